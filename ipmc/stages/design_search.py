"""Stage `design`: the design search beyond the three species (config section ``design``).

The jobs of ``workflow/rules/design.smk``, each one function here, each taking the part of
:func:`ipmc.study.config.design_search.design_spec` it computes from
(:func:`ipmc.study.config.design_search.design_part`) and writing one file atomically:

- :func:`run_design_chunk`: chunk ``k`` of the nested sample (whole geometries) through the
  solver; its shard holds the chunk's front candidates (the points of its main and towed
  fronts, float64 unit-box coordinates), the chunk's counts and its evaluated points (float32,
  for the sample cube). Chunks compose exactly (:mod:`ipmc.analysis.design_search.search`).
- :func:`run_design_merge`: the candidates of every shard, checked against the spec.
- :func:`run_design_sample`: the sample cube from the shards (lazily).
- :func:`run_design_polish`: one front (self-propelled or towed), extracted exactly and
  polished (one job per front: the two cost about the same and run in parallel).
- :func:`run_design_lowest_voltage`: the lowest self-propelled lifting voltage per geometry of
  a grid over the box and per species (independent of the sample: it runs beside it).
- :func:`run_design_front`: ``front.nc``: both fronts, the main front's robustness under the
  Monte-Carlo study's uncertainty, the picked designs with their flags and the species at
  their own operating points against both fronts.

Seeds: the sample ``seed``, ``seed + 1``, ``seed + 2``; the polishing ``seed + 3`` (as
:func:`ipmc.analysis.design_search.search.run_search`, so the stage's fronts are those of
``run_search`` on the same sample); the robustness draws ``seed + 4``.
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

from ipmc.analysis.design_search.front import Constraints, Objective
from ipmc.analysis.design_search.picks import (
    BOUND_TOL,
    NEGATIVE_POWER,
    compare_points,
    pick_designs,
)
from ipmc.analysis.design_search.robust import robustness
from ipmc.analysis.design_search.search import (
    chunk_candidates,
    front_dataset,
    merge_candidates,
    search_front,
)
from ipmc.analysis.design_search.space import DesignSpace, design_space, sample_unit
from ipmc.analysis.design_search.voltage import lowest_voltage
from ipmc.physics.units import deg_to_rad
from ipmc.seed import SPECIES
from ipmc.stages import design_search_files as files
from ipmc.study.adapters import nominal_model, performance_options
from ipmc.study.config import canonical_json, sha256_of
from ipmc.study.config.design_search import PARTS, design_chunks, geometries_per_chunk
from ipmc.study.formats.design_search import COUNTS, FRONTS
from ipmc.study.io import open_cube, write_netcdf
from ipmc.study.provenance import provenance

__all__ = [
    "constraints_of",
    "objectives_of",
    "polish_options",
    "run_design_chunk",
    "run_design_front",
    "run_design_lowest_voltage",
    "run_design_merge",
    "run_design_polish",
    "run_design_sample",
    "space_of",
    "species_designs",
]

log = logging.getLogger(__name__)

TITLE = "IPMC flapping wing: design search beyond the three species"

# --------------------------------------------------------------------------------------------
# The spec as the library's objects
# --------------------------------------------------------------------------------------------


def space_of(spec: Mapping) -> DesignSpace:
    """The design space of a spec: its bounds (edge units), the ``model``'s nominal material,
    aerodynamics and discretisation, the spec's aerodynamic ``method``."""
    material, aero = nominal_model(spec["model"])
    model = spec["model"]
    return design_space(
        {name: (b["min"], b["max"]) for name, b in spec["bounds"].items()},
        material=material,
        aero=aero,
        method=spec["method"],
        **performance_options(model),
        **structure_options(spec),
    )


def structure_options(spec: Mapping) -> dict:
    """The design space's structural model (``design.structure`` and its resolved limits)."""
    structure = spec.get("structure", "linear")
    if structure == "linear":
        return {"structure": "linear"}
    limits = spec["structure_limits"]
    return {
        "structure": structure,
        "small_slope_limit": math.radians(limits["small_slope_deg"]),
        "fast_limit": math.radians(limits["fast_limit_deg"]),
    }


