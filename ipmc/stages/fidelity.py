"""Stage `fidelity`: its design and UVLM runs beside the strip theory, merged into one cube
(config `fidelity`; the fit of the multi-fidelity surrogates is :mod:`ipmc.stages.fidelity_fit`).

Per species: :func:`fidelity_design` draws a space-filling training and test design over the
``monte_carlo`` study's uncertain inputs plus voltage and speed (and pitch), exactly as the
surrogate stage does (:func:`ipmc.study.experiments.study_inputs`), and runs the strip theory at
every point, total and inviscid (:func:`ipmc.analysis.fidelity.strip_values`);
:func:`uvlm_point` runs one point through the UVLM (:func:`ipmc.physics.uvlm.uvlm_performance`;
:func:`run_uvlm_block`: ``points_per_job`` consecutive points per Snakemake job);
:func:`fidelity_cube` merges the design and the points into the CF cube with both fidelities
side by side; :func:`ipmc.stages.fidelity_fit.fit_target` then fits and audits the
multi-fidelity surrogate of one target (:mod:`ipmc.analysis.fidelity`) on the attached-flow
points.

Kinematics and the strip integration they stand beside (:data:`STRIP_METHOD`): ``rigid``
(rotation about the root hinge at the flapping angle) with ``section75`` (the seed's 3/4-span
section, which moves the span as that rotation does), ``elastic`` (the beam's deflection shape)
with ``strip`` (elastic strips).

Attached flow. The UVLM is attached potential flow without stall: the higher fidelity where
the flow stays attached, an attached-flow bound where it separates. A point is attached when
the strip model's attached fraction (its share of phases, and strips, below the stall switch)
is at least ``attached_min`` (default 1: fully attached, to the 1e-9 of
:data:`ipmc.study.formats.fidelity.ATTACHED_ROUNDING` that the strip method's Gauss-weighted
mean leaves below 1); the surrogates are fitted and audited on attached points only
(:mod:`ipmc.stages.fidelity_fit`) and the separated points are scored apart.
"""

from __future__ import annotations

import json
import logging
import math
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

from ipmc.analysis.fidelity import (
    strip_values,
)
from ipmc.physics import uvlm
from ipmc.physics.units import deg_to_rad
from ipmc.study.adapters import point_model
from ipmc.study.config import canonical_json, sha256_of
from ipmc.study.cube import PERFORMANCE_OUTPUTS, REASONS
from ipmc.study.domains import DOMAINS
from ipmc.study.experiments import study_inputs, unit_design
from ipmc.study.formats.fidelity import (
    BLOCK_FORMAT,
    POINT_FORMAT,
    STRIP_METHOD,
    UVLM_OUTPUTS,
)
from ipmc.study.io import load_netcdf, read_json, write_json, write_netcdf
from ipmc.study.provenance import package_versions, provenance

__all__ = [
    "block_points",
    "fidelity_cube",
    "fidelity_design",
    "input_attrs",
    "run_fidelity_design",
    "run_fidelity_merge",
    "run_uvlm_block",
    "run_uvlm_point",
    "strip_vars",
    "uvlm_point",
]

log = logging.getLogger(__name__)

_STRIP_INVISCID = ("lift", "thrust", "power", "net_lift_pair", "attached_fraction")
_SPLITS = ("train", "test")


# ---------------------------------------------------------------------------------------------
# The design job


def _reason_attrs(what: str) -> dict:
    return {
        "long_name": f"why the point has no valid {what} outputs (0: it has)",
        "units": "1",
        "flag_values": np.array(list(REASONS), dtype=np.int8),
        "flag_meanings": " ".join(REASONS.values()),
    }


def input_attrs(name: str, units: str) -> dict:
    """CF attributes of design input ``name`` (its units, the long name of its domain)."""
    domain = DOMAINS[name]
    return {"units": units, "long_name": domain.long_name}


