"""Gaussian-process surrogates of the solver's outputs, audited against fresh solver runs.

A :class:`Surrogate` is a scikit-learn :class:`~sklearn.pipeline.Pipeline` (input scaling to the
unit box of the design bounds, then a :class:`~sklearn.gaussian_process.GaussianProcessRegressor`
with kernel ``C * Matern(anisotropic, nu) + White`` and ``normalize_y=True``) plus everything
needed to trust, store and rebuild it: input names and bounds, whether the target is modelled in
log space, the training data and the fitted hyperparameters.

Workflow (the library stays pure: the solver is called by the caller, through a callback)::

    sur = fit(train_inputs, train_target, name="lift", bounds=design_bounds)
    sur, history = refine(sur, candidates, evaluate, rounds=2, batch_size=32,
                          test_inputs=test_inputs, test_target=test_target)
    report = audit(sur, test_inputs, test_target)
    save(sur, "results/surrogates/aeshna/lift.nc", audit=report, history=history,
         check_inputs=test_inputs)
    sur = load("results/surrogates/aeshna/lift.nc")      # no optimizer run; verified
    pred = predict(sur, inputs)                          # natural units

Study level (the pipeline's surrogate stage, config section ``surrogates``):
:func:`training_data` builds a species' training, test and candidate designs over the
``monte_carlo`` study's uncertain inputs plus voltage and speed (and pitch) and runs the first
two through the solver (:func:`ipmc.study.cube.evaluate_points`); :func:`fit_target` fits, refines
(the solver evaluates each batch) and audits one target; :func:`save_study_surrogate` stores it.

Choices, stated once:

- **Scaling.** Inputs are mapped to ``[0, 1]`` with the surrogate's *bounds* (the design box when
  given, else the training min/max), not with the training min/max of each refit, so adding
  points never moves the scaling and a length scale reads as a fraction of the input's range.
- **Log targets.** A positive target may be modelled as ``log(y)``; the GP is then Gaussian in
  log space and the prediction in natural units is log-normal. :attr:`Prediction.mean` and
  :attr:`Prediction.std` are that log-normal's exact mean ``exp(mu + s^2/2)`` and standard
  deviation; :attr:`Prediction.median` is ``exp(mu)``. Quantiles and intervals are transformed
  exactly (``exp`` of the log-space quantile), never by a Gaussian approximation in natural units;
  the audit's coverage and PIT values use them. Targets that can be negative stay linear.
- **Predictive intervals** include the fitted white-noise variance (they are intervals for a
  fresh solver output at that input).
- **Hyperparameters** maximise the log marginal likelihood with L-BFGS-B from the initial guess
  and ``n_restarts`` log-uniform random starts drawn with ``random_state`` (as scikit-learn does).
  By default the signal and noise variances are then rescaled by leave-one-out cross-validation
  (``variance_calibration="loo"``, Bachoc 2013): for smooth deterministic targets maximum
  likelihood alone gives intervals several times too wide.
  The objective and its gradient are computed here, in closed form for the Matern kernel with
  BLAS-level array operations: a 512 x 10 fit with 5 restarts takes ~6 s of one core against
  ~40 s with scikit-learn's generic kernel gradient (same optimum); tests check the objective
  and gradient against scikit-learn's ``log_marginal_likelihood``. The fitted Pipeline's GP is
  built with ``optimizer=None`` and these hyperparameters, exactly as :func:`load` rebuilds it.
- **Prediction** uses the fitted GP's Cholesky factor and dual coefficients, in chunks with
  reused buffers (1e5 points in ~1 s and a few tens of MB for 512 training points, against
  ~2.6 s for the Pipeline's own chunked ``predict``); tests check it against the Pipeline's
  ``predict(return_std=True)``.
- **Storage** has no pickle: a netCDF file (training data, bounds, hyperparameters) and a JSON
  file beside it (audit, training-set sha256, package versions, seed, stored predictions that
  :func:`load` reproduces to 1e-10 before returning).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import sklearn
import xarray as xr
from scipy.linalg import blas, cho_solve, cholesky, lapack, solve_triangular
from scipy.optimize import minimize
from scipy.spatial.distance import cdist
from scipy.special import ndtr, ndtri
from scipy.stats import qmc
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel
from sklearn.pipeline import Pipeline

from ipmc.physics.checks import check_choice, check_int_at_least
from ipmc.study.io import (
    load_netcdf,
    package_versions,
    provenance,
    read_json,
    write_json,
    write_netcdf,
)

__all__ = [
    "COVERAGE_90_RANGE",
    "COVERAGE_LEVELS",
    "R2_MIN",
    "Prediction",
    "Surrogate",
    "audit",
    "fit",
    "load",
    "predict",
    "refine",
    "save",
    "select_batch",
    "training_sha256",
    "update",
]

FORMAT = "ipmc.analysis.surrogate/1"
"""Identifier written into every stored surrogate; :func:`load` refuses other formats."""

COVERAGE_LEVELS = (0.5, 0.9, 0.95)
"""Central predictive-interval levels whose empirical coverage the audit reports."""

COVERAGE_90_RANGE = (0.85, 0.95)
"""Allowed empirical coverage of the central 90 % interval (issue #6); outside it is flagged."""

R2_MIN = 0.99
"""Minimum test-set R^2 (issue #6); below it the surrogate is flagged."""

AT_BOUND_MARGIN = 0.01
"""A fitted hyperparameter is "at its bound" within this fraction of its log-range of a bound."""

BOUNDS_RTOL = 1e-9
"""Inputs within this fraction of an input's range outside the bounds count as inside (rounding)."""

STD_DISCREPANCY_MAX = 1e-2
"""Largest tolerated relative disagreement of two exact predictive-std algorithms (see
:func:`audit`, ``numerics``); above it the std is rounding noise and the surrogate is flagged."""

REPRODUCE_RTOL = 1e-10
"""Relative tolerance of the reproduction check in :func:`load`."""

JITTER = 1e-10
"""Added to the kernel diagonal (scikit-learn's default ``alpha``) for a stable Cholesky."""

_NU_CHOICES = (0.5, 1.5, 2.5, math.inf)
_PREDICT_CHUNK = 2048
_N_CHECK_DEFAULT = 64
_N_NUMERICS = 512


# ---------------------------------------------------------------------------------------------
# Scaling step of the Pipeline
# ---------------------------------------------------------------------------------------------


class BoundsScaler(TransformerMixin, BaseEstimator):
    """Map each input linearly from ``[lower, upper]`` to ``[0, 1]`` (fixed bounds, not data).

    Parameters
    ----------
    lower, upper : array of shape (n_inputs,)
        Bounds of the inputs [input units].
    """

    def __init__(self, lower=None, upper=None):
        self.lower = lower
        self.upper = upper

    def fit(self, X, y=None):
        lower = np.asarray(self.lower, dtype=float)
        upper = np.asarray(self.upper, dtype=float)
        X = np.asarray(X, dtype=float)
        if lower.shape != (X.shape[1],) or upper.shape != (X.shape[1],):
            raise ValueError(
                f"BoundsScaler: lower/upper must have shape ({X.shape[1]},), "
                f"got {lower.shape} and {upper.shape}"
            )
        self.data_lower_ = lower
        self.data_range_ = upper - lower
        self.n_features_in_ = X.shape[1]
        return self

    def transform(self, X):
        return (np.asarray(X, dtype=float) - self.data_lower_) / self.data_range_


# ---------------------------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class Surrogate:
    """A fitted GP surrogate of one target. Build with :func:`fit`, :func:`update` or :func:`load`.

    Attributes
    ----------
    name : str
        Target name (e.g. ``"lift"``).
    input_names : tuple of str
        Inputs in model column order.
    lower, upper : ndarray (n_inputs,)
        Bounds of the inputs [input units]; they define the scaling and the trusted domain.
    bounds_source : str
        ``"given"`` (design bounds passed to :func:`fit`) or ``"training"`` (training min/max).
    log_target : bool
        Whether the GP models ``log(target)``.
    nu : float
        Matern smoothness (0.5, 1.5, 2.5 or inf).
    x_train : ndarray (n_train, n_inputs)
        Training inputs [input units].
    y_train : ndarray (n_train,)
        Training target in natural units.
    theta : ndarray (n_inputs + 2,)
        Maximum-likelihood log hyperparameters ``[log constant, log length_scale_1..n,
        log noise]`` (scikit-learn's ``kernel_.theta`` order). Length scales are in units of each
        input's range.
    variance_calibration : str
        ``"loo"``: the kernel's signal and noise variances are the maximum-likelihood ones times
        ``variance_scale``, the mean squared standardised leave-one-out residual (see
        :func:`fit`); ``"ml"``: plain maximum likelihood (``variance_scale = 1``).
    variance_scale : float
        Factor on the ML signal and noise variances in the Pipeline's kernel (scales every
        predictive variance; leaves the mean unchanged up to the fixed ``JITTER``).
    length_scale_bounds, constant_bounds, noise_bounds : tuple of float
        Optimisation bounds of the hyperparameters.
    n_restarts, random_state : int
        Optimiser restarts and seed used for the hyperparameters.
    log_marginal_likelihood : float
        At ``theta`` (the ML hyperparameters), of the normalised (possibly log) training target.
    optimizer_runs : tuple of dict
        One entry per optimiser start: ``start`` (``"initial"``, ``"previous"``, ``"random"``),
        ``log_marginal_likelihood``, ``converged``, ``n_iter``, ``message``.
    target_units : str
        UDUNITS string of the target, ``""`` if unknown.
    input_units : tuple of str
        UDUNITS strings of the inputs.
    pipeline : sklearn.pipeline.Pipeline
        ``BoundsScaler`` then ``GaussianProcessRegressor(optimizer=None)`` fitted on the training
        data (log target if ``log_target``).
    """

    name: str
    input_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    bounds_source: str
    log_target: bool
    nu: float
    x_train: np.ndarray = dataclasses.field(repr=False)
    y_train: np.ndarray = dataclasses.field(repr=False)
    theta: np.ndarray
    variance_calibration: str
    variance_scale: float
    length_scale_bounds: tuple[float, float]
    constant_bounds: tuple[float, float]
    noise_bounds: tuple[float, float]
    n_restarts: int
    random_state: int
    log_marginal_likelihood: float
    optimizer_runs: tuple[dict, ...] = dataclasses.field(repr=False)
    target_units: str
    input_units: tuple[str, ...]
    pipeline: Pipeline = dataclasses.field(repr=False)
    _fast: dict = dataclasses.field(init=False, repr=False, default_factory=dict)

    @property
    def n_train(self) -> int:
        """Number of training points."""
        return self.x_train.shape[0]

    @property
    def kernel_theta(self) -> np.ndarray:
        """Log hyperparameters of the Pipeline's kernel: ``theta`` with the variance scale."""
        out = np.array(self.theta)
        out[[0, -1]] += math.log(self.variance_scale)
        return out

    @property
    def constant_value(self) -> float:
        """ML signal variance of the kernel (normalised target units squared)."""
        return float(np.exp(self.theta[0]))

    @property
    def length_scale(self) -> dict[str, float]:
        """Fitted length scales as fractions of each input's range."""
        return dict(zip(self.input_names, np.exp(self.theta[1:-1]).tolist(), strict=True))

    @property
    def noise_level(self) -> float:
        """ML white-noise variance (normalised target units squared)."""
        return float(np.exp(self.theta[-1]))

    def hyperparameters(self) -> dict[str, Any]:
        """Fitted hyperparameters, with length scales also in input units."""
        rng = self.upper - self.lower
        return {
            "constant_value": self.constant_value,
            "length_scale": self.length_scale,
            "length_scale_input_units": dict(
                zip(self.input_names, (np.exp(self.theta[1:-1]) * rng).tolist(), strict=True)
            ),
            "noise_level": self.noise_level,
            "variance_calibration": self.variance_calibration,
            "variance_scale": self.variance_scale,
            "nu": self.nu,
            "log_marginal_likelihood": self.log_marginal_likelihood,
        }

    def at_bound(self) -> dict[str, Any]:
        """Which fitted hyperparameters lie at an optimisation bound (see ``AT_BOUND_MARGIN``).

        A length scale at its *upper* bound means the target hardly depends on that input (benign
        but worth knowing); at its *lower* bound it means the design under-resolves the input.
        """
        lo_ls, hi_ls = np.log(self.length_scale_bounds)
        margin = AT_BOUND_MARGIN * (hi_ls - lo_ls)
        log_ls = self.theta[1:-1]
        lo_n, hi_n = np.log(self.noise_bounds)
        lo_c, hi_c = np.log(self.constant_bounds)
        return {
            "length_scale_at_lower_bound": [
                n for n, v in zip(self.input_names, log_ls, strict=True) if v <= lo_ls + margin
            ],
            "length_scale_at_upper_bound": [
                n for n, v in zip(self.input_names, log_ls, strict=True) if v >= hi_ls - margin
            ],
            "noise_at_upper_bound": bool(self.theta[-1] >= hi_n - AT_BOUND_MARGIN * (hi_n - lo_n)),
            "constant_at_bound": bool(
                self.theta[0] <= lo_c + AT_BOUND_MARGIN * (hi_c - lo_c)
                or self.theta[0] >= hi_c - AT_BOUND_MARGIN * (hi_c - lo_c)
            ),
        }


@dataclasses.dataclass(frozen=True, eq=False)
class Prediction:
    """A surrogate's predictive distribution at some inputs, in natural units.

    Attributes
    ----------
    mean, std : ndarray
        Predictive mean and standard deviation [target units] (log-normal moments for a log
        target).
    median : ndarray
        Predictive median [target units] (equals ``mean`` for a linear target).
    latent_mean, latent_std : ndarray
        Mean and standard deviation of the Gaussian the GP predicts (of ``log(y)`` for a log
        target, else of ``y``).
    in_bounds : ndarray of bool
        Whether each point lies inside the surrogate's bounds (always True with
        ``out_of_bounds="raise"``).
    log_target : bool
        Whether the latent Gaussian is of ``log(y)``.
    """

    mean: np.ndarray
    std: np.ndarray
    median: np.ndarray
    latent_mean: np.ndarray
    latent_std: np.ndarray
    in_bounds: np.ndarray
    log_target: bool

    def quantile(self, q) -> np.ndarray:
        """Predictive quantile of level ``q`` in (0, 1) [target units], exact for log targets."""
        q = np.asarray(q, dtype=float)
        if np.any((q <= 0) | (q >= 1)):
            raise ValueError(f"q must lie in (0, 1), got {q!r}")
        z = self.latent_mean + ndtri(q) * self.latent_std
        return np.exp(z) if self.log_target else z

    def interval(self, level: float) -> tuple[np.ndarray, np.ndarray]:
        """Central predictive interval of probability ``level`` in (0, 1) [target units]."""
        if not 0.0 < float(level) < 1.0:
            raise ValueError(f"level must lie in (0, 1), got {level!r}")
        return self.quantile(0.5 - level / 2.0), self.quantile(0.5 + level / 2.0)

    def pit(self, y) -> np.ndarray:
        """Probability-integral-transform values ``F(y)`` of observations ``y`` (0 for y <= 0
        under a log target)."""
        y = np.asarray(y, dtype=float)
        if self.log_target:
            with np.errstate(divide="ignore", invalid="ignore"):
                z = np.where(y > 0, np.log(np.where(y > 0, y, 1.0)), -np.inf)
        else:
            z = y
        return ndtr((z - self.latent_mean) / self.latent_std)


# ---------------------------------------------------------------------------------------------
# Input handling
# ---------------------------------------------------------------------------------------------


def _columns(inputs, names: Sequence[str] | None, what: str) -> tuple[tuple[str, ...], list]:
    """Return (names, list of arrays) from a Dataset or a mapping of arrays."""
    if isinstance(inputs, xr.Dataset):
        available = list(inputs.data_vars) if names is None else list(names)
        getter = inputs.__getitem__
        keys = set(inputs.variables)
    elif isinstance(inputs, Mapping):
        available = list(inputs) if names is None else list(names)
        getter = inputs.__getitem__
        keys = set(inputs)
    else:
        raise ValueError(
            f"{what} must be an xarray.Dataset or a mapping of input name to array, "
            f"got {type(inputs).__name__}"
        )
    missing = [n for n in available if n not in keys]
    if missing:
        raise ValueError(f"{what} lacks input(s) {missing!r}; it has {sorted(keys)!r}")
    if not available:
        raise ValueError(f"{what} has no inputs")
    return tuple(available), [getter(n) for n in available]


def _matrix(inputs, names: Sequence[str], what: str) -> tuple[np.ndarray, tuple[int, ...]]:
    """Stack the named inputs (broadcast together) into an (n_points, n_inputs) float matrix."""
    _, cols = _columns(inputs, names, what)
    if isinstance(inputs, xr.Dataset):
        cols = list(xr.broadcast(*cols))
        dims = cols[0].dims
        cols = [c.transpose(*dims).values for c in cols]
    try:
        arrays = np.broadcast_arrays(*[np.asarray(c, dtype=float) for c in cols])
    except ValueError as exc:
        shapes = {n: np.shape(c) for n, c in zip(names, cols, strict=True)}
        raise ValueError(f"{what}: inputs do not broadcast together, shapes {shapes}") from exc
    shape = arrays[0].shape
    X = np.stack([a.ravel() for a in arrays], axis=1)
    bad = ~np.isfinite(X)
    if bad.any():
        j = int(np.nonzero(bad.any(axis=0))[0][0])
        raise ValueError(
            f"{what}: input {names[j]!r} must be finite, got {float(X[bad[:, j], j][0])!r} "
            f"({int(bad[:, j].sum())} bad entries); allowed: any finite real number"
        )
    return X, shape


def _units(inputs, names) -> tuple[str, ...]:
    if isinstance(inputs, xr.Dataset):
        return tuple(str(inputs[n].attrs.get("units", "")) for n in names)
    return ("",) * len(names)


def _check_bound_pair(name: str, pair, *, positive: bool = True) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in pair)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a pair (low, high), got {pair!r}") from exc
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi and (lo > 0 or not positive)):
        allowed = "0 < low < high < inf" if positive else "finite low < high"
        raise ValueError(f"{name} must satisfy {allowed}, got {pair!r}")
    return lo, hi


