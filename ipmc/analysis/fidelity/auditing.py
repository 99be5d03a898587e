"""Auditing a multi-fidelity surrogate on held-out high-fidelity points, beside the two
predictors it combines: the low fidelity alone, and a GP fitted to the high-fidelity training
points alone (the project's GP with the discrepancy GP's settings): :func:`audit`."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ipmc.analysis.fidelity.model import MultiFidelitySurrogate, predict
from ipmc.analysis.surrogate import COVERAGE_90_RANGE, COVERAGE_LEVELS, Prediction
from ipmc.analysis.surrogate import fit as fit_gp
from ipmc.analysis.surrogate import predict as predict_gp
from ipmc.analysis.surrogate.inputs import matrix

__all__ = ["audit", "scores"]


def _none_if_nan(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def scores(y, mean, prediction: Prediction | None = None) -> dict[str, Any]:
    """Accuracy of ``mean`` against ``y`` [target units] and, with its ``prediction``, the
    coverage of the central 50/90/95 % intervals, the mean predictive std and the PIT values.

    ``n``, ``rmse``, ``max_abs_error``, ``bias`` (mean of ``mean - y``), ``r2``; ``coverage``
    (keys ``"0.5"``, ``"0.9"``, ``"0.95"``), ``mean_std`` and ``pit``: None without a
    prediction. Every score is None when ``y`` is empty.
    """
    y = np.asarray(y, dtype=float).ravel()
    mean = np.asarray(mean, dtype=float).ravel()
    if y.shape != mean.shape:
        raise ValueError(f"y and mean must have the same shape, got {y.shape} and {mean.shape}")
    out: dict[str, Any] = {"n": int(y.size)}
    if y.size == 0:
        keys = ("rmse", "max_abs_error", "bias", "r2", "coverage", "mean_std", "pit")
        return {**out, **dict.fromkeys(keys)}
    err = mean - y
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    out.update(
        rmse=float(np.sqrt(np.mean(err**2))),
        max_abs_error=float(np.max(np.abs(err))),
        bias=float(np.mean(err)),
        r2=_none_if_nan(1.0 - float(np.sum(err**2)) / ss_tot if ss_tot > 0 else math.nan),
        coverage=None,
        mean_std=None,
        pit=None,
    )
    if prediction is not None:
        coverage = {}
        for level in COVERAGE_LEVELS:
            lo, hi = prediction.interval(level)
            coverage[str(level)] = float(np.mean((y >= lo.ravel()) & (y <= hi.ravel())))
        out.update(
            coverage=coverage,
            mean_std=float(np.mean(prediction.std)),
            pit=prediction.pit(y).ravel().tolist(),
        )
    return out


def _gp_options(s: MultiFidelitySurrogate) -> dict[str, Any]:
    d = s.delta
    return {
        "bounds": {
            n: (float(lo), float(hi))
            for n, lo, hi in zip(d.input_names, d.lower, d.upper, strict=True)
        },
        "nu": d.nu,
        "n_starts": d.n_starts,
        "seed": d.seed,
        "length_scale_bounds": d.length_scale_bounds,
        "constant_bounds": d.constant_bounds,
        "noise_bounds": d.noise_bounds,
        "variance_calibration": d.variance_calibration,
        "log_target": False,
        "target_units": d.target_units,
    }


def audit(
    surrogate: MultiFidelitySurrogate,
    test_inputs,
    test_high,
    *,
    low_fidelity=None,
) -> dict[str, Any]:
    """Score the surrogate, the low fidelity alone and a high-fidelity-only GP on test points.

    Parameters
    ----------
    surrogate : MultiFidelitySurrogate
    test_inputs : mapping of str to 1-D array
        Held-out inputs (not in the training set) [input units].
    test_high : array
        High-fidelity values there [target units], finite.
    low_fidelity : array, optional
        ``f_low`` there (default: the surrogate's regressor).

    Returns
    -------
    dict (JSON-ready)
        ``n_train``, ``n_test``; ``multi_fidelity``, ``low_fidelity`` and ``high_fidelity_gp``:
        :func:`scores` of each (the low fidelity has no intervals); ``bias``: ``rho``,
        ``beta`` with standard errors (:meth:`MultiFidelitySurrogate.bias`);
        ``high_fidelity_gp_hyperparameters``; ``flags``: ``coverage_90_out_of_range``
        (``COVERAGE_90_RANGE``), ``worse_than_low_fidelity`` and ``worse_than_gp`` (RMSE);
        ``test``: per point ``y``, ``mean``, ``std``, ``lower90``, ``upper90``,
        ``low_fidelity``, ``gp_mean``, ``gp_std`` (the report's parity plots).
    """
    s = surrogate
    y = np.asarray(test_high, dtype=float).ravel()
    if not np.all(np.isfinite(y)):
        raise ValueError(f"test_high of {s.name!r} must be finite")
    X, _ = matrix(test_inputs, s.input_names, "test_inputs")
    if X.shape[0] != y.size:
        raise ValueError(f"test_high must have {X.shape[0]} values, got {y.size}")
    columns = {n: X[:, j] for j, n in enumerate(s.input_names)}
    train = {n: s.x_train[:, j] for j, n in enumerate(s.input_names)}
    pred = predict(s, columns, low_fidelity=low_fidelity, out_of_bounds="flag")
    gp = fit_gp(train, s.y_high, name=s.name, **_gp_options(s))
    gp_pred = predict_gp(gp, columns, out_of_bounds="flag")
    mf = scores(y, pred.mean, pred)
    low = scores(y, pred.low_fidelity)
    alone = scores(y, gp_pred.mean, gp_pred)
    lo90, hi90 = pred.interval(0.9)
    cov90 = (mf["coverage"] or {}).get("0.9")
    return {
        "target": s.name,
        "target_units": s.target_units,
        "n_train": s.n_train,
        "n_test": int(y.size),
        "multi_fidelity": mf,
        "low_fidelity": low,
        "high_fidelity_gp": alone,
        "bias": s.bias(),
        "high_fidelity_gp_hyperparameters": gp.hyperparameters(),
        "flags": {
            "coverage_90_out_of_range": bool(
                cov90 is not None and not COVERAGE_90_RANGE[0] <= cov90 <= COVERAGE_90_RANGE[1]
            ),
            "worse_than_low_fidelity": _worse(mf, low),
            "worse_than_gp": _worse(mf, alone),
        },
        "thresholds": {"coverage_90_range": list(COVERAGE_90_RANGE)},
        "test": {
            "y": y.tolist(),
            "mean": pred.mean.tolist(),
            "std": pred.std.tolist(),
            "lower90": lo90.tolist(),
            "upper90": hi90.tolist(),
            "low_fidelity": pred.low_fidelity.tolist(),
            "gp_mean": gp_pred.mean.tolist(),
            "gp_std": gp_pred.std.tolist(),
        },
    }


def _worse(a: Mapping, b: Mapping) -> bool:
    return bool(a["rmse"] is not None and b["rmse"] is not None and a["rmse"] > b["rmse"])