def strip_vars(inputs, spec, species, method, fixed) -> dict[str, Any]:
    """Strip-model variables of the design: every output (total) and the inviscid parts."""
    data: dict[str, Any] = {}
    out, reason = strip_values(inputs, spec, species, method, fixed=fixed)
    for name, (units, long_name) in PERFORMANCE_OUTPUTS.items():
        data[f"strip_{name}"] = (
            ("point",),
            out[name],
            {"units": units, "long_name": f"{long_name}, strip theory ({method})"},
        )
    data["strip_invalid_reason"] = (("point",), reason, _reason_attrs("strip-theory"))
    out, reason = strip_values(inputs, spec, species, method, fixed=fixed, inviscid=True)
    for name in _STRIP_INVISCID:
        units, long_name = PERFORMANCE_OUTPUTS[name]
        data[f"strip_inviscid_{name}"] = (
            ("point",),
            out[name],
            {
                "units": units,
                "long_name": f"{long_name}, strip theory ({method}) without "
                "friction, full leading-edge suction",
            },
        )
    data["strip_inviscid_invalid_reason"] = (
        ("point",),
        reason,
        _reason_attrs("inviscid strip-theory"),
    )
    return data


def fidelity_design(spec: Mapping, species: str, settings: Mapping) -> xr.Dataset:
    """The UVLM points of one species with the strip theory's values at each.

    Parameters
    ----------
    spec : mapping
        The ``monte_carlo`` study specification (its ``parameters``, ``pitch`` and ``model``).
    species : str
        A wing of :data:`ipmc.seed.SPECIES`.
    settings : mapping
        Of the ``fidelity`` config section: ``kinematics``, ``inputs`` {``quantile``,
        ``voltage``, ``speed``, ``pitch``} and ``design`` {``kind``, ``n_train``, ``n_test``,
        ``seed``}.

    Returns
    -------
    xarray.Dataset
        On ``point`` (the training points, then the test points): ``split`` (0 train, 1 test),
        every input (units, long_name), ``strip_<output>`` (every performance output, cube
        units), ``strip_inviscid_<output>`` (lift, thrust, power, net lift, attached
        fraction) and their invalid reasons; ``lower``/``upper`` on ``input`` (the design
        box). Attrs: species, kinematics, strip method, fixed inputs, seeds, the spec, and
        ``design_sha256`` (of the inputs: every point file records it).
    """
    names, units, bounds, fixed, to_inputs = study_inputs(spec, species, settings)
    des = settings["design"]
    sizes = (int(des["n_train"]), int(des["n_test"]))
    parts = [
        to_inputs(unit_design(des["kind"], n, len(names), int(des["seed"]) + k))
        for k, n in enumerate(sizes)
    ]
    inputs = {n: np.concatenate([p[n] for p in parts]) for n in names}
    method = STRIP_METHOD[settings["kinematics"]]
    data: dict[str, Any] = {
        "split": (
            ("point",),
            np.repeat(np.arange(2, dtype=np.int8), sizes),
            {
                "long_name": "design the point belongs to",
                "units": "1",
                "flag_values": np.array([0, 1], dtype=np.int8),
                "flag_meanings": "train test",
            },
        ),
    }
    for n, u in zip(names, units, strict=True):
        data[n] = (("point",), inputs[n], input_attrs(n, u))
    for n, value in fixed.items():  # held fixed (the study's pitch): a scalar variable
        data[n] = ((), float(value), input_attrs(n, DOMAINS[n].units))
    data.update(strip_vars(inputs, spec, species, method, fixed))
    data["lower"] = (
        ("input",),
        np.array([bounds[n][0] for n in names]),
        {"long_name": "lower edge of the design box", "comment": "input units"},
    )
    data["upper"] = (
        ("input",),
        np.array([bounds[n][1] for n in names]),
        {"long_name": "upper edge of the design box", "comment": "input units"},
    )
    ds = xr.Dataset(
        data,
        coords={
            "point": (
                "point",
                np.arange(sum(sizes), dtype=np.int32),
                {"long_name": "design point index", "units": "1"},
            ),
            "input": (
                "input",
                np.array(names, dtype=object),
                {"long_name": "name of the design input"},
            ),
        },
    )
    ds.attrs = {
        "title": f"UVLM design points of {species} with the strip theory's values",
        "species": species,
        "kinematics": settings["kinematics"],
        "strip_method": method,
        "fixed_inputs": json.dumps(fixed, sort_keys=True),
        "design": des["kind"],
        "seed_train": int(des["seed"]),
        "seed_test": int(des["seed"]) + 1,
        "quantile": float(settings["inputs"]["quantile"]),
        "spec": canonical_json(spec),
        "design_sha256": sha256_of({n: inputs[n].tolist() for n in sorted(names)}),
        "config_sha256": sha256_of({"fidelity": dict(settings), "study": spec}),
    }
    return ds


