"""Stage `sensitivity`: Sobol and Morris indices of the solver (and of the surrogates) at the
config's operating point, and total-index maps over (voltage, speed) (config `sensitivity`).

:func:`study_problem` turns a ``monte_carlo`` study's uncertain inputs into a Sobol problem and
the unit-cube transform of its Monte-Carlo design (:func:`ipmc.study.design.uncertain_inputs`);
:func:`sobol_study` and :func:`map_study` run :mod:`ipmc.analysis.sensitivity` on the solver
model at the operating point.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

from ipmc.analysis.sensitivity import (
    Transform,
    compare,
    make_problem,
    morris,
    performance_model,
    sensitivity_map,
    sobol_indices,
    surrogate_model,
)
from ipmc.analysis.surrogate import load
from ipmc.seed import SPECIES
from ipmc.study.adapters import nominal_model
from ipmc.study.config import sha256_of
from ipmc.study.design import axis_values, uncertain_inputs
from ipmc.study.io import provenance, write_netcdf

__all__ = [
    "MORRIS_PREFIX",
    "POINT_ATTRS",
    "SURROGATE_PREFIX",
    "map_study",
    "operating_point",
    "prefixed_name",
    "run_maps",
    "run_sobol",
    "sobol_study",
    "study_problem",
]

MORRIS_PREFIX = "morris"
"""Prefix of the Morris variables in :func:`sobol_study`'s result (``morris_mu_star``, ...)."""

SURROGATE_PREFIX = "surrogate"
"""Prefix of the surrogate Sobol run's bookkeeping variables (``surrogate_status``, ...)."""


POINT_ATTRS = {
    "species": "species",
    "aero_method": "method",
    "voltage": "voltage",
    "pitch": "pitch_deg",
    "speed": "speed",
}
"""Global attributes of the Sobol result naming its species and operating point, by the cubes'
dimension names (:data:`ipmc.study.design.CONDITIONS`); the maps carry species, method, pitch."""


def operating_point(attrs: Mapping) -> dict[str, object]:
    """The species and operating point a sensitivity file was computed at (``{dim: value}``,
    pitch [deg], speed [m/s], voltage [V]), from its global attributes."""
    return {dim: attrs[name] for dim, name in POINT_ATTRS.items() if name in attrs}


def prefixed_name(prefix: str, name: str) -> str:
    """The name of variable ``name`` of a part stored under ``prefix`` (``morris_mu_star``)."""
    return f"{prefix}_{name}"


def study_problem(spec: Mapping, species: str) -> tuple[dict, Transform]:
    """Sobol problem and unit-cube transform of a ``monte_carlo`` study's uncertain inputs.

    The inputs are the study's ``parameters`` (in their order), mapped exactly as the
    Monte-Carlo design maps them (:func:`ipmc.study.design.uncertain_inputs`: the marginal's
    inverse CDF, times the species' nominal for a relative draw). The problem's bounds are the
    unit interval (the transform does the mapping); its ``dists`` entry records the marginals.
    """
    names, transform, descriptions = uncertain_inputs(spec, species)
    problem = make_problem({n: (0.0, 1.0) for n in names})
    problem["dists"] = list(descriptions)
    return problem, transform


# --------------------------------------------------------------------------------------------
# study-level entry points (one call per pipeline job)
# --------------------------------------------------------------------------------------------


def _operating_model(spec: Mapping, species: str, settings: Mapping, *, fixed_speed: bool):
    """The solver model of a species at the settings' operating point and nominal model."""
    # the config mapping of the cubes (degrees -> radians, null -> inf)
    model_cfg = spec["model"]
    material, aero = nominal_model(model_cfg)
    op = settings["operating_point"]
    return performance_model(
        SPECIES[species],
        material,
        aero,
        pitch=float(np.deg2rad(op["pitch"])),
        speed=float(op["speed"][species]) if fixed_speed else None,
        voltage=float(op["voltage"]) if fixed_speed else None,
        targets=tuple(settings["targets"]),
        method=settings["method"],
        n_phase=int(model_cfg["n_phase"]),
        n_strips=int(model_cfg["n_strips"]),
        n_modes=int(model_cfg["n_modes"]),
    )


