"""Unit tests of :class:`ipmc.analysis.surrogate.SurrogateRegressor`, the project's GP as a
scikit-learn estimator: scikit-learn's own estimator checks, the same numbers as the functional
API (bit for bit), the scikit-learn tools it must work in, the shapes of ``predict`` and
``sample_y``, and bad parameters. Its agreement with scikit-learn's GaussianProcessRegressor is
in tests/unit/test_surrogate.py and tests/validation/test_surrogate_sklearn.py."""

from __future__ import annotations

import inspect
import math
import pickle

import numpy as np
import pandas as pd
import pytest
from scipy.stats import qmc
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.metrics import r2_score
from sklearn.model_selection import GridSearchCV, KFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.estimator_checks import parametrize_with_checks
from threadpoolctl import threadpool_limits

from ipmc.analysis import surrogate as sur
from ipmc.analysis.surrogate import SurrogateRegressor
from tests.fixtures.reference_gp import sklearn_twin

NAMES = ("a", "b", "c")
BOUNDS = {"a": (0.0, 2.0), "b": (-1.0, 1.0), "c": (10.0, 20.0)}
PAIRS = list(BOUNDS.values())


@pytest.fixture(autouse=True)
def _one_thread():
    with threadpool_limits(1):
        yield


def _X(n, seed):
    u = qmc.LatinHypercube(d=3, seed=seed).random(n)
    lo, hi = np.array(PAIRS).T
    return lo + u * (hi - lo)


def _smooth(X):
    """A smooth positive test function of the three inputs."""
    return np.exp(0.6 * np.sin(1.5 * X[:, 0]) + 0.4 * X[:, 1] ** 2 + 0.03 * (X[:, 2] - 15.0))


def _mapping(X, names=NAMES):
    return {n: X[:, j] for j, n in enumerate(names)}


@pytest.fixture(scope="module")
def fitted():
    with threadpool_limits(1):
        X = _X(60, seed=1)
        return SurrogateRegressor(n_starts=2, bounds=PAIRS, log_target=True).fit(X, _smooth(X))


@pytest.fixture(scope="module")
def rough():
    """A GP of a target the 60 points under-resolve: a well-conditioned kernel matrix (cond
    3e4: test_surrogate.py's test_prediction_matches_sklearn, nu = 2.5), where two algorithms
    for one variance agree to rounding (cond x eps ~ 7e-12)."""
    with threadpool_limits(1):
        X = _X(60, seed=1)
        y = np.sin(4 * X[:, 0]) * np.cos(3 * X[:, 1]) + 0.1 * X[:, 2]  # > 0.6 here
        return SurrogateRegressor(n_starts=1, bounds=PAIRS, log_target=True).fit(X, y)


# ---------------------------------------------------------------- scikit-learn's own checks


@parametrize_with_checks(
    [SurrogateRegressor(n_starts=2), SurrogateRegressor(n_starts=1, log_target="auto", nu=1.5)]
)
def test_scikit_learn_estimator_checks(estimator, check):
    # every check scikit-learn applies to a single-output regressor (API, input validation,
    # pickling, subset and order invariance, check_regressors_train's R^2 > 0.5, ...), none
    # excluded. scikit-learn itself skips one, check_array_api_input, unless SCIPY_ARRAY_API=1
    # is set before scipy is imported: the estimator claims no array API support (the default
    # tag) and converts every input to a float64 numpy array
    check(estimator)


# ------------------------------------------------------------- the functional API's numbers


