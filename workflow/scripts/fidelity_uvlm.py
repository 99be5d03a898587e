"""The UVLM runs of one block of design points: ipmc.stages.fidelity.run_uvlm_block."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

log_to(snakemake.log[0])

from ipmc.stages.fidelity import run_uvlm_block  # noqa: E402

run_uvlm_block(
    snakemake.input[0],
    int(snakemake.wildcards.block),
    snakemake.params.points_per_job,
    snakemake.params.model,
    snakemake.params.settings,
    snakemake.output[0],
    threads=snakemake.threads,
)