# ---------------------------------------------------------------------------------------------
# GP numerics: Matern correlation, log marginal likelihood, hyperparameter optimisation
# ---------------------------------------------------------------------------------------------


def _correlation(r: np.ndarray, nu: float, work: tuple | None = None) -> np.ndarray:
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


def _correlation_and_slope(r: np.ndarray, nu: float) -> tuple[np.ndarray, np.ndarray, float]:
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


def _log_marginal_likelihood(
    theta: np.ndarray, xs: np.ndarray, y: np.ndarray, nu: float
) -> tuple[float, np.ndarray]:
    """Log marginal likelihood of the normalised target ``y`` at scaled inputs ``xs`` and its
    gradient in ``theta = [log c, log l_1..l_d, log noise]`` (Rasmussen & Williams 2006,
    eqs. (2.30) and (5.9)); the same objective as scikit-learn's, with ``alpha = JITTER``.

    With ``W = alpha alpha^T - K^-1``: ``dL/dlog c = tr(W c M)/2``, ``dL/dlog noise =
    noise tr(W)/2``, and, since ``dK/dlog l_k = c (-M'(r)/r) (x_ik - x_jk)^2 / l_k^2``, with
    ``G = W o (-M'/r)`` and ``a = x / l``: ``dL/dlog l_k = c (sum_i a_ik^2 (G 1)_i - a_k^T G a_k)``
    (two BLAS products instead of an n x n x d tensor).
    """
    n = xs.shape[0]
    c = math.exp(theta[0])
    noise = math.exp(theta[-1])
    a = xs / np.exp(theta[1:-1])
    m, slope, k = _correlation_and_slope(cdist(a, a), nu)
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