# ---------------------------------------------------------------------------------------------
# One UVLM point


def _point_inputs(design: xr.Dataset, point: int) -> dict[str, float]:
    names = [str(n) for n in design["input"].values]
    row = {n: float(design[n].values[point]) for n in names}
    row.update({k: float(v) for k, v in json.loads(design.attrs["fixed_inputs"]).items()})
    return row


def _out_of_domain(row: Mapping[str, float]) -> list[str]:
    bad = []
    for name, value in row.items():
        if not bool(DOMAINS[name].contains(value)):
            bad.append(f"{name} = {value!r} outside {DOMAINS[name].allowed}")
    return bad


def uvlm_point(
    row: Mapping[str, float], species: str, model: Mapping, settings: Mapping, *, threads: int = 1
) -> dict[str, Any]:
    """One UVLM run at a design point: outputs, or the reason it has none.

    Parameters
    ----------
    row : mapping
        The point's inputs (cube units: PARAMETERS absolute SI, voltage [V], speed [m/s],
        pitch [deg]).
    species : str
        A wing of :data:`ipmc.seed.SPECIES`.
    model : mapping
        The ``model`` config section (nominal material and aero, ``n_modes``).
    settings : mapping
        ``kinematics`` and ``uvlm`` (the discretisation) of the ``fidelity`` section.
    threads : int
        numba threads of the run.

    Returns
    -------
    dict
        ``reason`` (:data:`ipmc.study.cube.REASONS`: 0 valid, 1 an input outside
        :data:`ipmc.study.domains.DOMAINS`, 2 a non-finite output, 3 the solver raised a
        ValueError or ArithmeticError), ``message`` (why, or ""), ``outputs`` (the
        :data:`UVLM_OUTPUTS` in cube units, None where invalid) and ``timings``. Other
        exceptions propagate: a bug is not a bad point.
    """
    bad = _out_of_domain(row)
    if bad:
        return {"reason": 1, "message": "; ".join(bad), "outputs": None, "timings": {}}
    wing, material, aero = point_model(row, species, model)
    start = time.perf_counter()
    try:
        r = uvlm.uvlm_performance(
            wing,
            material,
            pitch=float(deg_to_rad(row["pitch"])),
            speed=row["speed"],
            voltage=row["voltage"],
            kinematics=settings["kinematics"],
            aero=aero,
            n_modes=int(model["n_modes"]),
            coupling=model.get("coupling", "aeroelastic"),
            threads=threads,
            **settings["uvlm"],
        )
    except (ValueError, ArithmeticError) as exc:
        return {
            "reason": 3,
            "message": f"{type(exc).__name__}: {exc}",
            "outputs": None,
            "timings": {"run": time.perf_counter() - start},
        }
    outputs = {name: float(getattr(r, name)) for name in UVLM_OUTPUTS if hasattr(r, name)}
    outputs["flapping_angle"] = math.degrees(r.flapping_angle)
    outputs["run_time"] = float(r.run_time)
    if not all(math.isfinite(v) for v in outputs.values()):
        bad = sorted(k for k, v in outputs.items() if not math.isfinite(v))
        return {
            "reason": 2,
            "message": f"non-finite {', '.join(bad)}",
            "outputs": None,
            "timings": dict(r.timings),
        }
    return {"reason": 0, "message": "", "outputs": outputs, "timings": dict(r.timings)}


