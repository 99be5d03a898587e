"""Extract and polish one front of the design search: ipmc.stages.design_search."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.design_search import run_design_polish  # noqa: E402

run_design_polish(
    snakemake.input[0],
    snakemake.params.spec,
    snakemake.wildcards.front,
    snakemake.output[0],
    command=command,
    threads=snakemake.threads,
)
