"""Total Sobol indices over a (voltage, speed) grid: ipmc.stages.sensitivity.run_maps."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.sensitivity import run_maps  # noqa: E402

run_maps(
    snakemake.params.spec,
    snakemake.wildcards.species,
    snakemake.params.settings,
    snakemake.output[0],
    command=command,
    threads=snakemake.threads,
)