def _ml_diagnostics(theta, xs, y, nu) -> tuple[float, float]:
    """Log marginal likelihood at ``theta`` and the leave-one-out variance scale.

    The scale is the mean squared standardised leave-one-out residual, ``mean_i alpha_i^2 /
    [K^-1]_ii`` in closed form (Rasmussen & Williams 2006, eq. 5.12): the factor on the kernel's
    variances that makes the leave-one-out predictive distributions calibrated on average.
    Maximum likelihood estimates the variance poorly when the kernel is misspecified (a
    deterministic target smoother than Matern sample paths: its intervals come out several
    times too wide); cross-validation estimates it robustly (Bachoc 2013, Comput. Stat. Data
    Anal. 66:55-69).
    """
    K = _kernel_matrix(theta, xs, nu)
    L = cholesky(K, lower=True, check_finite=False)
    alpha = cho_solve((L, True), y, check_finite=False)
    n = len(y)
    lml = -0.5 * float(y @ alpha) - float(np.log(np.diag(L)).sum()) - 0.5 * n * math.log(2 * np.pi)
    K_inv, _ = lapack.dpotri(L, lower=1)
    return lml, float(np.mean(alpha**2 / np.diag(K_inv)))


def _kernel_matrix(theta, xs, nu) -> np.ndarray:
    """``K = c M(r) + (noise + JITTER) I`` of the scaled training inputs."""
    a = xs / np.exp(theta[1:-1])
    K = _correlation(cdist(a, a), nu)
    K *= math.exp(theta[0])
    K[np.diag_indices(len(a))] += math.exp(theta[-1]) + JITTER
    return K


