"""Stage `design`, the multi-fidelity UVLM-level search (config ``design.mf``; the library is
:mod:`ipmc.analysis.design_search.mf`).

The jobs of ``workflow/rules/design_mf.smk``, each one function here, each writing one sealed
file atomically (spec part ``mf`` of :func:`ipmc.study.config.design_search.design_part`):

- :func:`run_mf_points`: ``results/design/mf/points.nc``: the initial space-filling training
  points, the held-out points (another seed; never used to fit or to select) and the
  acquisition's candidates, each with the strip model's values; only points of the surrogate's
  domain (:func:`domain_reason`: the strip flow attached over the cycle, the coupled solve
  converged, inside the strip theory's validity domain) are kept, and the excluded ones counted
  per reason. Candidates also meet the flapping-angle limit.
- :func:`run_mf_uvlm`: one job of a round: ``points_per_job`` consecutive points of the round
  through :func:`ipmc.physics.uvlm.uvlm_performance` (``results/design/mf/uvlm/{round}_{block}
  .json``; group ``uvlm``). Round 0 holds the initial and the held-out points.
- :func:`run_mf_round`: ``results/design/mf/rounds/{round}.nc``: the surrogate fitted on every
  training run of the earlier rounds and the batch its acquisition picks among the candidates.
- :func:`run_mf_audit` (module :mod:`ipmc.stages.design_mf_audit`): the final fit, its audit on
  the held-out runs (``mf_audit.nc``) and every run beside its prediction (``mf/search.nc``).

Candidates [choice]: a fixed scrambled Sobol set of ``n_candidates`` designs evaluated by the
strip model here, rather than the design stage's 2^21-point sample (float32, and predicting at
2^21 points four times per round costs minutes) or an optimiser over the surrogate's mean (a
multi-start constrained optimisation per batch member, for a resolution the batch cannot use).
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

from ipmc.analysis.design_search.mf import TARGETS, fit_targets, select_batch
from ipmc.analysis.design_search.space import DesignSpace, evaluate
from ipmc.physics.geometry import Wing
from ipmc.physics.uvlm import uvlm_performance
from ipmc.physics.validity import strip_validity
from ipmc.stages.design_search import _attrs, _check_sha, space_of
from ipmc.stages.design_search_uvlm import kinematics_of
from ipmc.study.adapters import gp_settings, nominal_model
from ipmc.study.config import sha256_of
from ipmc.study.config.design_search import mf_blocks
from ipmc.study.experiments import unit_design
from ipmc.study.formats.design_search import (
    MF_BLOCK_FORMAT,
    MF_DOMAIN_REASONS,
    MF_UVLM_OUTPUTS,
    OUTPUTS,
)
from ipmc.study.io import load_netcdf, read_json, write_json, write_netcdf

__all__ = [
    "domain_reason",
    "round_points",
    "run_mf_points",
    "run_mf_round",
    "run_mf_uvlm",
    "strip_targets",
    "uvlm_design",
]

log = logging.getLogger(__name__)

ATTACHED_ROUNDING = 1e-9  # as ipmc.study.formats.fidelity.ATTACHED_ROUNDING
_OVERSAMPLE = 16  # Sobol points drawn per point kept (the domain holds a few % of the box)


# --------------------------------------------------------------------------------------------
# The strip model at unit-box points, the domain
# --------------------------------------------------------------------------------------------


def strip_targets(space: DesignSpace, u: np.ndarray) -> dict[str, np.ndarray]:
    """The strip model's outputs at unit-box points ``u`` (n, d): every output of
    :func:`~ipmc.analysis.design_search.space.evaluate` (NaN where the coupled solve did not
    converge), SI with angles in rad."""
    return evaluate(space, space.from_unit(np.asarray(u, dtype=float)))


def domain_reason(space: DesignSpace, u: np.ndarray, out: Mapping[str, np.ndarray]) -> np.ndarray:
    """Code of :data:`MF_DOMAIN_REASONS` per point: 0 in the surrogate's domain; 1 the strip
    outputs are not finite (the coupled solve did not converge); 2 the strip flow separates in
    part of the cycle (the UVLM has no stall); 3 outside the strip theory's validity domain
    (:func:`ipmc.physics.validity.strip_validity`, its reasons 1-3); 5 beyond the fast
    large-amplitude model's reach (output ``structure`` 2)."""
    # the strip validity mask: the one place it is applied (to the sample, the held-out points
    # and the candidates alike)
    finite = np.all([np.isfinite(out[t]) for t in ("lift", "thrust", "power")], axis=0)
    values = space.from_unit(np.asarray(u, dtype=float))
    wing = Wing(**{n: values[n] for n in ("length", "width", "thickness", "clamp_length")})
    freq = np.where(finite, out["frequency"], 1.0)
    tip = np.where(finite, out["tip_deflection"], 0.0)
    valid = strip_validity(
        wing, frequency=freq, speed=values["speed"], tip_deflection=tip, method=space.method
    ).reason
    reason = np.zeros(len(u), dtype=np.int8)
    reason[valid != 0] = 3
    reason[out["attached_fraction"] < 1.0 - ATTACHED_ROUNDING] = 2
    reason[~finite] = 1
    # beyond the fast large-amplitude model's reach: no motion to give the UVLM (a point the
    # fast model re-evaluated is flown at its motion by uvlm_design, so it stays in)
    reason[np.asarray(out["structure"]) == 2] = 5
    return reason


