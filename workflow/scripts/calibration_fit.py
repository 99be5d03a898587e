"""Calibration to the seed's numbers, per species and joint: ipmc.calibration.calibration_study."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
import logging
import os
import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # the job's log, open until exit
logging.basicConfig(
    stream=sys.stderr, level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
)

from threadpoolctl import threadpool_limits  # noqa: E402

from ipmc.calibration import calibration_study  # noqa: E402
from ipmc.config import sha256_of  # noqa: E402
from ipmc.io import provenance, write_json  # noqa: E402

with threadpool_limits(limits=snakemake.threads):
    result = calibration_study(snakemake.params.settings, snakemake.params.model)
meta = {
    **provenance(os.environ.get("IPMC_WORKFLOW_COMMAND")),
    "config_sha256": sha256_of(
        {"calibration": snakemake.params.settings, "model": snakemake.params.model}
    ),
}
write_json({"provenance": meta, "per_species": result["per_species"]}, snakemake.output.per_species)
write_json({"provenance": meta, "joint": result["joint"]}, snakemake.output.joint)
logging.getLogger("calibration").info("verdict: %s", result["joint"]["verdict"]["summary"])
