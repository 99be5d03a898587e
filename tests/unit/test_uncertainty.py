"""Unit tests of ipmc.analysis.uncertainty (hand-computed statistics, laziness, validation)."""

from __future__ import annotations

import math

import dask.array as da
import numpy as np
import pytest
import xarray as xr

from ipmc.analysis.uncertainty import (
    QUANTILES,
    analyze_monte_carlo,
    convergence,
    default_checkpoints,
    p_positive_names,
    probability_positive,
    quantile_label,
    summarize,
)


def _cube(n=64, seed=0):
    rng = np.random.default_rng(seed)
    y = rng.normal(1.0, 0.1, (n, 2, 3))
    return xr.Dataset(
        {
            "lift": (("sample", "voltage", "speed"), y, {"units": "N", "long_name": "lift"}),
            "net_lift_pair": (("sample", "voltage", "speed"), y - 1.0, {"units": "N"}),
            "label": ("voltage", ["low", "high"]),
        },
        coords={"voltage": [1.0, 5.0], "speed": [2.0, 3.0, 4.0]},
        attrs={"title": "mc", "seed": 7},
    )


def test_summarize_values_and_layout():
    cube = _cube()
    s = summarize(cube)
    assert set(s.data_vars) == {"lift", "lift_n_valid", "net_lift_pair", "net_lift_pair_n_valid"}
    assert list(s["statistic"].values) == ["mean", "std", "sem", "q05", "q50", "q95"]
    assert s["lift"].dims == ("statistic", "voltage", "speed")
    assert s["lift"].attrs["units"] == "N"
    y = cube["lift"].values
    np.testing.assert_allclose(s["lift"].sel(statistic="mean"), y.mean(0))
    np.testing.assert_allclose(s["lift"].sel(statistic="std"), y.std(0, ddof=1))
    np.testing.assert_allclose(s["lift"].sel(statistic="q95"), np.quantile(y, 0.95, axis=0))
    np.testing.assert_allclose(
        s["lift"].sel(statistic="sem"), y.std(0, ddof=1) / math.sqrt(y.shape[0])
    )


def test_nonfinite_samples_are_excluded_and_counted():
    cube = _cube()
    cube["lift"][0:5, 0, 0] = np.nan
    cube["lift"][5, 0, 0] = np.inf
    s = summarize(cube, variables=["lift"])
    assert int(s["lift_n_valid"][0, 0]) == 58 and int(s["lift_n_valid"][1, 1]) == 64
    np.testing.assert_allclose(float(s["lift"][0, 0, 0]), cube["lift"].values[6:, 0, 0].mean())


def test_lazy_on_dask_with_chunked_samples():
    cube = _cube(n=256)
    lazy = cube.chunk({"sample": 32, "speed": 1})
    s = summarize(lazy)
    assert isinstance(s["lift"].data, da.Array)
    xr.testing.assert_allclose(s.compute(), summarize(cube))


def test_probability_positive_wilson_by_hand():
    x = xr.DataArray(np.r_[np.ones(50), -np.ones(50)], dims="sample")
    p = probability_positive(x)
    # Wilson 95 %, n = 100, k = 50: 0.5 -+ 0.0962 (z = 1.95996)
    z = 1.959963984540054
    half = z / (1 + z**2 / 100) * math.sqrt(0.25 / 100 + z**2 / 4e4)
    assert float(p["p"]) == 0.5
    np.testing.assert_allclose([float(p["lower"]), float(p["upper"])], [0.5 - half, 0.5 + half])
    assert int(p["n_valid"]) == 100 and int(p["n_positive"]) == 50


def test_probability_positive_extremes():
    x = xr.DataArray(-np.ones(10), dims="sample")
    w = probability_positive(x)
    assert float(w["lower"]) == 0.0 and 0.0 < float(w["upper"]) < 0.35
    cp = probability_positive(x, method="clopper_pearson")
    # Clopper-Pearson, k = 0: upper = 1 - (alpha/2)^(1/n)
    np.testing.assert_allclose(float(cp["upper"]), 1 - 0.025 ** (1 / 10))
    assert float(cp["lower"]) == 0.0
    allnan = probability_positive(xr.DataArray(np.full(4, np.nan), dims="sample"))
    assert np.isnan(float(allnan["p"])) and int(allnan["n_valid"]) == 0


@pytest.mark.parametrize("n", [7, 10, 48, 100, 4096])
def test_wilson_interval_contains_its_estimate_at_zero_and_one(n):
    # at k = 0 the Wilson bound centre - half is 0 only to rounding (6.9e-18 at n = 48 before the
    # fix): the estimate p = 0 must not lie outside its own interval, nor p = 1 at k = n
    none = probability_positive(xr.DataArray(-np.ones(n), dims="sample"))
    assert float(none["p"]) == 0.0 == float(none["lower"])
    every = probability_positive(xr.DataArray(np.ones(n), dims="sample"))
    assert float(every["p"]) == 1.0 == float(every["upper"])


