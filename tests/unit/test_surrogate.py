"""Unit tests of :mod:`ipmc.analysis.surrogate`: small training sets, few optimiser starts,
fixed seeds. scikit-learn's GaussianProcessRegressor is the independent reference of the
likelihood, its gradient and the predictions (tests.fixtures.reference_gp): for the predictions
a drop-in one, the same calls on the project's estimator and on scikit-learn's."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import ndtri
from scipy.stats import qmc
from sklearn.gaussian_process import GaussianProcessRegressor
from threadpoolctl import threadpool_limits

from ipmc.analysis import surrogate as sur
from ipmc.analysis.surrogate import kernel
from ipmc.study.io import read_json, write_json
from tests.fixtures.reference_gp import sklearn_kernel, sklearn_twin

NAMES = ("a", "b", "c")
BOUNDS = {"a": (0.0, 2.0), "b": (-1.0, 1.0), "c": (10.0, 20.0)}


@pytest.fixture(autouse=True)
def _one_thread():
    with threadpool_limits(1):
        yield


def _points(n, seed, names=NAMES, bounds=BOUNDS):
    u = qmc.LatinHypercube(d=len(names), seed=seed).random(n)
    lo = np.array([bounds[k][0] for k in names])
    hi = np.array([bounds[k][1] for k in names])
    x = lo + u * (hi - lo)
    return {k: x[:, j] for j, k in enumerate(names)}


def _smooth(p):
    """A smooth positive test function of the three inputs."""
    return np.exp(0.6 * np.sin(1.5 * p["a"]) + 0.4 * p["b"] ** 2 + 0.03 * (p["c"] - 15.0))


@pytest.fixture(scope="module")
def fitted():
    with threadpool_limits(1):
        train = _points(60, seed=1)
        return sur.fit(train, _smooth(train), name="lift", bounds=BOUNDS, n_starts=2)


# ------------------------------------------------------------------------------- numerics


@pytest.mark.parametrize("nu", [0.5, 1.5, 2.5, math.inf])
def test_log_marginal_likelihood_and_gradient_match_sklearn(nu):
    rng = np.random.default_rng(0)
    x = rng.random((40, 3))
    y = np.sin(3 * x[:, 0]) + x[:, 1] ** 2
    y = (y - y.mean()) / y.std()
    theta = np.log([1.3, 0.3, 0.7, 2.0, 1e-4])
    reference = sklearn_kernel(theta, nu, bounds=(1e-10, 1e3))
    gp = GaussianProcessRegressor(reference, alpha=sur.JITTER, optimizer=None).fit(x, y)
    lml_ref, grad_ref = gp.log_marginal_likelihood(theta, eval_gradient=True)
    lml, grad = kernel.log_marginal_likelihood(theta, x, y, nu)
    # both are the same closed form evaluated in a different order: rounding only
    assert lml == pytest.approx(lml_ref, rel=1e-12)
    np.testing.assert_allclose(grad, grad_ref, rtol=1e-9, atol=1e-9 * np.abs(grad_ref).max())


def _matrix(points, names=NAMES):
    return np.column_stack([points[k] for k in names])


@pytest.mark.parametrize("nu", [0.5, 1.5, 2.5, math.inf])
def test_prediction_matches_sklearn(nu):
    # a target the 60 points under-resolve: a well-conditioned kernel matrix (cond <= 3e4), so
    # both algorithms agree to rounding, cond x eps ~ 1e-11 (for smooth targets see
    # test_audit_reports_numerics). The target is log(y) of a positive function, modelled
    # linearly by both: the GP that fit(..., log_target=True) builds from y, bit for bit
    train, test = _points(60, seed=1), _points(300, seed=5)
    rough = lambda p: np.sin(4 * p["a"]) * np.cos(3 * p["b"]) + 0.1 * p["c"]  # noqa: E731
    X, z, X_test = _matrix(train), np.log(rough(train)), _matrix(test)
    ours = sur.SurrogateRegressor(nu=nu, n_starts=1, bounds=list(BOUNDS.values())).fit(X, z)
    theirs = sklearn_twin(ours)  # GaussianProcessRegressor(ours.kernel_, optimizer=None, ...)
    (mean, std), (mean_ref, std_ref) = (g.predict(X_test, return_std=True) for g in (ours, theirs))
    np.testing.assert_allclose(mean, mean_ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(std, std_ref, rtol=1e-10)
    (_, cov), (_, cov_ref) = (g.predict(X_test, return_cov=True) for g in (ours, theirs))
    np.testing.assert_allclose(cov, cov_ref, rtol=1e-10, atol=1e-10 * np.abs(cov_ref).max())
    z_test = np.log(rough(test))  # R^2 from RegressorMixin on both
    assert ours.score(X_test, z_test) == pytest.approx(theirs.score(X_test, z_test), rel=1e-10)
    # the functional API is the same GP: the log target's latent moments, bit for bit
    s = sur.fit(train, rough(train), bounds=BOUNDS, n_starts=1, nu=nu, log_target=True)
    np.testing.assert_array_equal(s.theta, ours.surrogate_.theta)
    pred = sur.predict(s, test)
    np.testing.assert_array_equal(pred.latent_mean, mean)
    np.testing.assert_array_equal(pred.latent_std, std)


def test_predict_mean_is_the_mean_without_the_variance(fitted):
    x = _points(300, seed=5)
    pred = sur.predict(fitted, x)
    assert fitted.log_target
    np.testing.assert_array_equal(sur.predict_mean(fitted, x), pred.median)  # exp(latent mean)
    train = _points(30, seed=2)
    linear = sur.fit(train, _smooth(train) - 1.5, bounds=BOUNDS, n_starts=1)
    np.testing.assert_array_equal(sur.predict_mean(linear, x), sur.predict(linear, x).mean)
    grid = {"a": np.linspace(0, 2, 4)[:, None], "b": np.linspace(-1, 1, 3)[None, :], "c": 15.0}
    assert sur.predict_mean(fitted, grid).shape == (4, 3)
    with pytest.raises(ValueError, match=r"input 'a' = 3\.0 .*outside"):
        sur.predict_mean(fitted, {"a": [3.0], "b": [0.0], "c": [15.0]})
    with pytest.raises(TypeError, match="surrogate must be an ipmc"):
        sur.predict_mean(sklearn_twin(sur.SurrogateRegressor.from_surrogate(fitted)), x)


def test_audit_reports_numerics(fitted):
    # smooth target: large signal variance, cond(K) ~ 1e12; the two std algorithms then differ
    # by rounding amplified by the conditioning, which the audit measures and reports
    test = _points(50, seed=5)
    numerics = sur.audit(fitted, test, _smooth(test))["numerics"]
    gp = sklearn_twin(sur.SurrogateRegressor.from_surrogate(fitted))
    cond = np.linalg.cond(gp.kernel_(gp.X_train_) + sur.JITTER * np.eye(fitted.n_train))
    assert 1 <= numerics["condition_number_lower_bound"] <= cond * (1 + 1e-6)
    assert 0 < numerics["max_rel_std_discrepancy"] < sur.STD_DISCREPANCY_MAX


def test_prediction_does_not_depend_on_chunking(fitted):
    n = 2 * 2048 + 3  # two full chunks of ipmc.analysis.surrogate.model and a partial one
    x = _points(n, seed=6)
    whole = sur.predict(fitted, x)
    part = sur.predict(fitted, {k: v[-3:] for k, v in x.items()})
    np.testing.assert_array_equal(whole.mean[-3:], part.mean)
    np.testing.assert_array_equal(whole.std[-3:], part.std)


def test_fitted_hyperparameters_are_a_maximum(fitted):
    # the optimiser's result is at least as likely as every start it ran from
    best = max(r["log_marginal_likelihood"] for r in fitted.optimizer_runs)
    assert fitted.log_marginal_likelihood == pytest.approx(best, rel=1e-7)
    assert [r["start"] for r in fitted.optimizer_runs] == ["initial", "random"]  # n_starts=2


def _reference_lml(fitted):
    """scikit-learn's log marginal likelihood (and its gradient) of the fitted GP's training set
    as a function of the log hyperparameters ``[log c, log l_1..l_d, log noise]`` (the
    independent reference: its own kernel and Cholesky; bounds wide open)."""
    z = np.log(fitted.y_train) if fitted.log_target else np.asarray(fitted.y_train)
    kernel = sklearn_kernel(fitted.theta, fitted.nu, bounds=(1e-12, 1e12))
    gp = GaussianProcessRegressor(kernel, alpha=sur.JITTER, optimizer=None, normalize_y=True)
    return gp.fit(fitted.scaled(np.asarray(fitted.x_train)), z).log_marginal_likelihood


def test_fitted_hyperparameters_are_a_local_maximum_of_the_likelihood(fitted):
    # A maximum under the box constraints of the optimiser, checked with scikit-learn's LML:
    # (1) at a bound the gradient points out of the box, inside it theta sits at the top along
    # each axis (KKT); (2) no hyperparameters 1 % away (log step 0.01) along any axis or any of
    # 16 random feasible directions are more likely.
    lml = _reference_lml(fitted)
    theta = np.asarray(fitted.theta)
    # the same closed form evaluated in another order, with cond(K) ~ 1e12 (the audit test
    # above): rounding only, measured 1e-8 relative
    assert lml(theta) == pytest.approx(fitted.log_marginal_likelihood, rel=1e-6)
    lower = np.log([fitted.constant_bounds[0], *[fitted.length_scale_bounds[0]] * (theta.size - 2),
                    fitted.noise_bounds[0]])  # fmt: skip
    upper = np.log([fitted.constant_bounds[1], *[fitted.length_scale_bounds[1]] * (theta.size - 2),
                    fitted.noise_bounds[1]])  # fmt: skip
    at_lower, at_upper = theta <= lower + 1e-9, theta >= upper - 1e-9  # L-BFGS-B clips exactly
    inside = ~(at_lower | at_upper)
    assert inside.any()  # the length scales here: the test is not vacuous
    value, gradient = lml(theta, eval_gradient=True)
    assert np.all(gradient[at_upper] > 0) and np.all(gradient[at_lower] < 0), gradient
    # inside, the distance to the maximum along each axis, gradient / curvature (a central
    # second difference), is below 1e-3 in log space: the optimiser cannot resolve LML changes
    # below its rounding, ~2e-6 here, which leaves it within sqrt(2 x 2e-6 / curvature) <= 4e-4
    # of the maximum (curvatures 26-360 per unit log step squared, measured)
    h = 0.01
    for i in np.flatnonzero(inside):
        e = h * np.eye(theta.size)[i]
        curvature = -(lml(theta + e) - 2 * value + lml(theta - e)) / h**2
        assert curvature > 0 and abs(gradient[i]) / curvature < 1e-3, (i, gradient[i], curvature)
    directions = [sign * np.eye(theta.size)[i] for i in range(theta.size) for sign in (-1, 1)]
    rng = np.random.default_rng(0)
    directions += list(rng.normal(size=(16, theta.size)))
    for d in directions:
        d = np.where(at_lower, np.abs(d), np.where(at_upper, -np.abs(d), d))  # stay in the box
        step = theta + h * d / np.linalg.norm(d)
        # 1 % steps lower the LML by >= 5e-4 here (measured), three orders of magnitude above
        # the rounding of its evaluation (1e-8 relative of ~160)
        assert lml(step) < value, (d, lml(step) - value)


# ------------------------------------------------------------------ log target, intervals


def test_log_target_is_automatic_for_positive_targets(fitted):
    assert fitted.log_target
    train = _points(20, seed=2)
    linear = sur.fit(train, _smooth(train) - 1.5, bounds=BOUNDS, n_starts=1)
    assert not linear.log_target


def test_log_normal_moments_and_exact_quantiles(fitted):
    p = sur.predict(fitted, _points(50, seed=3))
    mu, s = p.latent_mean, p.latent_std
    np.testing.assert_allclose(p.median, np.exp(mu))
    np.testing.assert_allclose(p.mean, np.exp(mu + s**2 / 2))
    np.testing.assert_allclose(p.std, np.exp(mu + s**2 / 2) * np.sqrt(np.expm1(s**2)))
    lo, hi = p.interval(0.9)
    np.testing.assert_allclose(lo, np.exp(mu + ndtri(0.05) * s))
    np.testing.assert_allclose(hi, np.exp(mu + ndtri(0.95) * s))


@settings(max_examples=30, deadline=None)
@given(
    mu=st.floats(-5, 5),
    s=st.floats(1e-3, 2.0),
    q=st.floats(0.01, 0.99),
    log=st.booleans(),
)
def test_pit_inverts_quantile(mu, s, q, log):
    p = sur.Prediction(
        mean=np.array([0.0]),
        std=np.array([1.0]),
        median=np.array([0.0]),
        latent_mean=np.array([mu]),
        latent_std=np.array([s]),
        in_bounds=np.array([True]),
        log_target=log,
    )
    np.testing.assert_allclose(p.pit(p.quantile(q)), q, rtol=1e-9, atol=1e-12)


def test_audit_coverage_agrees_with_pit(fitted):
    test = _points(200, seed=4)
    report = sur.audit(fitted, test, _smooth(test))
    pit = np.asarray(report["pit"])
    for level in sur.COVERAGE_LEVELS:
        from_pit = np.mean(np.abs(pit - 0.5) <= level / 2)
        assert report["coverage"][str(level)] == pytest.approx(from_pit, abs=1 / len(pit))
    assert report["r2"] > 0.999
    assert report["n_test"] == 200 and len(pit) == 200
    assert set(report["flags"]) >= {
        "r2_below_min",
        "coverage_90_out_of_range",
        "length_scale_at_lower_bound",
        "length_scale_at_upper_bound",
        "std_numerically_unreliable",
    }
    json.dumps(report, allow_nan=False)  # JSON-ready


def test_audit_flags_a_poor_surrogate():
    names, bounds = ("x",), {"x": (0.0, 1.0)}
    train = {"x": np.linspace(0, 1, 6)}
    wiggly = lambda p: np.sin(25 * p["x"])  # noqa: E731 -- six points cannot resolve it
    s = sur.fit(train, wiggly(train), input_names=names, bounds=bounds, n_starts=2)
    test = {"x": np.linspace(0.01, 0.99, 200)}
    report = sur.audit(s, test, wiggly(test))
    assert report["flags"]["r2_below_min"]
    assert not report["trusted"]


def test_irrelevant_input_is_flagged_at_its_upper_length_scale_bound():
    train = _points(40, seed=7)
    y = np.sin(2 * train["a"]) + train["b"]  # ignores c
    s = sur.fit(train, y, bounds=BOUNDS, n_starts=2)
    assert s.at_bound()["length_scale_at_upper_bound"] == ["c"]
    assert s.at_bound()["length_scale_at_lower_bound"] == []


# --------------------------------------------------------------------------- bounds, errors


def test_out_of_bounds_raises_with_name_value_and_range(fitted):
    x = _points(5, seed=8)
    x["c"] = x["c"].copy()
    x["c"][2] = 25.0
    with pytest.raises(ValueError, match=r"input 'c' = 25\.0 .*outside.*\[10\.0, 20\.0\]"):
        sur.predict(fitted, x)
    p = sur.predict(fitted, x, out_of_bounds="flag")
    assert p.in_bounds.tolist() == [True, True, False, True, True]
    assert np.all(np.isfinite(p.mean))


def test_bounds_are_closed_with_rounding_tolerance(fitted):
    edge = {"a": np.array([0.0, 2.0 * (1 + 1e-13)]), "b": np.array([-1.0, 1.0]), "c": [10.0, 20.0]}
    assert sur.predict(fitted, edge).in_bounds.all()


def test_predict_broadcasts_and_ignores_extra_variables(fitted):
    grid = {
        "a": np.linspace(0, 2, 4)[:, None],
        "b": np.linspace(-1, 1, 3)[None, :],
        "c": 15.0,
        "other": "ignored",
    }
    p = sur.predict(fitted, grid)
    assert p.mean.shape == p.std.shape == p.in_bounds.shape == (4, 3)


def test_dataset_inputs_carry_units_and_broadcast():
    train = _points(30, seed=9)
    ds = xr.Dataset(
        {k: ("point", v, {"units": u}) for (k, v), u in zip(train.items(), "VKm", strict=True)}
    )
    s = sur.fit(
        ds,
        xr.DataArray(_smooth(train), name="power", attrs={"units": "W"}),
        bounds=BOUNDS,
        n_starts=1,
    )
    assert (s.name, s.target_units, s.input_units) == ("power", "W", ("V", "K", "m"))
    grid = xr.Dataset(coords={"a": [0.5, 1.0], "b": [0.0, 0.2, 0.4]}).assign(c=15.0)
    assert sur.predict(s, grid).mean.shape == (2, 3)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"nu": 2.0}, "nu must be one of"),
        ({"n_starts": 0}, "n_starts must be an integer >= 1"),
        ({"seed": -1}, "seed must be an integer >= 0"),
        ({"length_scale_bounds": (1.0, 0.1)}, "length_scale_bounds must satisfy 0 < low < high"),
        ({"bounds": {"a": (0, 2), "b": (-1, 1)}}, r"bounds must name exactly.*missing \['c'\]"),
        ({"bounds": {**BOUNDS, "a": (0.5, 2.0)}}, "input 'a' .* outside the surrogate's bounds"),
        ({"log_target": True, "shift": -2.0}, "log_target=True needs target 'y' > 0"),
        ({"input_names": ("a", "z")}, r"inputs lacks input\(s\) \['z'\]"),
    ],
)
def test_bad_fit_arguments_raise_clear_errors(kwargs, message):
    train = _points(12, seed=10)
    y = _smooth(train) + kwargs.pop("shift", 0.0)
    kwargs.setdefault("bounds", BOUNDS)
    with pytest.raises(ValueError, match=message):
        sur.fit(train, y, name="y", n_starts=kwargs.pop("n_starts", 1), **kwargs)


def test_bad_training_data_raise_clear_errors():
    train = _points(12, seed=11)
    y = _smooth(train)
    with pytest.raises(ValueError, match=r"target must have shape \(12,\)"):
        sur.fit(train, y[:-1])
    with pytest.raises(ValueError, match="input 'b' must be finite, got nan"):
        sur.fit({**train, "b": np.where(np.arange(12) == 3, np.nan, train["b"])}, y)
    with pytest.raises(ValueError, match="input 'c' is constant in the training set"):
        sur.fit({**train, "c": np.full(12, 3.0)}, y)
    with pytest.raises(ValueError, match="is constant"):
        sur.fit(train, np.ones(12))
    with pytest.raises(ValueError, match=r"must be an xarray\.Dataset or a mapping"):
        sur.fit(np.zeros((12, 3)), y)


# ------------------------------------------------------------------------ storage round trip


def test_save_load_round_trip_reproduces_predictions(fitted, tmp_path):
    test = _points(40, seed=12)
    report = sur.audit(fitted, test, _smooth(test))
    nc, js = sur.save(
        fitted,
        tmp_path / "aeshna" / "lift.nc",
        audit=report,
        check_inputs=test,
        extra_meta={"species": "aeshna"},
    )
    loaded = sur.load(nc)  # verifies the stored check predictions to 1e-10
    x = _points(100, seed=13)
    a, b = sur.predict(fitted, x), sur.predict(loaded, x)
    np.testing.assert_allclose(b.mean, a.mean, rtol=1e-12)
    np.testing.assert_allclose(b.std, a.std, rtol=1e-12)
    np.testing.assert_array_equal(loaded.theta, fitted.theta)
    assert loaded.input_names == fitted.input_names and loaded.log_target
    assert sur.training_sha256(loaded) == sur.training_sha256(fitted)

    meta = json.loads(js.read_text())
    assert meta["audit"]["r2"] == report["r2"] and meta["meta"] == {"species": "aeshna"}
    assert meta["seed"] == fitted.seed
    assert set(meta["versions"]) >= {"numpy", "scipy", "xarray"}
    assert meta["training_sha256"] == sur.training_sha256(fitted)
    with xr.open_dataset(nc) as ds:  # plain netCDF: data and hyperparameters, no pickle
        assert ds["x_train"].shape == (60, 3) and ds.attrs["format"] == sur.FORMAT
        np.testing.assert_array_equal(ds["length_scale"].values, np.exp(fitted.theta[1:-1]))


def test_load_refuses_a_surrogate_that_does_not_reproduce(fitted, tmp_path):
    nc, js = sur.save(fitted, tmp_path / "lift.nc")
    meta = read_json(js)
    meta["check"]["mean"][0] *= 1 + 1e-8
    write_json(meta, js)  # sealed again: an edit that keeps the file whole
    with pytest.raises(ValueError, match="does not reproduce the stored predictive mean"):
        sur.load(nc)
    meta["training_sha256"] = "0" * 64
    write_json(meta, js)
    with pytest.raises(ValueError, match="sha256"):
        sur.load(nc)


def test_failed_save_leaves_no_file(fitted, tmp_path):
    with pytest.raises(TypeError):
        sur.save(fitted, tmp_path / "lift.nc", extra_meta={"bad": object()})
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ValueError, match=r"path must end in \.nc"):
        sur.save(fitted, tmp_path / "lift.json")


def test_training_hash_is_canonical(fitted):
    reordered = {k: fitted.x_train[:, j] for j, k in reversed(list(enumerate(NAMES)))}
    s2 = sur.fit(reordered, fitted.y_train, bounds=BOUNDS, n_starts=1)
    assert s2.input_names == ("c", "b", "a")
    assert sur.training_sha256(s2) == sur.training_sha256(fitted)
    y = np.array(fitted.y_train)
    y[0] = np.nextafter(y[0], 2 * y[0])
    s3 = sur.fit(dict(zip(NAMES, fitted.x_train.T, strict=True)), y, bounds=BOUNDS, n_starts=1)
    assert sur.training_sha256(s3) != sur.training_sha256(fitted)


# ------------------------------------------------------------------------------- refinement


def test_select_batch_is_greedy_posterior_variance(fitted):
    cand = _points(300, seed=14)
    pick = sur.select_batch(fitted, cand, 4)
    assert len(set(pick.tolist())) == 4
    assert pick[0] == np.argmax(sur.predict(fitted, cand).latent_std)
    # the 4th pick maximises the variance after conditioning on the first three: check with
    # scikit-learn, same kernel, the three picks appended (the variance ignores the outputs)
    gp = sklearn_twin(sur.SurrogateRegressor.from_surrogate(fitted))
    xc = _matrix(cand)
    augmented = np.vstack([gp.X_train_, xc[pick[:3]]])
    ref = GaussianProcessRegressor(gp.kernel_, alpha=sur.JITTER, optimizer=None)
    ref.fit(augmented, np.zeros(len(augmented)))
    _, std = ref.predict(xc, return_std=True)
    std[pick[:3]] = -np.inf
    assert pick[3] == np.argmax(std)


def test_refine_runs_the_callback_and_records_each_round(fitted):
    calls = []

    def evaluate(points):
        calls.append(points)
        return _smooth(points)

    test = _points(100, seed=15)
    refined, history = sur.refine(
        fitted,
        _points(200, seed=16),
        evaluate,
        rounds=2,
        batch_size=5,
        test_inputs=test,
        test_target=_smooth(test),
        n_starts=1,
    )
    assert [h["round"] for h in history] == [0, 1, 2]
    assert [h["n_train"] for h in history] == [60, 65, 70]
    assert refined.n_train == 70 and len(calls) == 2
    assert all(set(c) == set(NAMES) and len(c["a"]) == 5 for c in calls)
    assert all("coverage" in h and "r2" in h for h in history)
    np.testing.assert_array_equal(refined.lower, fitted.lower)
    # the refined points are the largest-std ones: the max std over the pool falls
    assert history[2]["max_candidate_latent_std"] < history[0]["max_candidate_latent_std"]


def test_update_refuses_points_outside_the_bounds(fitted):
    with pytest.raises(ValueError, match=r"update inputs: input 'a' = 3\.0"):
        sur.update(fitted, {"a": [3.0], "b": [0.0], "c": [15.0]}, [1.0])
    with pytest.raises(ValueError, match="log space and must be > 0"):
        sur.update(fitted, {"a": [1.0], "b": [0.0], "c": [15.0]}, [-1.0])


def test_refine_leaves_out_points_the_solver_could_not_evaluate(fitted):
    def evaluate(points):
        y = _smooth(points)
        y[0] = np.nan  # e.g. a point the cube masks as a solver error
        return y

    refined, history = sur.refine(
        fitted, _points(50, seed=17), evaluate, rounds=1, batch_size=4, n_starts=1
    )
    assert refined.n_train == fitted.n_train + 3
    assert history[0]["n_failed_next"] == 1 and "r2" not in history[0]
