"""Solve one chunk of a study into its netCDF shard: ipmc.cube.evaluate_chunk, then write."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
import logging
import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # the job's log, open until exit
logging.basicConfig(
    stream=sys.stderr, level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
)

from threadpoolctl import threadpool_limits  # noqa: E402

from ipmc.cube import evaluate_chunk  # noqa: E402
from ipmc.io import write_netcdf  # noqa: E402

with threadpool_limits(limits=snakemake.threads):
    shard = evaluate_chunk(
        snakemake.params.spec, int(snakemake.wildcards.chunk), delay=snakemake.params.delay
    )
write_netcdf(shard, snakemake.output[0])
