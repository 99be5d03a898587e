"""Stage `uncertainty`: statistics of a Monte-Carlo cube per species (config `uncertainty`)."""

from __future__ import annotations

import logging
from collections.abc import Mapping

import xarray as xr

from ipmc.analysis.uncertainty import analyze_monte_carlo
from ipmc.study.config import sha256_of
from ipmc.study.io import open_cube, write_netcdf
from ipmc.study.provenance import provenance

__all__ = ["run_uncertainty"]

log = logging.getLogger(__name__)


def run_uncertainty(
    cube_path, species: str, settings: Mapping, output, *, command: str | None = None
) -> xr.Dataset:
    """Rule ``uncertainty``: :func:`ipmc.analysis.uncertainty.analyze_monte_carlo` of one
    species of the cube at ``cube_path``, written as netCDF."""
    cube = open_cube(cube_path).sel(species=species)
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
    result.attrs.update(provenance(command))
    result.attrs["history"] = f"{history}\n{result.attrs['history']}".strip()
    result.attrs["uncertainty_config_sha256"] = sha256_of(settings)
    write_netcdf(result, output)
    if result.attrs["n_dropped_max"]:
        log.warning(
            "%s: up to %d of %d samples per operating point are invalid and left out of the "
            "statistics (the file's <variable>_n_dropped)",
            species,
            result.attrs["n_dropped_max"],
            result.attrs["n_samples"],
        )
    return result
