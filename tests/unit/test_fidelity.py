"""Unit tests of ipmc.analysis.fidelity: GLS, the universal-kriging predictor, posterior
realizations, storage, audit, the strip regressor and bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr
from scipy.stats import qmc

from ipmc.analysis import fidelity
from ipmc.analysis.fidelity import model as fmodel
from ipmc.analysis.surrogate.kernel import correlation
from ipmc.physics import uvlm
from ipmc.physics.material import IPMC
from ipmc.physics.wing import performance
from ipmc.seed import SPECIES
from ipmc.study.io import CorruptFileError, read_json, write_json, write_netcdf

BOUNDS = {"a": (0.0, 1.0), "b": (0.0, 1.0)}


def f_low(x):
    return np.sin(3.0 * x[:, 0]) + x[:, 1] ** 2


def regressor(inputs):
    return f_low(np.column_stack([inputs["a"], inputs["b"]]))


def _cols(x):
    return {"a": x[:, 0], "b": x[:, 1]}


def _design(n, seed):
    return qmc.LatinHypercube(d=2, rng=np.random.default_rng(seed)).random(n)


@pytest.fixture(scope="module")
def mf():
    x = _design(30, 0)
    y = 0.9 * f_low(x) - 0.2 + 0.05 * np.cos(4 * x[:, 0]) * x[:, 1]
    return fidelity.fit(_cols(x), y, f_low(x), regressor=regressor, bounds=BOUNDS, n_starts=2)


# --------------------------------------------------------------------------------------------
# GLS and the predictor against independent formulas


def test_gls_equals_the_explicit_normal_equations():
    rng = np.random.default_rng(1)
    n = 12
    A = rng.standard_normal((n, n))
    K = A @ A.T + n * np.eye(n)
    H = np.column_stack([rng.standard_normal(n), np.ones(n)])
    y = rng.standard_normal(n)
    b, cov = fidelity.gls(H, y, np.linalg.cholesky(K))
    Ki = np.linalg.inv(K)
    expected_cov = np.linalg.inv(H.T @ Ki @ H)
    # the whitened QR solution against the textbook inverse: agreement to rounding of a
    # well-conditioned 12 x 12 system
    np.testing.assert_allclose(b, expected_cov @ H.T @ Ki @ y, rtol=1e-10)
    np.testing.assert_allclose(cov, expected_cov, rtol=1e-10)


def test_gls_refuses_dependent_regressors():
    H = np.column_stack([np.full(5, 2.0), np.ones(5)])
    with pytest.raises(ValueError, match="linearly dependent"):
        fidelity.gls(H, np.arange(5.0), np.eye(5))


def _kriging_system(mf, X, f):
    """Mean and variance by the bordered kriging system [[C, H], [H^T, 0]] [w; m] = [c; h]
    (Cressie 1993, eq. 3.4.57), solved with numpy: an independent route to the predictor."""
    d = mf.delta
    s2 = d.target_std_**2

    def cov(P, Q):
        a, b = d.scaled(P) / np.exp(d.theta[1:-1]), d.scaled(Q) / np.exp(d.theta[1:-1])
        r = np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(-1))
        return s2 * d.kernel_signal_variance * correlation(r, d.nu)

    C = cov(d.x_train, d.x_train) + s2 * (d.kernel_noise_variance + 1e-10) * np.eye(d.n_train)
    H = np.column_stack([mf.f_low, np.ones(d.n_train)])
    n = d.n_train
    M = np.block([[C, H], [H.T, np.zeros((2, 2))]])
    c = cov(d.x_train, X)
    rhs = np.vstack([c, np.vstack([f, np.ones(len(f))])])
    sol = np.linalg.solve(M, rhs)
    w = sol[:n]
    mean = w.T @ mf.y_high
    prior = s2 * (d.kernel_signal_variance + d.kernel_noise_variance)
    var = prior - np.sum(sol * rhs, axis=0)
    return mean, var


def test_mean_and_variance_equal_the_bordered_kriging_system(mf):
    X = _design(40, 5)
    pred = fidelity.predict(mf, _cols(X))
    mean, var = _kriging_system(mf, X, f_low(X))
    # two exact algorithms for the same universal-kriging predictor; the bordered system is
    # worse conditioned (smooth kernel), so agreement to 1e-6 of the spread and of the variance
    np.testing.assert_allclose(pred.mean, mean, atol=1e-6 * np.std(mf.y_high))
    np.testing.assert_allclose(pred.std**2, var, rtol=1e-4, atol=1e-6 * np.max(var))


def test_the_predictor_interpolates_the_training_points(mf):
    pred = fidelity.predict(mf, _cols(mf.x_train))
    # the fitted noise is at most noise_bounds[0]-ish: interpolation to 1e-5 of the spread
    np.testing.assert_allclose(pred.mean, mf.y_high, atol=1e-5 * np.ptp(mf.y_high))


def test_mean_is_the_predictive_mean_and_low_fidelity_may_be_given(mf):
    X = _design(20, 6)
    pred = fidelity.predict(mf, _cols(X))
    np.testing.assert_allclose(mf.mean(_cols(X)), pred.mean, rtol=1e-13)
    np.testing.assert_allclose(pred.low_fidelity, f_low(X), rtol=0)
    given = fidelity.predict(mf, _cols(X), low_fidelity=f_low(X))
    np.testing.assert_array_equal(given.mean, pred.mean)
    lo, hi = pred.interval(0.9)
    assert np.all(lo < pred.mean) and np.all(pred.mean < hi)


def test_bias_reports_rho_beta_and_their_errors(mf):
    b = mf.bias()
    assert b["rho"] == mf.rho and b["beta"] == mf.beta
    assert b["rho_se"] == pytest.approx(math.sqrt(mf.coefficient_covariance[0, 0]))
    assert -1 <= b["rho_beta_correlation"] <= 1


# --------------------------------------------------------------------------------------------
# posterior realizations


def test_exact_realizations_have_the_predictive_moments(mf):
    X = _design(25, 8)
    pred = fidelity.predict(mf, _cols(X))
    paths = mf.sample(_cols(X), 4000, seed=3, method="exact")
    latent_var = pred.std**2 - mf.delta.target_std_**2 * mf.delta.kernel_noise_variance
    # 4000 draws: the sample variance is within ~2.2 % (1 sd) of the truth, the mean within
    # 1.6 % of a std; 5 sd bounds
    np.testing.assert_allclose(paths.var(axis=0), latent_var, rtol=0.12)
    assert np.max(np.abs(paths.mean(axis=0) - pred.mean) / np.sqrt(latent_var)) < 0.08


def test_pathwise_realizations_agree_with_the_exact_ones(mf):
    X = _design(25, 9)
    exact = mf.sample(_cols(X), 3000, seed=4, method="exact").var(axis=0)
    path = mf.sample(_cols(X), 3000, seed=4, method="pathwise").var(axis=0)
    # random Fourier features (2048 frequencies) carry a few % of feature error on top of the
    # ~2.6 % sampling error of each variance: the median ratio within 10 %
    assert np.median(path / exact) == pytest.approx(1.0, abs=0.1)


def test_realizations_are_reproducible_and_shaped_like_the_inputs(mf):
    X = _design(6, 10)
    inputs = {"a": X[:, 0].reshape(2, 3), "b": X[:, 1].reshape(2, 3)}
    a = mf.sample(inputs, 5, seed=11)
    b = fidelity.sample_posterior(mf, inputs, 5, seed=11)
    assert a.shape == (5, 2, 3)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, mf.sample(inputs, 5, seed=12))
    with pytest.raises(TypeError, match="n_samples must be an integer"):
        mf.sample(inputs, 2.5, seed=1)


# --------------------------------------------------------------------------------------------
# storage


def test_save_and_load_reproduce_the_surrogate_without_pickle(mf, tmp_path):
    path, meta_path = fidelity.save(mf, tmp_path / "lift.nc", audit={"note": "x"})
    assert not list(tmp_path.glob("*.pkl"))
    loaded = fidelity.load(path, regressor=regressor)
    X = _design(10, 12)
    np.testing.assert_allclose(loaded.predict(_cols(X)).mean, mf.predict(_cols(X)).mean, rtol=1e-12)
    assert loaded.rho == mf.rho and loaded.beta == mf.beta
    meta = read_json(meta_path)
    assert meta["bias"]["rho"] == mf.rho and meta["regressor"] is None
    assert meta["training_sha256"] == fidelity.training_sha256(mf)


def test_load_detects_tampering_and_a_changed_regressor(mf, tmp_path):
    path, _ = fidelity.save(mf, tmp_path / "lift.nc")
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    ds["y_high"].values[0] *= 1.001
    write_netcdf(ds, tmp_path / "bad.nc")  # sealed again: an edit that keeps the file whole
    write_json(read_json(tmp_path / "lift.json"), tmp_path / "bad.json")
    with pytest.raises(ValueError, match="sha256"):
        fidelity.load(tmp_path / "bad.nc", regressor=regressor)
    ds.to_netcdf(tmp_path / "raw.nc")  # not written through ipmc.study.io: no seal
    write_json(read_json(tmp_path / "lift.json"), tmp_path / "raw.json")
    with pytest.raises(CorruptFileError, match=r"raw\.nc"):
        fidelity.load(tmp_path / "raw.nc", regressor=regressor)
    with pytest.raises(ValueError, match="low fidelity"):
        fidelity.load(path, regressor=lambda inputs: 1.01 * regressor(inputs))
    meta = read_json(tmp_path / "lift.json")
    meta["check"]["mean"][0] *= 1 + 1e-8
    (tmp_path / "lift.json").write_text(json.dumps(meta))  # edited without a seal
    with pytest.raises(CorruptFileError, match=r"lift\.json"):
        fidelity.load(path, regressor=regressor)


# --------------------------------------------------------------------------------------------
# audit


def test_audit_scores_match_direct_computations(mf):
    X = _design(30, 13)
    y = 0.9 * f_low(X) - 0.2 + 0.05 * np.cos(4 * X[:, 0]) * X[:, 1]
    report = fidelity.audit(mf, _cols(X), y)
    assert report["n_test"] == 30 and report["n_train"] == mf.n_train
    low_rmse = np.sqrt(np.mean((f_low(X) - y) ** 2))
    assert report["low_fidelity"]["rmse"] == pytest.approx(low_rmse, rel=1e-12)
    assert report["low_fidelity"]["coverage"] is None
    mf_rmse = np.sqrt(np.mean((mf.predict(_cols(X)).mean - y) ** 2))
    assert report["multi_fidelity"]["rmse"] == pytest.approx(mf_rmse, rel=1e-12)
    lo, hi = np.array(report["test"]["lower90"]), np.array(report["test"]["upper90"])
    assert report["multi_fidelity"]["coverage"]["0.9"] == np.mean((y >= lo) & (y <= hi))
    json.dumps(report, allow_nan=False)


def test_scores_of_no_points_are_none():
    out = fidelity.scores([], [])
    assert out["n"] == 0 and out["rmse"] is None and out["coverage"] is None


# --------------------------------------------------------------------------------------------
# bad input


@pytest.mark.parametrize(
    ("change", "error", "match"),
    [
        ({"y_high": np.r_[np.nan, np.ones(9)]}, ValueError, r"y_high must be finite"),
        ({"f_low": np.ones(9)}, ValueError, r"f_low must have shape \(10,\)"),
        ({"f_low": np.ones(10)}, ValueError, r"f_low is constant"),
        ({"max_iterations": 0}, ValueError, r"max_iterations must be an integer >= 1"),
        ({"tolerance": -1.0}, ValueError, r"tolerance must be a finite number > 0"),
        ({"log_target": True}, TypeError, r"log_target is not an option"),
    ],
)
def test_bad_fit_input_is_refused(change, error, match):
    x = _design(10, 14)
    kwargs = {"y_high": f_low(x) + x[:, 0], "f_low": f_low(x), **change}
    y, f = kwargs.pop("y_high"), kwargs.pop("f_low")
    with pytest.raises(error, match=match):
        fidelity.fit(_cols(x), y, f, bounds=BOUNDS, **kwargs)


def test_too_few_points_and_a_missing_regressor_are_refused(mf):
    x = _design(fidelity.MIN_TRAIN - 1, 15)
    with pytest.raises(ValueError, match=f"at least {fidelity.MIN_TRAIN} training points"):
        fidelity.fit(_cols(x), f_low(x), f_low(x))
    bare = fmodel.rebuild(mf.name, mf.delta, mf.y_high, mf.f_low)
    with pytest.raises(ValueError, match="has no regressor: pass low_fidelity"):
        bare.predict(_cols(x))
    with pytest.raises(ValueError, match="outside the surrogate's bounds"):
        mf.predict({"a": np.array([1.5]), "b": np.array([0.5])})
    with pytest.raises(TypeError, match="MultiFidelitySurrogate"):
        fidelity.predict("lift", _cols(x))


def test_rebuild_reproduces_the_fitted_coefficients_exactly(mf):
    again = fmodel.rebuild(mf.name, mf.delta, mf.y_high, mf.f_low)
    np.testing.assert_array_equal(again.coefficients, mf.coefficients)
    assert again.log_likelihood == mf.log_likelihood


# --------------------------------------------------------------------------------------------
# the strip regressor


SPEC = {
    "name": "mc",
    "kind": "monte_carlo",
    "model": {
        "n_modes": 6,
        "n_phase": 180,
        "n_strips": 20,
        "material": {
            "density": 2000.0,
            "youngs_modulus": 4.546e8,
            "loss_factor": 0.045,
            "strain_scale": 1e-5,
            "permittivity": 3e-2,
        },
        "aero": {
            "air_density": 1.225,
            "zero_lift_angle": 0.0,
            "suction_efficiency": 0.98,
            "friction": "laminar",
            "kinematic_viscosity": 1.5e-5,
            "moment_coefficient": 0.0,
            "stall_angle_max": 13.0,
            "stall_angle_min": None,
            "crossflow_drag": 1.98,
            "exact_theodorsen": False,
            "finite_span": True,
        },
    },
}


@pytest.mark.parametrize("method", ["section75", "strip"])
def test_strip_values_are_the_solver_total_and_inviscid(method):
    inputs = {"voltage": np.array([1.0, 2.0]), "speed": np.array([3.0, 5.0])}
    wing = SPECIES["anax_parthenope_julius"]
    out, reason = fidelity.strip_values(
        inputs, SPEC, "anax_parthenope_julius", method, fixed={"pitch": 6.5}
    )
    inv, _ = fidelity.strip_values(
        inputs, SPEC, "anax_parthenope_julius", method, fixed={"pitch": 6.5}, inviscid=True
    )
    assert np.all(reason == 0)
    for i, (v, u) in enumerate(zip(inputs["voltage"], inputs["speed"], strict=True)):
        total = performance(
            wing, IPMC(), pitch=math.radians(6.5), speed=u, voltage=v, method=method
        )
        bare = uvlm.strip_inviscid(
            wing,
            IPMC(),
            pitch=math.radians(6.5),
            speed=u,
            voltage=v,
            kinematics="rigid" if method == "section75" else "elastic",
        )
        # the same solver through another path: equal to rounding
        assert out["lift"][i] == pytest.approx(float(total.lift), rel=1e-12)
        assert out["thrust"][i] == pytest.approx(float(total.thrust), rel=1e-12)
        assert inv["lift"][i] == pytest.approx(float(bare.lift), rel=1e-12)
        assert inv["thrust"][i] == pytest.approx(float(bare.thrust), rel=1e-12)


def test_the_strip_regressor_round_trips_through_json():
    r = fidelity.StripRegressor(SPEC, "sympetrum_frequens", "section75", "lift", {"pitch": 6.5})
    again = fidelity.StripRegressor.from_dict(json.loads(json.dumps(r.to_dict())))
    inputs = {"voltage": np.array([1.0, 7.0]), "speed": np.array([4.0, 200.0])}
    np.testing.assert_array_equal(r(inputs)[:1], again(inputs)[:1])
    assert np.isnan(r(inputs)[1])  # 200 m/s is outside the domain: masked, not evaluated
    with pytest.raises(ValueError, match="output must be one of"):
        fidelity.StripRegressor(SPEC, "sympetrum_frequens", "section75", "lift_n")


def test_rescaled_scales_every_std_and_keeps_the_mean():
    from ipmc.analysis.fidelity import calibrate, predict, rescaled

    rng = np.random.default_rng(4)
    x = rng.random((20, 2))
    f = np.sin(3 * x[:, 0]) + x[:, 1]
    y = 0.8 * f + 0.1 + 0.05 * np.cos(4 * x[:, 1])
    box = {"a": (0.0, 1.0), "b": (0.0, 1.0)}
    # a nugget far above the kernel's fixed JITTER (1e-10, which the scale does not touch)
    s = fidelity.fit(
        {"a": x[:, 0], "b": x[:, 1]},
        y,
        f,
        bounds=box,
        n_starts=1,
        seed=0,
        noise_bounds=(1e-4, 1e-1),
    )
    xt = {"a": rng.random(7), "b": rng.random(7)}
    ft = np.sin(3 * xt["a"]) + xt["b"]
    p0 = predict(s, xt, low_fidelity=ft)
    p1 = predict(rescaled(s, 2.5), xt, low_fidelity=ft)
    # exact algebra but for the fixed jitter (C scales by 6.25, the GLS step and the mean are
    # scale-free): JITTER / nugget <= 1e-6 relative, plus round-off amplified by cond(K)
    L = s.delta.cholesky_
    tol = 1e-6 + 10 * np.linalg.cond(L @ L.T) * np.finfo(float).eps
    np.testing.assert_allclose(p1.mean, p0.mean, rtol=tol, atol=tol * np.ptp(y))
    # the unscaled jitter moves a variance by at most ~JITTER (normalised units) through the
    # solves: relative to the smallest predictive variance there, times 10 for the solves
    var_min = float(np.min((p0.std / s.delta.target_std_) ** 2))
    np.testing.assert_allclose(p1.std, 2.5 * p0.std, rtol=tol + 10 * 1e-10 / var_min)
    _, c, z = calibrate(s)
    assert np.mean(np.abs(z) <= c * 1.6448536269514722) >= 0.9 - 1 / len(z)
