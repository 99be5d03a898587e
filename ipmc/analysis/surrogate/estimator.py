"""The project's GP as a scikit-learn estimator: :class:`SurrogateRegressor`.

It is the GP of :func:`~ipmc.analysis.surrogate.fit` (same kernel, optimiser, variance
calibration, Cholesky factor and prediction code, so the same numbers bit for bit) behind
scikit-learn's estimator API: constructor arguments stored as given and checked in :meth:`fit`,
fitted attributes ending in ``_``, ``get_params``/``set_params``, ``score`` (R^2) from
``RegressorMixin``, ``predict(X, return_std=, return_cov=)`` and ``sample_y(X, n_samples,
random_state)`` with the shapes of ``sklearn.gaussian_process.GaussianProcessRegressor``. It can
sit in ``sklearn.model_selection.cross_val_score``, a ``Pipeline`` (after a scaler), a grid
search, or be swapped for ``GaussianProcessRegressor``: :attr:`SurrogateRegressor.kernel_` is
the fitted kernel in scikit-learn's terms, and ``GaussianProcessRegressor(kernel=gp.kernel_,
alpha=JITTER, optimizer=None, normalize_y=True).fit(X, y)`` predicts what ``gp`` predicts (for a
linear target).

Where it differs from ``GaussianProcessRegressor`` (each a choice of the project's GP, stated in
:mod:`ipmc.analysis.surrogate`):

- inputs are scaled to the unit box of ``bounds`` (default: the training min/max), so the
  length-scale bounds are fractions of each input's range;
- ``variance_calibration="loo"`` by default: the signal and noise variances are rescaled by
  leave-one-out cross-validation after the maximum-likelihood fit;
- ``log_target=True`` (or ``"auto"``) models ``log(y)``; ``predict`` then returns the log-normal
  mean, std and covariance in natural units;
- one target only (``y`` of shape ``(n_samples,)``);
- ``sample_y`` draws realizations of the latent *function* (the white noise excluded, see
  :func:`~ipmc.analysis.surrogate.sample_posterior`), exactly or pathwise, from
  ``np.random.default_rng(random_state)``: an integer seed, so that draws are reproducible;
- predicting before ``fit`` raises ``NotFittedError`` (no predictions from the prior).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils.validation import check_is_fitted, validate_data

from ipmc.analysis.surrogate.fitting import fit as fit_surrogate
from ipmc.analysis.surrogate.inputs import check_inside
from ipmc.analysis.surrogate.model import (
    Surrogate,
    check_surrogate,
    joint_latent,
    latent_moments,
    natural_moments,
)
from ipmc.analysis.surrogate.sampling import N_FEATURES, sample_posterior
from ipmc.physics.checks import check_choice

__all__ = ["SurrogateRegressor"]

_LOG_TARGET = {False: False, True: True, "auto": None}  # the parameter -> fit's log_target


def _check_log_target(value) -> bool | None:
    if isinstance(value, bool | np.bool_) or (isinstance(value, str) and value == "auto"):
        return _LOG_TARGET[bool(value) if not isinstance(value, str) else value]
    raise ValueError(f"log_target must be False, True or 'auto', got {value!r}")


def _bounds_mapping(bounds, names: tuple[str, ...]) -> dict | None:
    """``bounds`` as the mapping of input name to ``(low, high)`` that ``fit`` takes."""
    if bounds is None or isinstance(bounds, Mapping):
        return bounds
    try:
        pairs = np.asarray(bounds, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"bounds must hold numbers (low, high), got {bounds!r}") from exc
    if pairs.shape != (len(names), 2):
        raise ValueError(
            f"bounds must be None, a mapping of feature name to (low, high), or one (low, high) "
            f"pair per feature, shape ({len(names)}, 2); got shape {pairs.shape}"
        )
    return {n: (float(lo), float(hi)) for n, (lo, hi) in zip(names, pairs, strict=True)}


class SurrogateRegressor(RegressorMixin, BaseEstimator):
    """The project's Gaussian process ``c Matern_nu(anisotropic) + noise`` as a scikit-learn
    regressor. Parameters are those of :func:`ipmc.analysis.surrogate.fit`, with the same
    defaults, except where scikit-learn's conventions differ (``log_target``, ``bounds``,
    ``out_of_bounds``); they are checked in :meth:`fit`, before any work.

    Parameters
    ----------
    nu : {0.5, 1.5, 2.5, inf}
        Matern smoothness.
    n_starts : int >= 1
        L-BFGS-B starts of the likelihood maximisation (the initial guess included).
    seed : int >= 0
        Seed of the random starts.
    length_scale_bounds : (float, float)
        Bounds of the length scales as fractions of each input's range [1].
    constant_bounds, noise_bounds : (float, float)
        Bounds of the signal and white-noise variances, normalised target units squared [1].
    variance_calibration : {"loo", "ml"}
        Leave-one-out rescaling of the variances (default) or plain maximum likelihood.
    log_target : {False, True, "auto"}
        Model ``log(y)`` (``"auto"``: when every training value is > 0). Default False, as
        scikit-learn's regressors model ``y`` as given.
    bounds : None, mapping of feature name to (low, high), or sequence of (low, high)
        The scaling box and trusted domain [input units], one pair per feature in column order
        (or by the names of a DataFrame's columns); None: the training min/max.
    out_of_bounds : {"allow", "raise"}
        ``"allow"`` (default, as scikit-learn's model-selection tools predict on folds outside
        the training box): predict anywhere (extrapolation); ``"raise"``: a ValueError names the
        first input outside the bounds.

    Attributes
    ----------
    surrogate_ : Surrogate
        The fitted GP (:func:`~ipmc.analysis.surrogate.predict`,
        :func:`~ipmc.analysis.surrogate.save`, ... take it). Its inputs are named after the
        DataFrame's columns, else ``x0, x1, ...``; its target is ``"target"``.
    n_features_in_ : int
    feature_names_in_ : ndarray of str
        Only when ``X`` had string column names.
    """

    def __init__(
        self,
        *,
        nu: float = 2.5,
        n_starts: int = 6,
        seed: int = 0,
        length_scale_bounds: tuple[float, float] = (1e-2, 1e3),
        constant_bounds: tuple[float, float] = (1e-3, 1e4),
        noise_bounds: tuple[float, float] = (1e-8, 1e-1),
        variance_calibration: str = "loo",
        log_target=False,
        bounds=None,
        out_of_bounds: str = "allow",
    ):
        self.nu = nu
        self.n_starts = n_starts
        self.seed = seed
        self.length_scale_bounds = length_scale_bounds
        self.constant_bounds = constant_bounds
        self.noise_bounds = noise_bounds
        self.variance_calibration = variance_calibration
        self.log_target = log_target
        self.bounds = bounds
        self.out_of_bounds = out_of_bounds

    def __sklearn_is_fitted__(self) -> bool:
        return hasattr(self, "surrogate_")  # not n_features_in_: a fit may fail after it

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.single_output = True
        tags.target_tags.multi_output = False
        return tags

    # ------------------------------------------------------------------------------ fitting

    def fit(self, X, y):
        """Fit the GP to ``X`` (n_samples, n_features) [input units] and ``y`` (n_samples,)
        [target units]; at least 3 samples. Returns ``self``."""
        log_target = _check_log_target(self.log_target)
        check_choice("out_of_bounds", self.out_of_bounds, ("allow", "raise"))
        X, y = validate_data(self, X, y, dtype=np.float64, y_numeric=True, ensure_min_samples=3)
        names = self._input_names()
        self.surrogate_ = fit_surrogate(
            {n: X[:, j] for j, n in enumerate(names)},
            y,
            name="target",
            input_names=names,
            bounds=_bounds_mapping(self.bounds, names),
            log_target=log_target,
            nu=self.nu,
            n_starts=self.n_starts,
            seed=self.seed,
            length_scale_bounds=self.length_scale_bounds,
            constant_bounds=self.constant_bounds,
            noise_bounds=self.noise_bounds,
            variance_calibration=self.variance_calibration,
        )
        return self

    def _input_names(self) -> tuple[str, ...]:
        names = getattr(self, "feature_names_in_", None)
        if names is None:
            return tuple(f"x{j}" for j in range(self.n_features_in_))
        names = tuple(str(n) for n in names)
        if len(set(names)) != len(names):
            raise ValueError(f"X has duplicate column names {list(names)!r}")
        return names

    @classmethod
    def from_surrogate(cls, surrogate: Surrogate) -> SurrogateRegressor:
        """A fitted estimator around ``surrogate`` (from :func:`~ipmc.analysis.surrogate.fit`,
        :func:`~ipmc.analysis.surrogate.update` or :func:`~ipmc.analysis.surrogate.load`): its
        parameters are the surrogate's settings, its columns the surrogate's inputs (in
        ``surrogate.input_names`` order), and ``clone`` of it refits with those settings."""
        s = check_surrogate(surrogate)
        given = s.bounds_source == "given"
        est = cls(
            nu=s.nu,
            n_starts=s.n_starts,
            seed=s.seed,
            length_scale_bounds=tuple(s.length_scale_bounds),
            constant_bounds=tuple(s.constant_bounds),
            noise_bounds=tuple(s.noise_bounds),
            variance_calibration=s.variance_calibration,
            log_target=s.log_target,
            bounds=tuple(zip(s.lower.tolist(), s.upper.tolist(), strict=True)) if given else None,
        )
        est.surrogate_ = s
        est.n_features_in_ = len(s.input_names)
        if s.input_names != tuple(f"x{j}" for j in range(len(s.input_names))):
            est.feature_names_in_ = np.asarray(s.input_names, dtype=object)
        return est

    # --------------------------------------------------------------------------- prediction

    def _matrix(self, X) -> np.ndarray:
        check_is_fitted(self)
        X = validate_data(self, X, dtype=np.float64, reset=False)
        if self.out_of_bounds == "raise":
            s = self.surrogate_
            check_inside(s.input_names, X, s.lower, s.upper, "X", allow="allow")
        return X

    def predict(self, X, return_std: bool = False, return_cov: bool = False):
        """Predictive mean at ``X`` (n_points, n_features) [target units]; with
        ``return_std``, also the predictive standard deviation (n_points,), with ``return_cov``
        the joint predictive covariance (n_points, n_points) [target units squared]; at most
        one of the two. Both include the fitted white noise (as scikit-learn's with a
        ``WhiteKernel``); for a log target they are the log-normal's moments.
        """
        if return_std and return_cov:
            raise RuntimeError("At most one of return_std or return_cov can be requested.")
        X = self._matrix(X)
        s = self.surrogate_
        mu, sd = latent_moments(s, X, variance=return_std or return_cov or s.log_target)
        if sd is None:  # a linear target's mean needs no variance
            return mu
        mean, std, _ = natural_moments(mu, sd, s.log_target)
        if return_std:
            return mean, std
        if not return_cov:
            return mean
        _, cov = joint_latent(s, X)
        cov[np.diag_indices(len(cov))] += s.kernel_noise_variance
        cov *= s.target_std_**2
        if s.log_target:  # Cov(exp u, exp v) = E[exp u] E[exp v] (exp Cov(u, v) - 1)
            cov = np.outer(mean, mean) * np.expm1(cov)
        return mean, cov

    def sample_y(
        self,
        X,
        n_samples: int = 1,
        random_state: int = 0,
        *,
        method: str = "auto",
        n_features: int = N_FEATURES,
    ) -> np.ndarray:
        """Joint realizations of the latent function at ``X``, shape (n_points, n_samples)
        [target units], as scikit-learn's ``sample_y`` lays them out.

        ``random_state`` is the integer seed (>= 0) of ``np.random.default_rng``: the same
        seed gives the same realizations bit for bit. ``method`` and ``n_features`` are those
        of :func:`~ipmc.analysis.surrogate.sample_posterior`, which this calls.
        """
        if isinstance(random_state, bool) or not isinstance(random_state, int | np.integer):
            raise TypeError(
                "random_state must be an integer seed >= 0 (realizations are reproducible "
                f"from it), got {type(random_state).__name__}"
            )
        if random_state < 0:
            raise ValueError(f"random_state must be an integer seed >= 0, got {random_state}")
        X = self._matrix(X)
        s = self.surrogate_
        f = sample_posterior(
            s,
            {n: X[:, j] for j, n in enumerate(s.input_names)},
            n_samples,
            seed=int(random_state),
            method=method,
            n_features=n_features,
            out_of_bounds="allow",  # checked above when out_of_bounds="raise"
        )
        return f.T

    # ----------------------------------------------------- fitted state, scikit-learn names

    @property
    def kernel_(self):
        """The predictive kernel in scikit-learn's terms, on the *natural* inputs and the
        normalised latent target: ``ConstantKernel(c_s) * Matern(length_scale = l * (upper -
        lower), nu) + WhiteKernel(noise_s)``, hyperparameters fixed (the variance scale of the
        leave-one-out calibration included)."""
        # lazy: the kernels module costs ~0.1 CPU s per job that imports the surrogates, and
        # only this property (a user's swap to GaussianProcessRegressor, the tests) needs it
        from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

        check_is_fitted(self)
        s = self.surrogate_
        length = np.exp(s.theta[1:-1]) * (s.upper - s.lower)
        return ConstantKernel(s.kernel_signal_variance, "fixed") * Matern(
            length_scale=length, length_scale_bounds="fixed", nu=s.nu
        ) + WhiteKernel(s.kernel_noise_variance, "fixed")

    @property
    def X_train_(self) -> np.ndarray:
        """Training inputs (n_samples, n_features) [input units]."""
        check_is_fitted(self)
        return self.surrogate_.x_train

    @property
    def y_train_(self) -> np.ndarray:
        """Training target (n_samples,) [target units]."""
        check_is_fitted(self)
        return self.surrogate_.y_train

    @property
    def log_marginal_likelihood_value_(self) -> float:
        """Log marginal likelihood of the normalised (possibly log) training target at the
        maximum-likelihood hyperparameters (before the variance scale)."""
        check_is_fitted(self)
        return self.surrogate_.log_marginal_likelihood

    @property
    def variance_scale_(self) -> float:
        """The leave-one-out factor on the kernel's variances (1 for ``"ml"``)."""
        check_is_fitted(self)
        return self.surrogate_.variance_scale
