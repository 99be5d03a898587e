"""Merge a study's shards into its cube (lazily, with dask): ipmc.io.merge_shards."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
import logging
import os
import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # the job's log, open until exit
logging.basicConfig(
    stream=sys.stderr, level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
)

from ipmc.io import merge_shards  # noqa: E402

path = merge_shards(
    snakemake.input,
    snakemake.params.spec,
    snakemake.output[0],
    command=os.environ.get("IPMC_WORKFLOW_COMMAND"),
)
logging.getLogger("merge_cube").info("wrote %s from %d shards", path, len(snakemake.input))
