"""The batch of one round of the multi-fidelity search: ipmc.stages.design_mf.run_mf_round."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.design_mf import run_mf_round  # noqa: E402

run_mf_round(
    snakemake.input.points,
    list(snakemake.input.blocks),
    snakemake.wildcards.round,
    snakemake.params.spec,
    snakemake.output[0],
    command=command,
    threads=snakemake.threads,
)