def _draw(space, n, seed, mask_fn) -> tuple[np.ndarray, dict, np.ndarray]:
    """The first ``n`` points of a scrambled Sobol sequence that pass ``mask_fn``, their strip
    outputs and the reason counts of every point drawn (ValueError when too few pass)."""
    m = 1 << max(4, math.ceil(math.log2(max(1, n) * _OVERSAMPLE)))
    u = unit_design("sobol", m, len(space.names), seed)
    out = strip_targets(space, u)
    reason = mask_fn(u, out)
    keep = np.flatnonzero(reason == 0)
    if keep.size < n:
        raise ValueError(
            f"{keep.size} of {m} space-filling points lie in the surrogate's domain; "
            f"design.mf needs {n}: widen design.bounds or lower the count"
        )
    keep = keep[:n]
    return u[keep], {k: v[keep] for k, v in out.items()}, reason


def _counts(reason: np.ndarray, prefix: str) -> dict[str, int]:
    out = {f"{prefix}_n_drawn": int(reason.size)}
    for code, name in MF_DOMAIN_REASONS.items():
        out[f"{prefix}_n_{name}"] = int(np.sum(reason == code))
    return out


def _points_dataset(space, spec, parts) -> xr.Dataset:
    names = list(space.names)
    data: dict[str, Any] = {}
    for dim, (u, out) in parts.items():
        data[f"u_{dim}"] = ((dim, "input"), u, {"units": "1", "long_name": "unit-box coordinates"})
        for t in (*TARGETS, "flapping_angle", "attached_fraction"):
            units, long_name = OUTPUTS[t]
            data[f"{dim}_strip_{t}"] = ((dim,), out[t], {"units": units, "long_name": long_name})
    n_i, n_h = spec["mf"]["n_initial"], spec["mf"]["n_holdout"]
    data["split"] = (
        ("point",),
        np.repeat(np.array([0, 1], dtype=np.int8), [n_i, n_h]),
        {"flag_values": np.array([0, 1], np.int8), "flag_meanings": "initial holdout"},
    )
    return xr.Dataset(data, coords={"input": ("input", np.array(names, dtype="S"))})