def constraints_of(spec: Mapping) -> Constraints:
    """The main front's constraints (the validity limit converted from degrees)."""
    return Constraints(max_flapping_angle=math.radians(spec["constraints"]["max_flapping_angle"]))


def objectives_of(spec: Mapping) -> tuple[Objective, ...]:
    """The spec's objectives, in order."""
    return tuple(Objective(o["output"], o["sense"]) for o in spec["objectives"])


def polish_options(spec: Mapping) -> dict:
    """Keyword arguments of :func:`~ipmc.analysis.design_search.search.search_front`."""
    p = spec["polish"]
    return {
        "rounds": p["rounds"],
        "max_centers": p["max_centers"],
        "max_starts": p["max_starts"],
        "refine_options": {"rounds": p["refine_rounds"], "n_local": p["refine_n_local"]},
        "epsilon_options": {"rounds": p["converge_rounds"], "n_local": p["converge_n_local"]},
        "slsqp_options": {"max_iter": p["slsqp_max_iter"]},
    }


def species_designs(spec: Mapping) -> dict[str, dict[str, float]]:
    """Each species of the spec at its own operating point: variables [SI, rad]."""
    op = spec["operating_point"]
    designs = {}
    for name in spec["species"]:
        wing = SPECIES[name]
        designs[name] = {
            "length": float(wing.length),
            "width": float(wing.width),
            "thickness": float(wing.thickness),
            "clamp_length": float(wing.clamp_length),
            "voltage": float(op["voltage"]),
            "pitch": float(deg_to_rad(op["pitch"])),
            "speed": float(op["speed"][name]),
        }
    return designs


def _attrs(spec: Mapping, command: str | None, **extra) -> dict:
    """Global attrs: title, CF conventions, provenance, the spec and its sha256, seed."""
    return {
        "title": TITLE,
        "Conventions": "CF-1.8",
        **provenance(command or "ipmc.stages.design_search"),
        "config": canonical_json(spec),
        "config_sha256": sha256_of(spec),
        "seed": int(spec["seed"]) if "seed" in spec else "none (deterministic grid)",
        **extra,
    }


def _check_sha(path, attrs: Mapping, spec: Mapping) -> None:
    expected = sha256_of(spec)
    if attrs.get("config_sha256") != expected:
        raise ValueError(
            f"{path} was computed from another configuration (config_sha256 "
            f"{attrs.get('config_sha256')}, expected {expected}); delete it and rerun"
        )


# --------------------------------------------------------------------------------------------
# The sample: chunk jobs, the candidates' merge, the sample cube
# --------------------------------------------------------------------------------------------


def run_design_chunk(
    spec: Mapping, chunk: int, output: str | os.PathLike, *, threads: int = 1
) -> Path:
    """Rule ``design_chunk``: chunk ``chunk`` of the sample (spec part ``sample``)."""
    n = design_chunks(spec)
    if not 0 <= int(chunk) < n:
        raise ValueError(f"chunk must be in [0, {n - 1}] for this sample, got {chunk!r}")
    sample = spec["sample"]
    per = geometries_per_chunk(spec)
    start, stop = int(chunk) * per, min(sample["n_geometries"], (int(chunk) + 1) * per)
    space, constraints = space_of(spec), constraints_of(spec)
    clock = time.perf_counter()
    with threadpool_limits(limits=threads):
        u_g, u_c = sample_unit(
            space,
            sample["n_geometries"],
            sample["n_conditions"],
            kind=sample["design"],
            seed=spec["seed"],
        )
        candidates, (values, outputs) = chunk_candidates(
            space,
            u_g[start:stop],
            u_c[start:stop],
            constraints=constraints,
            objectives=objectives_of(spec),
            return_sample=True,
        )
    shard = files.sample_part(space, values, outputs, constraints, first_geometry=start)
    shard = shard.merge(files.candidates_part(candidates["u"].values, space.names))
    counts = {k: int(candidates.attrs[k]) for k in COUNTS}
    shard.attrs = {
        "title": f"{TITLE}: chunk {int(chunk)} of the sample",
        "Conventions": "CF-1.8",
        "config_sha256": sha256_of(spec),
        "chunk": int(chunk),
        "geometry_start": start,
        "geometry_stop": stop,
        **counts,
    }
    log.info(
        "chunk %d: geometries %d-%d, %d points solved in %.1f s; %d candidates, %d feasible",
        int(chunk),
        start,
        stop - 1,
        counts["n_points"],
        time.perf_counter() - clock,
        shard.sizes["candidate"],
        counts["n_feasible"],
    )
    return write_netcdf(shard, output)


