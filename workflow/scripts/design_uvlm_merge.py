"""uvlm.nc: the UVLM recheck of every pick of the main front: ipmc.stages.design_search_uvlm."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.design_search_uvlm import run_design_uvlm_merge  # noqa: E402

run_design_uvlm_merge(
    list(snakemake.input), snakemake.params.spec, snakemake.output[0], command=command
)
