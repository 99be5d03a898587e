"""Unit tests of the posterior Sobol analysis (ipmc.analysis.sensitivity: estimators, posterior,
predictivity, agreement) against independent references: SALib's ``analyze`` on the same
sample (its estimators and its bootstrap resamples, ``keep_resamples=True``), scikit-learn's
``r2_score``, closed forms, and hand-made cases.

Tolerance 1e-12 against SALib: the estimators are the same arithmetic on standardised outputs
of order 1, summed in another order (a matrix product instead of ``np.mean``), so they differ
by rounding only (measured 2e-16 to 5e-16).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr
from SALib.analyze import sobol as salib_sobol
from sklearn.metrics import r2_score

from ipmc.analysis import surrogate as sur
from ipmc.analysis.sensitivity import (
    AGREEMENT_CODES,
    SurrogatePosterior,
    agreement,
    bootstrap_counts,
    choose_source,
    gate,
    make_problem,
    posterior_sobol,
    predictivity,
    q2,
    resolution_bounds,
    saltelli_indices,
    sobol_sample,
)

ROUNDING = 1e-12  # see the module docstring
NAMES = ("a", "b", "c")
PROBLEM = make_problem({n: (-1.0, 1.0) for n in NAMES})


def _ishigami_like(x, shift=0.0, scale=1.0):
    return scale * (np.sin(3 * x["a"]) + 2.0 * x["b"] ** 2 + 0.5 * x["c"] ** 4 * x["a"]) + shift


def _salib(y, n_base, seed, n_bootstrap=30):
    unit = {"num_vars": 3, "names": list(NAMES), "bounds": [[0.0, 1.0]] * 3}
    return salib_sobol.analyze(
        unit, y, calc_second_order=False, num_resamples=n_bootstrap, seed=seed,
        keep_resamples=True,
    )  # fmt: skip


@pytest.mark.parametrize("seed", [1, 5])
def test_estimators_match_salib_on_the_same_sample(seed):
    n_base = 128
    _, x = sobol_sample(PROBLEM, n_base, seed=seed)
    ys = np.stack([_ishigami_like(x), _ishigami_like(x, 3.0, 0.5), x["a"] + x["b"] * x["c"]])
    counts = bootstrap_counts(n_base, 30, seed + 10)
    est = saltelli_indices(ys, 3, counts)
    assert est["S1"].shape == (3, 3) and est["S1_boot"].shape == (30, 3, 3)
    for k, y in enumerate(ys):
        ref = _salib(y, n_base, seed + 10)
        for key in ("S1", "ST"):
            np.testing.assert_allclose(est[key][k], ref[key], rtol=0, atol=ROUNDING)
            boot = ref[f"{key}_conf_all"]  # (B, D): SALib's value on each resample
            np.testing.assert_allclose(est[f"{key}_boot"][:, k], boot, rtol=0, atol=ROUNDING)
            z = 1.959963984540054  # the normal 97.5 % quantile SALib uses at conf_level 0.95
            conf = z * est[f"{key}_boot"][:, k].std(axis=0, ddof=1)
            np.testing.assert_allclose(conf, ref[f"{key}_conf"], rtol=0, atol=ROUNDING)


def test_bootstrap_counts_are_salibs_resamples():
    r = np.random.default_rng(4).integers(50, size=(50, 7))  # SALib's draw, column = resample
    counts = bootstrap_counts(50, 7, 4)
    assert counts.shape == (7, 50)
    for b in range(7):
        np.testing.assert_array_equal(counts[b], np.bincount(r[:, b], minlength=50))
    np.testing.assert_array_equal(counts.sum(axis=1), 50)


def test_saltelli_indices_rejects_a_sample_of_another_size():
    with pytest.raises(ValueError, match="Saltelli sample of 3 inputs"):
        saltelli_indices(np.ones(51), 3)
    with pytest.raises(ValueError, match="counts must have shape"):
        saltelli_indices(np.arange(50.0), 3, np.ones((4, 9)))


class FakePosterior:
    """Realizations ``y_k = f + c_k g`` with ``c_k`` drawn from the seed; records the calls."""

    def __init__(self, spread=0.3):
        self.spread = spread
        self.calls = []

    def mean(self, inputs):
        return _ishigami_like(inputs)

    def sample(self, inputs, n_samples, seed):
        self.calls.append((n_samples, seed))
        c = self.spread * np.random.default_rng(seed).standard_normal(n_samples)
        g = inputs["c"] ** 2 + inputs["a"] * inputs["b"]
        return self.mean(inputs)[None, :] + c[:, None] * g[None, :]


def test_posterior_sobol_is_salib_per_realization():
    # expected statistics built from SALib's own analysis of every realization
    n_base, n_boot, seed, level = 64, 30, 3, 0.9
    fake = FakePosterior()
    ds = posterior_sobol(
        fake, PROBLEM, n_base, n_realizations=7, n_bootstrap=n_boot, conf_level=level,
        seed=seed, sample_seed=20, group_size=3,
    )  # fmt: skip
    assert fake.calls == [(3, 20), (3, 21), (1, 22)]  # groups and their seeds
    assert ds.attrs["group_sizes"] == "3 3 1"
    _, x = sobol_sample(PROBLEM, n_base, seed=seed)
    ys = np.concatenate([FakePosterior().sample(x, n, 20 + g) for g, n in enumerate((3, 3, 1))])
    refs = [_salib(y, n_base, seed + 1, n_boot) for y in ys]  # the bootstrap seed is seed + 1
    point = _salib(fake.mean(x), n_base, seed + 1, n_boot)
    for j, key in enumerate(("S1", "ST")):
        full = np.array([r[key] for r in refs])  # (K, D)
        boot = np.array([r[f"{key}_conf_all"] for r in refs])  # (K, B, D)
        pooled = boot.reshape(-1, 3)
        got = ds.isel(index=j)
        assert str(ds["index"].values[j]) == key
        expected = {
            "mean": full.mean(axis=0),
            "lower": np.quantile(pooled, 0.05, axis=0),
            "upper": np.quantile(pooled, 0.95, axis=0),
            "var_gp": boot.mean(axis=1).var(axis=0, ddof=1),
            "var_mc": boot.var(axis=1, ddof=1).mean(axis=0),
            "point": point[key],
        }
        for var, value in expected.items():
            np.testing.assert_allclose(got[var].values, value, rtol=0, atol=ROUNDING, err_msg=var)
    assert str(ds["status"].values) == "ok" and ds["mean"].dims == ("input", "index")


def test_identical_realizations_have_no_gp_variance():
    ds = posterior_sobol(FakePosterior(spread=0.0), PROBLEM, 64, n_realizations=4, n_bootstrap=20)
    assert float(np.abs(ds["var_gp"]).max()) < 1e-28  # rounding of identical numbers
    np.testing.assert_allclose(ds["mean"], ds["point"], rtol=0, atol=ROUNDING)
    assert float(ds["var_mc"].min()) > 0


def test_default_groups_follow_the_memory_budget():
    from ipmc.analysis.sensitivity import GROUP_BUDGET

    fake = FakePosterior()
    posterior_sobol(fake, PROBLEM, 64, n_realizations=5, n_bootstrap=10)
    assert fake.calls == [(5, 0)]  # 64 x 5 rows x 48 bytes x 5 is far below GROUP_BUDGET
    assert GROUP_BUDGET // (48 * 64 * 5) >= 5


def test_posterior_sobol_flags_nonfinite_realizations():
    class Bad(FakePosterior):
        def sample(self, inputs, n_samples, seed):
            out = super().sample(inputs, n_samples, seed)
            out[0, 3] = np.nan
            return out

    ds = posterior_sobol(Bad(), PROBLEM, 32, n_realizations=3, n_bootstrap=10)
    assert str(ds["status"].values) == "nonfinite"
    assert bool(ds["mean"].isnull().all()) and bool(ds["lower"].isnull().all())


def test_posterior_sobol_refuses_what_is_not_a_posterior():
    with pytest.raises(TypeError, match="mean\\(inputs\\) and sample"):
        posterior_sobol(object(), PROBLEM, 32)

    class Short(FakePosterior):
        def mean(self, inputs):
            return np.zeros(3)

    with pytest.raises(ValueError, match=r"posterior\.mean returned shape"):
        posterior_sobol(Short(), PROBLEM, 32)
    with pytest.raises(ValueError, match="n_realizations"):
        posterior_sobol(FakePosterior(), PROBLEM, 32, n_realizations=1)


# -- predictivity -------------------------------------------------------------------------------


def test_q2_is_the_coefficient_of_determination():
    rng = np.random.default_rng(0)
    y = rng.normal(size=50)
    pred = y + 0.3 * rng.normal(size=50)
    assert q2(y, pred) == pytest.approx(r2_score(y, pred), abs=1e-14)  # same formula, rounding
    assert q2(y, y) == 1.0
    assert q2(y, np.full(50, y.mean())) == pytest.approx(0.0, abs=1e-14)
    assert math.isnan(q2(np.ones(4), np.arange(4.0)))
    with pytest.raises(ValueError, match="same size"):
        q2(y, pred[:-1])
    with pytest.raises(ValueError, match="finite"):
        q2(np.array([1.0, np.nan]), np.array([1.0, 2.0]))


def test_predictivity_of_a_known_posterior():
    # mean = truth + bias, realizations mean + sigma z: Q^2 = 1 - bias^2 / var(y) exactly and
    # the ratio sigma^2 / var(y) up to the sampling error of the variances: relative standard
    # error sqrt(2 / (n_samples - 1)) per point, averaged over 200 independent points: 0.5 %;
    # the tolerance is 5 of them.
    rng = np.random.default_rng(1)
    x = {"a": rng.random(200)}
    y = np.sin(6 * x["a"])
    bias, sigma = 0.05, 0.1

    class Known:
        def mean(self, inputs):
            return np.sin(6 * inputs["a"]) + bias

        def sample(self, inputs, n_samples, seed):
            z = np.random.default_rng(seed).standard_normal((n_samples, inputs["a"].size))
            return self.mean(inputs) + sigma * z

    out = predictivity(Known(), x, y, n_samples=400, seed=2)
    assert out["q2"] == pytest.approx(1.0 - bias**2 / np.var(y), abs=1e-12)
    assert out["variance_ratio"] == pytest.approx(sigma**2 / np.var(y), rel=0.025)
    assert out["rmse"] == pytest.approx(bias, rel=1e-12) and out["n_points"] == 200


def test_gate_and_its_reasons():
    ok, why = gate(0.95, 0.9, 256)
    assert ok and "0.95 >= 0.9" in why and "256" in why
    ok, why = gate(0.4, 0.9, 256)
    assert not ok and "0.4 < 0.9" in why and "60 %" in why
    ok, why = gate(math.nan, 0.9, 256)
    assert not ok and "no Q²" in why


def test_choose_source():
    assert choose_source({"global": 0.3, "local": 0.99}, "auto")[0] == "local"
    assert choose_source({"global": 0.99, "local": 0.3}, "auto")[0] == "global"
    assert choose_source({"global": 0.9, "local": 0.9}, "auto")[0] == "global"  # tie
    assert choose_source({"local": 0.5}, "auto") == (
        "local",
        "auto: only the local surrogate is available (Q² 0.5)",
    )
    assert choose_source({"global": 0.3, "local": 0.99}, "global")[0] == "global"
    source, why = choose_source({"global": math.nan, "local": 0.9}, "global")
    assert source is None and "no global surrogate" in why
    assert choose_source({}, "auto")[0] is None
    with pytest.raises(ValueError, match="mode"):
        choose_source({}, "best")
    with pytest.raises(ValueError, match="keys"):
        choose_source({"other": 1.0}, "auto")


# -- agreement ----------------------------------------------------------------------------------


def _tables(direct, conf, lower, upper, point):
    dims = ("target", "input")
    d = xr.Dataset(
        {
            k: (dims, np.array([v]))
            for k, v in (("S1", direct), ("S1_conf", conf), ("ST", direct), ("ST_conf", conf))
        },
        coords={"target": ["y"], "input": [f"i{j}" for j in range(len(direct))]},
    )
    p = xr.Dataset(
        {
            k: (("target", "input", "index"), np.repeat(np.array([v])[..., None], 2, axis=-1))
            for k, v in (("lower", lower), ("upper", upper), ("point", point))
        },
        coords={"target": ["y"], "input": d["input"].values, "index": ["S1", "ST"]},
    )
    return d, p


def test_agreement_codes():
    # i0 inside; i1 overlap; i2 within the resolution bound; i3 above it; i4 below; i5 NaN
    r = 0.01  # bounds of [0.5, 0.6]: ((0.7071 * 0.9 - 0.1)^2, (0.7746 * 1.1 + 0.1)^2)
    direct = [0.55, 0.63, 0.75, 0.95, 0.10, np.nan]
    conf = [0.01, 0.05, 0.01, 0.01, 0.01, 0.01]
    d, p = _tables(direct, conf, [0.5] * 6, [0.6] * 6, [0.55] * 6)
    table = agreement(d, p, xr.DataArray([r], dims="target", coords={"target": ["y"]}))
    codes = table["agreement"].sel(index="ST").values[0].tolist()
    assert codes == ["inside", "overlap", "within_resolution", "solver_above", "solver_below",
                     "not_comparable"]  # fmt: skip
    assert table["agree"].sel(index="S1").values[0].tolist() == [True, True] + [False] * 4
    assert int(table["n_agree"].sel(target="y")) == 4
    assert int(table["n_inside"].sel(target="y")) == 2
    assert set(codes) <= set(AGREEMENT_CODES)
    # without a resolution the third one is a plain disagreement
    plain = agreement(d, p)["agreement"].sel(index="ST").values[0, 2]
    assert plain == "solver_above"


def test_resolution_bounds_by_hand():
    lo, hi = resolution_bounds(0.25, 0.36, 0.04)  # sqrt: 0.5, 0.6, 0.2
    assert lo == pytest.approx((0.5 * 0.8 - 0.2) ** 2, abs=1e-15)
    assert hi == pytest.approx((0.6 * 1.2 + 0.2) ** 2, abs=1e-15)
    lo, hi = resolution_bounds(-0.01, 0.0, 0.09)  # negative estimates count as 0
    assert lo == 0.0 and hi == pytest.approx(0.09, abs=1e-15)
    np.testing.assert_allclose(resolution_bounds(0.3, 0.4, 0.0), (0.3, 0.4), rtol=1e-15)


# -- the GP adapter -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def gp():
    rng = np.random.default_rng(0)
    x = {"a": rng.uniform(0.1, 0.9, 30), "v": rng.uniform(1.0, 3.0, 30)}
    return sur.fit(
        x, np.exp(x["a"]) * x["v"], name="y", n_starts=1, bounds={"a": (0.1, 0.9), "v": (1, 3)}
    )


def test_surrogate_posterior_is_the_gp_at_clipped_points(gp):
    post = SurrogatePosterior(gp, fixed={"v": 2.0})
    x = {"a": np.array([0.0, 0.5, 1.0])}
    clipped = {"a": np.array([0.1, 0.5, 0.9]), "v": np.full(3, 2.0)}
    np.testing.assert_array_equal(post.mean(x), sur.predict_mean(gp, clipped))
    np.testing.assert_array_equal(
        post.sample(x, 4, seed=3), sur.sample_posterior(gp, clipped, 4, seed=3)
    )
    assert post.n_outside(x) == 2


def test_surrogate_posterior_refuses_bad_arguments(gp):
    with pytest.raises(TypeError, match="Surrogate"):
        SurrogatePosterior("not a GP")
    with pytest.raises(ValueError, match="v = 5 lies outside"):
        SurrogatePosterior(gp, fixed={"v": 5.0})
    with pytest.raises(ValueError, match="method"):
        SurrogatePosterior(gp, method="fast")
