"""Uncertainty statistics of one species: ipmc.uncertainty.analyze_monte_carlo."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
import logging
import os
import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # the job's log, open until exit
logging.basicConfig(
    stream=sys.stderr, level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
)

from ipmc.config import sha256_of  # noqa: E402
from ipmc.io import open_cube, provenance, write_netcdf  # noqa: E402
from ipmc.uncertainty import analyze_monte_carlo  # noqa: E402

settings = snakemake.params.settings
cube = open_cube(snakemake.input.cube[0]).sel(species=snakemake.wildcards.species)
result = analyze_monte_carlo(
    cube,
    variables=settings["variables"],
    positive=settings["positive"],
    quantiles=settings["quantiles"],
    conf_level=settings["conf_level"],
    method=settings["interval"],
    tol=settings["cov_tol"],
    atol=settings["atol"],
)
history = result.attrs.get("history", "")
result.attrs.update(provenance(os.environ.get("IPMC_WORKFLOW_COMMAND")))
result.attrs["history"] = f"{history}\n{result.attrs['history']}".strip()
result.attrs["uncertainty_config_sha256"] = sha256_of(settings)
write_netcdf(result, snakemake.output[0])
logging.getLogger("uncertainty").info("wrote %s", snakemake.output[0])
