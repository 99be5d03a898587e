"""Joint posterior realizations of a multi-fidelity surrogate's ``y_high`` at given inputs:
:func:`draw`, exactly or pathwise (the input handling is
:func:`ipmc.analysis.fidelity.sample_posterior`).

What is sampled: the latent ``rho f_low(x) + beta + delta(x)`` given the training data, with
``(rho, beta)`` estimated (flat prior: the universal-kriging posterior) and ``delta``'s
hyperparameters fixed at their fit; the white noise is not added (realizations are smooth
functions, as :func:`ipmc.analysis.surrogate.sample_posterior`'s).

- ``exact``: the mean plus the Cholesky factor of the joint covariance
  ``s^2 (c M(x, x') - k(x)^T K^-1 k(x')) + u(x)^T cov_b u(x')`` (``SAMPLE_JITTER`` times its
  mean variance on the diagonal; a clipped eigendecomposition if even that is not positive
  definite) times normal draws.
- ``pathwise``: conditioning by kriging (Matheron's rule, Wilson et al. 2020, ICML, eq. 7, with
  the regression: Journel & Huijbregts 1978, "Mining Geostatistics", ch. V), linear in the
  number of points: with ``g`` a prior realization of ``delta`` (random Fourier features of the
  Matern spectral density, :func:`ipmc.analysis.surrogate.kernel.spectral_frequencies`) and
  ``e`` white noise, ``y_s(x) = g(x) + P(x; y - g(X) - e)``, where ``P(x; d)`` is the
  universal-kriging mean of data ``d`` (GLS coefficients included). ``P`` is linear and
  reproduces the regression exactly, so ``y_s`` has the posterior's mean and covariance.

This module reads the surrogate's fields only (``delta``, ``f_low``, ``coefficients``,
``coefficient_covariance``, ``weights_``, ``basis_factor_``); it does not import
:mod:`ipmc.analysis.fidelity.model`, which imports it.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import cho_solve, cholesky, eigh, solve_triangular
from scipy.spatial.distance import cdist

from ipmc.analysis.surrogate.kernel import correlation
from ipmc.analysis.surrogate.model import cross_covariance, scaled_by_length
from ipmc.analysis.surrogate.sampling import (
    SAMPLE_JITTER,
    pathwise_chunk,
    prior_draws,
    resolve_method,
)
from ipmc.physics.checks import check_choice

__all__ = ["draw"]


def _basis(f: np.ndarray) -> np.ndarray:
    return np.column_stack([f, np.ones_like(f)])


def _exact(s, X: np.ndarray, f: np.ndarray, n_samples: int, rng) -> np.ndarray:
    d = s.delta
    scale2 = d.target_std_**2
    k = cross_covariance(d, X)  # (m, n)
    v = solve_triangular(d.cholesky_, k.T, lower=True, check_finite=False)
    h = _basis(f)
    u = h - v.T @ s.basis_factor_
    mean = h @ s.coefficients + k @ s.weights_
    a = scaled_by_length(d, X)
    C = correlation(cdist(a, a), d.nu)
    C *= d.kernel_signal_variance
    C -= v.T @ v
    C *= scale2
    C += u @ s.coefficient_covariance @ u.T
    # jitter relative to the posterior's own variance: for the smooth targets here it is
    # 1e-12..1e-8 of the prior's, which a jitter relative to the prior would swamp
    diag = np.diag_indices(len(C))
    C[diag] += SAMPLE_JITTER * max(float(np.mean(C[diag])), np.finfo(float).tiny)
    try:
        root = cholesky(C, lower=True, check_finite=False)
    except np.linalg.LinAlgError:  # numerically semi-definite: clipped eigendecomposition
        lam, U = eigh(C, check_finite=False)
        root = U * np.sqrt(np.maximum(lam, 0.0))
    return mean + rng.standard_normal((n_samples, X.shape[0])) @ root.T


def _features(a: np.ndarray, omega: np.ndarray) -> np.ndarray:
    phase = a @ omega
    return np.concatenate([np.cos(phase), np.sin(phase)], axis=1)


def _pathwise(s, X, f, n_samples: int, n_features: int, rng) -> np.ndarray:
    d = s.delta
    scale = d.target_std_
    a_train, omega, w, eps = prior_draws(d, n_features, n_samples, rng)
    # the data of the prior realizations at the training points, in target units
    data = scale * (_features(a_train, omega) @ w + eps)  # (n, S)
    # their universal-kriging coefficients and weights: P(x; data) = h B + k A
    z = solve_triangular(d.cholesky_, data, lower=True, check_finite=False)
    B, *_ = np.linalg.lstsq(s.basis_factor_, z, rcond=None)  # GLS of every column, (2, S)
    A = cho_solve((d.cholesky_, True), data - _basis(s.f_low) @ B, check_finite=False)  # (n, S)
    a = scaled_by_length(d, X)
    n_pts = a.shape[0]
    chunk = pathwise_chunk(n_pts, n_features, d.n_train, n_samples)
    out = np.empty((n_samples, n_pts))
    for i in range(0, n_pts, chunk):
        sl = slice(i, i + chunk)
        k = cross_covariance(d, X[sl])  # (m, n)
        h = _basis(f[sl])
        prior = scale * (_features(a[sl], omega) @ w)  # (m, S)
        mean = h @ s.coefficients + k @ s.weights_
        out[:, sl] = (mean[:, None] + prior - h @ B - k @ A).T
    return out


def draw(
    surrogate,
    X: np.ndarray,
    f: np.ndarray,
    n_samples: int,
    rng: np.random.Generator,
    *,
    method: str = "auto",
    n_features: int = 2048,
) -> np.ndarray:
    """Realizations (n_samples, n_points) at the input matrix ``X`` with low fidelity ``f``.

    ``method``: ``"exact"`` (up to ``EXACT_MAX_POINTS`` points), ``"pathwise"`` or ``"auto"``
    (exact up to ``EXACT_AUTO_MAX_POINTS``), the thresholds of
    :func:`ipmc.analysis.surrogate.sample_posterior` (:func:`resolve_method`).
    """
    check_choice("method", method, ("auto", "exact", "pathwise"))
    if resolve_method(method, X.shape[0]) == "exact":
        return _exact(surrogate, X, f, n_samples, rng)
    return _pathwise(surrogate, X, f, n_samples, n_features, rng)