def test_fit_and_predict_are_the_functional_api_bit_for_bit(fitted):
    X, X_test = _X(60, seed=1), _X(200, seed=5)
    s = sur.fit(_mapping(X), _smooth(X), bounds=BOUNDS, n_starts=2, log_target=True)
    g = fitted.surrogate_
    assert g.input_names == ("x0", "x1", "x2") and g.name == "target"
    for field in ("theta", "x_train", "y_train", "lower", "upper", "cholesky_", "dual_coef_"):
        np.testing.assert_array_equal(getattr(g, field), getattr(s, field))
    assert g.variance_scale == s.variance_scale and g.optimizer_runs == s.optimizer_runs
    pred = sur.predict(s, _mapping(X_test))
    mean, std = fitted.predict(X_test, return_std=True)
    np.testing.assert_array_equal(mean, pred.mean)  # the log-normal mean of a log target
    np.testing.assert_array_equal(std, pred.std)
    np.testing.assert_array_equal(fitted.predict(X_test), pred.mean)
    np.testing.assert_array_equal(fitted.predict(X_test, return_cov=True)[0], pred.mean)
    draws = fitted.sample_y(X_test, 7, random_state=3)
    np.testing.assert_array_equal(draws, sur.sample_posterior(s, _mapping(X_test), 7, seed=3).T)


def test_a_linear_target_predicts_the_functional_mean_without_variance():
    X, X_test = _X(40, seed=2), _X(100, seed=6)
    y = _smooth(X) - 1.5  # negative somewhere
    gp = SurrogateRegressor(n_starts=1, log_target="auto").fit(X, y)
    s = sur.fit(_mapping(X), y, n_starts=1)  # training min/max bounds, like bounds=None
    assert not gp.surrogate_.log_target and not s.log_target
    expected = sur.predict_mean(s, _mapping(X_test), out_of_bounds="flag")
    np.testing.assert_array_equal(gp.predict(X_test), expected)


def test_defaults_are_those_of_fit():
    fit_defaults = inspect.signature(sur.fit).parameters
    for name, value in SurrogateRegressor().get_params().items():
        if name in fit_defaults and name != "log_target" and name != "bounds":
            assert value == fit_defaults[name].default, name


def test_a_dataframe_names_the_inputs_and_is_checked_on_predict():
    X = _X(30, seed=3)
    frame = pd.DataFrame(X, columns=NAMES)
    gp = SurrogateRegressor(n_starts=1, bounds=BOUNDS).fit(frame, _smooth(X))
    assert gp.surrogate_.input_names == NAMES
    assert list(gp.feature_names_in_) == list(NAMES) and gp.n_features_in_ == 3
    with pytest.warns(UserWarning, match="X does not have valid feature names"):
        plain = gp.predict(frame.to_numpy())  # scikit-learn's warning: columns unchecked
    np.testing.assert_array_equal(gp.predict(frame), plain)
    with pytest.raises(ValueError, match="feature names should match"):
        gp.predict(frame[["c", "b", "a"]])


def test_from_surrogate_wraps_a_stored_gp_and_clones_to_the_same_fit(fitted, tmp_path):
    nc, _ = sur.save(fitted.surrogate_, tmp_path / "target.nc")
    gp = SurrogateRegressor.from_surrogate(sur.load(nc))
    X_test = _X(50, seed=7)
    np.testing.assert_allclose(gp.predict(X_test), fitted.predict(X_test), rtol=1e-12)
    assert not hasattr(gp, "feature_names_in_")  # the inputs are x0, x1, x2: no names
    params = gp.get_params()
    assert params["bounds"] == tuple(tuple(p) for p in PAIRS) and params["log_target"] is True
    # a clone is unfitted with the surrogate's settings: refitting reproduces the optimum
    again = clone(gp).fit(fitted.X_train_, fitted.y_train_)
    np.testing.assert_array_equal(again.surrogate_.theta, fitted.surrogate_.theta)
    named = sur.fit(_mapping(fitted.X_train_), fitted.y_train_, bounds=BOUNDS, n_starts=1)
    assert list(SurrogateRegressor.from_surrogate(named).feature_names_in_) == list(NAMES)
    with pytest.raises(TypeError, match="surrogate must be an ipmc"):
        SurrogateRegressor.from_surrogate(fitted)


# ---------------------------------------------------------------- inside scikit-learn tools


