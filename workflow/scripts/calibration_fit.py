"""Calibration to the seed's numbers: ipmc.stages.calibration.run_calibration."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.calibration import run_calibration  # noqa: E402

run_calibration(
    snakemake.params.settings,
    snakemake.params.model,
    snakemake.output.per_species,
    snakemake.output.joint,
    command=command,
    threads=snakemake.threads,
)
