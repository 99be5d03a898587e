"""The species' operating points at UVLM fidelity beside the strip theory:
ipmc.stages.fidelity_points.run_fidelity_points."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.fidelity_points import run_fidelity_points  # noqa: E402

run_fidelity_points(
    snakemake.params.spec,
    snakemake.wildcards.species,
    snakemake.params.settings,
    snakemake.output[0],
    command=command,
    threads=snakemake.threads,
)
