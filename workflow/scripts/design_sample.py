"""The design sample cube from the shards: ipmc.stages.design_search.run_design_sample."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.design_search import run_design_sample  # noqa: E402

run_design_sample(
    list(snakemake.input), snakemake.params.spec, snakemake.output[0], command=command
)