def run_mf_points(
    spec: Mapping, output: str | os.PathLike, *, command: str | None = None, threads: int = 1
) -> Path:
    """Rule ``design_mf_points``: the initial, held-out and candidate points (module
    docstring). Seeds: ``mf.seed``, ``mf.seed + 1``, ``mf.seed + 2``."""
    mf = spec["mf"]
    space = space_of(spec)
    limit = math.radians(spec["constraints"]["max_flapping_angle"])

    def domain(u, out):
        return domain_reason(space, u, out)

    def candidate(u, out):
        r = domain_reason(space, u, out)
        return np.where((r == 0) & ~(out["flapping_angle"] <= limit), 4, r).astype(np.int8)

    with threadpool_limits(limits=threads):
        u_i, o_i, r_i = _draw(space, mf["n_initial"], mf["seed"], domain)
        u_h, o_h, r_h = _draw(space, mf["n_holdout"], mf["seed"] + 1, domain)
        m = mf["n_candidates"]
        u_c = unit_design("sobol", m, len(space.names), mf["seed"] + 2)
        o_c = strip_targets(space, u_c)
        r_c = candidate(u_c, o_c)
    keep = r_c == 0
    parts = {
        "point": (np.vstack([u_i, u_h]), {k: np.concatenate([o_i[k], o_h[k]]) for k in o_i}),
        "candidate": (u_c[keep], {k: v[keep] for k, v in o_c.items()}),
    }
    ds = _points_dataset(space, spec, parts)
    counts = _counts(r_i, "initial") | _counts(r_h, "holdout") | _counts(r_c, "candidate")
    counts["candidate_n_flapping_angle_above_limit"] = int(np.sum(r_c == 4))
    ds.attrs = _attrs(spec, command, **counts, max_flapping_angle_deg=float(math.degrees(limit)))
    log.info("mf points: %s", counts)
    return write_netcdf(ds, output)


# --------------------------------------------------------------------------------------------
# UVLM runs
# --------------------------------------------------------------------------------------------


def _screened_motion(space: DesignSpace, u: np.ndarray) -> dict:
    """``{"motion": (frequency, tip deflection)}`` where the strip screen hands point ``u`` to
    the fast large-amplitude model (output ``structure`` 1), so that the UVLM flaps the wing as
    the screen did; ``{}`` where the screen's motion is the linear beam's (the UVLM's own)."""
    if space.structure == "linear":
        return {}
    out = strip_targets(space, np.asarray(u, dtype=float)[None, :])
    if int(np.ravel(out["structure"])[0]) != 1:
        return {}
    return {
        "motion": (float(np.ravel(out["frequency"])[0]), float(np.ravel(out["tip_deflection"])[0]))
    }


def uvlm_design(space: DesignSpace, spec: Mapping, u: np.ndarray) -> dict[str, Any]:
    """One UVLM run at unit-box point ``u`` (d,): ``reason`` (0 ran, 3 the solver raised a
    ValueError or ArithmeticError, 2 a non-finite output), ``message`` and ``outputs``
    (:data:`MF_UVLM_OUTPUTS`, SI; the flapping angle in rad)."""
    values = {
        k: float(np.ravel(v)[0]) for k, v in space.from_unit(np.asarray(u, float)[None, :]).items()
    }
    values = {**space.fixed, **values}
    wing = Wing(**{n: values[n] for n in ("length", "width", "thickness", "clamp_length")})
    material, aero = nominal_model(spec["model"])
    start = time.perf_counter()
    try:
        r = uvlm_performance(
            wing,
            material,
            pitch=values["pitch"],
            speed=values["speed"],
            voltage=values["voltage"],
            kinematics=kinematics_of(spec["method"]),
            aero=aero,
            n_modes=spec["model"]["n_modes"],
            coupling=spec["model"].get("coupling", "aeroelastic"),
            **spec["mf"]["uvlm"],
            **_screened_motion(space, u),
        )
    except (ValueError, ArithmeticError) as exc:
        return {"reason": 3, "message": f"{type(exc).__name__}: {exc}", "outputs": None}
    out = {
        "lift": r.lift,
        "thrust": r.thrust,
        "power": r.power,
        "net_lift_pair": r.net_lift_pair,
        "power_pair": 2.0 * r.power,
        "flapping_angle": r.flapping_angle,
    }
    out = {k: float(v) for k, v in out.items()}
    if not all(math.isfinite(v) for v in out.values()):
        return {"reason": 2, "message": "non-finite UVLM output", "outputs": None}
    log.info("UVLM point in %.2f s", time.perf_counter() - start)
    return {"reason": 0, "message": "", "outputs": out}