def _optimize(
    xs: np.ndarray,
    y: np.ndarray,
    nu: float,
    bounds: np.ndarray,
    starts: list[tuple[str, np.ndarray]],
) -> tuple[np.ndarray, float, list[dict]]:
    """Maximise the log marginal likelihood from each start with L-BFGS-B; return the best."""

    def objective(theta):
        lml, grad = _log_marginal_likelihood(theta, xs, y, nu)
        return -lml, -grad

    runs, best = [], None
    for kind, theta0 in starts:
        x0 = np.clip(theta0, bounds[:, 0], bounds[:, 1])
        res = minimize(objective, x0, method="L-BFGS-B", jac=True, bounds=bounds)
        runs.append(
            {
                "start": kind,
                "log_marginal_likelihood": float(-res.fun) if np.isfinite(res.fun) else None,
                "converged": bool(res.success),
                "n_iter": int(res.nit),
                "message": str(res.message),
            }
        )
        if np.isfinite(res.fun) and (best is None or res.fun < best.fun):
            best = res
    if best is None:
        raise ValueError(
            "surrogate fit failed: the kernel matrix is not positive definite at any optimiser "
            "start; raise noise_bounds[0] (the lower bound of the white-noise variance)"
        )
    return np.asarray(best.x, dtype=float), float(-best.fun), runs


def _kernel(theta: np.ndarray, nu: float, ls_bounds, c_bounds, n_bounds):
    """scikit-learn kernel ``C * Matern + White`` with hyperparameters ``exp(theta)``."""
    return ConstantKernel(float(np.exp(theta[0])), c_bounds) * Matern(
        length_scale=np.exp(theta[1:-1]), length_scale_bounds=ls_bounds, nu=nu
    ) + WhiteKernel(float(np.exp(theta[-1])), n_bounds)


def _build(
    *,
    name,
    input_names,
    lower,
    upper,
    bounds_source,
    log_target,
    nu,
    x_train,
    y_train,
    theta,
    variance_calibration,
    length_scale_bounds,
    constant_bounds,
    noise_bounds,
    n_restarts,
    random_state,
    optimizer_runs,
    target_units,
    input_units,
    variance_scale=None,
) -> Surrogate:
    """Fit the Pipeline at fixed hyperparameters (one Cholesky) and wrap it in a Surrogate.

    ``variance_scale`` None: computed from ``variance_calibration`` (a stored surrogate passes
    its stored value).
    """
    z = np.log(y_train) if log_target else y_train
    xs = (x_train - lower) / (upper - lower)
    lml, loo_scale = _ml_diagnostics(theta, xs, (z - z.mean()) / z.std(), nu)
    if variance_scale is None:
        variance_scale = loo_scale if variance_calibration == "loo" else 1.0
    kernel_theta = np.array(theta)
    kernel_theta[[0, -1]] += math.log(variance_scale)
    gp = GaussianProcessRegressor(
        kernel=_kernel(kernel_theta, nu, length_scale_bounds, constant_bounds, noise_bounds),
        alpha=JITTER,
        optimizer=None,
        normalize_y=True,
        copy_X_train=True,
        random_state=random_state,
    )
    pipeline = Pipeline([("scale", BoundsScaler(lower=lower, upper=upper)), ("gp", gp)])
    pipeline.fit(x_train, z)
    for arr in (lower, upper, x_train, y_train, theta):
        arr.flags.writeable = False
    return Surrogate(
        name=name,
        input_names=tuple(input_names),
        lower=lower,
        upper=upper,
        bounds_source=bounds_source,
        log_target=bool(log_target),
        nu=float(nu),
        x_train=x_train,
        y_train=y_train,
        theta=theta,
        variance_calibration=str(variance_calibration),
        variance_scale=float(variance_scale),
        length_scale_bounds=tuple(length_scale_bounds),
        constant_bounds=tuple(constant_bounds),
        noise_bounds=tuple(noise_bounds),
        n_restarts=int(n_restarts),
        random_state=int(random_state),
        log_marginal_likelihood=lml,
        optimizer_runs=tuple(optimizer_runs),
        target_units=str(target_units),
        input_units=tuple(input_units),
        pipeline=pipeline,
    )


def _log_bounds(n_inputs: int, kernel_bounds) -> np.ndarray:
    """Optimisation bounds of ``theta`` (log hyperparameters), one row per hyperparameter."""
    ls_b, c_b, n_b = kernel_bounds
    return np.log(np.array([c_b] + [ls_b] * n_inputs + [n_b]))


def _starts(theta0, n_inputs, kernel_bounds, n_restarts, seed, kind):
    """The initial guess, then ``n_restarts`` log-uniform random starts within the bounds."""
    bounds = _log_bounds(n_inputs, kernel_bounds)
    rng = np.random.default_rng(seed)
    starts = [(kind, np.asarray(theta0, dtype=float))]
    starts += [("random", rng.uniform(bounds[:, 0], bounds[:, 1])) for _ in range(n_restarts)]
    return starts


def _fit_theta(X, y, lower, upper, log_target, nu, kernel_bounds, starts):
    """Maximum-likelihood hyperparameters for training data ``X``, ``y`` (natural units)."""
    z = np.log(y) if log_target else y
    z_norm = (z - z.mean()) / z.std()  # what normalize_y=True does
    xs = (X - lower) / (upper - lower)  # what BoundsScaler does
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        theta, _, runs = _optimize(xs, z_norm, nu, _log_bounds(X.shape[1], kernel_bounds), starts)
    return theta, runs


# ---------------------------------------------------------------------------------------------
# Public API
# ---------------------------------------------------------------------------------------------


