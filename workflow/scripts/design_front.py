"""front.nc of the design search (robustness, picks, species): ipmc.stages.design_search."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.design_search import run_design_front  # noqa: E402

run_design_front(
    {"self_propelled": snakemake.input.self_propelled[0], "towed": snakemake.input.towed[0]},
    snakemake.params.spec,
    snakemake.output[0],
    command=command,
    threads=snakemake.threads,
)
