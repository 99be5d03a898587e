"""Fit, audit and store one multi-fidelity surrogate: ipmc.stages.fidelity_fit.run_fidelity_fit."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

log_to(snakemake.log[0])

from ipmc.stages.fidelity_fit import run_fidelity_fit  # noqa: E402

run_fidelity_fit(
    snakemake.input[0],
    snakemake.wildcards.target,
    snakemake.params.settings,
    snakemake.output.surrogate,
    threads=snakemake.threads,
)