def fit(
    inputs,
    target,
    *,
    name: str | None = None,
    input_names: Sequence[str] | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    log_target: bool | None = None,
    nu: float = 2.5,
    n_restarts: int = 5,
    random_state: int = 0,
    length_scale_bounds: tuple[float, float] = (1e-2, 1e3),
    constant_bounds: tuple[float, float] = (1e-3, 1e4),
    noise_bounds: tuple[float, float] = (1e-8, 1e-1),
    variance_calibration: str = "loo",
    target_units: str | None = None,
) -> Surrogate:
    """Fit a GP surrogate of ``target`` over ``inputs``.

    Parameters
    ----------
    inputs : xarray.Dataset or mapping of str to 1-D array
        Training inputs, one variable per input, all of length ``n_train`` [input units; units
        are taken from a Dataset's ``units`` attrs].
    target : array of shape (n_train,) or xarray.DataArray
        Training outputs [target units].
    name : str, optional
        Target name; default the DataArray's name, else ``"target"``.
    input_names : sequence of str, optional
        Which variables of ``inputs`` are inputs, in model order; default all of them.
    bounds : mapping of input name to (low, high), optional
        Trusted domain and scaling box [input units]; pass the design bounds. Default: the
        training min/max (then a test design over the same box has points outside it).
    log_target : bool, optional
        Model ``log(target)``. Default (None): True when every training value is > 0.
    nu : {0.5, 1.5, 2.5, inf}
        Matern smoothness; 2.5 (twice differentiable) suits the smooth solver outputs.
    n_restarts : int >= 0
        Optimiser restarts from log-uniform random hyperparameters, besides the initial guess.
    random_state : int
        Seed of the restarts.
    length_scale_bounds : (float, float)
        Bounds of the length scales as fractions of each input's range.
    constant_bounds, noise_bounds : (float, float)
        Bounds of the signal variance and of the white-noise variance, in units of the
        normalised (zero-mean, unit-variance) training target, squared. The noise floor is tiny
        by default because the solver is deterministic.
    variance_calibration : {"loo", "ml"}
        ``"loo"`` (default): keep the maximum-likelihood length scales but rescale the kernel's
        signal and noise variances so that the leave-one-out residuals of the training points
        are calibrated on average (Bachoc 2013; see :attr:`Surrogate.variance_scale`). For the
        smooth deterministic targets of this project, plain maximum likelihood (``"ml"``) gives
        intervals that are far too wide (90 % intervals covering ~100 % of test points).
    target_units : str, optional
        UDUNITS string of the target (default: the DataArray's ``units`` attr or ``""``).

    Returns
    -------
    Surrogate
    """
    check_choice("nu", nu, _NU_CHOICES)
    check_choice("variance_calibration", variance_calibration, ("loo", "ml"))
    n_restarts = check_int_at_least("n_restarts", n_restarts, 0)
    random_state = check_int_at_least("random_state", random_state, 0)
    ls_b = _check_bound_pair("length_scale_bounds", length_scale_bounds)
    c_b = _check_bound_pair("constant_bounds", constant_bounds)
    n_b = _check_bound_pair("noise_bounds", noise_bounds)
    names, _ = _columns(inputs, input_names, "inputs")
    X, shape = _matrix(inputs, names, "inputs")
    if len(shape) != 1:
        raise ValueError(f"inputs must be 1-D (one entry per training point), got shape {shape}")
    if isinstance(target, xr.DataArray):
        name = name if name is not None else (str(target.name) if target.name else None)
        if target_units is None:
            target_units = str(target.attrs.get("units", ""))
    name = "target" if name is None else str(name)
    y = np.array(target, dtype=float)  # a copy: the surrogate's arrays are made read-only
    if y.shape != (X.shape[0],):
        raise ValueError(
            f"target must have shape ({X.shape[0]},) to match the inputs, got {y.shape}"
        )
    if not np.all(np.isfinite(y)):
        raise ValueError(f"target {name!r} must be finite, got {float(y[~np.isfinite(y)][0])!r}")
    if X.shape[0] < 3:
        raise ValueError(f"inputs must hold at least 3 training points, got {X.shape[0]}")
    if np.ptp(y) == 0:
        raise ValueError(f"target {name!r} is constant ({float(y[0])!r}); a surrogate is pointless")
    if log_target is None:
        log_target = bool(np.all(y > 0))
    elif log_target and not np.all(y > 0):
        raise ValueError(
            f"log_target=True needs target {name!r} > 0 everywhere, got {float(y[y <= 0][0])!r} "
            f"({int(np.sum(y <= 0))} entries <= 0); allowed range: (0, inf)"
        )
    lower, upper, source = _bounds(names, X, bounds)
    theta0 = np.log(np.r_[1.0, np.full(len(names), 0.5), max(1e-6, 10 * n_b[0])])
    theta, runs = _fit_theta(
        X,
        y,
        lower,
        upper,
        log_target,
        float(nu),
        (ls_b, c_b, n_b),
        _starts(theta0, len(names), (ls_b, c_b, n_b), n_restarts, random_state, "initial"),
    )
    return _build(
        name=name,
        input_names=names,
        lower=lower,
        upper=upper,
        bounds_source=source,
        log_target=log_target,
        nu=float(nu),
        x_train=X,
        y_train=y,
        theta=theta,
        variance_calibration=variance_calibration,
        length_scale_bounds=ls_b,
        constant_bounds=c_b,
        noise_bounds=n_b,
        n_restarts=n_restarts,
        random_state=random_state,
        optimizer_runs=runs,
        target_units=target_units or "",
        input_units=_units(inputs, names),
    )


def _bounds(names, X, bounds) -> tuple[np.ndarray, np.ndarray, str]:
    if bounds is None:
        lower, upper = X.min(axis=0), X.max(axis=0)
        flat = np.nonzero(upper <= lower)[0]
        if flat.size:
            n = names[flat[0]]
            raise ValueError(
                f"input {n!r} is constant in the training set ({float(lower[flat[0]])!r}); "
                "drop it or pass its design bounds explicitly"
            )
        return lower, upper, "training"
    if not isinstance(bounds, Mapping):
        raise ValueError(f"bounds must be a mapping of input name to (low, high), got {bounds!r}")
    unknown = sorted(set(bounds) - set(names))
    missing = [n for n in names if n not in bounds]
    if unknown or missing:
        raise ValueError(
            f"bounds must name exactly the inputs {list(names)!r}; "
            f"missing {missing!r}, unknown {unknown!r}"
        )
    pairs = [_check_bound_pair(f"bounds[{n!r}]", bounds[n], positive=False) for n in names]
    lower = np.array([p[0] for p in pairs])
    upper = np.array([p[1] for p in pairs])
    _check_inside(names, X, lower, upper, "training inputs")
    return lower, upper, "given"


def _inside(X, lower, upper) -> np.ndarray:
    tol = BOUNDS_RTOL * (upper - lower)
    return (X >= lower - tol) & (X <= upper + tol)


def _check_inside(names, X, lower, upper, what) -> None:
    ok = _inside(X, lower, upper)
    if not ok.all():
        j = int(np.nonzero(~ok.all(axis=0))[0][0])
        bad = X[~ok[:, j], j]
        raise ValueError(
            f"{what}: input {names[j]!r} = {float(bad[0])!r} ({bad.size} point(s)) is outside "
            f"the surrogate's bounds [{float(lower[j])!r}, {float(upper[j])!r}]; a GP does not "
            "extrapolate. "
            'Pass out_of_bounds="flag" to predict anyway and get in_bounds=False there.'
        )


def update(surrogate: Surrogate, inputs, target, *, n_restarts: int | None = None) -> Surrogate:
    """Add training points and refit the hyperparameters (bounds, scaling and seed unchanged).

    The optimiser starts from the current hyperparameters and ``n_restarts`` (default: the
    surrogate's) random starts. New points must lie inside the bounds.
    """
    s = surrogate
    if n_restarts is None:
        n_restarts = s.n_restarts
    n_restarts = check_int_at_least("n_restarts", n_restarts, 0)
    X_new, shape = _matrix(inputs, s.input_names, "inputs")
    y_new = np.asarray(target, dtype=float).ravel()
    if len(shape) != 1 or y_new.shape != (X_new.shape[0],):
        raise ValueError(
            f"update: inputs must be 1-D and target of the same length, got input shape {shape} "
            f"and target shape {np.shape(target)}"
        )
    if not np.all(np.isfinite(y_new)):
        raise ValueError(f"update: target {s.name!r} must be finite")
    if s.log_target and not np.all(y_new > 0):
        raise ValueError(
            f"update: target {s.name!r} is modelled in log space and must be > 0, "
            f"got {float(y_new[y_new <= 0][0])!r}; allowed range: (0, inf)"
        )
    _check_inside(s.input_names, X_new, s.lower, s.upper, "update inputs")
    X = np.concatenate([s.x_train, X_new])
    y = np.concatenate([s.y_train, y_new])
    kernel_bounds = (s.length_scale_bounds, s.constant_bounds, s.noise_bounds)
    seed = s.random_state + X.shape[0]  # fixed, and new for every training-set size
    theta, runs = _fit_theta(
        X,
        y,
        s.lower,
        s.upper,
        s.log_target,
        s.nu,
        kernel_bounds,
        _starts(s.theta, len(s.input_names), kernel_bounds, n_restarts, seed, "previous"),
    )
    return _build(
        name=s.name,
        input_names=s.input_names,
        lower=np.array(s.lower),
        upper=np.array(s.upper),
        bounds_source=s.bounds_source,
        log_target=s.log_target,
        nu=s.nu,
        x_train=X,
        y_train=y,
        theta=theta,
        variance_calibration=s.variance_calibration,
        length_scale_bounds=s.length_scale_bounds,
        constant_bounds=s.constant_bounds,
        noise_bounds=s.noise_bounds,
        n_restarts=n_restarts,
        random_state=s.random_state,
        optimizer_runs=runs,
        target_units=s.target_units,
        input_units=s.input_units,
    )


