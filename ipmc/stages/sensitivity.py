"""Stage `sensitivity`: Sobol and Morris indices of the solver (and of a surrogate, with its
own uncertainty) at the config's operating point, and total-index maps over (voltage, speed)
(config `sensitivity`).

:func:`study_problem` turns a ``monte_carlo`` study's uncertain inputs into a Sobol problem and
the unit-cube transform of its Monte-Carlo design (:func:`ipmc.study.experiments.uncertain_inputs`);
:func:`sobol_study` and :func:`map_study` run :mod:`ipmc.analysis.sensitivity` on the solver
model at the operating point; the surrogate half of :func:`sobol_study` (Q^2 gate, global or
local surrogate, posterior indices, agreement with the solver) is
:mod:`ipmc.stages.sensitivity_surrogate`.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

from ipmc.analysis.sensitivity import (
    Transform,
    make_problem,
    morris,
    performance_model,
    sensitivity_map,
    sobol_indices,
)
from ipmc.analysis.surrogate import load
from ipmc.seed import SPECIES
from ipmc.stages.sensitivity_surrogate import STALL_OUTPUT, surrogate_parts
from ipmc.study.adapters import nominal_model, performance_options
from ipmc.study.config import sha256_of
from ipmc.study.experiments import axis_values, uncertain_inputs
from ipmc.study.formats.sensitivity import GATE_REASON, MORRIS_PREFIX, POINT_ATTRS, prefixed_name
from ipmc.study.io import write_netcdf
from ipmc.study.provenance import provenance

__all__ = [
    "map_study",
    "run_maps",
    "run_sobol",
    "sobol_study",
    "study_problem",
]

log = logging.getLogger(__name__)


def study_problem(spec: Mapping, species: str) -> tuple[dict, Transform]:
    """Sobol problem and unit-cube transform of a ``monte_carlo`` study's uncertain inputs.

    The inputs are the study's ``parameters`` (in their order), mapped exactly as the
    Monte-Carlo design maps them (:func:`ipmc.study.experiments.uncertain_inputs`: the marginal's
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


def _operating_model(
    spec: Mapping, species: str, settings: Mapping, *, fixed_speed: bool, extra=()
):
    """The solver model of a species at the settings' operating point and nominal model
    (outputs: the settings' targets, then the Performance fields ``extra``)."""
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
        targets=tuple(dict.fromkeys([*settings["targets"], *extra])),
        method=settings["method"],
        **performance_options(model_cfg),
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
    """Morris screening, direct Sobol and (optionally) the surrogate's posterior Sobol indices.

    ``spec`` is the ``monte_carlo`` study specification (its input distributions and nominal
    model); ``settings`` the ``sensitivity`` config section (keys ``method``, ``targets``,
    ``operating_point`` {voltage [V], pitch [deg], speed {species: m/s}}, ``sobol``
    {n_base, n_base_surrogate, n_bootstrap, conf_level, seed, nonfinite}, ``morris``
    {n_trajectories, num_levels}, and for the surrogate part ``surrogate`` (bool),
    ``surrogate_source``, ``surrogate_gate``, ``posterior``, ``local_surrogate``).
    ``surrogates`` maps targets to the surrogate stage's (global) surrogates, whose inputs are
    the study's input names plus any of voltage, pitch [deg], speed (fixed at the operating
    point).

    Returns one Dataset with dims (target, input): the solver's :func:`sobol_indices` variables
    unprefixed (``S1``, ``S1_conf``, ``ST``, ``ST_conf``, ``n_nonfinite``, ``status``...) and
    :func:`morris`'s prefixed ``morris_``. With ``settings["surrogate"]`` (and a global
    surrogate or ``surrogate_source`` other than ``global``), the variables of
    :func:`ipmc.stages.sensitivity_surrogate.surrogate_parts` (names: the constants of that
    module): the posterior indices (dims target, input, index), Q^2 of the global and local
    surrogates, the source used and why, the gate's verdict and reason, and per index the
    agreement with the solver.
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
    extra = {}
    if _with_surrogates(settings, surrogates):
        op = settings["operating_point"]
        fixed = {
            "voltage": float(op["voltage"]),
            "pitch": float(op["pitch"]),
            "speed": float(op["speed"][species]),
        }
        # the check points also tell where the flow stalls (a kink a smooth GP cannot follow)
        solver = _operating_model(spec, species, settings, fixed_speed=True, extra=(STALL_OUTPUT,))
        part, extra = surrogate_parts(
            direct, problem, transform, solver, fixed, settings, surrogates
        )
        parts.append(part)
    out = xr.merge(parts, join="outer", combine_attrs="drop_conflicts")
    out.attrs.update(_sobol_attrs(problem, species, settings))
    out.attrs.update(extra)
    return out


def _with_surrogates(settings: Mapping, surrogates) -> bool:
    """Whether :func:`sobol_study` runs the surrogate part."""
    if not settings.get("surrogate", False):
        return False
    if surrogates or settings["surrogate_source"] != "global":
        return True
    log.warning(
        "sensitivity.surrogate_source is global but the surrogate stage provides no "
        "surrogates: no surrogate indices"
    )
    return False


def _sobol_attrs(problem, species, settings) -> dict:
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
        "seed": int(sob["seed"]),
        "n_bootstrap": int(sob["n_bootstrap"]),
        "conf_level": float(sob["conf_level"]),
        "nonfinite_policy": sob["nonfinite"],
        "input_distributions": "; ".join(
            f"{n}: {d}" for n, d in zip(problem["names"], problem["dists"], strict=True)
        ),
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
    if GATE_REASON in result:  # the surrogate's gate per target (the report words its verdict)
        for target in result["target"].values:
            reason = result[GATE_REASON].sel(target=target).item()
            log.info("%s: surrogate gate: %s", target, reason)
    return result


def run_maps(
    spec: Mapping, species: str, settings: Mapping, output, *, command=None, threads: int = 1
) -> xr.Dataset:
    """Rule ``sensitivity_maps``: :func:`map_study` written as netCDF."""
    with threadpool_limits(limits=threads):
        result = map_study(spec, species, settings)
    write_netcdf(_stage_attrs(result, settings, spec, command), output)
    return result
