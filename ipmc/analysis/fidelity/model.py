"""The multi-fidelity model ``y_high(x) = rho f_low(x) + beta + delta(x)``: :func:`fit`,
:class:`MultiFidelitySurrogate` and its predictions.

``f_low`` is the cheap model's exact output at ``x`` (the strip theory: free, so never modelled
by a GP); ``rho`` and ``beta`` are the coefficients of a linear regression on it, ``delta`` a
zero-mean Gaussian process (the project's GP, :mod:`ipmc.analysis.surrogate`: Matern kernel,
maximum-likelihood hyperparameters, leave-one-out variance calibration) for what the
regression misses. This is the universal-kriging form of Kennedy & O'Hagan's (2000,
Biometrika 87:1-13) autoregressive model with the low fidelity known exactly.

Fit. With ``H = [f_low, 1]`` and ``C`` the covariance of ``delta`` at the training inputs, the
coefficients ``b = (rho, beta)`` are the generalised least-squares estimate
``b = (H^T C^-1 H)^-1 H^T C^-1 y`` given ``C``, and ``C`` is the GP fitted to the residual
``y - H b`` given ``b``. :func:`fit` starts from ordinary least squares and alternates the two
until the log likelihood ``log N(y; H b, C)`` (``C`` at the maximum-likelihood
hyperparameters) improves by less than ``tolerance``, keeping the best state.

Prediction (Santner, Williams & Notz 2003, "The Design and Analysis of Computer Experiments",
sec. 3.3, the universal-kriging predictor and its variance with ``b`` estimated)::

    mean(x) = h(x)^T b + k(x)^T C^-1 (y - H b)
    var(x)  = c(x, x) - k(x)^T C^-1 k(x) + u(x)^T (H^T C^-1 H)^-1 u(x),
    u(x)    = h(x) - H^T C^-1 k(x),       h(x) = (f_low(x), 1),

``c`` the predictive kernel of ``delta`` (its signal variance times the leave-one-out scale)
plus its white noise, as :func:`ipmc.analysis.surrogate.predict`: the interval is for a fresh
high-fidelity run at ``x``. ``(H^T C^-1 H)^-1`` is the covariance of ``b``: the standard
errors of ``rho`` and ``beta``. Posterior realizations: :mod:`ipmc.analysis.fidelity.sampling`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np
from scipy.linalg import cho_solve, cholesky, solve_triangular

from ipmc.analysis.fidelity.sampling import draw
from ipmc.analysis.surrogate import Prediction, Surrogate
from ipmc.analysis.surrogate import fit as fit_gp
from ipmc.analysis.surrogate.inputs import check_inside, columns, inside, matrix
from ipmc.analysis.surrogate.kernel import kernel_matrix
from ipmc.analysis.surrogate.model import cross_covariance
from ipmc.analysis.surrogate.sampling import _check_count
from ipmc.physics.checks import check_choice, check_int_at_least

__all__ = [
    "MIN_TRAIN",
    "FidelityPrediction",
    "MultiFidelitySurrogate",
    "fit",
    "gls",
    "log_likelihood",
    "predict",
    "rebuild",
    "sample_posterior",
]

MIN_TRAIN = 6
"""Fewest training points of a fit: two regression coefficients plus a GP of at least four."""

_CHUNK = 2048  # prediction points per block (bounded memory for Sobol-size input sets)


@dataclasses.dataclass(frozen=True, eq=False)
class FidelityPrediction(Prediction):
    """A multi-fidelity prediction: :class:`ipmc.analysis.surrogate.Prediction` (linear target:
    ``mean == median == latent_mean``) plus the low-fidelity values it was built on.

    Attributes
    ----------
    low_fidelity : ndarray
        ``f_low`` at the inputs [target units] (NaN where the low fidelity has no value, and
        then the prediction is NaN too).
    """

    low_fidelity: np.ndarray


@dataclasses.dataclass(frozen=True, eq=False)
class MultiFidelitySurrogate:
    """``y_high = rho f_low + beta + delta``: build with :func:`fit` or
    :func:`ipmc.analysis.fidelity.load`.

    Attributes
    ----------
    name : str
        Target name (e.g. ``"lift"``).
    delta : ipmc.analysis.surrogate.Surrogate
        The GP of the discrepancy: its inputs, bounds, hyperparameters, Cholesky factor
        ``L`` of the normalised kernel matrix ``K`` (``C = s^2 K``, ``s = delta.target_std_``)
        and its training target (the residual ``y - H b`` of the alternation's last GP step).
    y_high : ndarray (n_train,)
        High-fidelity training values [target units].
    f_low : ndarray (n_train,)
        Low-fidelity values at the training inputs [target units].
    coefficients : ndarray (2,)
        ``(rho, beta)``: GLS estimate given ``delta``'s covariance [1, target units].
    coefficient_covariance : ndarray (2, 2)
        ``(H^T C^-1 H)^-1`` [1, target units; squared].
    log_likelihood : float
        ``log N(y; H b, C)`` at the maximum-likelihood hyperparameters of ``delta``.
    iterations : tuple of dict
        One entry per alternation: ``rho``, ``beta``, ``log_likelihood``.
    regressor : callable or None
        ``regressor(inputs) -> f_low`` [target units] at a mapping of input arrays; None: every
        prediction needs ``low_fidelity`` passed in.
    weights_ : ndarray (n_train,)
        ``K^-1 (y - H b)`` [target units]: ``k(x)^T weights_``, with ``k`` of the normalised
        predictive kernel, is the GP part of the mean (``C = s^2 K``, ``k_C = s^2 k``).
    basis_factor_ : ndarray (n_train, 2)
        ``L^-1 H`` (the whitened regressors).
    """

    name: str
    delta: Surrogate = dataclasses.field(repr=False)
    y_high: np.ndarray = dataclasses.field(repr=False)
    f_low: np.ndarray = dataclasses.field(repr=False)
    coefficients: np.ndarray
    coefficient_covariance: np.ndarray
    log_likelihood: float
    iterations: tuple[dict, ...] = dataclasses.field(repr=False)
    regressor: Callable | None = dataclasses.field(repr=False)
    weights_: np.ndarray = dataclasses.field(repr=False)
    basis_factor_: np.ndarray = dataclasses.field(repr=False)

    @property
    def input_names(self) -> tuple[str, ...]:
        """Inputs in model column order."""
        return self.delta.input_names

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds of the inputs [input units]."""
        return self.delta.lower

    @property
    def upper(self) -> np.ndarray:
        """Upper bounds of the inputs [input units]."""
        return self.delta.upper

    @property
    def x_train(self) -> np.ndarray:
        """Training inputs (n_train, n_inputs) [input units]."""
        return self.delta.x_train

    @property
    def n_train(self) -> int:
        """Number of training points."""
        return self.delta.n_train

    @property
    def target_units(self) -> str:
        """UDUNITS string of the target."""
        return self.delta.target_units

    @property
    def rho(self) -> float:
        """Scale of the low fidelity [1]."""
        return float(self.coefficients[0])

    @property
    def beta(self) -> float:
        """Offset [target units]."""
        return float(self.coefficients[1])

    @property
    def rho_se(self) -> float:
        """Standard error of ``rho`` [1]."""
        return float(math.sqrt(self.coefficient_covariance[0, 0]))

    @property
    def beta_se(self) -> float:
        """Standard error of ``beta`` [target units]."""
        return float(math.sqrt(self.coefficient_covariance[1, 1]))

    def bias(self) -> dict[str, float]:
        """``rho``, ``beta`` and their standard errors and correlation (JSON-ready)."""
        cov = self.coefficient_covariance
        return {
            "rho": self.rho,
            "rho_se": self.rho_se,
            "beta": self.beta,
            "beta_se": self.beta_se,
            "rho_beta_correlation": float(cov[0, 1] / math.sqrt(cov[0, 0] * cov[1, 1])),
            "target_units": self.target_units,
        }

    def predict(self, inputs, *, low_fidelity=None, out_of_bounds: str = "raise"):
        """:func:`predict` of this surrogate."""
        return predict(self, inputs, low_fidelity=low_fidelity, out_of_bounds=out_of_bounds)

    def mean(self, inputs, *, low_fidelity=None) -> np.ndarray:
        """Posterior mean of ``y_high`` at ``inputs`` [target units], without the variance
        (the posterior protocol's ``mean``; points outside the bounds are predicted)."""
        X, shape, f = _inputs_and_low(self, inputs, low_fidelity, "flag")
        out = np.empty(X.shape[0])
        for i in range(0, X.shape[0], _CHUNK):
            k = cross_covariance(self.delta, X[i : i + _CHUNK])
            out[i : i + _CHUNK] = k @ self.weights_
        out += f * self.coefficients[0] + self.coefficients[1]
        return out.reshape(shape)

    def sample(self, inputs, n_samples: int, seed: int, **options) -> np.ndarray:
        """Joint posterior realizations at ``inputs`` (:func:`sample_posterior`; the posterior
        protocol's ``sample``), shape ``(n_samples, *inputs' shape)`` [target units]."""
        return sample_posterior(self, inputs, n_samples, seed=seed, **options)


# ---------------------------------------------------------------------------------------------
# Generalised least squares and the likelihood


def gls(basis: np.ndarray, y: np.ndarray, factor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Generalised least squares ``b = (H^T K^-1 H)^-1 H^T K^-1 y`` with ``K = L L^T``.

    Computed by whitening (``W = L^-1 H``, ``z = L^-1 y``) and the least-squares solution of
    ``W b = z`` (an orthogonal factorisation, never forming ``H^T K^-1 H``).

    Parameters
    ----------
    basis : ndarray (n, p)
        ``H``, full column rank.
    y : ndarray (n,)
        Observations.
    factor : ndarray (n, n)
        Lower Cholesky factor ``L`` of ``K``.

    Returns
    -------
    (ndarray (p,), ndarray (p, p))
        ``b`` and ``(H^T K^-1 H)^-1`` (in the units of ``K``'s inverse: scale by ``s^2`` when
        the covariance is ``s^2 K``).
    """
    W = solve_triangular(factor, basis, lower=True, check_finite=False)
    z = solve_triangular(factor, y, lower=True, check_finite=False)
    b, _, rank, _ = np.linalg.lstsq(W, z, rcond=None)
    if rank < basis.shape[1]:
        raise ValueError(
            "the regressors are linearly dependent at the training points (f_low constant?): "
            "rho and beta cannot both be estimated"
        )
    _, r = np.linalg.qr(W)
    r_inv = solve_triangular(r, np.eye(r.shape[0]), lower=False)
    return b, r_inv @ r_inv.T


def log_likelihood(residual: np.ndarray, delta: Surrogate) -> float:
    """``log N(residual; 0, s^2 K_ml)``: the Gaussian log density of the residual ``y - H b``
    [target units] under ``delta``'s maximum-likelihood kernel (``theta``, before the
    leave-one-out variance scale) times ``s^2`` (``s = delta.target_std_``)."""
    xs = delta.scaled(delta.x_train)
    L = cholesky(kernel_matrix(delta.theta, xs, delta.nu), lower=True, check_finite=False)
    s = delta.target_std_
    z = solve_triangular(L, residual / s, lower=True, check_finite=False)
    n = len(residual)
    return float(
        -0.5 * z @ z - np.log(np.diag(L)).sum() - n * math.log(s) - 0.5 * n * math.log(2 * np.pi)
    )


# ---------------------------------------------------------------------------------------------
# Fitting


def _training(inputs, input_names, y_high, f_low):
    names, _ = columns(inputs, input_names, "inputs")
    X, shape = matrix(inputs, names, "inputs")
    if len(shape) != 1:
        raise ValueError(f"inputs must be 1-D (one entry per training point), got shape {shape}")
    arrays = []
    for label, values in (("y_high", y_high), ("f_low", f_low)):
        a = np.array(values, dtype=float)
        if a.shape != (X.shape[0],):
            raise ValueError(
                f"{label} must have shape ({X.shape[0]},) to match the inputs, got {a.shape}"
            )
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{label} must be finite, got {float(a[~np.isfinite(a)][0])!r}")
        arrays.append(a)
    if X.shape[0] < MIN_TRAIN:
        raise ValueError(
            f"a multi-fidelity fit needs at least {MIN_TRAIN} training points (2 regression "
            f"coefficients and a GP), got {X.shape[0]}"
        )
    return names, X, arrays[0], arrays[1]


def _state(delta: Surrogate, basis: np.ndarray, y: np.ndarray) -> dict:
    """GLS coefficients given ``delta``'s covariance and the likelihood there."""
    b, cov = gls(basis, y, delta.cholesky_)
    return {
        "delta": delta,
        "b": b,
        "cov": cov * delta.target_std_**2,
        "log_likelihood": log_likelihood(y - basis @ b, delta),
    }


def fit(
    inputs,
    y_high,
    f_low,
    *,
    regressor: Callable | None = None,
    name: str = "target",
    input_names: Sequence[str] | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    target_units: str = "",
    max_iterations: int = 20,
    tolerance: float = 1e-4,
    **gp_options,
) -> MultiFidelitySurrogate:
    """Fit ``y_high = rho f_low + beta + delta`` by GLS alternating with the GP fit of delta.

    Parameters
    ----------
    inputs : xarray.Dataset or mapping of str to 1-D array
        Training inputs [input units].
    y_high, f_low : array (n_train,)
        High- and low-fidelity values at the training inputs [target units], finite.
    regressor : callable, optional
        ``regressor(inputs) -> f_low`` at a mapping of input arrays (e.g.
        :class:`ipmc.analysis.fidelity.StripRegressor`); stored for :func:`predict`.
    name : str
        Target name.
    input_names, bounds
        As :func:`ipmc.analysis.surrogate.fit` (pass the design box as ``bounds``).
    target_units : str
        UDUNITS string of the target.
    max_iterations : int >= 1
        Most GP fits; each is followed by the GLS step.
    tolerance : float > 0
        Stop when the log likelihood improves by less than this [nats].
    **gp_options
        ``nu``, ``n_starts``, ``seed``, ``length_scale_bounds``, ``constant_bounds``,
        ``noise_bounds``, ``variance_calibration`` of :func:`ipmc.analysis.surrogate.fit`
        (the GP of delta; ``log_target`` is always False).

    Returns
    -------
    MultiFidelitySurrogate
        At the alternation's best likelihood; ``iterations`` records each step.
    """
    max_iterations = check_int_at_least("max_iterations", max_iterations, 1)
    if not (isinstance(tolerance, int | float) and math.isfinite(tolerance) and tolerance > 0):
        raise ValueError(f"tolerance must be a finite number > 0 [nats], got {tolerance!r}")
    if "log_target" in gp_options:
        raise TypeError("log_target is not an option here: the discrepancy delta is linear")
    names, X, y, f = _training(inputs, input_names, y_high, f_low)
    basis = np.column_stack([f, np.ones_like(f)])
    b, _, rank, _ = np.linalg.lstsq(basis, y, rcond=None)  # ordinary least squares: the start
    if rank < 2:
        raise ValueError(
            "f_low is constant at the training points: rho and beta cannot both be estimated"
        )
    columns_ = {n: X[:, j] for j, n in enumerate(names)}
    best, iterations = None, []
    for _ in range(max_iterations):
        delta = fit_gp(
            columns_,
            y - basis @ b,
            name=f"delta_{name}",
            bounds=bounds,
            log_target=False,
            target_units=target_units,
            **gp_options,
        )
        state = _state(delta, basis, y)
        iterations.append(
            {
                "rho": float(state["b"][0]),
                "beta": float(state["b"][1]),
                "log_likelihood": state["log_likelihood"],
            }
        )
        gain = math.inf if best is None else state["log_likelihood"] - best["log_likelihood"]
        if gain > 0:
            best = state
        if gain < tolerance:
            break
        b = state["b"]
    return _assemble(name, best, y, f, basis, tuple(iterations), regressor)


def _assemble(name, state, y, f, basis, iterations, regressor) -> MultiFidelitySurrogate:
    delta, b = state["delta"], state["b"]
    L = delta.cholesky_
    return MultiFidelitySurrogate(
        name=str(name),
        delta=delta,
        y_high=y,
        f_low=f,
        coefficients=np.asarray(b, dtype=float),
        coefficient_covariance=np.asarray(state["cov"], dtype=float),
        log_likelihood=float(state["log_likelihood"]),
        iterations=iterations,
        regressor=regressor,
        weights_=cho_solve((L, True), y - basis @ b, check_finite=False),
        basis_factor_=solve_triangular(L, basis, lower=True, check_finite=False),
    )


def rebuild(
    name: str,
    delta: Surrogate,
    y_high: np.ndarray,
    f_low: np.ndarray,
    *,
    iterations=(),
    regressor: Callable | None = None,
) -> MultiFidelitySurrogate:
    """The surrogate of a stored ``delta`` and training data: the GLS step only (no GP fit),
    which reproduces the fitted coefficients and likelihood exactly (the same operations)."""
    y, f = np.asarray(y_high, dtype=float), np.asarray(f_low, dtype=float)
    basis = np.column_stack([f, np.ones_like(f)])
    return _assemble(name, _state(delta, basis, y), y, f, basis, tuple(iterations), regressor)


# ---------------------------------------------------------------------------------------------
# Prediction


def _inputs_and_low(s: MultiFidelitySurrogate, inputs, low_fidelity, out_of_bounds):
    """``(X, shape, f_low)`` at prediction inputs: the matrix, its shape, the low fidelity."""
    check_choice("out_of_bounds", out_of_bounds, ("raise", "flag"))
    X, shape = matrix(inputs, s.input_names, "inputs")
    if out_of_bounds == "raise":
        check_inside(s.input_names, X, s.lower, s.upper, "inputs")
    if low_fidelity is None:
        if s.regressor is None:
            raise ValueError(
                f"surrogate {s.name!r} has no regressor: pass low_fidelity (f_low at the inputs)"
            )
        low_fidelity = s.regressor({n: X[:, j] for j, n in enumerate(s.input_names)})
    f = np.asarray(low_fidelity, dtype=float).ravel()
    if f.shape != (X.shape[0],):
        raise ValueError(f"low_fidelity must have {X.shape[0]} values, got shape {f.shape}")
    return X, shape, f


def _moments(s: MultiFidelitySurrogate, X: np.ndarray, f: np.ndarray):
    """Universal-kriging mean and variance (with the white noise) at ``X``, chunked."""
    d = s.delta
    scale2 = d.target_std_**2
    prior = d.kernel_signal_variance + d.kernel_noise_variance
    cov_b = s.coefficient_covariance
    mean = np.empty(X.shape[0])
    var = np.empty(X.shape[0])
    for i in range(0, X.shape[0], _CHUNK):
        k = cross_covariance(d, X[i : i + _CHUNK])  # (m, n), normalised units
        v = solve_triangular(d.cholesky_, k.T, lower=True, check_finite=False)  # L^-1 k
        h = np.column_stack([f[i : i + _CHUNK], np.ones(k.shape[0])])
        u = h - v.T @ s.basis_factor_  # h - H^T K^-1 k
        mean[i : i + _CHUNK] = h @ s.coefficients + k @ s.weights_
        gp_var = scale2 * np.maximum(prior - np.einsum("ij,ij->j", v, v), d.kernel_noise_variance)
        var[i : i + _CHUNK] = gp_var + np.einsum("ij,jk,ik->i", u, cov_b, u)
    return mean, np.sqrt(var)


def predict(
    surrogate: MultiFidelitySurrogate, inputs, *, low_fidelity=None, out_of_bounds: str = "raise"
) -> FidelityPrediction:
    """Predictive distribution of ``y_high`` at ``inputs`` (Gaussian, see the module docstring).

    Parameters
    ----------
    surrogate : MultiFidelitySurrogate
    inputs : xarray.Dataset or mapping of str to array
        Every input of the surrogate (arrays broadcast together).
    low_fidelity : array, optional
        ``f_low`` at the inputs (flattened in the inputs' broadcast order); default: the
        surrogate's ``regressor``.
    out_of_bounds : {"raise", "flag"}
        As :func:`ipmc.analysis.surrogate.predict`.

    Returns
    -------
    FidelityPrediction
    """
    if not isinstance(surrogate, MultiFidelitySurrogate):
        raise TypeError(
            "surrogate must be an ipmc.analysis.fidelity.MultiFidelitySurrogate, got "
            f"{type(surrogate).__name__}"
        )
    X, shape, f = _inputs_and_low(surrogate, inputs, low_fidelity, out_of_bounds)
    mean, std = _moments(surrogate, X, f)
    ok = inside(X, surrogate.lower, surrogate.upper).all(axis=1)
    return FidelityPrediction(
        mean=mean.reshape(shape),
        std=std.reshape(shape),
        median=mean.reshape(shape),
        latent_mean=mean.reshape(shape),
        latent_std=std.reshape(shape),
        in_bounds=ok.reshape(shape),
        log_target=False,
        low_fidelity=f.reshape(shape),
    )


def sample_posterior(
    surrogate: MultiFidelitySurrogate,
    inputs,
    n_samples: int,
    *,
    seed: int,
    low_fidelity=None,
    method: str = "auto",
    n_features: int = 2048,
    out_of_bounds: str = "raise",
) -> np.ndarray:
    """Joint posterior realizations of ``y_high`` at ``inputs``
    (:mod:`ipmc.analysis.fidelity.sampling`: the latent function, ``rho`` and ``beta``
    uncertain, no white noise).

    Parameters
    ----------
    surrogate : MultiFidelitySurrogate
    inputs : xarray.Dataset or mapping of str to array
        As for :func:`predict`.
    n_samples : int >= 1
    seed : int >= 0
        Seed of ``np.random.default_rng``: the same seed, surrogate and inputs give the same
        realizations bit for bit.
    low_fidelity : array, optional
        ``f_low`` at the inputs; default: the surrogate's ``regressor``.
    method : {"auto", "exact", "pathwise"}
        See :func:`ipmc.analysis.fidelity.sampling.draw`.
    n_features : int >= 1
        Random frequencies of the pathwise prior.
    out_of_bounds : {"raise", "flag"}
        ``"flag"``: sample outside the bounds too (extrapolation).

    Returns
    -------
    ndarray (n_samples, *inputs' broadcast shape) [target units]
    """
    n_samples = _check_count("n_samples", n_samples, 1)
    seed = _check_count("seed", seed, 0)
    n_features = _check_count("n_features", n_features, 1)
    X, shape, f = _inputs_and_low(surrogate, inputs, low_fidelity, out_of_bounds)
    rng = np.random.default_rng(seed)
    out = draw(surrogate, X, f, n_samples, rng, method=method, n_features=n_features)
    return out.reshape((n_samples, *shape))
