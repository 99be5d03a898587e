"""The fitted surrogate and its predictions: :class:`Surrogate`, :class:`Prediction`,
:func:`build` (the factor at given hyperparameters), :func:`predict` and :func:`predict_mean`
(fitting: :mod:`ipmc.analysis.surrogate.fitting`).

The GP is this package's own: the maximum-likelihood hyperparameters of
:mod:`ipmc.analysis.surrogate.optimize`, then one Cholesky factor of the kernel matrix at those
hyperparameters (with the leave-one-out variance scale) from which every prediction, variance
and posterior sample is computed. Notation: ``z`` is the latent target (``log(y)`` for a log
target, else ``y``), normalised to zero mean and unit variance over the training set; inputs are
scaled to the unit box of the bounds, then divided by the length scales (``a``).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from scipy.linalg import blas, cho_solve, cholesky, solve_triangular
from scipy.spatial.distance import cdist
from scipy.special import ndtr, ndtri

from ipmc.analysis.surrogate.inputs import (
    check_inside,
    inside,
    matrix,
)
from ipmc.analysis.surrogate.kernel import (
    correlation,
    kernel_matrix,
    loo_diagnostics,
)
from ipmc.physics.checks import check_choice

__all__ = [
    "AT_BOUND_MARGIN",
    "Prediction",
    "Surrogate",
    "build",
    "check_surrogate",
    "cross_covariance",
    "joint_latent",
    "latent_moments",
    "natural_moments",
    "predict",
    "predict_mean",
    "scaled_by_length",
]

AT_BOUND_MARGIN = 0.01
"""A fitted hyperparameter is "at its bound" within this fraction of its log-range of a bound."""

_PREDICT_CHUNK = 2048


@dataclasses.dataclass(frozen=True, eq=False)
class Surrogate:
    """A fitted GP surrogate of one target. Build with :func:`fit`, :func:`update` or
    :func:`~ipmc.analysis.surrogate.load`.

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
        Factor on the ML signal and noise variances of the predictive kernel (scales every
        predictive variance; leaves the mean unchanged up to the fixed ``JITTER``).
    length_scale_bounds, constant_bounds, noise_bounds : tuple of float
        Optimisation bounds of the hyperparameters.
    n_starts, seed : int
        Optimiser starts (the initial guess included) and the seed of the random ones.
    log_marginal_likelihood : float
        At ``theta`` (the ML hyperparameters), of the normalised (possibly log) training target.
    optimizer_runs : tuple of dict
        One entry per optimiser start: ``start`` (``"initial"``, ``"previous"``, ``"random"``),
        ``log_marginal_likelihood``, ``converged``, ``n_iter``, ``message``.
    target_units : str
        UDUNITS string of the target, ``""`` if unknown.
    input_units : tuple of str
        UDUNITS strings of the inputs.
    cholesky_ : ndarray (n_train, n_train)
        Lower Cholesky factor ``L`` of the predictive kernel matrix ``K = c_s M + (noise_s +
        JITTER) I`` at :attr:`kernel_theta` (normalised latent target).
    cholesky_inverse_ : ndarray (n_train, n_train)
        ``L^-1`` (Fortran order), for the predictive variance as a triangular product.
    dual_coef_ : ndarray (n_train,)
        ``K^-1 z`` of the normalised latent training target ``z``.
    target_mean_, target_std_ : float
        Mean and standard deviation of the latent training target (its normalisation).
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
    n_starts: int
    seed: int
    log_marginal_likelihood: float
    optimizer_runs: tuple[dict, ...] = dataclasses.field(repr=False)
    target_units: str
    input_units: tuple[str, ...]
    cholesky_: np.ndarray = dataclasses.field(repr=False)
    cholesky_inverse_: np.ndarray = dataclasses.field(repr=False)
    dual_coef_: np.ndarray = dataclasses.field(repr=False)
    target_mean_: float = dataclasses.field(repr=False)
    target_std_: float = dataclasses.field(repr=False)

    @property
    def n_train(self) -> int:
        """Number of training points."""
        return self.x_train.shape[0]

    @property
    def kernel_theta(self) -> np.ndarray:
        """Log hyperparameters of the predictive kernel: ``theta`` with the variance scale."""
        out = np.array(self.theta)
        out[[0, -1]] += math.log(self.variance_scale)
        return out

    @property
    def kernel_signal_variance(self) -> float:
        """``c_s``: signal variance of the predictive kernel (normalised latent units squared)."""
        return float(np.exp(self.kernel_theta[0]))

    @property
    def kernel_noise_variance(self) -> float:
        """``noise_s``: white-noise variance of the predictive kernel (normalised, squared)."""
        return float(np.exp(self.kernel_theta[-1]))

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

    def scaled(self, X: np.ndarray) -> np.ndarray:
        """Inputs ``X`` (n_points, n_inputs) [input units] mapped to the unit box of the bounds."""
        return (X - self.lower) / (self.upper - self.lower)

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
# Building: one Cholesky factor at fixed hyperparameters
# ---------------------------------------------------------------------------------------------


