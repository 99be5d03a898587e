"""The seed comparison with the config's nominal model: ipmc.reproduction.reproduce_study."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
import logging
import os
import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # the job's log, open until exit
logging.basicConfig(
    stream=sys.stderr, level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
)

from ipmc.io import provenance, write_json  # noqa: E402
from ipmc.reproduction import reproduce_study  # noqa: E402

result = reproduce_study(snakemake.params.model)
result["provenance"] = provenance(os.environ.get("IPMC_WORKFLOW_COMMAND"))
write_json(result, snakemake.output[0])
logging.getLogger("reproduction").info(
    "wrote %s (%d rows)", snakemake.output[0], len(result["rows"])
)