def test_cross_val_score_is_the_r2_of_each_fold():
    X = _X(90, seed=8)
    y = _smooth(X)
    gp = SurrogateRegressor(n_starts=1, log_target=True)
    folds = KFold(3, shuffle=True, random_state=0)
    scores = cross_val_score(gp, X, y, cv=folds)
    by_hand = [
        r2_score(y[te], clone(gp).fit(X[tr], y[tr]).predict(X[te])) for tr, te in folds.split(X)
    ]
    np.testing.assert_array_equal(scores, by_hand)  # the same fits and predictions
    assert scores.min() > 0.99  # a smooth function of three inputs, 60 training points per fold


def test_pipeline_with_a_scaler_and_grid_search():
    X, X_test = _X(60, seed=9), _X(100, seed=10)
    y = _smooth(X)
    gp = SurrogateRegressor(n_starts=1, log_target=True)
    pipe = make_pipeline(StandardScaler(), gp).fit(X, y)
    scaler = StandardScaler().fit(X)
    by_hand = clone(gp).fit(scaler.transform(X), y).predict(scaler.transform(X_test))
    np.testing.assert_array_equal(pipe.predict(X_test), by_hand)
    assert pipe.score(X_test, _smooth(X_test)) > 0.99
    search = GridSearchCV(gp, {"nu": [0.5, 2.5]}, cv=3).fit(X, y)
    assert search.best_params_ == {"nu": 2.5}  # a smooth function: the smoother kernel wins


def test_pickle_round_trip_predicts_the_same(fitted):
    # scikit-learn's tools pickle estimators to run folds in parallel (joblib); the project
    # stores surrogates without pickle (sur.save), which this does not change
    X_test = _X(20, seed=11)
    again = pickle.loads(pickle.dumps(fitted))
    np.testing.assert_array_equal(again.predict(X_test), fitted.predict(X_test))


# ---------------------------------------------------------------------- predict, sample_y


def test_predict_shapes_and_covariance_diagonal(rough):
    X_test = _X(40, seed=12)
    mean, std = rough.predict(X_test, return_std=True)
    mean_c, cov = rough.predict(X_test, return_cov=True)
    assert mean.shape == std.shape == (40,) and cov.shape == (40, 40)
    np.testing.assert_array_equal(mean_c, mean)
    np.testing.assert_array_equal(rough.predict(X_test), mean)
    np.testing.assert_allclose(cov, cov.T, rtol=1e-12)  # v^T v in two orders: rounding
    # two algorithms for one variance (a triangular product; the joint covariance): rounding
    np.testing.assert_allclose(np.diag(cov), std**2, rtol=1e-10)
    with pytest.raises(RuntimeError, match="At most one of return_std or return_cov"):
        rough.predict(X_test, return_std=True, return_cov=True)


def test_log_target_covariance_is_the_log_normal_one(rough):
    # the latent joint covariance by scikit-learn (the twin on log y, white noise included as
    # in return_cov), mapped to natural units by Cov(exp u, exp v) = m_u m_v (exp(C_uv) - 1)
    X_test = _X(30, seed=13)
    mean, cov = rough.predict(X_test, return_cov=True)
    _, latent = sklearn_twin(rough).predict(X_test, return_cov=True)
    expected = np.outer(mean, mean) * np.expm1(latent)
    # rounding of two algorithms at cond 3e4 (the fixture), relative to the largest entry
    np.testing.assert_allclose(cov, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())