def round_points(path: str | os.PathLike, round_: int) -> dict[str, np.ndarray]:
    """The points of round ``round_`` from its file (``points.nc`` for round 0, else
    ``rounds/{round}.nc``): ``u`` (n, d), ``split`` (0 initial, 1 held out, 2 acquired),
    ``candidate`` (index in the candidates, -1 for round 0) and the strip targets."""
    ds = load_netcdf(path)
    if int(round_) == 0:
        out = {"u": ds["u_point"].values, "split": ds["split"].values.astype(int)}
        out["candidate"] = np.full(len(out["u"]), -1)
        prefix = "point_strip_"
    else:
        out = {"u": ds["u_batch"].values, "candidate": ds["candidate_index"].values.astype(int)}
        out["split"] = np.full(len(out["u"]), 2)
        prefix = "batch_strip_"
    for t in (*TARGETS, "flapping_angle"):
        out[f"strip_{t}"] = ds[prefix + t].values
    out["attrs"] = dict(ds.attrs)
    return out


def run_mf_uvlm(
    points_path: str | os.PathLike,
    round_: int,
    block: int,
    spec: Mapping,
    output: str | os.PathLike,
    *,
    threads: int = 1,
) -> Path:
    """Rule ``design_mf_uvlm``: the points of block ``block`` of round ``round_`` through the
    UVLM, one JSON file of point records (:data:`MF_BLOCK_FORMAT`)."""
    round_, block = int(round_), int(block)
    n_blocks = mf_blocks(spec, round_)
    if not 0 <= block < n_blocks:
        raise ValueError(f"block must be in [0, {n_blocks - 1}] for round {round_}, got {block}")
    pts = round_points(points_path, round_)
    _check_sha(points_path, pts["attrs"], spec)
    size = spec["mf"]["points_per_job"]
    space = space_of(spec)
    records = []
    with threadpool_limits(limits=threads):
        for i in range(block * size, min(len(pts["u"]), (block + 1) * size)):
            res = uvlm_design(space, spec, pts["u"][i])
            strip = {t: float(pts[f"strip_{t}"][i]) for t in (*TARGETS, "flapping_angle")}
            records.append(
                {
                    "round": round_,
                    "index": i,
                    "split": int(pts["split"][i]),
                    "candidate": int(pts["candidate"][i]),
                    "u": [float(x) for x in pts["u"][i]],
                    "strip": strip,
                    **res,
                }
            )
    doc = {
        "format": MF_BLOCK_FORMAT,
        "round": round_,
        "block": block,
        "config_sha256": sha256_of(spec),
        "points": records,
    }
    return write_json(doc, output)


def read_blocks(paths: Sequence[str | os.PathLike], spec: Mapping) -> list[dict]:
    """The point records of UVLM block files, checked against the spec, ordered by round and
    index (ValueError naming a file of another configuration)."""
    sha = sha256_of(spec)
    records = []
    for p in paths:
        doc = read_json(p)
        if doc.get("format") != MF_BLOCK_FORMAT or doc.get("config_sha256") != sha:
            raise ValueError(
                f"{p} was computed from another configuration (config_sha256 "
                f"{doc.get('config_sha256')}, expected {sha}); delete it and rerun"
            )
        records += doc["points"]
    return sorted(records, key=lambda r: (r["round"], r["index"]))


def runs_table(records: Sequence[Mapping], names: Sequence[str]) -> dict[str, np.ndarray]:
    """The records as arrays: ``u`` (n, d), ``round``, ``split``, ``candidate``, ``reason``,
    ``uvlm_<output>`` (NaN where the run failed) and ``strip_<target>``."""
    n = len(records)
    out: dict[str, np.ndarray] = {
        "u": np.array([r["u"] for r in records], dtype=float).reshape(n, len(names)),
        "round": np.array([r["round"] for r in records], dtype=np.int32),
        "index": np.array([r["index"] for r in records], dtype=np.int32),
        "split": np.array([r["split"] for r in records], dtype=np.int8),
        "candidate": np.array([r["candidate"] for r in records], dtype=np.int64),
        "reason": np.array([r["reason"] for r in records], dtype=np.int8),
    }
    for k in MF_UVLM_OUTPUTS:
        out[f"uvlm_{k}"] = np.array(
            [(r["outputs"] or {}).get(k, math.nan) for r in records], dtype=float
        )
    for t in (*TARGETS, "flapping_angle"):
        out[f"strip_{t}"] = np.array([r["strip"][t] for r in records], dtype=float)
    return out


def training_mask(table: Mapping[str, np.ndarray]) -> np.ndarray:
    """Runs that train the surrogate and inform the acquisition: every valid run except the
    held-out ones."""
    return (table["split"] != 1) & (table["reason"] == 0)