def _sobol_options(settings: Mapping, transform: Transform) -> dict:
    """Keyword arguments of the analyses from the ``sobol`` settings (seed, bootstrap, policy)."""
    sob = settings["sobol"]
    return {
        "seed": int(sob["seed"]),
        "transform": transform,
        "n_bootstrap": int(sob["n_bootstrap"]),
        "conf_level": float(sob["conf_level"]),
        "nonfinite": sob["nonfinite"],
    }


def sobol_study(
    spec: Mapping,
    species: str,
    settings: Mapping,
    surrogates: Mapping[str, object] | None = None,
) -> xr.Dataset:
    """Morris screening, direct Sobol and (optionally) surrogate Sobol with the comparison.

    ``spec`` is the ``monte_carlo`` study specification (its input distributions and nominal
    model); ``settings`` the ``sensitivity`` config section (keys ``method``, ``targets``,
    ``operating_point`` {voltage [V], pitch [deg], speed {species: m/s}}, ``sobol``
    {n_base, n_base_surrogate, n_bootstrap, conf_level, seed, nonfinite}, ``morris``
    {n_trajectories, num_levels}). ``surrogates`` maps targets to fitted surrogates whose
    inputs are the study's input names (plus any of voltage, pitch [deg], speed fixed at the
    operating point). Returns one Dataset with dims (target, input): the solver's
    :func:`sobol_indices` variables unprefixed (``S1``, ``S1_conf``, ``ST``, ``ST_conf``,
    ``n_nonfinite``, ``status``...), :func:`morris`'s prefixed ``morris_``, and with surrogates
    the :func:`compare` table (``direct``, ``direct_conf``, ``surrogate``, ``surrogate_conf``,
    ``difference``, ``disagree`` over an ``index`` dim S1/ST, ``n_disagree``) and
    ``surrogate_n_nonfinite``, ``surrogate_status``, ``surrogate_n_clipped`` (Sobol points
    outside a surrogate's training bounds, predicted at the nearest bound).
    """
    problem, transform = study_problem(spec, species)
    common = _sobol_options(settings, transform)
    model = _operating_model(spec, species, settings, fixed_speed=True)
    direct = sobol_indices(model, problem, int(settings["sobol"]["n_base"]), **common)
    mor = settings["morris"]
    screening = morris(
        model, problem, int(mor["n_trajectories"]), num_levels=int(mor["num_levels"]), **common
    )
    parts = [_without_attrs(direct), _prefixed(screening, MORRIS_PREFIX)]
    if surrogates:
        parts += _surrogate_parts(direct, problem, species, settings, surrogates, common)
    # outer join: the surrogate parts may cover fewer targets than the solver's
    out = xr.merge(parts, join="outer", combine_attrs="drop")
    out.attrs.update(_sobol_attrs(problem, species, settings, with_surrogates=bool(surrogates)))
    return out


def _surrogate_parts(direct, problem, species, settings, surrogates, common) -> list[xr.Dataset]:
    """Sobol indices of the surrogates at the operating point and their comparison table."""
    op = settings["operating_point"]
    fixed = {
        "voltage": float(op["voltage"]),
        "pitch": float(op["pitch"]),
        "speed": float(op["speed"][species]),
    }
    sm = surrogate_model(
        {t: s for t, s in surrogates.items() if t in settings["targets"]},
        fixed={k: v for k, v in fixed.items() if k not in problem["names"]},
        out_of_bounds="clip",
    )
    sur = sobol_indices(sm, problem, int(settings["sobol"]["n_base_surrogate"]), **common)
    clipped = xr.DataArray(
        [sm.n_clipped.get(t, 0) for t in sur["target"].values],
        dims="target",
        attrs={
            "units": "1",
            "long_name": "Sobol points outside the surrogate's bounds"
            " (predicted at the nearest bound)",
        },
    )
    return [
        _prefixed(sur[["n_nonfinite", "status"]], SURROGATE_PREFIX),
        xr.Dataset(
            {prefixed_name(SURROGATE_PREFIX, "n_clipped"): clipped},
            coords={"target": sur["target"]},
        ),
        _without_attrs(compare(direct, sur)),
    ]