def test_convergence_running_stats_and_rule():
    y = np.r_[np.full(32, 10.0), np.linspace(9.0, 11.0, 96)]
    x = xr.DataArray(y, dims="sample")
    c = convergence(x, checkpoints=[2, 16, 32, 64, 128], tol=0.01)
    for n in (16, 64, 128):
        np.testing.assert_allclose(float(c["running_mean"].sel(n=n)), y[:n].mean())
        np.testing.assert_allclose(
            float(c["running_se"].sel(n=n)), y[:n].std(ddof=1) / math.sqrt(n), atol=1e-12
        )
    # se = 0 for the first 32 (constant), then > 0 but below 1 % of 10 => holds from n = 2
    assert bool(c["converged"]) and int(c["n_converged"]) == 2
    strict = convergence(x, checkpoints=[2, 16, 32, 64, 128], tol=1e-4)
    assert not bool(strict["converged"]) and int(strict["n_converged"]) == -1


def test_convergence_first_from_which_rule_always_holds():
    # mean ~ 0 -> cov blows up, so only atol can make it converge
    y = np.tile([1.0, -1.0], 64)
    x = xr.DataArray(y, dims="sample")
    assert int(convergence(x, tol=0.05)["n_converged"]) == -1
    c = convergence(x, tol=0.05, atol=0.1)
    # se = ~1/sqrt(n) <= 0.1 from n ~ 100: the checkpoint is 128 (the full N)
    assert int(c["n_converged"]) == 128


def test_default_checkpoints():
    assert default_checkpoints(100).tolist() == [16, 32, 64, 100]
    assert default_checkpoints(64).tolist() == [16, 32, 64]


def test_convergence_bad_checkpoints():
    x = xr.DataArray(np.arange(10.0), dims="sample")
    with pytest.raises(ValueError, match="checkpoints"):
        convergence(x, checkpoints=[5, 20])
    with pytest.raises(ValueError, match="tol"):
        convergence(x, tol=-1.0)


def test_analyze_monte_carlo_contents():
    cube = _cube(n=128).chunk({"sample": 64})
    out = analyze_monte_carlo(cube, positive=("net_lift_pair", "thrust"), tol=0.05)
    assert "net_lift_pair_p_positive" in out and "thrust_p_positive" not in out
    for v in ("lift", "net_lift_pair"):
        for suffix in (
            "",
            "_n_valid",
            "_running_mean",
            "_running_se",
            "_converged",
            "_n_converged",
        ):
            assert f"{v}{suffix}" in out
    assert out["lift_running_mean"].dims == ("n", "voltage", "speed")
    assert out.attrs["title"] == "mc" and "analyze_monte_carlo" in out.attrs["history"]
    assert [str(v) for v in out["statistic"].values[3:]] == ["q05", "q50", "q95"]
    assert [quantile_label(q) for q in QUANTILES] == ["q05", "q50", "q95"]
    assert p_positive_names("net_lift_pair") == (
        "net_lift_pair_p_positive",
        "net_lift_pair_p_positive_lower",
        "net_lift_pair_p_positive_upper",
    )
    res = out.compute()
    assert (res["lift_converged"] == 1).all()  # cov ~ 0.1/1/sqrt(128) < 0.05
    p = res["net_lift_pair_p_positive"]
    assert (
        (res["net_lift_pair_p_positive_lower"] <= p) & (p <= res["net_lift_pair_p_positive_upper"])
    ).all()


def test_bad_inputs():
    with pytest.raises(ValueError, match="sample_dim 'draw'"):
        summarize(_cube(), "draw")
    with pytest.raises(ValueError, match="variable 'nope'"):
        summarize(_cube(), variables=["nope"])
    with pytest.raises(ValueError, match="method"):
        probability_positive(_cube()["lift"], method="agresti")


def test_dropped_samples_are_counted_per_point_and_in_the_attrs():
    # 5 draws at two points: the second has two invalid (NaN) draws, left out of its statistics
    values = np.array([[1.0, 2.0], [2.0, np.nan], [3.0, 4.0], [4.0, np.nan], [5.0, 6.0]])
    cube = xr.Dataset({"lift": (("sample", "speed"), values)}, coords={"speed": [1.0, 2.0]})
    out = analyze_monte_carlo(cube, variables=["lift"], positive=[])
    assert out["lift_n_valid"].values.tolist() == [5, 3]
    assert out["lift_n_dropped"].values.tolist() == [0, 2]
    assert out.attrs["n_samples"] == 5 and out.attrs["n_dropped_max"] == 2