def fit_on(table: Mapping[str, np.ndarray], keep: np.ndarray, names, spec: Mapping) -> dict:
    """:func:`ipmc.analysis.design_search.mf.fit_targets` on the runs ``keep`` of ``table``."""
    mf = spec["mf"]
    initial = table["split"][keep] == 0  # the space-filling runs score (fit_targets)
    return fit_targets(
        table["u"][keep],
        names,
        {t: table[f"uvlm_{t}"][keep] for t in TARGETS},
        {t: table[f"strip_{t}"][keep] for t in TARGETS},
        calibrate=mf["calibrate"],
        calibration=initial if initial.any() else None,
        max_iterations=mf["max_iterations"],
        **gp_settings(mf["gp"]),
    )


def verified_inputs(table: Mapping[str, np.ndarray], spec: Mapping) -> dict[str, np.ndarray]:
    """The direct runs as the acquisition and the front see them: ``thrust``, ``net_lift_pair``,
    ``power_pair`` and ``feasible`` (the flapping angle within the limit)."""
    limit = math.radians(spec["constraints"]["max_flapping_angle"])
    return {
        "thrust": table["uvlm_thrust"],
        "net_lift_pair": table["uvlm_net_lift_pair"],
        "power_pair": table["uvlm_power_pair"],
        "feasible": table["strip_flapping_angle"] <= limit,
    }


def run_mf_round(
    points_path: str | os.PathLike,
    block_paths: Sequence[str | os.PathLike],
    round_: int,
    spec: Mapping,
    output: str | os.PathLike,
    *,
    command: str | None = None,
    threads: int = 1,
) -> Path:
    """Rule ``design_mf_round``: the surrogate on the training runs of rounds before
    ``round_`` (the held-out runs excluded) and the batch of round ``round_`` it selects."""
    round_ = int(round_)
    if round_ < 1 or round_ > spec["mf"]["rounds"]:
        raise ValueError(f"round must be in [1, {spec['mf']['rounds']}], got {round_}")
    ds = load_netcdf(points_path)
    _check_sha(points_path, ds.attrs, spec)
    names = [v.decode() for v in ds["input"].values.tolist()]
    table = runs_table([r for r in read_blocks(block_paths, spec) if r["round"] < round_], names)
    keep = training_mask(table)
    u_c = ds["u_candidate"].values
    strip_c = {t: ds[f"candidate_strip_{t}"].values for t in TARGETS}
    with threadpool_limits(limits=threads):
        models = fit_on(table, keep, names, spec)
        pred = {t: models[t].predict(u_c, strip_c[t]) for t in TARGETS}
    free = np.ones(len(u_c), bool)
    free[table["candidate"][table["candidate"] >= 0]] = False  # acquired in an earlier round
    sub = np.flatnonzero(free)
    verified = {k: v[keep] for k, v in verified_inputs(table, spec).items()}
    pick, acq = select_batch(
        u_c[sub],
        {t: (m[sub], s[sub]) for t, (m, s) in pred.items()},
        verified,
        spec["mf"]["batch_size"],
    )
    idx = sub[pick]
    data: dict[str, Any] = {
        "candidate_index": (
            ("batch",),
            idx.astype(np.int32),
            {"long_name": "index along points.nc's candidate", "units": "1"},
        ),
        "u_batch": (("batch", "input"), u_c[idx], {"units": "1"}),
        "log_acquisition": (("batch",), acq, {"units": "1", "long_name": "log EI x P(thrust>=0)"}),
    }
    for t in (*TARGETS, "flapping_angle"):
        data[f"batch_strip_{t}"] = (("batch",), ds[f"candidate_strip_{t}"].values[idx])
    for t in TARGETS:
        data[f"batch_mf_mean_{t}"] = (("batch",), pred[t][0][idx])
        data[f"batch_mf_std_{t}"] = (("batch",), pred[t][1][idx])
    out = xr.Dataset(data, coords={"input": ds["input"]})
    out.attrs = _attrs(spec, command, round=round_, n_training_runs=int(keep.sum()))
    log.info("round %d: %d training runs, batch %s", round_, int(keep.sum()), idx.tolist())
    return write_netcdf(out, output)
