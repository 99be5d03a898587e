"""Uncertainty statistics of one species: ipmc.stages.uncertainty.run_uncertainty."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.uncertainty import run_uncertainty  # noqa: E402

run_uncertainty(
    snakemake.input.cube[0],
    snakemake.wildcards.species,
    snakemake.params.settings,
    snakemake.output[0],
    command=command,
)
