"""The seed comparison rerun with the calibrated fits: ipmc.calibration.calibrated_reproduction."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
import json
import logging
import os
import sys
from pathlib import Path

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # the job's log, open until exit
logging.basicConfig(
    stream=sys.stderr, level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
)

from ipmc.calibration import calibrated_reproduction  # noqa: E402
from ipmc.io import provenance, write_json  # noqa: E402

fits = {
    "per_species": json.loads(Path(snakemake.input.per_species).read_text())["per_species"],
    "joint": json.loads(Path(snakemake.input.joint).read_text())["joint"],
}
rows = calibrated_reproduction(fits, snakemake.params.model, method=snakemake.params.method)
rows["provenance"] = provenance(os.environ.get("IPMC_WORKFLOW_COMMAND"))
write_json(rows, snakemake.output[0])
logging.getLogger("calibration_reproduction").info("wrote %s", snakemake.output[0])