def _open_shards(paths: Sequence, spec: Mapping) -> list[xr.Dataset]:
    """Every shard (lazily), checked against ``spec``, in geometry order, covering the sample."""
    opened = sorted(
        ((p, open_cube(p)) for p in paths), key=lambda pair: pair[1].attrs["geometry_start"]
    )
    try:
        position = 0
        for path, ds in opened:
            _check_sha(path, ds.attrs, spec)
            if ds.attrs["geometry_start"] != position:
                raise ValueError(
                    f"shard {path} starts at geometry {ds.attrs['geometry_start']}, expected "
                    f"{position}: shards are missing or overlap"
                )
            position = int(ds.attrs["geometry_stop"])
        if position != spec["sample"]["n_geometries"]:
            raise ValueError(
                f"the shards cover {position} geometries, the sample has "
                f"{spec['sample']['n_geometries']}: shards are missing"
            )
    except ValueError:
        for _, ds in opened:
            ds.close()
        raise
    return [ds for _, ds in opened]


def _counts(shards: Sequence[xr.Dataset]) -> dict[str, int]:
    return {k: int(sum(int(ds.attrs[k]) for ds in shards)) for k in COUNTS}


def run_design_merge(
    paths: Sequence, spec: Mapping, output: str | os.PathLike, *, command: str | None = None
) -> Path:
    """Rule ``design_merge``: the front candidates of every shard (spec part ``sample``)."""
    shards = _open_shards(paths, spec)
    try:
        parts = [
            files.library_candidates(ds[["u", "variable_name"]].load(), ds.attrs) for ds in shards
        ]
    finally:
        for ds in shards:
            ds.close()
    merged = merge_candidates(parts)
    out = files.candidates_part(merged["u"].values, merged["variable"].values)
    out.attrs = _attrs(spec, command, **merged.attrs)
    log.info("%d candidates of %d points", out.sizes["candidate"], merged.attrs["n_points"])
    return write_netcdf(out, output)


def run_design_sample(
    paths: Sequence, spec: Mapping, output: str | os.PathLike, *, command: str | None = None
) -> Path:
    """Rule ``design_sample``: the sample cube, the shards' points concatenated along
    ``geometry`` (lazily, chunk by chunk; spec part ``sample``)."""
    shards = _open_shards(paths, spec)
    try:
        sample = xr.concat(
            [ds.drop_vars(["u", "variable_name"]) for ds in shards],
            dim="geometry",
            data_vars="minimal",
            coords="minimal",
            compat="override",
            join="override",
            combine_attrs="override",  # the variables' attrs; the global ones are set below
        )
        sample.attrs = _attrs(
            spec,
            command,
            **_counts(shards),
            sample_dims="geometry condition",
            sample_dtype="float32 (the fronts are computed in float64 from the chunks' candidates)",
            max_flapping_angle_deg=float(spec["constraints"]["max_flapping_angle"]),
        )
        return write_netcdf(sample, output)
    finally:
        for ds in shards:
            ds.close()


# --------------------------------------------------------------------------------------------
# Fronts
# --------------------------------------------------------------------------------------------


