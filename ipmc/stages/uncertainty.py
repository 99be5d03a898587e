"""Stage `uncertainty`: statistics of a Monte-Carlo cube per species (config `uncertainty`)."""

from __future__ import annotations

import logging
from collections.abc import Mapping

import xarray as xr

from ipmc.analysis.uncertainty import analyze_monte_carlo
from ipmc.study.config import sha256_of
from ipmc.study.cube import INVALID_REASON, REASONS
from ipmc.study.io import open_cube, write_netcdf
from ipmc.study.provenance import provenance

__all__ = ["run_uncertainty"]

log = logging.getLogger(__name__)


def run_uncertainty(
    cube_path, species: str, settings: Mapping, output, *, command: str | None = None
) -> xr.Dataset:
    """Rule ``uncertainty``: :func:`ipmc.analysis.uncertainty.analyze_monte_carlo` of one
    species of the cube at ``cube_path``, written as netCDF. Invalid samples (every
    ``invalid_reason`` of :data:`ipmc.study.cube.REASONS`, the strip theory's validity domain
    among them) are in no statistic: ``{v}_n_valid`` counts the valid ones per operating point
    and the attrs ``n_points``, ``n_invalid`` and ``n_invalid_<reason>`` the species' points."""
    cube = open_cube(cube_path).sel(species=species)
    # the species' own invalid points by reason (the cube's attrs count every species)
    reason = cube[INVALID_REASON].values
    counts = {f"n_invalid_{n}": int((reason == k).sum()) for k, n in REASONS.items() if k}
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
    # statistics are over the valid samples only ({v}_n_valid per operating point)
    result.attrs.update(counts, n_invalid=sum(counts.values()), n_points=int(reason.size))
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
