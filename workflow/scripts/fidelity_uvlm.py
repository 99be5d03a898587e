"""One UVLM run at one design point: ipmc.stages.fidelity.run_uvlm_point."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
from ipmc.stages.common import log_to

log_to(snakemake.log[0])

from ipmc.stages.fidelity import run_uvlm_point  # noqa: E402

run_uvlm_point(
    snakemake.input[0],
    int(snakemake.wildcards.point),
    snakemake.params.model,
    snakemake.params.settings,
    snakemake.output[0],
    threads=snakemake.threads,
)
