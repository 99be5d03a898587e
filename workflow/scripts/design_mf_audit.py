"""The final fit and audit of the multi-fidelity search: ipmc.stages.design_mf_audit."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])

from ipmc.stages.design_mf_audit import run_mf_audit  # noqa: E402

run_mf_audit(
    snakemake.input.points,
    list(snakemake.input.blocks),
    snakemake.params.spec,
    snakemake.output.audit,
    snakemake.output.search,
    command=command,
    threads=snakemake.threads,
)
