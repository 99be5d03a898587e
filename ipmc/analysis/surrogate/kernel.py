"""The surrogate's kernel ``c M_nu(r) + noise I``: Matern correlation, log marginal likelihood and
its closed-form gradient, leave-one-out diagnostics and the kernel's spectral density.

Inputs here are already scaled to the unit box (``xs``) or divided by the length scales (``a =
xs / l``, so that ``r = |a - a'|``); targets are normalised (zero mean, unit variance). The log
hyperparameters are ``theta = [log c, log l_1..l_d, log noise]``: the signal variance ``c``, the
length scales as fractions of each input's range and the white-noise variance.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import special
from scipy.linalg import cho_solve, cholesky, lapack
from scipy.spatial.distance import cdist

__all__ = [
    "JITTER",
    "NU_CHOICES",
    "SPECTRAL_SHELLS",
    "correlation",
    "correlation_and_slope",
    "kernel_matrix",
    "log_marginal_likelihood",
    "loo_diagnostics",
    "spectral_frequencies",
]

JITTER = 1e-10
"""Added to the kernel diagonal (scikit-learn's default ``alpha``) for a stable Cholesky."""

NU_CHOICES = (0.5, 1.5, 2.5, math.inf)
"""Matern smoothness values with a closed-form correlation."""

SPECTRAL_SHELLS = 16
"""Shells of one decade of spectral tail mass each in :func:`spectral_frequencies`."""

_TAIL_MIN_DECADE = 16  # spectral mass beyond the 1 - 1e-16 quantile of the radius is dropped


def correlation(r: np.ndarray, nu: float, work: tuple | None = None) -> np.ndarray:
    """Matern correlation of the scaled distance ``r`` (Rasmussen & Williams 2006, eq. 4.17;
    the squared exponential for nu = inf), computed with few passes over memory.

    Overwrites ``r``; ``work`` is an optional pair of scratch arrays of ``r``'s shape. Returns
    an array that is ``r`` or one of the scratch arrays.
    """
    if nu == 0.5:
        np.negative(r, out=r)
        return np.exp(r, out=r)
    if nu == math.inf:
        np.square(r, out=r)
        r *= -0.5
        return np.exp(r, out=r)
    e, w = (np.empty_like(r), np.empty_like(r)) if work is None else work
    scale = math.sqrt(3.0) if nu == 1.5 else math.sqrt(5.0)
    np.multiply(r, -scale, out=e)
    np.exp(e, out=e)  # exp(-t), t = scale * r
    r *= scale
    if nu == 1.5:  # (1 + t) exp(-t)
        r += 1.0
        r *= e
        return r
    np.multiply(r, 1.0 / 3.0, out=w)  # (1 + t (1 + t/3)) exp(-t)
    w += 1.0
    w *= r
    w += 1.0
    w *= e
    return w


def correlation_and_slope(r: np.ndarray, nu: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Matern correlation ``M(r)`` and ``-M'(r)/r = k * S(r)``: returns ``(M, S, k)``.

    Overwrites ``r`` (few temporaries: this runs once per likelihood evaluation on n x n).
    """
    if nu == 0.5:
        m = np.exp(-r)
        with np.errstate(divide="ignore", invalid="ignore"):
            slope = np.divide(m, r, out=np.zeros_like(r), where=r > 0)
        return m, slope, 1.0
    if nu == math.inf:
        np.square(r, out=r)
        r *= -0.5
        m = np.exp(r, out=r)
        return m, m.copy(), 1.0
    root = math.sqrt(3.0) if nu == 1.5 else math.sqrt(5.0)
    t = r
    t *= root
    e = np.negative(t)
    np.exp(e, out=e)  # exp(-t)
    if nu == 1.5:  # M = (1 + t) e, -M'/r = 3 e
        t += 1.0
        t *= e
        return t, e, 3.0
    slope = t + 1.0  # -M'/r = (5/3) (1 + t) e
    slope *= e
    m = np.square(t, out=t)  # M = (1 + t + t^2/3) e = (1 + t) e + t^2 e / 3
    m *= e
    m *= 1.0 / 3.0
    m += slope
    return m, slope, 5.0 / 3.0


def kernel_matrix(theta: np.ndarray, xs: np.ndarray, nu: float) -> np.ndarray:
    """``K = c M(r) + (noise + JITTER) I`` of the scaled training inputs ``xs``."""
    a = xs / np.exp(theta[1:-1])
    K = correlation(cdist(a, a), nu)
    K *= math.exp(theta[0])
    K[np.diag_indices(len(a))] += math.exp(theta[-1]) + JITTER
    return K


def log_marginal_likelihood(
    theta: np.ndarray, xs: np.ndarray, y: np.ndarray, nu: float
) -> tuple[float, np.ndarray]:
    """Log marginal likelihood of the normalised target ``y`` at scaled inputs ``xs`` and its
    gradient in ``theta = [log c, log l_1..l_d, log noise]`` (Rasmussen & Williams 2006,
    eqs. (2.30) and (5.9)); the same objective as scikit-learn's, with ``alpha = JITTER``.

    With ``W = alpha alpha^T - K^-1``: ``dL/dlog c = tr(W c M)/2``, ``dL/dlog noise =
    noise tr(W)/2``, and, since ``dK/dlog l_k = c (-M'(r)/r) (x_ik - x_jk)^2 / l_k^2``, with
    ``G = W o (-M'/r)`` and ``a = x / l``: ``dL/dlog l_k = c (sum_i a_ik^2 (G 1)_i - a_k^T G a_k)``
    (two BLAS products instead of an n x n x d tensor). ``(-inf, 0)`` where ``K`` is not
    positive definite.
    """
    n = xs.shape[0]
    c = math.exp(theta[0])
    noise = math.exp(theta[-1])
    a = xs / np.exp(theta[1:-1])
    m, slope, k = correlation_and_slope(cdist(a, a), nu)
    K = m
    K *= c
    diag = np.diag_indices(n)
    K[diag] += noise + JITTER
    try:
        L = cholesky(K, lower=True, check_finite=False)
    except np.linalg.LinAlgError:
        return -np.inf, np.zeros_like(theta)
    alpha = cho_solve((L, True), y, check_finite=False)
    lml = -0.5 * float(y @ alpha) - float(np.log(np.diag(L)).sum()) - 0.5 * n * math.log(2 * np.pi)
    T, info = lapack.dpotri(L, lower=1)  # lower triangle of K^-1; the upper one is L's zeros
    if info != 0:  # pragma: no cover - dpotri fails only when cholesky already has
        return -np.inf, np.zeros_like(theta)
    W = np.outer(alpha, alpha)
    W -= T
    W -= T.T
    W[diag] += np.diag(T)
    trace = float(np.trace(W))
    grad = np.empty_like(theta)
    grad[0] = 0.5 * (float(np.vdot(W, K)) - (noise + JITTER) * trace)  # K - diag = c M
    grad[-1] = 0.5 * noise * trace
    G = slope
    G *= W
    grad[1:-1] = (c * k) * ((a * a).T @ G.sum(axis=1) - np.sum(a * (G @ a), axis=0))
    return lml, grad


def loo_diagnostics(
    theta: np.ndarray, xs: np.ndarray, y: np.ndarray, nu: float
) -> tuple[float, float]:
    """Log marginal likelihood at ``theta`` and the leave-one-out variance scale.

    The scale is the mean squared standardised leave-one-out residual, ``mean_i alpha_i^2 /
    [K^-1]_ii`` in closed form (Rasmussen & Williams 2006, eq. 5.12): the factor on the kernel's
    variances that makes the leave-one-out predictive distributions calibrated on average.
    Maximum likelihood estimates the variance poorly when the kernel is misspecified (a
    deterministic target smoother than Matern sample paths: its intervals come out several
    times too wide); cross-validation estimates it robustly (Bachoc 2013, Comput. Stat. Data
    Anal. 66:55-69).
    """
    K = kernel_matrix(theta, xs, nu)
    L = cholesky(K, lower=True, check_finite=False)
    alpha = cho_solve((L, True), y, check_finite=False)
    n = len(y)
    lml = -0.5 * float(y @ alpha) - float(np.log(np.diag(L)).sum()) - 0.5 * n * math.log(2 * np.pi)
    K_inv, _ = lapack.dpotri(L, lower=1)
    return lml, float(np.mean(alpha**2 / np.diag(K_inv)))


def spectral_frequencies(
    nu: float, n_dims: int, n_frequencies: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Random frequencies ``omega`` (n_dims, n_frequencies) and weights ``m`` (n_frequencies,)
    of the unit-length-scale Matern(nu) spectral density, for random Fourier features (Rahimi &
    Recht 2007): ``E[sum_j m_j cos(omega_j . (a - a'))] = M_nu(|a - a'|)``.

    By Bochner's theorem the spectral density of Matern nu is, up to normalisation,
    ``(2 nu + |omega|^2)^-(nu + d/2)`` (Rasmussen & Williams 2006, eq. 4.15): a multivariate
    Student-t with ``2 nu`` degrees of freedom, whose squared radius is ``d F(d, 2 nu)``
    (F-distributed); for nu = inf (``exp(-r^2/2)``) the standard normal, squared radius
    chi-squared with ``d`` degrees of freedom. Directions are uniform on the sphere.

    The radius is *stratified by spectral tail mass*: ``SPECTRAL_SHELLS`` shells, shell ``k``
    holding the frequencies whose tail probability ``P(|omega'| > |omega|)`` lies in
    ``(10^-(k+1), 10^-k]`` (the last one reaching down to ``10^-16``, below which the mass is
    dropped), with equal numbers of frequencies per shell, stratified uniformly in tail
    probability within it, each weighted by its shell's mass over its count. The estimate stays
    unbiased, and the far tail, which holds the posterior variance of a data-rich surrogate
    (the data resolve the low frequencies), is sampled as densely as the bulk: with plain
    Monte-Carlo frequencies the pathwise posterior variance of the study surrogates is off by
    factors of 0.3 to 3 even with 8192 frequencies, stratified it is within ~10 % with 2048.
    """
    n_shells = min(SPECTRAL_SHELLS, n_frequencies)
    edges = 10.0 ** -np.arange(n_shells + 1, dtype=float)
    edges[-1] = 10.0**-_TAIL_MIN_DECADE
    sizes = np.full(n_shells, n_frequencies // n_shells)
    sizes[: n_frequencies % n_shells] += 1
    shell = np.repeat(np.arange(n_shells), sizes)
    rank = np.arange(n_frequencies) - np.repeat(np.cumsum(sizes) - sizes, sizes)
    v = (rank + rng.random(n_frequencies)) / sizes[shell]  # stratified in (0, 1) per shell
    tail = edges[shell + 1] + (edges[shell] - edges[shell + 1]) * v
    if nu == math.inf:
        radius = np.sqrt(special.chdtri(n_dims, tail))  # scipy.stats.chi2.isf's own formula
    else:  # scipy.stats.f.isf's own formula: the F quantile at 1 - tail
        radius = np.sqrt(n_dims * special.fdtri(n_dims, 2.0 * nu, 1.0 - tail))
    direction = rng.standard_normal((n_dims, n_frequencies))
    direction /= np.linalg.norm(direction, axis=0)
    weights = (edges[shell] - edges[shell + 1]) / sizes[shell]
    return direction * radius, weights
