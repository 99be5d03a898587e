"""Merge the front candidates of the design sample: ipmc.stages.design_search.run_design_merge."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.design_search import run_design_merge  # noqa: E402

run_design_merge(list(snakemake.input), snakemake.params.spec, snakemake.output[0], command=command)
