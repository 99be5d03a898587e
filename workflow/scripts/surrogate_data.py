"""Surrogate designs of one species run through the solver: ipmc.surrogate.training_data."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
import logging
import os
import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # the job's log, open until exit
logging.basicConfig(
    stream=sys.stderr, level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
)

from threadpoolctl import threadpool_limits  # noqa: E402

from ipmc.io import provenance, write_netcdf  # noqa: E402
from ipmc.surrogate import training_data  # noqa: E402

with threadpool_limits(limits=snakemake.threads):
    data = training_data(
        snakemake.params.spec, snakemake.wildcards.species, snakemake.params.settings
    )
data.attrs.update(provenance(os.environ.get("IPMC_WORKFLOW_COMMAND")))
write_netcdf(data, snakemake.output[0])
invalid = {k: int((data[f"invalid_reason_{k}"] != 0).sum()) for k in ("train", "test")}
logging.getLogger("surrogate").info("wrote %s; invalid points %s", snakemake.output[0], invalid)
