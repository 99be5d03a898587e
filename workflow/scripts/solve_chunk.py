"""Solve one chunk of a study into its netCDF shard: ipmc.stages.cubes.solve_chunk."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.cubes import solve_chunk  # noqa: E402

solve_chunk(
    snakemake.params.spec,
    int(snakemake.wildcards.chunk),
    snakemake.output[0],
    bounds=tuple(snakemake.params.bounds),
    # a test aid read from the config, not a param: it changes how the job runs, not its result
    delay=float(snakemake.config["execution"]["debug_delay_s"]),
    threads=snakemake.threads,
)
