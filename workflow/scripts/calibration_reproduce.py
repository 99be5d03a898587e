"""The seed comparison with the calibrated fits:
ipmc.stages.calibration.run_calibrated_reproduction."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.calibration import run_calibrated_reproduction  # noqa: E402

run_calibrated_reproduction(
    snakemake.input.per_species,
    snakemake.input.joint,
    snakemake.params.model,
    snakemake.output[0],
    method=snakemake.params.method,
    command=command,
)
