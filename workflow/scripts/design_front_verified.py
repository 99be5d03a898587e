"""front.nc: the strip fronts with the verified UVLM-level front: ipmc.stages.design_mf_audit."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.design_mf_audit import run_design_front_verified  # noqa: E402

run_design_front_verified(
    snakemake.input.strip,
    (list(snakemake.input.search) or [None])[0],
    (list(snakemake.input.audit) or [None])[0],
    (list(snakemake.input.uvlm) or [None])[0],
    snakemake.params.spec,
    snakemake.params.mf_spec,
    snakemake.output[0],
    command=command,
)