def _fast_state(s: Surrogate) -> dict:
    """Quantities of the fitted GP reused by every prediction (cached on the surrogate)."""
    if not s._fast:
        gp = s.pipeline.named_steps["gp"]
        z = np.log(s.y_train) if s.log_target else s.y_train
        ls = np.exp(s.theta[1:-1])
        s._fast.update(
            a_train=gp.X_train_ / ls,
            ls=ls,
            alpha=gp.alpha_,
            linv_f=np.asfortranarray(
                solve_triangular(gp.L_, np.eye(gp.L_.shape[0]), lower=True, check_finite=False)
            ),
            c=float(np.exp(s.kernel_theta[0])),
            noise=float(np.exp(s.kernel_theta[-1])),
            z_mean=float(np.mean(z)),
            z_std=float(np.std(z)),
        )
    return s._fast


def _latent(s: Surrogate, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Latent (log-space for log targets) predictive mean and std at the natural inputs ``X``."""
    f = _fast_state(s)
    a = s.pipeline.named_steps["scale"].transform(X) / f["ls"]
    n_pts, n_tr = a.shape[0], f["a_train"].shape[0]
    mean = np.empty(n_pts)
    var = np.empty(n_pts)
    chunk = min(_PREDICT_CHUNK, max(n_pts, 1))
    bufs = [np.empty((chunk, n_tr)) for _ in range(3)]
    for i in range(0, n_pts, chunk):
        m = min(chunk, n_pts - i)
        r, e, w = (b[:m] for b in bufs)
        cdist(a[i : i + m], f["a_train"], out=r)
        k = _correlation(r, s.nu, (e, w))
        k *= f["c"]
        np.matmul(k, f["alpha"], out=mean[i : i + m])  # R&W (2006) Alg. 2.1 line 4
        # v = L^-1 k* (Alg. 2.1 line 5) as a triangular product, in place: k^T is Fortran-ordered
        v = blas.dtrmm(1.0, f["linv_f"], k.T, side=0, lower=1, overwrite_b=1).T
        v *= v
        var[i : i + m] = f["c"] + f["noise"] - v.sum(axis=1)
    np.maximum(var, f["noise"], out=var)  # the predictive variance is >= the noise variance
    return f["z_std"] * mean + f["z_mean"], f["z_std"] * np.sqrt(var)


def predict(surrogate: Surrogate, inputs, *, out_of_bounds: str = "raise") -> Prediction:
    """Predict the target at ``inputs`` in natural units.

    Parameters
    ----------
    surrogate : Surrogate
    inputs : xarray.Dataset or mapping of str to array
        Must hold every input of the surrogate (extra variables are ignored); arrays broadcast
        together and the prediction has their broadcast shape (for a Dataset: the dims of the
        broadcast variables, in the order of the first input's dims).
    out_of_bounds : {"raise", "flag"}
        ``"raise"``: a ValueError names the first input outside the surrogate's bounds, its value
        and the bounds. ``"flag"``: predict anyway (extrapolation, not trustworthy) and mark those
        points ``in_bounds=False``.

    Returns
    -------
    Prediction
    """
    check_choice("out_of_bounds", out_of_bounds, ("raise", "flag"))
    s = surrogate
    X, shape = _matrix(inputs, s.input_names, "inputs")
    if out_of_bounds == "raise":
        _check_inside(s.input_names, X, s.lower, s.upper, "inputs")
        in_bounds = np.ones(X.shape[0], dtype=bool)
    else:
        in_bounds = _inside(X, s.lower, s.upper).all(axis=1)
    mu, sd = _latent(s, X)
    if s.log_target:
        median = np.exp(mu)
        mean = np.exp(mu + 0.5 * sd**2)
        std = mean * np.sqrt(np.expm1(sd**2))
    else:
        mean = median = mu
        std = sd
    return Prediction(
        mean=mean.reshape(shape),
        std=std.reshape(shape),
        median=np.array(median).reshape(shape),
        latent_mean=mu.reshape(shape),
        latent_std=sd.reshape(shape),
        in_bounds=in_bounds.reshape(shape),
        log_target=s.log_target,
    )


def _nan_to_none(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def _numerics(s: Surrogate, inputs) -> dict[str, float]:
    """Numerical health of the fitted GP.

    ``condition_number_lower_bound``: ``(max L_ii / min L_ii)^2`` of the Cholesky factor, a
    lower bound of the kernel matrix's condition number. ``max_rel_std_discrepancy``: the
    largest relative difference, at ``inputs``, between this module's predictive std and
    scikit-learn's (``Pipeline.predict(return_std=True)``, a triangular solve instead of a
    triangular product). Both are exact in exact arithmetic; when they disagree, the predictive
    variance ``c - k*^T K^-1 k*`` is dominated by cancellation (typically a very large fitted
    signal variance, i.e. a target much smoother than the kernel, such as a low-order
    polynomial) and the intervals mean little.
    """
    X, _ = _matrix(inputs, s.input_names, "inputs")
    X = X[:_N_NUMERICS]
    gp = s.pipeline.named_steps["gp"]
    diag = np.diag(gp.L_)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # "Predicted variances smaller than 0"
        _, sd_ref = s.pipeline.predict(X, return_std=True)
    _, sd = _latent(s, X)
    f = _fast_state(s)
    sd_ref = f["z_std"] * np.maximum(sd_ref / f["z_std"], math.sqrt(f["noise"]))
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
    - ``hyperparameters`` and ``flags``: ``r2_below_min`` (R^2 < ``R2_MIN``),
      ``coverage_90_out_of_range`` (outside ``COVERAGE_90_RANGE``), the at-bound lists of
      :meth:`Surrogate.at_bound`, ``n_out_of_bounds``; ``trusted`` is True when neither of the
      first two flags is raised and no length scale sits at its lower bound;
    - ``thresholds`` used.
    """
    s = surrogate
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
    pit = pred.pit(y).ravel()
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
        "pit": pit.tolist(),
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


def select_batch(surrogate: Surrogate, candidates, batch_size: int) -> np.ndarray:
    """Pick ``batch_size`` candidates for the solver: greedy maximum predictive variance.

    The first pick is the candidate with the largest predictive std; each next pick is the
    largest std *after conditioning on the picks so far* (the GP's variance does not depend on
    the outputs there, so this is exact at the current hyperparameters). Unlike the plain top-k,
    this spreads the batch instead of clustering it around one poorly known corner. It is a
    pivoted Cholesky factorisation of the candidates' posterior covariance. The variance is the
    latent one (of ``log(y)`` for log targets: relative uncertainty).

    Returns
    -------
    ndarray of int
        Indices into the flattened candidates, in order of selection.
    """
    s = surrogate
    X, _ = _matrix(candidates, s.input_names, "candidates")
    batch_size = check_int_at_least("batch_size", batch_size, 1)
    if batch_size > X.shape[0]:
        raise ValueError(
            f"batch_size must be <= the number of candidates ({X.shape[0]}), got {batch_size}"
        )
    _check_inside(s.input_names, X, s.lower, s.upper, "candidates")
    f = _fast_state(s)
    a = s.pipeline.named_steps["scale"].transform(X) / f["ls"]
    kc = f["c"] * _correlation(cdist(a, f["a_train"]), s.nu)  # k(candidates, train)
    v = kc @ f["linv_f"].T
    var = f["c"] - np.einsum("ij,ij->i", v, v)  # latent-function variance (no noise)
    G = np.zeros((X.shape[0], batch_size))
    chosen = np.empty(batch_size, dtype=int)
    for t in range(batch_size):
        j = int(np.argmax(var))
        chosen[t] = j
        kj = f["c"] * _correlation(cdist(a, a[j : j + 1])[:, 0], s.nu)
        col = kj - v @ v[j] - G[:, :t] @ G[j, :t]
        g = col / math.sqrt(max(col[j], 0.0) + f["noise"] + JITTER)
        var -= g * g
        var[chosen[: t + 1]] = -np.inf
        G[:, t] = g
    return chosen


def _subset(inputs, names, idx) -> dict[str, np.ndarray]:
    X, _ = _matrix(inputs, names, "candidates")
    return {n: X[idx, j] for j, n in enumerate(names)}


def _round_summary(round_: int, s: Surrogate, report: dict | None, max_std: float) -> dict:
    out = {"round": round_, "n_train": s.n_train, "max_candidate_latent_std": max_std}
    if report is not None:
        out.update(
            {k: report[k] for k in ("r2", "rmse", "max_abs_error_rel_range", "coverage", "trusted")}
        )
    out["hyperparameters"] = s.hyperparameters()
    return out


def refine(
    surrogate: Surrogate,
    candidates,
    evaluate: Callable[[dict[str, np.ndarray]], Any],
    *,
    rounds: int = 2,
    batch_size: int = 32,
    test_inputs=None,
    test_target=None,
    n_restarts: int | None = None,
) -> tuple[Surrogate, list[dict]]:
    """Active refinement: per round, pick a batch by :func:`select_batch`, evaluate it, refit.

    Parameters
    ----------
    candidates : xarray.Dataset or mapping of str to 1-D array
        Candidate inputs (e.g. a large space-filling design inside the bounds); each is used at
        most once.
    evaluate : callable
        ``evaluate(points) -> target values``, ``points`` a dict of 1-D arrays by input name;
        the caller runs the solver here (the library never does). A NaN value (a point the
        solver could not evaluate; or a value <= 0 for a log target) is left out of the refit
        and counted in that round's ``n_failed_next``.
    rounds : int >= 0
    batch_size : int >= 1
    test_inputs, test_target : optional
        When given, every round (0 = before refinement) is audited.
    n_restarts : int, optional
        Optimiser restarts per refit (default: the surrogate's).

    Returns
    -------
    (Surrogate, list of dict)
        The refined surrogate and one summary per round: ``round``, ``n_train``,
        ``max_candidate_latent_std`` (of the remaining candidates, before that round's batch),
        the test ``r2``, ``rmse``, ``max_abs_error_rel_range``, ``coverage``, ``trusted`` when a
        test set is given, and the hyperparameters.
    """
    rounds = check_int_at_least("rounds", rounds, 0)
    batch_size = check_int_at_least("batch_size", batch_size, 1)
    if (test_inputs is None) != (test_target is None):
        raise ValueError("refine: pass both test_inputs and test_target, or neither")
    names = surrogate.input_names
    X_all, _ = _matrix(candidates, names, "candidates")
    if rounds * batch_size > X_all.shape[0]:
        raise ValueError(
            f"refine needs rounds * batch_size = {rounds * batch_size} candidates, "
            f"got {X_all.shape[0]}"
        )
    remaining = np.arange(X_all.shape[0])
    history = []
    s = surrogate
    for r in range(rounds + 1):
        pool = {n: X_all[remaining, j] for j, n in enumerate(names)}
        max_std = float(np.max(predict(s, pool).latent_std)) if remaining.size else math.nan
        report = audit(s, test_inputs, test_target) if test_inputs is not None else None
        history.append(_round_summary(r, s, report, max_std))
        if r == rounds:
            break
        pick = select_batch(s, pool, batch_size)
        points = _subset(pool, names, pick)
        values = np.asarray(evaluate(points), dtype=float).reshape(-1)
        if values.shape != (pick.size,):
            raise ValueError(
                f"refine: evaluate returned {values.size} values for {pick.size} points"
            )
        ok = np.isfinite(values) & ((values > 0) | (not s.log_target))
        history[-1]["n_failed_next"] = int(pick.size - ok.sum())
        if ok.any():
            s = update(s, {n: v[ok] for n, v in points.items()}, values[ok], n_restarts=n_restarts)
        remaining = np.delete(remaining, pick)
    return s, history


# ---------------------------------------------------------------------------------------------
# Storage: netCDF + JSON, no pickle
# ---------------------------------------------------------------------------------------------


def training_sha256(surrogate: Surrogate) -> str:
    """SHA-256 of the training set, independent of input column order.

    Canonical byte stream: for each input name in sorted order, the UTF-8 name, a NUL byte and
    its training column as little-endian float64; then ``b"target\\0"`` and the target the same
    way.
    """
    h = hashlib.sha256()
    order = sorted(range(len(surrogate.input_names)), key=lambda j: surrogate.input_names[j])
    for j in order:
        h.update(surrogate.input_names[j].encode() + b"\0")
        h.update(np.ascontiguousarray(surrogate.x_train[:, j], dtype="<f8").tobytes())
    h.update(b"target\0")
    h.update(np.ascontiguousarray(surrogate.y_train, dtype="<f8").tobytes())
    return h.hexdigest()


def _versions() -> dict[str, str]:
    """Versions of the packages a stored surrogate depends on (ipmc.study.io's list +
    scikit-learn)."""
    return {**package_versions(), "scikit-learn": sklearn.__version__}


def _json_path(path: Path) -> Path:
    return path.with_suffix(".json")


def _to_dataset(s: Surrogate, sha: str, extra_meta: Mapping) -> xr.Dataset:
    ds = xr.Dataset(
        {
            "x_train": (("point", "input"), s.x_train, {"long_name": "training inputs"}),
            "y_train": (
                ("point",),
                s.y_train,
                {"long_name": f"training target {s.name}", "units": s.target_units},
            ),
            "lower": (("input",), s.lower, {"long_name": "lower bound of the input (scaling)"}),
            "upper": (("input",), s.upper, {"long_name": "upper bound of the input (scaling)"}),
            "input_units": (("input",), np.array(s.input_units, dtype=object)),
            "length_scale": (
                ("input",),
                np.exp(s.theta[1:-1]),
                {"long_name": "Matern length scale", "units": "1", "comment": "fraction of range"},
            ),
            "theta": (
                ("hyperparameter",),
                s.theta,
                {"long_name": "maximum-likelihood log hyperparameters (before variance_scale)"},
            ),
        },
        coords={
            "input": np.array(s.input_names, dtype=object),
            "hyperparameter": np.array(
                ["log_constant", *[f"log_length_scale_{n}" for n in s.input_names], "log_noise"],
                dtype=object,
            ),
        },
        attrs={
            "title": f"Gaussian-process surrogate of {s.name}",
            "format": FORMAT,
            "target": s.name,
            "target_units": s.target_units,
            "log_target": int(s.log_target),
            "bounds_source": s.bounds_source,
            "kernel": "ConstantKernel * Matern(anisotropic) + WhiteKernel",
            "nu": s.nu,
            "normalize_y": 1,
            "jitter": JITTER,
            "constant_value": s.constant_value,
            "noise_level": s.noise_level,
            "variance_calibration": s.variance_calibration,
            "variance_scale": s.variance_scale,
            "length_scale_bounds": np.array(s.length_scale_bounds),
            "constant_bounds": np.array(s.constant_bounds),
            "noise_bounds": np.array(s.noise_bounds),
            "n_restarts": s.n_restarts,
            "random_state": s.random_state,
            "seed": s.random_state,
            "log_marginal_likelihood": s.log_marginal_likelihood,
            "training_sha256": sha,
            **provenance("ipmc.analysis.surrogate.save"),
        },
    )
    if "config_sha256" in extra_meta:
        ds.attrs["config_sha256"] = str(extra_meta["config_sha256"])
    return ds


def _check_points(s: Surrogate, check_inputs, n_check: int) -> dict[str, np.ndarray]:
    if check_inputs is not None:
        X, _ = _matrix(check_inputs, s.input_names, "check_inputs")
    else:
        u = qmc.Sobol(d=len(s.input_names), scramble=True, seed=s.random_state).random(n_check)
        X = s.lower + u * (s.upper - s.lower)
    return {n: X[:, j] for j, n in enumerate(s.input_names)}


def save(
    surrogate: Surrogate,
    path,
    *,
    audit: Mapping | None = None,
    history: Sequence[Mapping] | None = None,
    check_inputs=None,
    extra_meta: Mapping | None = None,
) -> tuple[Path, Path]:
    """Write ``path`` (netCDF) and ``path`` with suffix ``.json``, each atomically.

    The JSON holds ``format``, ``target``, ``inputs``, ``training_sha256``, ``seed``,
    ``versions``, ``hyperparameters``, ``audit`` (with its flags), ``history`` (refinement rounds),
    ``check`` (inputs and the predicted mean/std that :func:`load` must reproduce; default 64
    Sobol points in the bounds, or ``check_inputs``, e.g. the test design) and ``meta``
    (``extra_meta``, e.g. config hash, species).

    Returns
    -------
    (Path, Path)
        The netCDF and JSON paths.
    """
    s = surrogate
    path = Path(path)
    if path.suffix != ".nc":
        raise ValueError(f"path must end in .nc, got {str(path)!r}")
    sha = training_sha256(s)
    pts = _check_points(s, check_inputs, _N_CHECK_DEFAULT)
    pred = predict(s, pts, out_of_bounds="flag")
    meta = {
        "format": FORMAT,
        "target": s.name,
        "target_units": s.target_units,
        "inputs": list(s.input_names),
        "input_units": list(s.input_units),
        "bounds": {
            n: [float(lo), float(hi)]
            for n, lo, hi in zip(s.input_names, s.lower, s.upper, strict=True)
        },
        "log_target": s.log_target,
        "n_train": s.n_train,
        "training_sha256": sha,
        "seed": s.random_state,
        "versions": _versions(),
        "hyperparameters": s.hyperparameters(),
        "optimizer_runs": list(s.optimizer_runs),
        "at_bound": s.at_bound(),
        "audit": dict(audit) if audit is not None else None,
        "history": [dict(h) for h in history] if history is not None else None,
        "check": {
            "inputs": {n: v.tolist() for n, v in pts.items()},
            "mean": pred.mean.tolist(),
            "std": pred.std.tolist(),
        },
        "meta": dict(extra_meta) if extra_meta is not None else {},
    }
    json.dumps(meta, allow_nan=False, default=_json_default)  # fail before writing anything
    json_path = _json_path(path)
    # netCDF first, JSON (the seal load() requires) last; each write is atomic and sealed
    write_netcdf(_to_dataset(s, sha, meta["meta"]), path)
    write_json(meta, json_path)
    return path, json_path


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"cannot store {type(o).__name__} in the surrogate JSON")


