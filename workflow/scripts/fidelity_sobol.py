"""UVLM-level Sobol indices of one species at the sensitivity stage's operating point:
ipmc.stages.fidelity_sobol.run_fidelity_sobol."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.fidelity_sobol import run_fidelity_sobol  # noqa: E402

run_fidelity_sobol(
    snakemake.params.spec,
    snakemake.wildcards.species,
    snakemake.params.settings,
    snakemake.params.sensitivity,
    list(snakemake.input.surrogates),
    snakemake.output[0],
    command=command,
    threads=snakemake.threads,
)