def run_design_polish(
    candidates_path: str | os.PathLike,
    spec: Mapping,
    front: str,
    output: str | os.PathLike,
    *,
    command: str | None = None,
    threads: int = 1,
) -> Path:
    """Rule ``design_polish``: front ``front`` of the merged candidates, polished (spec part
    ``polish``; the candidates were made from its ``sample`` part)."""
    if front not in FRONTS:
        raise ValueError(f"front must be one of {list(FRONTS)}, got {front!r}")
    space, constraints = space_of(spec), constraints_of(spec)
    with open_cube(candidates_path) as ds:
        _check_sha(candidates_path, ds.attrs, {k: spec[k] for k in PARTS["sample"]})
        candidates = files.library_candidates(ds.load(), ds.attrs)
    clock = time.perf_counter()
    with threadpool_limits(limits=threads):
        fronts = search_front(
            space,
            candidates,
            front,
            constraints=constraints,
            objectives=objectives_of(spec),
            seed=spec["seed"] + 3,  # the sample uses seed, seed + 1 and seed + 2
            **polish_options(spec),
        )
    ds = files.front_part(front_dataset(space, fronts, constraints, front))
    log.info(
        "front %s: %d designs from %d candidates in %.1f s",
        front,
        ds.sizes["design"],
        candidates.sizes["candidate"],
        time.perf_counter() - clock,
    )
    ds.attrs = _attrs(spec, command, **ds.attrs)
    return write_netcdf(ds, output)


def _robustness(space, front: xr.Dataset, spec: Mapping, constraints) -> xr.Dataset:
    """The main front's robustness; for an empty front, an empty Dataset of the same layout
    (the statistics of the box's centre, none of its rows), so front.nc keeps its variables."""
    rob = spec["robustness"]
    u = front["u"].values
    result = robustness(
        space,
        space.from_unit(u if len(u) else np.full((1, len(space.names)), 0.5)),
        spec["uncertain_inputs"],  # the front Dataset is in degrees, its u is not
        n_samples=rob["n_samples"],
        kind=rob["design"],
        seed=spec["seed"] + 4,
        constraints=constraints,
        conf_level=rob["conf_level"],
        interval=rob["interval"],
    )
    return result if len(u) else result.isel(design=slice(0, 0))


def run_design_front(
    front_paths: Mapping[str, str | os.PathLike],
    spec: Mapping,
    output: str | os.PathLike,
    *,
    command: str | None = None,
    threads: int = 1,
) -> xr.Dataset:
    """Rule ``design_front``: ``front.nc`` from the two polished fronts (spec part ``front``).

    ``front_paths`` maps each front of :data:`~ipmc.study.formats.design_search.FRONTS` to
    its file (:func:`run_design_polish`).
    """
    space, constraints = space_of(spec), constraints_of(spec)
    polish_spec = {k: spec[k] for k in PARTS["polish"]}
    fronts = {}
    for name in FRONTS:
        with open_cube(front_paths[name]) as ds:
            _check_sha(front_paths[name], ds.attrs, polish_spec)
            fronts[name] = files.library_front(ds)
            fronts[name].attrs = {k: ds.attrs[k] for k in ("front", *COUNTS)}
    main = fronts[FRONTS[0]]
    with threadpool_limits(limits=threads):
        robust = _robustness(space, main, spec, constraints)
        picks = {
            name: pick_designs(space, fronts[name], robust if name == FRONTS[0] else None)
            for name in FRONTS
        }
        designs = species_designs(spec)
        species = {
            name: compare_points(space, designs, fronts[name], constraints=constraints)
            for name in FRONTS
        }
    limit = float(spec["constraints"]["max_flapping_angle"])
    ds = files.front_cube(space, fronts, robust, picks, species, limit_deg=limit)
    ds.attrs = _attrs(spec, command, **_front_attrs(spec, fronts, robust))
    write_netcdf(ds, output)
    return ds


def _structure_attrs(spec: Mapping) -> dict:
    """The structural model of the search and its limits (NaN with ``structure: linear``)."""
    limits = spec.get("structure_limits") or {}
    nan = float("nan")
    return {
        "structure": str(spec.get("structure", "linear")),
        "small_slope_deg": float(limits.get("small_slope_deg", nan)),
        "small_slope_tolerance": float(limits.get("small_slope_tolerance", nan)),
        "fast_limit_deg": float(limits.get("fast_limit_deg", nan)),
    }


