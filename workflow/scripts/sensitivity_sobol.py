"""Sobol (solver, surrogates if given) and Morris indices: ipmc.sensitivity.sobol_study."""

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
from ipmc.sensitivity import sobol_study  # noqa: E402

surrogates = None
if snakemake.input.surrogates:
    from ipmc.surrogate import load

    surrogates = {s.name: s for s in (load(p) for p in snakemake.input.surrogates)}
with threadpool_limits(limits=snakemake.threads):
    result = sobol_study(
        snakemake.params.spec, snakemake.wildcards.species, snakemake.params.settings, surrogates
    )
result.attrs.update(provenance(os.environ.get("IPMC_WORKFLOW_COMMAND")))
result.attrs["config_sha256"] = sha256_of(
    {"sensitivity": snakemake.params.settings, "study": snakemake.params.spec}
)
write_netcdf(result, snakemake.output[0])
logging.getLogger("sensitivity").info("wrote %s", snakemake.output[0])
