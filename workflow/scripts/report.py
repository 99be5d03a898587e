"""Write the HTML study report: ipmc.report.build.build_report."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
import logging
import os
import sys
from pathlib import Path

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # the job's log, open until exit
logging.basicConfig(
    stream=sys.stderr, level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
)

from ipmc.report.build import build_report, run_provenance  # noqa: E402

inputs = {key: list(snakemake.input[key]) for key in snakemake.input.keys()}
inputs["benchmarks"] = sorted(Path(snakemake.params.benchmarks).glob("**/*.tsv"))
path = build_report(
    inputs,
    snakemake.config,
    snakemake.output.html,
    provenance=run_provenance(
        snakemake.config,
        snakemake.params.configfiles,
        command=os.environ.get("IPMC_WORKFLOW_COMMAND"),
    ),
    figures_dir=Path(snakemake.output.fig_08).parent,
)
logging.getLogger("report").info("wrote %s", path)