def _readonly(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def build(
    *,
    theta: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    x_train: np.ndarray,
    y_train: np.ndarray,
    log_target: bool,
    nu: float,
    variance_calibration: str,
    variance_scale: float | None = None,
    **fields,
) -> Surrogate:
    """The Surrogate at hyperparameters ``theta``: LOO variance scale, then the Cholesky factor
    and dual coefficients of the predictive kernel matrix (no optimiser run).

    ``variance_scale`` None: computed from ``variance_calibration`` (a stored surrogate passes
    its stored value). ``fields`` are the remaining :class:`Surrogate` fields that describe the
    fit (name, bounds, optimiser settings and runs, units).
    """
    z = np.log(y_train) if log_target else y_train
    z_mean, z_std = float(np.mean(z)), float(np.std(z))
    z_norm = (z - z.mean()) / z.std()
    xs = (x_train - lower) / (upper - lower)
    lml, loo_scale = loo_diagnostics(theta, xs, z_norm, nu)
    if variance_scale is None:
        variance_scale = loo_scale if variance_calibration == "loo" else 1.0
    kernel_theta = np.array(theta)
    kernel_theta[[0, -1]] += math.log(variance_scale)
    try:
        L = cholesky(kernel_matrix(kernel_theta, xs, nu), lower=True, check_finite=False)
    except np.linalg.LinAlgError as exc:
        raise ValueError(
            f"the kernel matrix of {fields.get('name', 'the target')!r} is not positive definite "
            f"at the fitted hyperparameters (variance scale {variance_scale:.3g}); raise "
            "noise_bounds[0] (the lower bound of the white-noise variance)"
        ) from exc
    alpha = cho_solve((L, True), z_norm, check_finite=False)  # R&W (2006) Alg. 2.1 line 3
    l_inv = np.asfortranarray(solve_triangular(L, np.eye(len(L)), lower=True, check_finite=False))
    return Surrogate(
        theta=_readonly(np.asarray(theta, dtype=float)),
        lower=_readonly(lower),
        upper=_readonly(upper),
        x_train=_readonly(x_train),
        y_train=_readonly(y_train),
        log_target=bool(log_target),
        nu=float(nu),
        variance_calibration=str(variance_calibration),
        variance_scale=float(variance_scale),
        log_marginal_likelihood=lml,
        cholesky_=_readonly(L),
        cholesky_inverse_=_readonly(l_inv),
        dual_coef_=_readonly(alpha),
        target_mean_=z_mean,
        target_std_=z_std,
        **fields,
    )


# ---------------------------------------------------------------------------------------------
# Prediction
# ---------------------------------------------------------------------------------------------


def check_surrogate(surrogate) -> Surrogate:
    """``surrogate`` itself, or a TypeError if it is not a :class:`Surrogate`."""
    if not isinstance(surrogate, Surrogate):
        raise TypeError(
            f"surrogate must be an ipmc.analysis.surrogate.Surrogate (from fit, update or load), "
            f"got {type(surrogate).__name__}"
        )
    return surrogate


def scaled_by_length(s: Surrogate, X: np.ndarray) -> np.ndarray:
    """``a``: inputs ``X`` [input units] in the unit box, divided by the length scales."""
    return s.scaled(X) / np.exp(s.theta[1:-1])


def cross_covariance(s: Surrogate, X: np.ndarray) -> np.ndarray:
    """``k(X, X_train) = c_s M(a, a_train)`` of the predictive kernel, shape (n_points, n_train)
    (in one piece: for a few thousand points)."""
    k = correlation(cdist(scaled_by_length(s, X), scaled_by_length(s, s.x_train)), s.nu)
    k *= s.kernel_signal_variance
    return k


def latent_moments(
    s: Surrogate, X: np.ndarray, *, variance: bool = True
) -> tuple[np.ndarray, np.ndarray | None]:
    """Latent (log-space for log targets, un-normalised) predictive mean and std at the natural
    inputs ``X``, in chunks with reused buffers; the std (including the white noise) is None
    without ``variance``. The mean does not depend on ``variance`` (same operations)."""
    a = scaled_by_length(s, X)
    a_train = scaled_by_length(s, s.x_train)
    c, noise = s.kernel_signal_variance, s.kernel_noise_variance
    n_pts, n_tr = a.shape[0], a_train.shape[0]
    mean = np.empty(n_pts)
    var = np.empty(n_pts) if variance else None
    chunk = min(_PREDICT_CHUNK, max(n_pts, 1))
    bufs = [np.empty((chunk, n_tr)) for _ in range(3)]
    for i in range(0, n_pts, chunk):
        m = min(chunk, n_pts - i)
        r, e, w = (b[:m] for b in bufs)
        cdist(a[i : i + m], a_train, out=r)
        k = correlation(r, s.nu, (e, w))
        k *= c
        np.matmul(k, s.dual_coef_, out=mean[i : i + m])  # R&W (2006) Alg. 2.1 line 4
        if var is None:
            continue
        # v = L^-1 k* (Alg. 2.1 line 5) as a triangular product, in place: k^T is Fortran-ordered
        v = blas.dtrmm(1.0, s.cholesky_inverse_, k.T, side=0, lower=1, overwrite_b=1).T
        v *= v
        var[i : i + m] = c + noise - v.sum(axis=1)
    mean = s.target_std_ * mean + s.target_mean_
    if var is None:
        return mean, None
    np.maximum(var, noise, out=var)  # the predictive variance is >= the noise variance
    return mean, s.target_std_ * np.sqrt(var)


def joint_latent(s: Surrogate, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Normalised latent posterior mean ``k(X, X_train) K^-1 z`` (n_points,) and joint
    covariance of the latent *function*, ``c_s M(a, a) - k(a, X) K^-1 k(X, a)`` (R&W 2006,
    eq. 2.24; no white noise), at the natural inputs ``X`` (in one piece: n_points^2 floats)."""
    c = s.kernel_signal_variance
    k = cross_covariance(s, X)  # (n_points, n_train)
    mean = k @ s.dual_coef_
    v = s.cholesky_inverse_ @ k.T  # L^-1 k(X_train, x)
    a = scaled_by_length(s, X)
    C = correlation(cdist(a, a), s.nu)
    C *= c
    C -= v.T @ v
    return mean, C


def natural_moments(
    mu: np.ndarray, sd: np.ndarray, log_target: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(mean, std, median)`` in natural units of the latent Gaussian ``N(mu, sd^2)``: the
    log-normal's moments and median ``exp(mu)`` for a log target, else ``(mu, sd, mu)``."""
    if log_target:
        median = np.exp(mu)
        mean = np.exp(mu + 0.5 * sd**2)
        std = mean * np.sqrt(np.expm1(sd**2))
        return mean, std, median
    return mu, sd, mu


def _points(s: Surrogate, inputs, out_of_bounds: str):
    """``(X, shape, in_bounds)`` of prediction inputs, checked against the bounds."""
    check_choice("out_of_bounds", out_of_bounds, ("raise", "flag"))
    X, shape = matrix(inputs, s.input_names, "inputs")
    if out_of_bounds == "raise":
        check_inside(s.input_names, X, s.lower, s.upper, "inputs")
        return X, shape, np.ones(X.shape[0], dtype=bool)
    return X, shape, inside(X, s.lower, s.upper).all(axis=1)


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
    s = check_surrogate(surrogate)
    X, shape, in_bounds = _points(s, inputs, out_of_bounds)
    mu, sd = latent_moments(s, X)
    mean, std, median = natural_moments(mu, sd, s.log_target)
    return Prediction(
        mean=mean.reshape(shape),
        std=std.reshape(shape),
        median=np.array(median).reshape(shape),
        latent_mean=mu.reshape(shape),
        latent_std=sd.reshape(shape),
        in_bounds=in_bounds.reshape(shape),
        log_target=s.log_target,
    )


def predict_mean(surrogate: Surrogate, inputs, *, out_of_bounds: str = "raise") -> np.ndarray:
    """The posterior mean of the latent GP in natural units, without any variance: several
    times cheaper than :func:`predict` (``n_train`` instead of ``n_train^2`` flops per point).

    For a linear target this is the predictive mean (``predict(...).mean``, bit for bit). For a
    log target it is ``exp`` of the latent mean, i.e. the predictive *median*
    (``predict(...).median``, bit for bit); the log-normal mean ``exp(mu + s^2/2)`` needs the
    variance (use :func:`predict`). It is the function the realizations of
    :func:`~ipmc.analysis.surrogate.sample_posterior` scatter around (in log space for a log
    target).

    Parameters are those of :func:`predict`; points outside the bounds are predicted with
    ``out_of_bounds="flag"`` (not flagged: nothing is returned but the values).

    Returns
    -------
    ndarray
        Of the inputs' broadcast shape [target units].
    """
    s = check_surrogate(surrogate)
    X, shape, _ = _points(s, inputs, out_of_bounds)
    mu, _ = latent_moments(s, X, variance=False)
    return (np.exp(mu) if s.log_target else mu).reshape(shape)