def test_sample_y_shape_seed_and_errors(fitted):
    X_test = _X(15, seed=14)
    draws = fitted.sample_y(X_test, 4, random_state=5)
    assert draws.shape == (15, 4) and np.all(draws > 0)  # log target: log-normal
    np.testing.assert_array_equal(draws, fitted.sample_y(X_test, 4, random_state=5))
    assert not np.array_equal(draws, fitted.sample_y(X_test, 4, random_state=6))
    assert fitted.sample_y(X_test).shape == (15, 1)  # scikit-learn's defaults: 1, seed 0
    with pytest.raises(TypeError, match="random_state must be an integer seed"):
        fitted.sample_y(X_test, 2, random_state=np.random.RandomState(0))
    with pytest.raises(TypeError, match="random_state must be an integer seed"):
        fitted.sample_y(X_test, 2, random_state=None)
    with pytest.raises(ValueError, match="random_state must be an integer seed >= 0, got -1"):
        fitted.sample_y(X_test, 2, random_state=-1)


def test_fitted_attributes_in_scikit_learn_terms(fitted):
    s = fitted.surrogate_
    np.testing.assert_array_equal(fitted.X_train_, s.x_train)
    np.testing.assert_array_equal(fitted.y_train_, s.y_train)
    assert fitted.log_marginal_likelihood_value_ == s.log_marginal_likelihood
    assert fitted.variance_scale_ == s.variance_scale
    params = fitted.kernel_.get_params()
    assert params["k1__k1__constant_value"] == s.kernel_signal_variance
    assert params["k2__noise_level"] == s.kernel_noise_variance
    ranges = np.array([hi - lo for lo, hi in PAIRS])
    np.testing.assert_array_equal(params["k1__k2__length_scale"], np.exp(s.theta[1:-1]) * ranges)


# ------------------------------------------------------------------ parameters and errors


def test_parameters_are_stored_as_given_and_checked_in_fit():
    bounds = [[0.0, 2.0], [-1.0, 1.0], [10.0, 20.0]]
    gp = SurrogateRegressor(bounds=bounds, nu=7, log_target="yes", out_of_bounds="never")
    assert gp.get_params()["bounds"] is bounds and gp.nu == 7  # nothing checked yet
    X = _X(12, seed=15)
    y = _smooth(X)
    with pytest.raises(ValueError, match="log_target must be False, True or 'auto', got 'yes'"):
        gp.fit(X, y)
    gp.set_params(log_target=False)
    with pytest.raises(ValueError, match="out_of_bounds must be one of"):
        gp.fit(X, y)
    gp.set_params(out_of_bounds="raise")
    with pytest.raises(ValueError, match="nu must be one of"):
        gp.fit(X, y)
    gp.set_params(nu=2.5, bounds=[(0.0, 2.0)])
    with pytest.raises(ValueError, match=r"one \(low, high\) pair per feature, shape \(3, 2\)"):
        gp.fit(X, y)
    gp.set_params(bounds=[(0.0, 1.0), (-1.0, 1.0), (10.0, 20.0)])
    with pytest.raises(ValueError, match=r"input 'x0' .* outside the surrogate's bounds"):
        gp.fit(X, y)
    with pytest.raises(ValueError, match="1 sample"):
        gp.fit(X[:1], y[:1])
    with pytest.raises(ValueError, match="y should be a 1d array"):
        gp.fit(X, np.column_stack([y, y]))
    with pytest.raises(NotFittedError):
        gp.predict(X)


def test_out_of_bounds_raise_names_the_input():
    X = _X(20, seed=16)
    gp = SurrogateRegressor(n_starts=1, bounds=PAIRS, out_of_bounds="raise").fit(X, _smooth(X))
    outside = X[:3].copy()
    outside[1, 2] = 25.0
    for call in (gp.predict, gp.sample_y):
        with pytest.raises(ValueError, match=r"input 'x2' = 25\.0 .*out_of_bounds=\"allow\""):
            call(outside)
    allowed = clone(gp).set_params(out_of_bounds="allow").fit(X, _smooth(X))
    assert np.all(np.isfinite(allowed.predict(outside)))


def test_nu_infinity_is_accepted():
    X = _X(20, seed=17)
    gp = SurrogateRegressor(n_starts=1, nu=math.inf).fit(X, _smooth(X))
    assert gp.kernel_.get_params()["k1__k2__nu"] == math.inf
