"""UVLM design points of one species with the strip theory's values:
ipmc.stages.fidelity.run_fidelity_design."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.fidelity import run_fidelity_design  # noqa: E402

run_fidelity_design(
    snakemake.params.spec,
    snakemake.wildcards.species,
    snakemake.params.settings,
    snakemake.output[0],
    command=command,
    threads=snakemake.threads,
)