def run_uvlm_point(
    design_path,
    point: int,
    model: Mapping,
    settings: Mapping,
    output,
    *,
    threads: int = 1,
    design: xr.Dataset | None = None,
) -> dict[str, Any]:
    """:func:`uvlm_point` of one design point as a record (``format``, ``species``, ``point``,
    ``split``, ``inputs``, the result, ``design_sha256``, ``settings``, ``versions``), written
    atomically as a small JSON file when ``output`` is given (``design``: the design already
    read from ``design_path``)."""
    design = load_netcdf(design_path) if design is None else design
    point = int(point)
    if not 0 <= point < design.sizes["point"]:
        raise ValueError(f"point {point} is not in the design (0 to {design.sizes['point'] - 1})")
    species = str(design.attrs["species"])
    row = _point_inputs(design, point)
    with threadpool_limits(limits=threads):
        result = uvlm_point(row, species, model, settings, threads=threads)
    record = {
        "format": POINT_FORMAT,
        "species": species,
        "point": point,
        "split": _SPLITS[int(design["split"].values[point])],
        "inputs": row,
        **result,
        "reason_name": REASONS[result["reason"]],
        "design_sha256": str(design.attrs["design_sha256"]),
        "settings": {"kinematics": settings["kinematics"], **dict(settings["uvlm"])},
        "versions": package_versions(("numpy", "scipy", "pterasoftware", "numba")),
    }
    if output is not None:
        write_json(record, output)
    log.info(
        "%s point %d (%s): %s%s in %.2f s",
        species,
        point,
        record["split"],
        REASONS[result["reason"]],
        f" ({result['message']})" if result["message"] else "",
        (result["outputs"] or {}).get("run_time", math.nan),
    )
    return record


def block_points(block: int, n_points: int, points_per_job: int) -> range:
    """The design points of UVLM job ``block``: ``points_per_job`` consecutive points (the last
    block may hold fewer). ValueError for a block outside the design."""
    block, n, size = int(block), int(n_points), int(points_per_job)
    if size < 1:
        raise ValueError(f"points_per_job must be >= 1, got {size}")
    n_blocks = math.ceil(n / size)
    if not 0 <= block < n_blocks:
        raise ValueError(f"block {block} is not in the design (0 to {n_blocks - 1})")
    return range(block * size, min(n, (block + 1) * size))


def run_uvlm_block(design_path, block, points_per_job, model, settings, output, *, threads=1):
    """Rule ``fidelity_uvlm``: :func:`run_uvlm_point` of the points of one block
    (:func:`block_points`) in one process (one start and one PteraSoftware import for all),
    written atomically as one JSON file: ``format`` (:data:`BLOCK_FORMAT`), ``block``,
    ``points`` (the point records, in point order)."""
    design = load_netcdf(design_path)
    points = block_points(block, design.sizes["point"], points_per_job)
    records = [
        run_uvlm_point(design_path, p, model, settings, None, threads=threads, design=design)
        for p in points
    ]
    out = {"format": BLOCK_FORMAT, "block": int(block), "points": records}
    write_json(out, output)
    return out


# ---------------------------------------------------------------------------------------------
# The cube


def _read_points(paths: Sequence, design: xr.Dataset) -> list[dict]:
    """The point records of the block files (:func:`run_uvlm_block`; or single point files of
    :func:`run_uvlm_point`), in point order, checked against the design (every point once, same
    design); a ValueError names the file to delete."""
    records, source = [], {}
    for p in paths:
        obj = read_json(p)
        found = obj["points"] if obj.get("format") == BLOCK_FORMAT else [obj]
        for r in found:
            if (
                r.get("format") != POINT_FORMAT
                or r.get("design_sha256") != (design.attrs["design_sha256"])
            ):
                raise ValueError(
                    f"{p}: UVLM point {r.get('point')} was computed for another design "
                    f"(design_sha256 {r.get('design_sha256')}, expected "
                    f"{design.attrs['design_sha256']}); delete this file and rerun snakemake"
                )
            if r["point"] in source:
                raise ValueError(
                    f"{p}: UVLM point {r['point']} is also in {source[r['point']]}; delete "
                    "both files and rerun snakemake"
                )
            source[r["point"]] = p
        records += found
    records.sort(key=lambda r: r["point"])
    n = design.sizes["point"]
    found = [r["point"] for r in records]
    if found != list(range(n)):
        missing = sorted(set(range(n)) - set(found))
        raise ValueError(
            f"the UVLM point files hold points {found[:5]}...; expected 0 to "
            f"{n - 1} once each (missing {missing[:10]})"
        )
    return records


