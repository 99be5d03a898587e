"""Scoring a surrogate against solver outputs it was not trained on: :func:`audit`."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.linalg import solve_triangular

from ipmc.analysis.surrogate.inputs import matrix
from ipmc.analysis.surrogate.model import (
    AT_BOUND_MARGIN,
    Surrogate,
    check_surrogate,
    cross_covariance,
    latent_moments,
    predict,
)

__all__ = [
    "COVERAGE_90_RANGE",
    "COVERAGE_LEVELS",
    "R2_MIN",
    "STD_DISCREPANCY_MAX",
    "audit",
]

COVERAGE_LEVELS = (0.5, 0.9, 0.95)
"""Central predictive-interval levels whose empirical coverage the audit reports."""

COVERAGE_90_RANGE = (0.85, 0.95)
"""Allowed empirical coverage of the central 90 % interval on the held-out test points (a
calibrated interval covers 85-95 % of them); outside it the surrogate is flagged."""

R2_MIN = 0.99
"""Minimum test-set R^2 of a trusted surrogate (0.99); below it the surrogate is flagged."""

STD_DISCREPANCY_MAX = 1e-2
"""Largest tolerated relative disagreement of two exact predictive-std algorithms (see
:func:`audit`, ``numerics``); above it the std is rounding noise and the surrogate is flagged."""

_N_NUMERICS = 512


def _nan_to_none(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def _numerics(s: Surrogate, inputs) -> dict[str, float]:
    """Numerical health of the fitted GP.

    ``condition_number_lower_bound``: ``(max L_ii / min L_ii)^2`` of the Cholesky factor, a
    lower bound of the kernel matrix's condition number. ``max_rel_std_discrepancy``: the
    largest relative difference, at (the first 512 of) ``inputs``, between the predictive std
    of :func:`~ipmc.analysis.surrogate.predict` (``v = L^-1 k*`` as a triangular *product*)
    and that of a triangular *solve* ``L v = k*`` (Rasmussen & Williams 2006, Alg. 2.1, as
    scikit-learn computes it). Both are exact in exact arithmetic; when they disagree, the
    predictive variance ``c - k*^T K^-1 k*`` is dominated by cancellation (typically a very
    large fitted signal variance, i.e. a target much smoother than the kernel, such as a
    low-order polynomial) and the intervals mean little.
    """
    X, _ = matrix(inputs, s.input_names, "inputs")
    X = X[:_N_NUMERICS]
    diag = np.diag(s.cholesky_)
    _, sd = latent_moments(s, X)
    v = solve_triangular(s.cholesky_, cross_covariance(s, X).T, lower=True, check_finite=False)
    noise = s.kernel_noise_variance
    var_ref = s.kernel_signal_variance + noise - np.einsum("ij,ij->j", v, v)
    sd_ref = s.target_std_ * np.sqrt(np.maximum(var_ref, noise))
    return {
        "condition_number_lower_bound": float((diag.max() / diag.min()) ** 2),
        "max_rel_std_discrepancy": float(np.max(np.abs(sd - sd_ref) / sd)),
    }


def audit(
    surrogate: Surrogate,
    test_inputs,
    test_target,
    *,
    out_of_bounds: str = "raise",
) -> dict[str, Any]:
    """Score a surrogate against solver outputs it was not trained on.

    Returns a JSON-ready dict:

    - ``n_train``, ``n_test``;
    - ``r2``, ``rmse`` [target units] and ``max_abs_error`` [target units] of the predictive mean;
      ``max_abs_error_rel_range``: that over the test target's range (max - min);
    - ``coverage``: fraction of test values inside the central 50/90/95 % predictive intervals
      (exact quantiles, transformed by exp for log targets), keyed ``"0.5"``, ``"0.9"``, ``"0.95"``;
    - ``pit``: probability-integral-transform value of every test point (uniform on [0, 1] for a
      calibrated surrogate), for a calibration plot;
    - ``mean_std``: mean predictive std [target units] (sharpness);
    - ``hyperparameters``, ``numerics`` (see :func:`_numerics`) and ``flags``:
      ``r2_below_min`` (R^2 < ``R2_MIN``), ``coverage_90_out_of_range`` (outside
      ``COVERAGE_90_RANGE``), ``std_numerically_unreliable``, the at-bound lists of
      :meth:`Surrogate.at_bound`, ``n_out_of_bounds``; ``trusted`` is True when none of the
      first three flags is raised and no length scale sits at its lower bound;
    - ``thresholds`` used.
    """
    s = check_surrogate(surrogate)
    y = np.asarray(test_target, dtype=float).ravel()
    pred = predict(s, test_inputs, out_of_bounds=out_of_bounds)
    mean = pred.mean.ravel()
    if y.shape != mean.shape:
        raise ValueError(f"test_target must have shape {mean.shape}, got {np.shape(test_target)}")
    if not np.all(np.isfinite(y)):
        raise ValueError(f"test_target {s.name!r} must be finite")
    err = mean - y
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(err**2)) / ss_tot if ss_tot > 0 else math.nan
    y_range = float(np.ptp(y))
    max_abs = float(np.max(np.abs(err)))
    coverage = {}
    for level in COVERAGE_LEVELS:
        lo, hi = pred.interval(level)
        coverage[str(level)] = float(np.mean((y >= lo.ravel()) & (y <= hi.ravel())))
    bound_flags = s.at_bound()
    numerics = _numerics(s, test_inputs)
    std_bad = numerics["max_rel_std_discrepancy"] > STD_DISCREPANCY_MAX
    r2_low = not (r2 >= R2_MIN)
    cov_bad = not (COVERAGE_90_RANGE[0] <= coverage["0.9"] <= COVERAGE_90_RANGE[1])
    flags = {
        "r2_below_min": r2_low,
        "coverage_90_out_of_range": cov_bad,
        "std_numerically_unreliable": bool(std_bad),
        **bound_flags,
        "n_out_of_bounds": int(np.sum(~pred.in_bounds)),
    }
    return {
        "target": s.name,
        "target_units": s.target_units,
        "log_target": s.log_target,
        "n_train": s.n_train,
        "n_test": int(y.size),
        "r2": _nan_to_none(r2),
        "rmse": float(np.sqrt(np.mean(err**2))),
        "max_abs_error": max_abs,
        "max_abs_error_rel_range": _nan_to_none(max_abs / y_range if y_range > 0 else math.nan),
        "coverage": coverage,
        "mean_std": float(np.mean(pred.std)),
        "pit": pred.pit(y).ravel().tolist(),
        "hyperparameters": s.hyperparameters(),
        "numerics": numerics,
        "flags": flags,
        "trusted": not (r2_low or cov_bad or std_bad or bound_flags["length_scale_at_lower_bound"]),
        "thresholds": {
            "r2_min": R2_MIN,
            "coverage_90_range": list(COVERAGE_90_RANGE),
            "at_bound_margin": AT_BOUND_MARGIN,
            "std_discrepancy_max": STD_DISCREPANCY_MAX,
        },
    }
