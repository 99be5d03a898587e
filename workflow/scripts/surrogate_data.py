"""Surrogate designs of one species run through the solver:
ipmc.stages.surrogate.run_surrogate_data."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.surrogate import run_surrogate_data  # noqa: E402

run_surrogate_data(
    snakemake.params.spec,
    snakemake.wildcards.species,
    snakemake.params.settings,
    snakemake.output[0],
    command=command,
    threads=snakemake.threads,
)
