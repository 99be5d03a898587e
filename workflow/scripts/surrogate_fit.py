"""Fit, refine, audit and store one surrogate: ipmc.surrogate.fit_target (+ its save)."""

# ruff: noqa: F821 -- `snakemake` is injected by Snakemake's script directive
import logging
import sys

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # the job's log, open until exit
logging.basicConfig(
    stream=sys.stderr, level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
)

import xarray as xr  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

from ipmc.surrogate import fit_target, save_study_surrogate  # noqa: E402

settings = snakemake.params.settings
with xr.open_dataset(snakemake.input[0], engine="netcdf4") as ds:
    data = ds.load()
with threadpool_limits(limits=snakemake.threads):
    surrogate, audit, history = fit_target(data, snakemake.wildcards.target, settings)
save_study_surrogate(surrogate, audit, history, data, settings, snakemake.output.surrogate)
log = logging.getLogger("surrogate")
for h in history:
    log.info(
        "round %d: n_train %d, test r2 %s, coverage %s",
        h["round"],
        h["n_train"],
        h.get("r2"),
        h.get("coverage"),
    )
log.info(
    "wrote %s: r2 %s, coverage %s, trusted %s",
    snakemake.output.surrogate,
    audit["r2"],
    audit["coverage"],
    audit["trusted"],
)
