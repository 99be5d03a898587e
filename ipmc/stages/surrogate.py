"""Stage `surrogate`: GP surrogates of the solver per species and target (config `surrogates`).

:func:`training_data` builds a species' training, test and candidate designs over the
``monte_carlo`` study's uncertain inputs plus voltage and speed (and pitch) and runs the first
two through the solver (:func:`ipmc.study.cube.evaluate_points`); :func:`fit_target` fits,
refines (the solver evaluates each batch) and audits one target
(:mod:`ipmc.analysis.surrogate`); :func:`save_study_surrogate` stores it.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

from ipmc.analysis.surrogate import Surrogate, audit, fit, predict, refine, save
from ipmc.physics.checks import check_choice
from ipmc.study.adapters import gp_settings
from ipmc.study.config import canonical_json, sha256_of
from ipmc.study.cube import PERFORMANCE_OUTPUTS, REASONS, evaluate_points
from ipmc.study.experiments import study_inputs, unit_design
from ipmc.study.formats.surrogate import TEST_PREDICTIONS_KEY
from ipmc.study.io import load_netcdf, write_netcdf
from ipmc.study.provenance import provenance

# ---------------------------------------------------------------------------------------------

STUDY_TARGETS = (
    "lift",
    "thrust",
    "net_lift_pair",
    "power",
    "frequency",
    "flapping_angle",
    "tip_deflection",
)
"""Solver outputs a study surrogate may model, of ``ipmc.study.cube.PERFORMANCE_OUTPUTS``: the
forces and the power of a wing, the net lift of a pair, the flapping frequency and angle and the
tip deflection."""

_SETS = ("train", "test", "candidate")

log = logging.getLogger(__name__)


def _solver_points(inputs: Mapping, species: str, method: str, fixed: Mapping) -> dict:
    n = len(next(iter(inputs.values())))
    pts = {k: np.asarray(v, dtype=float) for k, v in inputs.items()}
    pts.update({k: np.full(n, float(v)) for k, v in fixed.items()})
    pts["species"] = np.full(n, species)
    pts["aero_method"] = np.full(n, method)
    return pts


def _solved(points: Mapping, spec: Mapping, name: str) -> dict[str, Any]:
    """Data variables of the solver's outputs at ``points`` on dimension ``name``: every
    performance output (cube units, NaN where invalid) and ``invalid_reason_{name}``."""
    out, reason = evaluate_points(points, spec)
    data_vars: dict[str, Any] = {
        f"{o}_{name}": ((name,), out[o], {"units": u, "long_name": ln})
        for o, (u, ln) in PERFORMANCE_OUTPUTS.items()
    }
    data_vars[f"invalid_reason_{name}"] = (
        (name,),
        reason,
        {
            "long_name": "why the point has no valid outputs (0: it has)",
            "units": "1",
            "flag_values": np.array(list(REASONS), dtype=np.int8),
            "flag_meanings": " ".join(REASONS.values()),
        },
    )
    return data_vars


def training_data(spec: Mapping, species: str, settings: Mapping) -> xr.Dataset:
    """Training, test and candidate designs of one species, the first two run through the solver.

    Parameters
    ----------
    spec : mapping
        The ``monte_carlo`` study specification (:func:`ipmc.study.config.study_spec`): uncertain
        inputs, their distributions and the nominal ``model``.
    species : str
        A wing of :data:`ipmc.seed.SPECIES`.
    settings : mapping
        The ``surrogates`` config section: ``method``, ``inputs`` {``quantile`` [1],
        ``voltage``/``speed`` {min, max} [V, m/s], ``pitch`` null or {min, max} [deg]},
        ``design`` {``kind`` (lhs | sobol | random), ``n_train``, ``n_test``, ``n_candidates``,
        ``seed``}.

    Returns
    -------
    xarray.Dataset
        ``x_train (train, input)``, ``x_test (test, input)``, ``x_candidate (candidate, input)``
        [input units, see ``input_units``], ``lower``/``upper (input)`` (the design box), every
        performance output on ``train`` and ``test`` as ``{output}_train``/``{output}_test``
        (cube units: angles in degrees; NaN at invalid points) and ``invalid_reason_train``/
        ``_test``. Attrs: ``species``, ``aero_method``, ``fixed_inputs`` (JSON, e.g. the pitch
        [deg]), the seeds of the three designs (``seed``, ``seed + 1``, ``seed + 2``), ``spec``
        (canonical JSON, for the refinement's solver runs) and ``config_sha256``.
    """
    names, units, bounds, fixed, to_inputs = study_inputs(spec, species, settings)
    des = settings["design"]
    kind, seed = des["kind"], int(des["seed"])
    sizes = {"train": des["n_train"], "test": des["n_test"], "candidate": des["n_candidates"]}
    data_vars: dict[str, Any] = {}
    for k, name in enumerate(_SETS):
        x = to_inputs(unit_design(kind, int(sizes[name]), len(names), seed + k))
        data_vars[f"x_{name}"] = (
            (name, "input"),
            np.column_stack([x[n] for n in names]),
            {"long_name": f"{name} design inputs", "comment": "units: see input_units"},
        )
        if name != "candidate":
            points = _solver_points(x, species, settings["method"], fixed)
            data_vars.update(_solved(points, spec, name))
    lo = np.array([bounds[n][0] for n in names])
    hi = np.array([bounds[n][1] for n in names])
    data_vars["lower"] = (("input",), lo, {"long_name": "lower edge of the design box"})
    data_vars["upper"] = (("input",), hi, {"long_name": "upper edge of the design box"})
    data_vars["input_units"] = (("input",), np.array(units, dtype=object))
    return xr.Dataset(
        data_vars,
        coords={"input": np.array(names, dtype=object)},
        attrs={
            "title": f"surrogate training, test and candidate designs of {species}",
            "species": species,
            "aero_method": settings["method"],
            "fixed_inputs": json.dumps(fixed, sort_keys=True),
            "design": kind,
            "seed": seed,
            "seed_train": seed,
            "seed_test": seed + 1,
            "seed_candidate": seed + 2,
            "quantile": float(settings["inputs"]["quantile"]),
            "spec": canonical_json(spec),
            "config_sha256": sha256_of({"surrogates": settings, "study": spec}),
        },
    )


def _set_inputs(data: xr.Dataset, name: str, keep=slice(None)) -> dict[str, np.ndarray]:
    X = np.asarray(data[f"x_{name}"].values, dtype=float)[keep]
    return {str(n): X[:, j] for j, n in enumerate(data["input"].values)}


def _usable(y: np.ndarray, reason: np.ndarray | None, log_target) -> np.ndarray:
    ok = np.isfinite(y)
    if reason is not None:
        ok &= reason == 0
    if log_target is True:
        ok &= y > 0
    return ok


def _fit_kwargs(data: xr.Dataset, target: str, settings: Mapping) -> dict[str, Any]:
    """Keyword arguments of :func:`fit` for ``target``: the design box as bounds, the ``gp``
    settings, ``log_target`` from ``settings["targets"]`` (``"auto"``/``True``/``False`` for
    None/True/False) and the cube's units."""
    log_setting = settings["targets"][target]
    names = [str(n) for n in data["input"].values]
    return {
        "name": target,
        "input_names": names,
        "bounds": {
            n: (float(lo), float(hi))
            for n, lo, hi in zip(names, data["lower"].values, data["upper"].values, strict=True)
        },
        "log_target": None if log_setting == "auto" else bool(log_setting),
        **gp_settings(settings["gp"]),
        "target_units": PERFORMANCE_OUTPUTS[target][0],
    }


def _solver_target(data: xr.Dataset, target: str):
    """``evaluate(points)``: the solver's ``target`` at surrogate inputs (NaN where invalid),
    with the study spec, species, method and fixed inputs stored in ``data``."""
    spec = json.loads(data.attrs["spec"])
    species, method = str(data.attrs["species"]), str(data.attrs["aero_method"])
    fixed = json.loads(data.attrs["fixed_inputs"])

    def evaluate(points: dict[str, np.ndarray]) -> np.ndarray:
        out, reason = evaluate_points(_solver_points(points, species, method, fixed), spec)
        return np.where(reason == 0, out[target], np.nan)

    return evaluate


def fit_target(
    data: xr.Dataset, target: str, settings: Mapping
) -> tuple[Surrogate, dict[str, Any], list[dict]]:
    """Fit, actively refine and audit the surrogate of one target from :func:`training_data`.

    The training points with a valid solver output are fitted (:func:`fit`, the design box as
    bounds, ``settings["gp"]`` with ``n_starts`` and ``seed``; ``settings["targets"][target]``
    is ``"auto"``/``True``/``False`` for ``log_target`` None/True/False), then refined for
    ``settings["refine"]["rounds"]`` rounds of ``batch_size`` candidates (:func:`refine`; the
    new points are run through the solver by :func:`ipmc.study.cube.evaluate_points` with the
    study spec stored in ``data``), then audited on the valid test points. The audit gains
    ``test``: ``y``, ``mean``, ``std``, ``lower90``, ``upper90`` per test point [target units]
    (the report's parity plot), ``n_train_invalid`` and ``n_test_invalid``.

    Returns
    -------
    (Surrogate, dict, list of dict)
        The refined surrogate, its audit and the refinement history (one entry per round).
    """
    check_choice("target", target, STUDY_TARGETS)
    kwargs = _fit_kwargs(data, target, settings)
    y_tr = np.asarray(data[f"{target}_train"].values, dtype=float)
    ok_tr = _usable(y_tr, data["invalid_reason_train"].values, kwargs["log_target"])
    y_te = np.asarray(data[f"{target}_test"].values, dtype=float)
    ok_te = _usable(y_te, data["invalid_reason_test"].values, kwargs["log_target"])
    s = fit(_set_inputs(data, "train", ok_tr), y_tr[ok_tr], **kwargs)
    test_inputs = _set_inputs(data, "test", ok_te)
    s, history = refine(
        s,
        _set_inputs(data, "candidate"),
        _solver_target(data, target),
        rounds=int(settings["refine"]["rounds"]),
        batch_size=int(settings["refine"]["batch_size"]),
        test_inputs=test_inputs,
        test_target=y_te[ok_te],
    )
    report = audit(s, test_inputs, y_te[ok_te])
    pred = predict(s, test_inputs)
    lo90, hi90 = pred.interval(0.9)
    report["n_train_invalid"] = int(np.sum(~ok_tr))
    report["n_test_invalid"] = int(np.sum(~ok_te))
    report[TEST_PREDICTIONS_KEY] = {
        "y": y_te[ok_te].tolist(),
        "mean": pred.mean.tolist(),
        "std": pred.std.tolist(),
        "lower90": lo90.tolist(),
        "upper90": hi90.tolist(),
    }
    return s, report, history


def save_study_surrogate(
    surrogate: Surrogate,
    report: Mapping,
    history: Sequence[Mapping],
    data: xr.Dataset,
    settings: Mapping,
    path,
) -> tuple[Path, Path]:
    """:func:`save` a study surrogate of :func:`fit_target`, its test design as the check points.

    The JSON's ``meta`` records the species, aerodynamic method, fixed inputs, the designs'
    kind and seeds, the GP and refinement settings and ``config_sha256`` of the data.
    """
    ok = _usable(
        np.asarray(data[f"{surrogate.name}_test"].values, dtype=float),
        data["invalid_reason_test"].values,
        surrogate.log_target or None,
    )
    meta = {
        "species": str(data.attrs["species"]),
        "aero_method": str(data.attrs["aero_method"]),
        "fixed_inputs": json.loads(data.attrs["fixed_inputs"]),
        "design": str(data.attrs["design"]),
        "seeds": {n: int(data.attrs[f"seed_{n}"]) for n in _SETS},
        "quantile": float(data.attrs["quantile"]),
        "gp": dict(settings["gp"]),
        "refine": dict(settings["refine"]),
        "config_sha256": str(data.attrs["config_sha256"]),
    }
    return save(
        surrogate,
        path,
        audit=report,
        history=history,
        check_inputs=_set_inputs(data, "test", ok),
        extra_meta=meta,
    )


def run_surrogate_data(
    spec: Mapping, species: str, settings: Mapping, output, *, command=None, threads: int = 1
) -> xr.Dataset:
    """Rule ``surrogate_data``: :func:`training_data` written as netCDF with provenance."""
    with threadpool_limits(limits=threads):
        data = training_data(spec, species, settings)
    data.attrs.update(provenance(command))
    write_netcdf(data, output)
    return data


def run_surrogate_fit(data_path, target: str, settings: Mapping, output, *, threads: int = 1):
    """Rule ``surrogate_fit``: :func:`fit_target` then :func:`save_study_surrogate`.

    Returns ``(surrogate, audit, history)``.
    """
    data = load_netcdf(data_path)  # verified: a damaged data.nc fails in one line
    with threadpool_limits(limits=threads):
        surrogate, report, history = fit_target(data, target, settings)
    save_study_surrogate(surrogate, report, history, data, settings, output)
    for h in history:
        log.info(
            "round %d: n_train %d, test r2 %s, coverage %s",
            h["round"], h["n_train"], h.get("r2"), h.get("coverage"),
        )  # fmt: skip
    log.info(
        "wrote %s: r2 %s, coverage %s, trusted %s",
        output, report["r2"], report["coverage"], report["trusted"],
    )  # fmt: skip
    return surrogate, report, history
