"""Calibration to the seed's numbers, per species and joint: ipmc.calibration.calibration_study."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
import json
import logging
import os
import sys
import tempfile
from pathlib import Path

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # the job's log, open until exit
logging.basicConfig(
    stream=sys.stderr, level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
)

from threadpoolctl import threadpool_limits  # noqa: E402

from ipmc.calibration import calibration_study  # noqa: E402
from ipmc.config import sha256_of  # noqa: E402
from ipmc.io import provenance  # noqa: E402


def write_json(obj, path):
    """Strict JSON, atomically (ipmc.io has no JSON writer yet; replace by it when it does)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(obj, f, indent=1, allow_nan=False)
        os.chmod(tmp, 0o644)  # mkstemp creates 0600; results are world-readable like the cubes
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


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