def _front_attrs(spec: Mapping, fronts: Mapping, robust: xr.Dataset) -> dict:
    limit = float(spec["constraints"]["max_flapping_angle"])
    objectives = "; ".join(f"{o['sense']} {o['output']}" for o in spec["objectives"])
    towed = f"net_lift_pair > 0, flapping_angle <= {limit:g} deg"
    op = spec["operating_point"]
    attrs = {
        **{k: int(fronts[FRONTS[0]].attrs[k]) for k in COUNTS},
        **{f"n_designs_{name}": int(fronts[name].sizes["design"]) for name in FRONTS},
        "objectives": objectives,
        "constraints_self_propelled": f"thrust >= 0, {towed}",
        "constraints_towed": towed,
        "max_flapping_angle_deg": limit,
        **_structure_attrs(spec),
        "bound_tol": BOUND_TOL,
        "negative_power_note": NEGATIVE_POWER,
        "species_operating_point": (
            f"voltage {op['voltage']:g} V, pitch {op['pitch']:g} deg, speed "
            + ", ".join(f"{s} {op['speed'][s]:g} m/s" for s in spec["species"])
        ),
    }
    attrs.update(
        {
            "robustness_n_samples": int(robust.attrs["n_samples"]),
            "robustness_design": robust.attrs["sample_design"],
            "robustness_seed": int(robust.attrs["seed"]),
            "robustness_uncertain_inputs": robust.attrs["uncertain_inputs"],
            "robustness_study": spec["robustness"]["study"],
            "robustness_conf_level": float(spec["robustness"]["conf_level"]),
            "robustness_interval": spec["robustness"]["interval"],
        }
    )
    return attrs


# --------------------------------------------------------------------------------------------
# Lowest voltage per geometry
# --------------------------------------------------------------------------------------------


def _grid_axis(space: DesignSpace, name: str, n: int) -> np.ndarray:
    lo, hi = next((lo, hi) for n_, lo, hi in space.bounds if n_ == name)
    return np.array([lo]) if lo == hi or n == 1 else np.linspace(lo, hi, n)


def run_design_lowest_voltage(
    spec: Mapping,
    output: str | os.PathLike,
    *,
    command: str | None = None,
    threads: int = 1,
) -> xr.Dataset:
    """Rule ``design_lowest_voltage`` (spec part ``lowest_voltage``): per geometry of a grid
    over the box (length slowest, clamp length at its lower bound: the clamp adds mass only,
    so no longer clamp needs less voltage) and per species, the lowest voltage at which the
    pair lifts its own weight while self-propelled, at some pitch and speed of the grid."""
    space, constraints = space_of(spec), constraints_of(spec)
    lv = spec["lowest_voltage"]
    axes = [_grid_axis(space, n, lv[f"n_{n}"]) for n in ("length", "width", "thickness")]
    grid = [g.ravel() for g in np.meshgrid(*axes, indexing="ij")]
    clamp = _grid_axis(space, "clamp_length", 1)[0]
    designs = species_designs(spec)
    geometries = {
        name: np.r_[values, [designs[s][name] for s in designs]]
        for name, values in zip(("length", "width", "thickness"), grid, strict=True)
    }
    geometries["clamp_length"] = np.r_[
        np.full(grid[0].size, clamp), [d["clamp_length"] for d in designs.values()]
    ]
    with threadpool_limits(limits=threads):
        ds = lowest_voltage(
            space,
            geometries,
            n_voltage=lv["n_voltage"],
            n_pitch=lv["n_pitch"],
            n_speed=lv["n_speed"],
            n_bisect=lv["n_bisect"],
            constraints=constraints,
        )
    labels = ["grid"] * grid[0].size + list(designs)
    ds = files.lowest_voltage_part(ds, labels)
    ds.attrs = _attrs(
        spec,
        command,
        **ds.attrs,
        grid_shape=" ".join(str(a.size) for a in axes),
        grid_order="row-major over (length, width, thickness): length varies slowest",
        n_grid=int(grid[0].size),
    )
    write_netcdf(ds, output)
    return ds
