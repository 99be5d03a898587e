"""Sobol and Morris indices of one species: ipmc.stages.sensitivity.run_sobol."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.sensitivity import run_sobol  # noqa: E402

run_sobol(
    snakemake.params.spec,
    snakemake.wildcards.species,
    snakemake.params.settings,
    list(snakemake.input.surrogates),
    snakemake.output[0],
    command=command,
    threads=snakemake.threads,
)
