"""Unit tests of ipmc.analysis.sensitivity on analytic models (closed-form indices)."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from ipmc.analysis.sensitivity import (
    compare,
    evaluate,
    make_problem,
    morris,
    sensitivity_map,
    sobol_analyze,
    sobol_indices,
    sobol_sample,
)
from ipmc.seed import SPECIES

COEF = {"a": 1.0, "b": 2.0, "c": 0.0}
PROBLEM = make_problem({"a": (0.0, 1.0), "b": (0.0, 1.0), "c": (0.0, 1.0)})


def linear(p):
    y = sum(COEF[k] * p[k] for k in COEF)
    return {"y": y, "z": p["a"] - p["b"]}


def test_linear_additive_indices():
    # additive model, equal input variances: S1 = ST = a_i^2 / sum a^2 = 0.2, 0.8, 0
    ds = sobol_indices(linear, PROBLEM, 2**10, seed=1, targets=["y"])
    assert ds["S1"].dims == ("target", "input")
    np.testing.assert_allclose(ds["S1"].sel(target="y"), [0.2, 0.8, 0.0], atol=0.03)
    np.testing.assert_allclose(ds["ST"].sel(target="y"), [0.2, 0.8, 0.0], atol=0.03)
    assert ds["status"].sel(target="y") == "ok"
    assert ds.attrs["n_evaluations"] == 2**10 * 5
    assert ds["S1"].attrs["units"] == "1"


def test_all_targets_by_default_and_seed_reproducible():
    a = sobol_indices(linear, PROBLEM, 2**8, seed=3)
    b = sobol_indices(linear, PROBLEM, 2**8, seed=3)
    assert list(a["target"].values) == ["y", "z"]
    xr.testing.assert_identical(a, b)


def test_transform_maps_unit_cube_to_distributions():
    # normal inputs through the inverse CDF: y = a + 2 b with sd(a) = 1, sd(b) = 0.25
    # => variances 1 and 0.25: S_a = 0.8, S_b = 0.2
    def transform(u):
        return {
            "a": stats.norm.ppf(u[:, 0]),
            "b": stats.norm.ppf(u[:, 1], scale=0.25),
            "c": u[:, 2],
        }

    ds = sobol_indices(linear, PROBLEM, 2**11, seed=0, transform=transform, targets=["y"])
    # 0.04: about twice the total-index estimator's Monte-Carlo error at N = 2^11
    np.testing.assert_allclose(ds["ST"].sel(target="y"), [0.8, 0.2, 0.0], atol=0.04)


def test_second_order():
    def product(p):
        return {"y": (p["a"] - 0.5) * (p["b"] - 0.5)}

    ds = sobol_indices(product, PROBLEM, 2**10, seed=0, calc_second_order=True)
    # pure interaction: S1 = 0, S2(a, b) = 1; tolerances: the Saltelli estimators' Monte-Carlo
    # error at N = 2^10 is ~1/sqrt(N) = 0.03 for S1, about twice that for S2 (a difference of
    # two estimates)
    np.testing.assert_allclose(ds["S1"].sel(target="y"), 0.0, atol=0.05)
    assert abs(float(ds["S2"].sel(target="y", input="a", input_2="b")) - 1.0) < 0.1


def _failing(p):
    y = p["a"] + 2 * p["b"]
    return {"y": np.where(p["a"] > 0.9, np.nan, y)}


def test_nonfinite_policy_nan():
    ds = sobol_indices(_failing, PROBLEM, 2**8, seed=0)
    assert np.isnan(ds["S1"]).all() and np.isnan(ds["ST_conf"]).all()
    assert int(ds["n_nonfinite"].sel(target="y")) > 0
    assert ds["status"].sel(target="y") == "nonfinite"


def test_nonfinite_policy_drop_blocks_keeps_structure():
    ds = sobol_indices(_failing, PROBLEM, 2**10, seed=0, nonfinite="drop_blocks")
    dropped = int(ds["n_dropped_blocks"].sel(target="y"))
    # a block fails when A or B or an AB row has a > 0.9: about 1 - 0.9^2 of the blocks
    assert 0.12 * 2**10 < dropped < 0.26 * 2**10
    assert ds["status"].sel(target="y") == "dropped_blocks"
    assert np.isfinite(ds["ST"]).all()
    # conditional on a <= 0.9 the variances are 0.81/12 and 4/12: S_a ~ 0.17 (0.05: the
    # estimator's Monte-Carlo error on the ~0.8 N kept blocks, ~1/sqrt(N) = 0.03, plus margin)
    assert abs(float(ds["ST"].sel(target="y", input="a")) - 0.81 / 4.81) < 0.05


def test_constant_output_is_flagged():
    ds = sobol_indices(lambda p: {"y": np.ones_like(p["a"])}, PROBLEM, 2**6, seed=0)
    assert ds["status"].sel(target="y") == "constant"
    assert np.isnan(ds["S1"]).all()


def test_chunked_evaluation_matches():
    calls = []

    def counted(p):
        calls.append(len(p["a"]))
        return linear(p)

    a = sobol_indices(counted, PROBLEM, 2**8, seed=2)
    assert calls == [2**8 * 5]
    calls.clear()
    b = sobol_indices(counted, PROBLEM, 2**8, seed=2, chunk_size=300)
    assert max(calls) == 300 and sum(calls) == 2**8 * 5
    xr.testing.assert_allclose(a, b)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_base": 1000}, "n_base must be a power of 2"),
        ({"n_base": 1}, "n_base"),
        ({"nonfinite": "drop"}, "nonfinite"),
        ({"conf_level": 1.5}, "conf_level"),
        ({"seed": -1}, "seed"),
        ({"targets": ["nope"]}, "no target 'nope'"),
    ],
)
def test_bad_arguments(kwargs, match):
    args = {"n_base": 2**6, **kwargs}
    with pytest.raises(ValueError, match=match):
        sobol_indices(linear, PROBLEM, **args)


def test_bad_problem():
    with pytest.raises(ValueError, match="bounds of input 'a'"):
        make_problem({"a": (1.0, 0.0)})
    with pytest.raises(ValueError, match="names"):
        sobol_indices(linear, {"bounds": [[0, 1]]}, 2**4)


def test_sample_then_analyze_is_sobol_indices():
    # the two halves of sobol_indices, for outputs computed elsewhere on the same sample
    u, inputs = sobol_sample(PROBLEM, 2**8, seed=4)
    assert u.shape == (2**8 * 5, 3) and set(inputs) == {"a", "b", "c"}
    ds = sobol_analyze({"y": linear(inputs)["y"]}, PROBLEM, 2**8, seed=4)
    xr.testing.assert_identical(ds, sobol_indices(linear, PROBLEM, 2**8, seed=4, targets=["y"]))
    # y = a + 2 b, uniform inputs: S = (1, 4, 0) / 5; 0.06: ~2x the estimator's Monte-Carlo
    # error at N = 2^8 (1/sqrt(N) = 0.06 for the total index of the dominant input)
    np.testing.assert_allclose(ds["ST"].sel(target="y"), [0.2, 0.8, 0.0], atol=0.06)


def test_sobol_analyze_refuses_outputs_of_another_sample():
    with pytest.raises(ValueError, match=r"outputs\['y'\] has 100 values.*80 rows"):
        sobol_analyze({"y": np.zeros(100)}, PROBLEM, 2**4)
    with pytest.raises(TypeError, match="outputs must map"):
        sobol_analyze([np.zeros(80)], PROBLEM, 2**4)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: sobol_indices("linear", PROBLEM, 2**4), "model must be callable"),
        (lambda: sobol_indices(linear, [("a", 0.0, 1.0)], 2**4), "problem must be a dict"),
        (lambda: sobol_indices(linear, PROBLEM, 16.0), "n_base must be an integer"),
        (lambda: sobol_indices(linear, PROBLEM, 2**4, seed=1.5), "seed must be an integer"),
        (lambda: sobol_indices(linear, PROBLEM, 2**4, transform=3), "transform must be callable"),
        (lambda: morris(linear, PROBLEM, 10.0), "n_trajectories must be an integer"),
        (lambda: sensitivity_map(linear, PROBLEM, [1.0], 2**4), "grid must map"),
        (lambda: make_problem([("a", 0.0, 1.0)]), "bounds must map"),
        (lambda: evaluate(linear, np.zeros((4, 3))), "inputs must map"),
    ],
)
def test_arguments_of_the_wrong_type_raise_type_error(call, match):
    with pytest.raises(TypeError, match=match):
        call()


def test_morris_linear_exact():
    # elementary effect of a_i x_i per unit-cube step is exactly a_i (range 1): mu* = |a_i|
    ds = morris(linear, PROBLEM, 20, seed=0, targets=["y"])
    np.testing.assert_allclose(ds["mu_star"].sel(target="y"), [1.0, 2.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(ds["sigma"].sel(target="y"), 0.0, atol=1e-12)
    np.testing.assert_allclose(ds["mu_star_normalized"].sel(target="y"), [0.5, 1.0, 0.0])
    assert ds.attrs["n_evaluations"] == 20 * 4


def test_morris_drops_failed_trajectories():
    ds = morris(_failing, PROBLEM, 40, seed=0, nonfinite="drop_blocks")
    assert int(ds["n_dropped_trajectories"].sel(target="y")) > 0
    np.testing.assert_allclose(ds["mu_star"].sel(target="y"), [1.0, 2.0, 0.0], atol=1e-12)
    assert np.isnan(morris(_failing, PROBLEM, 40, seed=0)["mu_star"]).all()


def _fake(s1, conf):
    dims = ("target", "input")
    arr = np.array([s1])
    c = np.full_like(arr, conf)
    return xr.Dataset(
        {"S1": (dims, arr), "S1_conf": (dims, c), "ST": (dims, arr), "ST_conf": (dims, c)},
        coords={"target": ["y"], "input": ["a", "b"]},
    )


def test_compare_flags_disjoint_intervals_only():
    direct = _fake([0.50, 0.20], 0.02)
    surrogate = _fake([0.53, 0.30], 0.02)  # a: |0.03| <= 0.04 agrees; b: 0.10 > 0.04
    table = compare(direct, surrogate)
    assert table["disagree"].dims == ("target", "input", "index")
    assert table["disagree"].sel(input="a").values.tolist() == [[False, False]]
    assert table["disagree"].sel(input="b").values.tolist() == [[True, True]]
    assert int(table["n_disagree"].sel(target="y")) == 2
    np.testing.assert_allclose(table["difference"].sel(input="b"), -0.10)


def test_compare_rejects_mismatched_inputs():
    other = _fake([0.5, 0.2], 0.01).assign_coords(input=["a", "c"])
    with pytest.raises(ValueError, match="different inputs"):
        compare(_fake([0.5, 0.2], 0.01), other)


def test_sensitivity_map_batched_and_analytic():
    calls = []

    def model(p):
        calls.append({k: np.shape(v) for k, v in p.items()})
        # y = v * a + s * b: ST_a = v^2 / (v^2 + s^2) (equal input variances)
        return {"y": p["voltage"] * p["a"] + p["speed"] * p["b"] + 0 * p["c"]}

    volts, speeds = [1.0, 2.0, 3.0], [1.0, 4.0]
    ds = sensitivity_map(
        model, PROBLEM, {"voltage": volts, "speed": speeds}, 2**10, targets=["y"], seed=0
    )
    assert len(calls) == 1
    assert calls[0]["a"] == (2**10 * 5, 1, 1) and calls[0]["voltage"] == (1, 3, 1)
    assert ds["ST"].dims == ("target", "input", "voltage", "speed")
    assert set(ds.data_vars) == {"ST", "ST_conf", "S1", "S1_conf", "n_nonfinite", "status"}
    ds = ds.sel(target="y")
    v = np.array(volts)[:, None]
    s = np.array(speeds)[None, :]
    np.testing.assert_allclose(ds["ST"].sel(input="a"), v**2 / (v**2 + s**2), atol=0.04)
    np.testing.assert_allclose(ds["ST"].sel(input="c"), 0.0, atol=1e-12)
    assert (ds["status"] == "ok").all()


def test_sensitivity_map_rejects_grid_clash():
    with pytest.raises(ValueError, match="also uncertain inputs"):
        sensitivity_map(linear, PROBLEM, {"a": [1.0]}, 2**4)


def test_evaluate_broadcasts_scalar_outputs():
    out = evaluate(lambda p: {"k": 1.0, "y": p["a"]}, {"a": np.arange(4.0)})
    np.testing.assert_array_equal(out["k"], np.ones(4))


# --------------------------------------------------------------------------------------------
# the solver and a surrogate as model callables
# --------------------------------------------------------------------------------------------


def test_performance_model_matches_a_direct_call():
    from ipmc.analysis.sensitivity import performance_model
    from ipmc.physics.material import IPMC
    from ipmc.physics.wing import performance

    wing = SPECIES["anax_parthenope_julius"]
    y = np.array([3e8, 6e8])
    model = performance_model(wing, pitch=np.radians(6.5), speed=5.0)
    out = model({"youngs_modulus": y})
    ref = performance(wing, IPMC(youngs_modulus=y), pitch=np.radians(6.5), speed=5.0)
    np.testing.assert_allclose(out["lift"], ref.lift, rtol=1e-12)
    np.testing.assert_allclose(out["net_lift_pair"], ref.net_lift_pair, rtol=1e-12)
    # aero parameters that vary between samples
    both = model({"youngs_modulus": y, "suction_efficiency": np.array([0.5, 0.98])})
    np.testing.assert_allclose(both["thrust"][1], ref.thrust[1], rtol=1e-12)
    assert both["thrust"][0] < both["thrust"][1]
    with pytest.raises(ValueError, match="unknown model inputs"):
        model({"young": y})
    with pytest.raises(ValueError, match="neither fixed nor inputs"):
        performance_model(wing, pitch=0.1)({"youngs_modulus": y})


def test_surrogate_model_is_a_model_callable():
    from ipmc.analysis import surrogate
    from ipmc.analysis.sensitivity import surrogate_model

    rng = np.random.default_rng(0)
    x = {"a": rng.random(30), "b": rng.random(30)}
    sur = surrogate.fit(
        x, 1.0 + x["a"] + 2 * x["b"], name="y", n_starts=1, bounds={"a": (0, 1), "b": (0, 1)}
    )
    model = surrogate_model({"y": sur}, fixed={"b": 0.5})
    out = model({"a": np.array([0.2, 0.4])})
    np.testing.assert_allclose(out["y"], [2.2, 2.4], rtol=1e-2)
    prob = make_problem({"a": (0.0, 1.0), "b": (0.0, 1.0)})
    ds = sobol_indices(surrogate_model({"y": sur}), prob, 2**8, seed=0)
    np.testing.assert_allclose(ds["ST"].sel(target="y"), [0.2, 0.8], atol=0.06)


@pytest.mark.parametrize("method", ["section75", "strip"])
def test_aero_parameters_per_sample_match_scalar_calls(method):
    # partly separated flow (12 deg pitch, 5 V, 3 m/s): eta_s, Cdcf and alpha0 all matter
    from ipmc.analysis.sensitivity import performance_model
    from ipmc.physics.aero import AeroParams
    from ipmc.physics.material import IPMC
    from ipmc.physics.wing import performance

    rng = np.random.default_rng(0)
    eta, cd = rng.uniform(0.3, 1.0, 3), rng.uniform(0.5, 3.0, 3)
    a0 = np.radians(rng.uniform(-2.0, 2.0, 3))
    y = 4.5e8 * rng.uniform(0.5, 2.0, 3)
    kw = {"pitch": np.radians(12.0), "speed": 3.0, "voltage": 5.0, "method": method}
    fields = ("lift", "thrust", "power", "efficiency", "net_lift_pair")
    wing = SPECIES["sympetrum_frequens"]
    out = performance_model(wing, targets=fields, **kw)(
        {
            "suction_efficiency": eta,
            "crossflow_drag": cd,
            "zero_lift_angle": a0,
            "youngs_modulus": y,
        }
    )
    for i in range(3):
        aero = AeroParams(suction_efficiency=eta[i], crossflow_drag=cd[i], zero_lift_angle=a0[i])
        ref = performance(wing, IPMC(youngs_modulus=y[i]), aero=aero, **kw)
        assert 0.0 < float(ref.attached_fraction) < 1.0
        for f in fields:
            np.testing.assert_allclose(out[f][i], getattr(ref, f), rtol=1e-10, atol=1e-15)


# --------------------------------------------------------------------------------------------
# study entry points
# --------------------------------------------------------------------------------------------

MODEL = {
    "n_modes": 6,
    "n_phase": 32,
    "n_strips": 4,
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
}
SPEC = {
    "kind": "monte_carlo",
    "model": MODEL,
    "parameters": {
        "youngs_modulus": {"distribution": "lognormal", "mean": 1.0, "cov": 0.1, "relative": True},
        "thickness": {"distribution": "normal", "mean": 1.0, "cov": 0.05, "relative": True},
        "suction_efficiency": {
            "distribution": "uniform",
            "lower": 0.5,
            "upper": 1.0,
            "relative": False,
        },
    },
}
SETTINGS = {
    "method": "section75",
    "targets": ["lift", "thrust"],
    "operating_point": {"voltage": 1.0, "pitch": 6.5, "speed": {"sympetrum_frequens": 4.0}},
    "sobol": {
        "n_base": 64,
        "n_base_surrogate": 64,
        "n_bootstrap": 20,
        "conf_level": 0.95,
        "seed": 1,
        "nonfinite": "nan",
    },
    "morris": {"n_trajectories": 8, "num_levels": 4},
    "maps": {"n_base": 32, "voltage": {"values": [1.0, 5.0]}, "speed": {"values": [2.0, 4.0, 6.0]}},
}


def test_study_problem_uses_the_design_marginals():
    from ipmc.stages.sensitivity import study_problem
    from ipmc.study.experiments import marginal

    problem, transform = study_problem(SPEC, "sympetrum_frequens")
    assert problem["names"] == list(SPEC["parameters"])
    u = np.array([[0.1, 0.5, 0.9]])
    x = transform(u)
    ym = marginal(SPEC["parameters"]["youngs_modulus"]).ppf(0.1) * 4.546e8
    assert x["youngs_modulus"][0] == pytest.approx(ym)
    assert x["thickness"][0] == pytest.approx(SPECIES["sympetrum_frequens"].thickness)
    assert x["suction_efficiency"][0] == pytest.approx(0.95)
    with pytest.raises(ValueError, match="monte_carlo"):
        study_problem({"kind": "operating_grid"}, "sympetrum_frequens")


def test_sobol_and_map_studies_layout():
    from ipmc.stages.sensitivity import map_study, sobol_study

    ds = sobol_study(SPEC, "sympetrum_frequens", SETTINGS)
    assert ds["ST"].dims == ("target", "input")
    assert list(ds["target"].values) == ["lift", "thrust"]
    assert "morris_mu_star" in ds and "surrogate" not in ds
    assert ds.attrs["speed"] == 4.0 and "youngs_modulus" in ds.attrs["input_distributions"]
    maps = map_study(SPEC, "sympetrum_frequens", SETTINGS)
    assert maps["ST"].dims == ("target", "input", "voltage", "speed")
    assert maps["ST"].shape == (2, 3, 2, 3) and maps["speed"].attrs["units"] == "m s-1"
    assert maps.attrs["target"] == "lift"
