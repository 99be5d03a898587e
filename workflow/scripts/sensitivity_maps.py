"""Total Sobol indices of one species over a (voltage, speed) grid: ipmc.sensitivity.map_study."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
import logging
import os
import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # the job's log, open until exit
logging.basicConfig(
    stream=sys.stderr, level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
)

from threadpoolctl import threadpool_limits  # noqa: E402

from ipmc.config import sha256_of  # noqa: E402
from ipmc.io import provenance, write_netcdf  # noqa: E402
from ipmc.sensitivity import map_study  # noqa: E402

with threadpool_limits(limits=snakemake.threads):
    result = map_study(
        snakemake.params.spec, snakemake.wildcards.species, snakemake.params.settings
    )
result.attrs.update(provenance(os.environ.get("IPMC_WORKFLOW_COMMAND")))
result.attrs["config_sha256"] = sha256_of(
    {"sensitivity": snakemake.params.settings, "study": snakemake.params.spec}
)
write_netcdf(result, snakemake.output[0])
logging.getLogger("sensitivity_maps").info("wrote %s", snakemake.output[0])
