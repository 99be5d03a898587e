"""One UVLM job of a round of the multi-fidelity search: ipmc.stages.design_mf.run_mf_uvlm."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

log_to(snakemake.log[0])

from ipmc.stages.design_mf import run_mf_uvlm  # noqa: E402

run_mf_uvlm(
    snakemake.input[0],
    snakemake.wildcards.round,
    snakemake.wildcards.block,
    snakemake.params.spec,
    snakemake.output[0],
    threads=snakemake.threads,
)
