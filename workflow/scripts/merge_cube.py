"""Merge a study's shards into its cube (lazily): ipmc.stages.cubes.merge_shards."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.cubes import merge_shards  # noqa: E402

merge_shards(snakemake.input, snakemake.params.spec, snakemake.output[0], command=command)
