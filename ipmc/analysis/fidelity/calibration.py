"""Interval calibration of a multi-fidelity surrogate by leave-one-out on its training points.

The intervals of :func:`ipmc.analysis.fidelity.predict` treat the GP's maximum-likelihood
hyperparameters as known; fitted on a few tens of points they come out too narrow (held-out
90 % coverage 0.36-0.93 of the per-species surrogates before any calibration). One factor per
surrogate on every predictive standard deviation fixes the level [choice]: a jackknife
conformal factor (:func:`interval_scale`). The conformity score of a training point is its
standardised leave-one-out residual ``|z_i| = |y_i - yhat_(-i)| / sd_(-i)``, exact for the
universal-kriging predictor at the fitted covariance, ``rho`` and ``beta`` re-estimated without
the point (Dubrule 1983, Math. Geol. 15:687-699; :func:`loo_residuals`); the factor is the
``ceil((n + 1) level)``-th smallest of the ``n`` scores over ``Phi^-1((1 + level) / 2)``
(:func:`conformal_quantile`). That order statistic, not the empirical quantile, is what puts a
fresh score exchangeable with the ``n`` below it with probability at least ``level`` (Vovk,
Gammerman & Shafer 2005, "Algorithmic Learning in a Random World", ch. 2; Barber, Candes,
Ramdas & Tibshirani 2021, Ann. Statist. 49:486-507, sec. 2, the jackknife; scores normalised
by the predictive standard deviation: Lei, G'Sell, Rinaldo, Tibshirani & Wasserman 2018, J.
Am. Stat. Assoc. 113:1094-1111, sec. 5.2). Its expected coverage is ``k / (n + 1)`` with
``k = ceil((n + 1) level)``, that of the interpolated empirical quantile ``np.quantile`` about
``(1 + level (n - 1)) / (n + 1)``: for ``n`` = 30 and ``level`` 0.9, 28/31 against 27.1/31.
A quantile of the scores, not the mean square of the GP's own ``loo`` calibration, because the
residuals are heavy-tailed where the flow changes.

Which points score [choice]: only those exchangeable with the points the intervals are for
(``calibration`` of :func:`calibrate`). The surrogate is fitted on all its training points,
but a point that the surrogate itself placed (an acquisition round: clustered near the front,
where dense neighbours make its leave-one-out residual small, or at an edge, where
extrapolation makes it large) is not exchangeable with a space-filling prediction point: the
design-space search scores its space-filling initial runs only
(:func:`ipmc.analysis.design_search.mf.fit_targets`). The fidelity stage's training and test
designs are both space-filling over one box (:func:`ipmc.stages.fidelity.fidelity_design`),
so all of its training points score. The guarantee is approximate in one respect, stated: the
hyperparameters were fitted with point ``i`` included (the score of a true jackknife would
refit them without it), which makes the scores somewhat small; nothing held out enters.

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

import math

import numpy as np
from scipy.linalg import cho_solve
from scipy.special import erfinv

from ipmc.analysis.fidelity.model import MultiFidelitySurrogate, rebuild
from ipmc.analysis.surrogate.model import build

__all__ = [
    "calibrate",
    "calibration_mask",
    "conformal_quantile",
    "interval_scale",
    "loo_residuals",
    "rescaled",
]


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


def _check_level(level) -> float:
    if not (isinstance(level, (int, float)) and 0.0 < level < 1.0):
        raise ValueError(f"level must be a number in (0, 1), got {level!r}")
    return float(level)


def conformal_quantile(scores, level: float = 0.9) -> float:
    """The ``ceil((n + 1) level)``-th smallest of the ``n`` finite ``scores``: a fresh score
    exchangeable with them is at most it with probability >= ``level`` (module docstring).
    The largest score when ``(n + 1) level > n`` (fewer than ``level / (1 - level)`` scores,
    9 at 0.9: no finite bound has that guarantee, the largest is the nearest); NaN when none."""
    level = _check_level(level)
    a = np.asarray(scores, dtype=float).ravel()
    a = np.sort(a[np.isfinite(a)])
    if not a.size:
        return math.nan
    k = math.ceil((a.size + 1) * level - 1e-9)  # 1e-9: 10 x 0.9 is 9, not 9 + 2e-15
    return float(a[min(k, a.size) - 1])


def interval_scale(z, level: float = 0.9) -> float:
    """The factor on the standard deviations that makes the central ``level`` interval hold a
    fresh standardised residual exchangeable with ``z`` with probability >= ``level``:
    ``conformal_quantile(|z|, level) / Phi^-1((1 + level) / 2)`` (1 when ``z`` has no finite
    value)."""
    q = conformal_quantile(np.abs(np.asarray(z, dtype=float)), level)
    if not np.isfinite(q):
        return 1.0
    return q / float(np.sqrt(2.0) * erfinv(level))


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
    s: MultiFidelitySurrogate, level: float = 0.9, calibration=None
) -> tuple[MultiFidelitySurrogate, float, np.ndarray]:
    """``(rescaled(s, c), c, z)``: ``z`` the standardised leave-one-out residuals of all of
    ``s``'s training points, ``c = interval_scale(z[calibration], level)``. ``calibration``
    (bool, ``(n_train,)``; default all): the training points exchangeable with the prediction
    points (module docstring)."""
    e, sd = loo_residuals(s)
    z = e / sd
    c = interval_scale(z[calibration_mask(calibration, s.n_train)], level)
    return rescaled(s, c), c, z


def calibration_mask(calibration, n: int) -> np.ndarray:
    """``calibration`` as a boolean mask over ``n`` training points (None: all); ValueError
    when it has another length or selects none."""
    if calibration is None:
        return np.ones(n, dtype=bool)
    m = np.asarray(calibration)
    if m.dtype != bool or m.shape != (n,) or not m.any():
        raise ValueError(
            f"calibration must be a boolean mask of the {n} training points selecting at least "
            f"one, got dtype {m.dtype}, shape {m.shape}, {int(m.sum()) if m.dtype == bool else 0}"
            " selected"
        )
    return m
