"""Solve one chunk of the design sample: ipmc.stages.design_search.run_design_chunk."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.design_search import run_design_chunk  # noqa: E402

run_design_chunk(
    snakemake.params.spec,
    int(snakemake.wildcards.chunk),
    snakemake.output[0],
    threads=snakemake.threads,
)
