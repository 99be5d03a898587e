"""Fit, refine, audit and store one surrogate: ipmc.stages.surrogate.run_surrogate_fit."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.surrogate import run_surrogate_fit  # noqa: E402

run_surrogate_fit(
    snakemake.input[0],
    snakemake.wildcards.target,
    snakemake.params.settings,
    snakemake.output.surrogate,
    threads=snakemake.threads,
)