def load(path, *, verify: bool = True) -> Surrogate:
    """Rebuild a surrogate written by :func:`save` (no optimiser run: one Cholesky).

    With ``verify`` (default), checks the training-set sha256 and that the rebuilt model
    reproduces the stored check predictions to a relative 1e-10 (``REPRODUCE_RTOL``, relative to
    each value's magnitude, with the training target's spread as the floor); raises ValueError
    otherwise.
    """
    path = Path(path)
    ds = load_netcdf(path)  # verified (checksums, content hash)
    a = ds.attrs
    if a.get("format") != FORMAT:
        raise ValueError(f"{path}: not an {FORMAT} file (format={a.get('format')!r})")
    s = _build(
        name=str(a["target"]),
        input_names=[str(v) for v in ds["input"].values],
        lower=np.array(ds["lower"].values, dtype=float),
        upper=np.array(ds["upper"].values, dtype=float),
        bounds_source=str(a["bounds_source"]),
        log_target=bool(int(a["log_target"])),
        nu=float(a["nu"]),
        x_train=np.array(ds["x_train"].values, dtype=float),
        y_train=np.array(ds["y_train"].values, dtype=float),
        theta=np.array(ds["theta"].values, dtype=float),
        variance_calibration=str(a["variance_calibration"]),
        variance_scale=float(a["variance_scale"]),
        length_scale_bounds=tuple(float(v) for v in np.atleast_1d(a["length_scale_bounds"])),
        constant_bounds=tuple(float(v) for v in np.atleast_1d(a["constant_bounds"])),
        noise_bounds=tuple(float(v) for v in np.atleast_1d(a["noise_bounds"])),
        n_restarts=int(a["n_restarts"]),
        random_state=int(a["random_state"]),
        optimizer_runs=(),
        target_units=str(a.get("target_units", "")),
        input_units=[str(v) for v in ds["input_units"].values],
    )
    if not verify:
        return s
    meta = read_json(_json_path(path))
    sha = training_sha256(s)
    if sha != meta["training_sha256"] or sha != a["training_sha256"]:
        raise ValueError(f"{path}: training-set sha256 {sha} does not match the stored one")
    s = dataclasses.replace(s, optimizer_runs=tuple(meta.get("optimizer_runs", ())))
    pred = predict(s, meta["check"]["inputs"], out_of_bounds="flag")
    floor = float(np.std(s.y_train))
    for key in ("mean", "std"):
        got, ref = getattr(pred, key), np.asarray(meta["check"][key], dtype=float)
        tol = REPRODUCE_RTOL * np.maximum(np.abs(ref), floor)
        bad = np.abs(got - ref) > tol
        if bad.any():
            worst = float(np.max(np.abs(got - ref)))
            raise ValueError(
                f"{path}: the rebuilt surrogate does not reproduce the stored predictive {key} "
                f"(max abs difference {worst:.3g} at {int(bad.sum())} point(s), tolerance "
                f"{REPRODUCE_RTOL:g} relative)"
            )
    return s
