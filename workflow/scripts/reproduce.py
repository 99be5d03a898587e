"""The seed comparison and the mode shapes with the config's nominal model:
ipmc.stages.reproduction.run_reproduction."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.reproduction import run_reproduction  # noqa: E402

run_reproduction(
    snakemake.params.model,
    snakemake.output.comparison,
    mode_shapes_output=snakemake.output.mode_shapes,
    command=command,
)
