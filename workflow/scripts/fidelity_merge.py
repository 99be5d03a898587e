"""The fidelity cube of one species: ipmc.stages.fidelity.run_fidelity_merge."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.fidelity import run_fidelity_merge  # noqa: E402

run_fidelity_merge(
    snakemake.input.design,
    snakemake.input.points,
    snakemake.params.settings,
    snakemake.output[0],
    command=command,
)
