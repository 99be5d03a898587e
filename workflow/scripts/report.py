"""Write the HTML study report: ipmc.report.build.build_report."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
import logging
from pathlib import Path

from ipmc.stages.common import log_to

command = log_to(snakemake.log[0])  # the job's log; a damaged input is reported in one line

from ipmc.report.build import build_report, run_provenance  # noqa: E402

inputs = {key: list(snakemake.input[key]) for key in snakemake.input.keys()}
inputs["benchmarks"] = sorted(Path(snakemake.params.benchmarks).glob("**/*.tsv"))
path = build_report(
    inputs,
    snakemake.config,
    snakemake.output.html,
    provenance=run_provenance(snakemake.config, snakemake.params.configfiles, command=command),
    figures_dir=Path(snakemake.output.fig_08).parent,
)
logging.getLogger("report").info("wrote %s", path)