def _sobol_attrs(problem, species, settings, *, with_surrogates: bool) -> dict:
    """Global attributes of :func:`sobol_study`'s result: operating point and Sobol settings."""
    sob, op = settings["sobol"], settings["operating_point"]
    point = {
        "species": species,
        "aero_method": settings["method"],
        "voltage": float(op["voltage"]),
        "pitch": float(op["pitch"]),
        "speed": float(op["speed"][species]),
    }
    return {
        **{POINT_ATTRS[k]: v for k, v in point.items()},
        "n_base": int(sob["n_base"]),
        "n_base_surrogate": int(sob["n_base_surrogate"]) if with_surrogates else -1,
        "seed": int(sob["seed"]),
        "n_bootstrap": int(sob["n_bootstrap"]),
        "conf_level": float(sob["conf_level"]),
        "nonfinite_policy": sob["nonfinite"],
        "input_distributions": "; ".join(
            f"{n}: {d}" for n, d in zip(problem["names"], problem["dists"], strict=True)
        ),
        "disagree_rule": "|S_direct - S_surrogate| > conf_direct + conf_surrogate",
    }


def _without_attrs(ds: xr.Dataset) -> xr.Dataset:
    """A copy of ``ds`` without its global attributes (the merged result sets its own)."""
    out = ds.copy()
    out.attrs = {}
    return out


def _prefixed(ds: xr.Dataset, prefix: str) -> xr.Dataset:
    """``ds`` with every data variable renamed ``{prefix}_{name}``, without global attributes."""
    out = ds.rename({v: prefixed_name(prefix, v) for v in ds.data_vars})
    out.attrs = {}
    return out


def map_study(spec: Mapping, species: str, settings: Mapping) -> xr.Dataset:
    """Total Sobol indices of every target on the settings' (voltage, speed) grid.

    ``settings["maps"]`` gives ``n_base`` and the ``voltage`` [V] and ``speed`` [m/s] axes
    (config axis forms); the pitch is the operating point's. One Saltelli sample broadcast
    over the grid (:func:`sensitivity_map`). Dims ``(input, voltage, speed)``.
    """
    problem, transform = study_problem(spec, species)
    maps = settings["maps"]
    model = _operating_model(spec, species, settings, fixed_speed=False)
    grid = {"voltage": axis_values(maps["voltage"]), "speed": axis_values(maps["speed"])}
    ds = sensitivity_map(
        model,
        problem,
        grid,
        int(maps["n_base"]),
        chunk_size=int(maps.get("chunk_size", 2**14)),
        **_sobol_options(settings, transform),
    )
    ds["voltage"].attrs = {"units": "V", "long_name": "amplitude of the harmonic drive voltage"}
    ds["speed"].attrs = {"units": "m s-1", "long_name": "flight speed U"}
    point = {
        "species": species,
        "aero_method": settings["method"],
        "pitch": float(settings["operating_point"]["pitch"]),
    }
    ds.attrs.update({POINT_ATTRS[k]: v for k, v in point.items()})
    return ds


def _stage_attrs(result: xr.Dataset, settings: Mapping, spec: Mapping, command) -> xr.Dataset:
    result.attrs.update(provenance(command))
    result.attrs["config_sha256"] = sha256_of({"sensitivity": settings, "study": spec})
    return result


def run_sobol(
    spec: Mapping,
    species: str,
    settings: Mapping,
    surrogate_paths,
    output,
    *,
    command: str | None = None,
    threads: int = 1,
) -> xr.Dataset:
    """Rule ``sensitivity_sobol``: :func:`sobol_study`, with the stored surrogates if any."""
    surrogates = None
    if surrogate_paths:
        surrogates = {s.name: s for s in (load(p) for p in surrogate_paths)}
    with threadpool_limits(limits=threads):
        result = sobol_study(spec, species, settings, surrogates)
    write_netcdf(_stage_attrs(result, settings, spec, command), output)
    return result


def run_maps(
    spec: Mapping, species: str, settings: Mapping, output, *, command=None, threads: int = 1
) -> xr.Dataset:
    """Rule ``sensitivity_maps``: :func:`map_study` written as netCDF."""
    with threadpool_limits(limits=threads):
        result = map_study(spec, species, settings)
    write_netcdf(_stage_attrs(result, settings, spec, command), output)
    return result
