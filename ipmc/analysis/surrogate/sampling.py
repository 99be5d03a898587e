"""Joint realizations of a surrogate's latent GP conditioned on its training data:
:func:`sample_posterior`, exactly (Cholesky of the joint covariance) or pathwise (Matheron's
rule with random Fourier features; Wilson et al. 2020).

What is sampled: the *latent function* ``f`` of the predictive kernel, ``c_s M_nu`` (the ML
signal variance times the leave-one-out ``variance_scale``; hyperparameters fixed at their fit),
conditioned on the normalised training target observed with white noise ``noise_s + JITTER``
(the kernel matrix's diagonal). The white noise is *not* added to the realizations: they are
smooth functions, the surrogate's uncertainty about the solver's deterministic output, and
their pointwise variance is ``Prediction.latent_std**2`` minus the noise variance. Realizations
are mapped to natural units (``exp`` for a log target: log-normal realizations).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import cho_solve, cholesky, eigh
from scipy.spatial.distance import cdist

from ipmc.analysis.surrogate.inputs import check_inside, matrix
from ipmc.analysis.surrogate.kernel import JITTER, correlation, spectral_frequencies
from ipmc.analysis.surrogate.model import (
    Surrogate,
    check_surrogate,
    joint_latent,
    scaled_by_length,
)
from ipmc.physics.checks import check_choice, check_int_at_least

__all__ = [
    "EXACT_AUTO_MAX_POINTS",
    "EXACT_MAX_POINTS",
    "N_FEATURES",
    "SAMPLE_JITTER",
    "pathwise_chunk",
    "prior_draws",
    "resolve_method",
    "sample_posterior",
]

EXACT_AUTO_MAX_POINTS = 2000
"""``method="auto"`` samples exactly up to this many points, pathwise above."""

EXACT_MAX_POINTS = 5000
"""Largest ``method="exact"`` request (an n x n covariance: 200 MB and an n^3 Cholesky)."""

N_FEATURES = 2048
"""Default number of random frequencies of the pathwise prior (each gives a cos and a sin
feature)."""

SAMPLE_JITTER = 1e-10
"""Relative diagonal jitter (times ``c_s``) of the exact joint covariance before its Cholesky."""

_MEMORY_BUDGET = 32 * 2**20  # [bytes] per work array of the pathwise chunks


def resolve_method(method: str, n_points: int) -> str:
    """The sampling method (``"exact"`` or ``"pathwise"``) of a request for ``n_points`` joint
    points: ``"auto"`` is exact up to :data:`EXACT_AUTO_MAX_POINTS`; ValueError for an exact
    request above :data:`EXACT_MAX_POINTS`. ``method`` is one of the three, checked by the
    caller."""
    if method == "auto":
        method = "exact" if n_points <= EXACT_AUTO_MAX_POINTS else "pathwise"
    if method == "exact" and n_points > EXACT_MAX_POINTS:
        raise ValueError(
            f'method="exact" samples at most {EXACT_MAX_POINTS} points jointly, got '
            f'{n_points}; use method="pathwise"'
        )
    return method


def _check_count(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name} must be an integer >= {minimum}, got {type(value).__name__}")
    return check_int_at_least(name, value, minimum)


def sample_posterior(
    surrogate: Surrogate,
    inputs,
    n_samples: int,
    *,
    seed: int,
    method: str = "auto",
    n_features: int = N_FEATURES,
    out_of_bounds: str = "raise",
) -> np.ndarray:
    """Joint posterior realizations of the surrogate's latent function at ``inputs``.

    Parameters
    ----------
    surrogate : Surrogate
    inputs : xarray.Dataset or mapping of str to array
        As for :func:`~ipmc.analysis.surrogate.predict` (arrays broadcast together).
    n_samples : int >= 1
        Number of realizations.
    seed : int >= 0
        Seed of ``np.random.default_rng``; the same seed, surrogate and inputs give the same
        realizations bit for bit.
    method : {"auto", "exact", "pathwise"}
        ``"exact"``: ``mean + chol(C) z`` with ``C`` the joint predictive covariance of the
        latent function at the points (up to ``EXACT_MAX_POINTS`` points; ``SAMPLE_JITTER``
        on its diagonal, and a clipped eigendecomposition if even that is not positive
        definite). ``"pathwise"``: Matheron's rule (Wilson et al. 2020, "Efficiently sampling
        functions from Gaussian process posteriors", ICML, eq. 7),
        ``f_post(x) = f(x) + k(x, X) K^-1 (z - f(X) - eps)``, with a prior realization ``f`` of
        ``n_features`` random Fourier frequencies stratified by spectral tail mass
        (:func:`ipmc.analysis.surrogate.kernel.spectral_frequencies`) and ``eps ~ N(0,
        (noise_s + JITTER) I)``; linear in the number of points, in memory-bounded chunks, and
        each realization is a function (its value at a point does not depend on the other
        points requested). One seed's frequencies are shared by its realizations, so their
        covariance carries that draw's random-feature error (on the study surrogates, 5-95 %
        of the pointwise posterior variances within about 15 % of the exact ones with 2048
        frequencies); over seeds it averages out exactly (the features are unbiased).
        ``"auto"``: exact up to ``EXACT_AUTO_MAX_POINTS`` points, else pathwise.
    n_features : int >= 1
        Random frequencies of the pathwise prior (``2 n_features`` features); ignored by
        ``"exact"``.
    out_of_bounds : {"raise", "allow"}
        ``"raise"``: a ValueError names the first input outside the bounds; ``"allow"``: sample
        there anyway (extrapolation).

    Returns
    -------
    ndarray of shape (n_samples, *inputs' broadcast shape)
        Realizations [target units]: ``exp`` of the log-space realizations for a log target.
    """
    s = check_surrogate(surrogate)
    n_samples = _check_count("n_samples", n_samples, 1)
    seed = _check_count("seed", seed, 0)
    n_features = _check_count("n_features", n_features, 1)
    check_choice("method", method, ("auto", "exact", "pathwise"))
    check_choice("out_of_bounds", out_of_bounds, ("raise", "allow"))
    X, shape = matrix(inputs, s.input_names, "inputs")
    if out_of_bounds == "raise":
        check_inside(s.input_names, X, s.lower, s.upper, "inputs", allow="allow")
    method = resolve_method(method, X.shape[0])
    rng = np.random.default_rng(seed)
    if method == "exact":
        f = _exact(s, X, n_samples, rng)
    else:
        f = _pathwise(s, X, n_samples, n_features, rng)
    f *= s.target_std_
    f += s.target_mean_
    if s.log_target:
        np.exp(f, out=f)
    return f.reshape((n_samples, *shape))


def _covariance_root(C: np.ndarray, c: float) -> np.ndarray:
    """A matrix ``R`` with ``R R^T ~ C``: the Cholesky factor of ``C + SAMPLE_JITTER c I``, or,
    if that fails (numerically semi-definite ``C``), ``U sqrt(max(lambda, 0))`` of its
    eigendecomposition."""
    C[np.diag_indices(len(C))] += SAMPLE_JITTER * c
    try:
        return cholesky(C, lower=True, check_finite=False)
    except np.linalg.LinAlgError:
        lam, U = eigh(C, check_finite=False)
        return U * np.sqrt(np.maximum(lam, 0.0))


def _exact(s: Surrogate, X: np.ndarray, n_samples: int, rng) -> np.ndarray:
    """Normalised latent realizations by the Cholesky factor of the joint covariance
    ``c_s M(a, a) - k(a, X) K^-1 k(X, a)`` (R&W 2006, eq. 2.24 without the noise)."""
    c = s.kernel_signal_variance
    mean, C = joint_latent(s, X)
    root = _covariance_root(C, c)
    z = rng.standard_normal((n_samples, X.shape[0]))
    f = z @ root.T
    f += mean
    return f


def _features(a: np.ndarray, omega: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``[cos(a omega), sin(a omega)]`` into ``out`` (n_points, 2 n_frequencies)."""
    n_freq = omega.shape[1]
    phase = np.matmul(a, omega, out=out[:, n_freq:])
    np.cos(phase, out=out[:, :n_freq])
    np.sin(phase, out=phase)
    return out


def prior_draws(gp: Surrogate, n_features: int, n_samples: int, rng):
    """The random draws of a pathwise sampler of ``gp`` (Matheron's rule), from ``rng`` in
    this order: the frequencies ``omega`` of :func:`spectral_frequencies`, the feature weights
    ``w`` (2 n_features, n_samples) with variances ``c_s m_j``, and the white noise ``eps``
    (n_train, n_samples) of variance ``noise_s + JITTER``; returned with the training inputs
    scaled by the length scales, ``(a_train, omega, w, eps)``."""
    c, noise = gp.kernel_signal_variance, gp.kernel_noise_variance
    a_train = scaled_by_length(gp, gp.x_train)
    omega, weight = spectral_frequencies(gp.nu, a_train.shape[1], n_features, rng)
    w = rng.standard_normal((2 * n_features, n_samples))
    w *= np.sqrt(c * np.concatenate([weight, weight]))[:, None]
    eps = rng.standard_normal((gp.n_train, n_samples))
    eps *= math.sqrt(noise + JITTER)
    return a_train, omega, w, eps


def pathwise_chunk(n_points: int, n_features: int, n_train: int, n_samples: int) -> int:
    """Points per chunk of a pathwise sampler: work arrays of about 32 MiB at the most."""
    return max(1, min(n_points, _MEMORY_BUDGET // (8 * max(2 * n_features, n_train, n_samples))))


def _pathwise(s: Surrogate, X: np.ndarray, n_samples: int, n_features: int, rng) -> np.ndarray:
    """Normalised latent realizations by Matheron's rule with a random-Fourier-feature prior.

    Prior: ``f(a) = sum_j sqrt(c_s m_j) (w_j cos(omega_j . a) + w'_j sin(omega_j . a))`` with
    ``w, w' ~ N(0, 1)``, so that ``Cov f = c_s sum_j m_j cos(omega_j . (a - a'))``, whose
    expectation over the frequencies ``omega`` (weights ``m``) is ``c_s M(|a - a'|)``.
    Update: ``k(x, X) v`` with ``v = K^-1 (z - f(X) - eps)`` (one triangular solve pair for all
    realizations).
    """
    c = s.kernel_signal_variance
    a_train, omega, w, eps = prior_draws(s, n_features, n_samples, rng)
    phi_train = _features(a_train, omega, np.empty((s.n_train, 2 * n_features)))
    f_train = phi_train @ w
    f_train += eps
    v = cho_solve((s.cholesky_, True), f_train, check_finite=False)  # K^-1 (f(X) + eps)
    np.subtract(s.dual_coef_[:, None], v, out=v)  # K^-1 (z - f(X) - eps)
    a = scaled_by_length(s, X)
    n_pts = a.shape[0]
    chunk = pathwise_chunk(n_pts, n_features, s.n_train, n_samples)
    phi = np.empty((chunk, 2 * n_features))
    r, e, t = (np.empty((chunk, s.n_train)) for _ in range(3))
    out = np.empty((n_samples, n_pts))
    for i in range(0, n_pts, chunk):
        m = min(chunk, n_pts - i)
        f = _features(a[i : i + m], omega, phi[:m]) @ w  # prior realizations (m, n_samples)
        cdist(a[i : i + m], a_train, out=r[:m])
        k = correlation(r[:m], s.nu, (e[:m], t[:m]))
        k *= c
        f += k @ v
        out[:, i : i + m] = f.T
    return out