def fidelity_cube(design: xr.Dataset, records: Sequence[Mapping], settings: Mapping) -> xr.Dataset:
    """The design with the UVLM's outputs beside the strip theory's (CF conventions).

    Adds ``uvlm_<output>`` for every :data:`UVLM_OUTPUTS` (NaN where invalid),
    ``uvlm_invalid_reason`` and ``uvlm_message`` to the design of :func:`fidelity_design`;
    attrs: ``Conventions``, the UVLM settings, the invalid counts of both fidelities
    (``n_uvlm_invalid_<reason>``, ``n_strip_invalid_<reason>``) and the total UVLM run time.
    """
    cube = design.copy()
    n = cube.sizes["point"]
    reason = np.array([r["reason"] for r in records], dtype=np.int8)
    for name, (units, long_name) in UVLM_OUTPUTS.items():
        values = np.array([(r["outputs"] or {}).get(name, math.nan) for r in records], float)
        cube[f"uvlm_{name}"] = (
            ("point",),
            np.where(reason == 0, values, np.nan),
            {"units": units, "long_name": f"{long_name}, UVLM"},
        )
    cube["uvlm_invalid_reason"] = (("point",), reason, _reason_attrs("UVLM"))
    cube["uvlm_message"] = (
        ("point",),
        np.array([r["message"] for r in records], dtype=object),
        {"long_name": "why the UVLM point is invalid (empty: it is valid)"},
    )
    counts = {f"n_uvlm_invalid_{REASONS[k]}": int(np.sum(reason == k)) for k in REASONS if k}
    # the strip theory's invalid points (outside_strip_validity among them): the UVLM is not
    # subject to the strip bound, but the multi-fidelity fit's strip input is (fidelity_fit)
    strip = cube["strip_invalid_reason"].values
    counts.update({f"n_strip_invalid_{REASONS[k]}": int(np.sum(strip == k)) for k in REASONS if k})
    times = np.array([(r["outputs"] or {}).get("run_time", 0.0) for r in records])
    cube.attrs.update(
        title=f"IPMC flapping wing: UVLM and strip theory at the fidelity points of "
        f"{design.attrs['species']}",
        Conventions="CF-1.8",
        uvlm_settings=canonical_json({"kinematics": settings["kinematics"], **settings["uvlm"]}),
        uvlm_run_time_total=float(times.sum()),
        n_points=int(n),
        **counts,
    )
    return cube


# ---------------------------------------------------------------------------------------------
# Rule entry points


def run_fidelity_design(spec, species, settings, output, *, command=None, threads: int = 1):
    """Rule ``fidelity_design``: :func:`fidelity_design` written as netCDF with provenance."""
    with threadpool_limits(limits=threads):
        design = fidelity_design(spec, species, settings)
    design.attrs.update(provenance(command))
    write_netcdf(design, output)
    log.info("wrote %s: %d points", output, design.sizes["point"])
    return design


def run_fidelity_merge(design_path, point_paths, settings, output, *, command=None):
    """Rule ``fidelity_merge``: :func:`fidelity_cube` of the design and its point files."""
    design = load_netcdf(design_path)
    records = _read_points(point_paths, design)
    cube = fidelity_cube(design, records, settings)
    cube.attrs.update(provenance(command))
    write_netcdf(cube, output)
    log.info(
        "wrote %s: %d points, UVLM run time %.1f s in all",
        output,
        cube.sizes["point"],
        cube.attrs["uvlm_run_time_total"],
    )
    return cube
