"""Interval calibration of a multi-fidelity surrogate by leave-one-out on its training points.

The intervals of :func:`ipmc.analysis.fidelity.predict` treat the GP's maximum-likelihood
hyperparameters as known; fitted on a few tens of points they come out too narrow (held-out
90 % coverage 0.36-0.93 of the per-species surrogates before this calibration). One factor per
surrogate on every predictive standard deviation fixes the level [choice]: the factor that puts
the nominal share of the standardised leave-one-out residuals of the *training* points inside the
interval (:func:`interval_scale`). The residuals are exact for the universal-kriging predictor
at the fitted covariance, ``rho`` and ``beta`` re-estimated without the point (Dubrule 1983,
Math. Geol. 15:687-699; :func:`loo_residuals`). A quantile, not the mean square of the GP's own
``loo`` calibration, because the residuals are heavy-tailed where the flow changes. Nothing
held out enters it.

:func:`rescaled` applies a factor ``c`` exactly: the GP of ``delta`` is rebuilt with its variance
scale times ``c^2`` (one Cholesky factorisation, no optimiser run), which scales the covariance
``C`` by ``c^2``; the GLS coefficients and the mean do not change, and both parts of the
predictive variance (the GP's and that of ``rho``, ``beta``) scale by ``c^2`` (exactly but for
the kernel's fixed ``JITTER`` of 1e-10 on the diagonal, which matters only where the fitted
nugget is within a few decades of it). The stored
surrogate keeps the factor in its variance scale, so :func:`ipmc.analysis.fidelity.load`
reproduces it.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import cho_solve
from scipy.special import erfinv

from ipmc.analysis.fidelity.model import MultiFidelitySurrogate, rebuild
from ipmc.analysis.surrogate.model import build

__all__ = ["calibrate", "interval_scale", "loo_residuals", "rescaled"]


def loo_residuals(s: MultiFidelitySurrogate) -> tuple[np.ndarray, np.ndarray]:
    """Leave-one-out residuals ``y_i - yhat_(-i)`` and their predictive standard deviations at
    the training points [target units] (module docstring): with
    ``Q = C^-1 - C^-1 H (H^T C^-1 H)^-1 H^T C^-1``, ``e = Q y / diag Q``, ``var = 1 / diag Q``."""
    d = s.delta
    n = s.n_train
    c_inv = cho_solve((d.cholesky_, True), np.eye(n), check_finite=False) / d.target_std_**2
    basis = np.column_stack([s.f_low, np.ones(n)])
    cih = c_inv @ basis
    q = c_inv - cih @ np.linalg.solve(basis.T @ cih, cih.T)
    diag = np.diag(q)
    return (q @ s.y_high) / diag, 1.0 / np.sqrt(diag)


def interval_scale(z, level: float = 0.9) -> float:
    """The factor on the standard deviations that puts a share ``level`` of the standardised
    residuals ``z`` inside the central interval: ``quantile(|z|, level) / Phi^-1((1 + level)
    / 2)`` (1 when ``z`` has no finite value)."""
    z = np.abs(np.asarray(z, dtype=float))
    z = z[np.isfinite(z)]
    if not z.size:
        return 1.0
    return float(np.quantile(z, level)) / float(np.sqrt(2.0) * erfinv(level))


def rescaled(s: MultiFidelitySurrogate, factor: float) -> MultiFidelitySurrogate:
    """``s`` with every predictive standard deviation times ``factor`` > 0 (module docstring)."""
    if not (np.isfinite(factor) and factor > 0):
        raise ValueError(f"factor must be a finite number > 0, got {factor!r}")
    d = s.delta
    delta = build(
        name=d.name,
        input_names=d.input_names,
        lower=np.array(d.lower),
        upper=np.array(d.upper),
        bounds_source=d.bounds_source,
        log_target=d.log_target,
        nu=d.nu,
        x_train=np.array(d.x_train),
        y_train=np.array(d.y_train),
        theta=np.array(d.theta),
        variance_calibration=d.variance_calibration,
        variance_scale=d.variance_scale * float(factor) ** 2,
        length_scale_bounds=d.length_scale_bounds,
        constant_bounds=d.constant_bounds,
        noise_bounds=d.noise_bounds,
        n_starts=d.n_starts,
        seed=d.seed,
        optimizer_runs=d.optimizer_runs,
        target_units=d.target_units,
        input_units=d.input_units,
    )
    return rebuild(s.name, delta, s.y_high, s.f_low, iterations=s.iterations, regressor=s.regressor)


def calibrate(
    s: MultiFidelitySurrogate, level: float = 0.9
) -> tuple[MultiFidelitySurrogate, float, np.ndarray]:
    """``(rescaled(s, c), c, z)``: ``c = interval_scale(z, level)`` of the standardised
    leave-one-out residuals ``z`` of ``s``'s training points."""
    e, sd = loo_residuals(s)
    z = e / sd
    c = interval_scale(z, level)
    return rescaled(s, c), c, z
