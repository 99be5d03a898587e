"""The UVLM recheck of one pick of the main front: ipmc.stages.design_search_uvlm."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.design_search_uvlm import run_design_uvlm  # noqa: E402

run_design_uvlm(
    snakemake.input[0],
    snakemake.wildcards.pick,
    snakemake.params.spec,
    snakemake.output[0],
    command=command,
    threads=snakemake.threads,
)
