"""Lowest self-propelled lifting voltage per geometry: ipmc.stages.design_search."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.design_search import run_design_lowest_voltage  # noqa: E402

run_design_lowest_voltage(
    snakemake.params.spec, snakemake.output[0], command=command, threads=snakemake.threads
)
