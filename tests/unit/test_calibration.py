"""Unit tests of ipmc.analysis.calibration on analytic models (known optimum, known diagnostics)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ipmc.analysis.calibration import (
    FitParameter,
    Target,
    calibrate,
    calibrate_joint,
    consistency_verdict,
    seed_model,
    seed_targets,
    structure_model,
)
from ipmc.seed import SPECIES

TRUE = {"a": 2.0, "b": 0.7, "c": 1.3}
PARAMS = [
    FitParameter("a", 0.1, 10.0),
    FitParameter("b", 0.1, 10.0),
    FitParameter("c", 0.0, 5.0, "linear"),
]


def toy(p):
    a, b, c = p["a"], p["b"], p["c"]
    return {"f": a * b, "g": a / b**2, "h": a + c, "k": a * np.sqrt(c) - 3.0}


def _targets(values=None, kinds=None):
    out = toy({k: np.array([v]) for k, v in TRUE.items()}) if values is None else values
    kinds = kinds or {"k": "relative"}
    return [Target(k, float(np.ravel(v)[0]), kind=kinds.get(k, "log")) for k, v in out.items()]


def test_recovers_exact_parameters_with_zero_cost():
    r = calibrate(toy, PARAMS, _targets(), n_starts=3)
    for k, v in TRUE.items():
        assert r["parameters"][k]["value"] == pytest.approx(v, rel=1e-8)
    assert r["cost"] < 1e-20 and r["success"]
    assert r["dof"] == 1 and r["rank"] == 3
    assert r["parameters"]["a"]["se_status"] == "ok"
    # k is negative at the truth (2 sqrt(1.3) - 3 < 0): the relative residual handles it
    assert r["targets"]["k"]["reported"] < 0 and r["targets"]["k"]["kind"] == "relative"
    json.dumps(r, allow_nan=False)


def test_inconsistent_targets_leave_a_residual_and_pulls_balance():
    values = {"f": 1.4, "g": 4.08, "h": 3.3, "k": 10.0}
    r = calibrate(toy, PARAMS, _targets(values), n_starts=4)
    assert r["cost"] > 1e-2
    assert math.isclose(sum(t["cost_share"] for t in r["targets"].values()), 1.0)
    # at an interior optimum the gradient vanishes: the pulls on each parameter cancel (to the
    # optimizer's ftol = 1e-10 on the cost, i.e. ~1e-5 on the gradient)
    for name, pulls in r["pulls"].items():
        if not r["parameters"][name]["at_bound"]:
            assert abs(sum(pulls.values())) < 1e-4 * max(map(abs, pulls.values()))
    assert all(math.isfinite(r["parameters"][k]["se"]) for k in TRUE)


def test_log_residual_definition():
    r = calibrate(lambda p: {"y": 2.0 * p["a"]}, [FitParameter("a", 1.0, 2.0)], [Target("y", 8.0)])
    # the best a is the upper bound 2 -> y = 4: residual log(4/8), at_bound flagged
    assert r["parameters"]["a"]["at_bound"] and r["parameters"]["a"]["value"] == pytest.approx(2)
    assert r["targets"]["y"]["residual"] == pytest.approx(math.log(0.5))
    assert r["targets"]["y"]["ratio"] == pytest.approx(0.5)
    assert any("at a bound" in n for n in r["notes"])


def test_underdetermined_gives_nan_standard_errors():
    r = calibrate(
        lambda p: {"y": p["a"] * p["b"]},
        [FitParameter("a", 0.1, 10.0), FitParameter("b", 0.1, 10.0)],
        [Target("y", 2.0)],
        n_starts=2,
    )
    assert r["cost"] < 1e-20 and r["dof"] == -1
    assert all(
        p["se"] is None and p["se_status"] == "underdetermined" for p in r["parameters"].values()
    )
    assert any("under-determined" in n for n in r["notes"])


def test_uninformed_parameter_is_not_identified():
    r = calibrate(
        lambda p: {"y": p["a"], "z": 2 * p["a"] ** 2 + 0 * p["b"], "w": p["a"]},
        [FitParameter("a", 0.1, 10.0), FitParameter("b", 0.1, 10.0)],
        [Target("y", 2.0), Target("z", 9.0), Target("w", 2.1)],
        n_starts=2,
    )
    assert r["parameters"]["b"]["se_status"] == "not_identified"
    assert r["parameters"]["a"]["se_status"] == "ok"
    assert r["rank"] == 1


def test_failed_model_region_is_penalised_not_fatal():
    def fragile(p):
        y = p["a"] ** 2
        return {"y": np.where(p["a"] > 3.0, np.nan, y)}

    r = calibrate(fragile, [FitParameter("a", 0.5, 10.0)], [Target("y", 4.0)], n_starts=4)
    assert r["parameters"]["a"]["value"] == pytest.approx(2.0, rel=1e-8)
    assert not r["targets"]["y"]["penalised"]


def test_fixed_inputs_and_initial_start():
    seen = {}

    def model(p):
        seen.update({k: np.asarray(v).shape for k, v in p.items()})
        return {"y": p["a"] * p["scale"]}

    r = calibrate(
        model, [FitParameter("a", 0.1, 10.0, initial=1.0)], [Target("y", 6.0)], fixed={"scale": 3.0}
    )
    assert r["parameters"]["a"]["value"] == pytest.approx(2.0)
    assert "scale" in seen and r["fixed"] == {"scale": 3.0}
    assert len(r["starts"]) == 8 + 1  # LHS starts + the initial point


def test_joint_shared_and_per_group_parameters():
    def make(k):
        return lambda p: {"f": p["a"] * k, "g": p["a"] * p["c"]}

    models = {"one": make(1.0), "two": make(2.0)}
    targets = {
        "one": [Target("f", 2.0), Target("g", 2.0)],
        "two": [Target("f", 4.0), Target("g", 6.0)],
    }
    params = [FitParameter("a", 0.1, 10.0), FitParameter("c", 0.1, 10.0)]
    r = calibrate_joint(models, params, targets, per_group=["c"], n_starts=3)
    assert set(r["parameters"]) == {"a", "c[one]", "c[two]"}
    assert r["parameters"]["a"]["value"] == pytest.approx(2.0)
    assert r["parameters"]["c[one]"]["value"] == pytest.approx(1.0)
    assert r["parameters"]["c[two]"]["value"] == pytest.approx(3.0)
    assert set(r["by_group"]) == {"one", "two"} and "f" in r["by_group"]["two"]
    json.dumps(r, allow_nan=False)


def test_verdict_quantifies_joint_misfit():
    # one shared k, f = k for both groups; their reported values imply k = 1 and k = 4
    def frequency(p):
        return {"frequency": p["k"]}

    models = {"x": frequency, "y": frequency}
    targets = {"x": [Target("frequency", 1.0)], "y": [Target("frequency", 4.0)]}
    joint = calibrate_joint(models, [FitParameter("k", 0.1, 10.0)], targets, n_starts=2)
    per = {
        g: calibrate(models[g], [FitParameter("k", 0.1, 10.0)], targets[g], n_starts=2)
        for g in models
    }
    v = consistency_verdict(joint, per, parameter="k")
    # log-space optimum: k = 2, ratios 2 and 0.5, factor 2 off for both
    assert v["frequency_ratio_model_over_reported"]["x"] == pytest.approx(2.0, rel=1e-6)
    assert v["frequency_ratio_model_over_reported"]["y"] == pytest.approx(0.5, rel=1e-6)
    assert v["max_factor_off"] == pytest.approx(2.0, rel=1e-6)
    assert not v["consistent_within_10pct"]
    assert "y/frequency" in v["pulls"]["k"]["up"] and "x/frequency" in v["pulls"]["k"]["down"]
    assert v["k_per_group"] == pytest.approx({"x": 1.0, "y": 4.0})
    assert v["joint_cost_minus_sum_per_group"] == pytest.approx(math.log(2) ** 2)
    json.dumps(v, allow_nan=False)


@pytest.mark.parametrize(
    ("factory", "match"),
    [
        (lambda: FitParameter("a", 0.0, 1.0), "lower must be > 0 for scale='log'"),
        (lambda: FitParameter("a", 2.0, 1.0), "lower < upper"),
        (lambda: FitParameter("a", 1.0, 2.0, "exp"), "scale"),
        (lambda: FitParameter("a", 1.0, 2.0, initial=3.0), "initial"),
        (lambda: Target("y", 0.0), "!= 0"),
        (lambda: Target("y", -1.0), "kind='relative'"),
        (lambda: Target("y", 1.0, weight=-1.0), "weight"),
    ],
)
def test_bad_specs(factory, match):
    with pytest.raises(ValueError, match=match):
        factory()


def test_bad_calls():
    p = [FitParameter("a", 0.1, 10.0)]
    with pytest.raises(ValueError, match="no output 'y'"):
        calibrate(lambda q: {"z": q["a"]}, p, [Target("y", 1.0)])
    with pytest.raises(ValueError, match="both fitted and fixed"):
        calibrate(lambda q: {"y": q["a"]}, p, [Target("y", 1.0)], fixed={"a": 1.0})
    with pytest.raises(ValueError, match="n_starts"):
        calibrate(lambda q: {"y": q["a"]}, p, [Target("y", 1.0)], n_starts=0)


def test_wrong_types_raise_type_error():
    from ipmc.study.experiments import PARAMETERS

    p = [FitParameter("a", 0.1, 10.0)]
    t = [Target("y", 1.0)]
    with pytest.raises(TypeError, match="parameters must be FitParameter objects"):
        calibrate(lambda q: {"y": q["a"]}, [PARAMETERS["density"]], t)
    with pytest.raises(TypeError, match="targets must be Target objects"):
        calibrate(lambda q: {"y": q["a"]}, p, [("y", 1.0)])
    with pytest.raises(TypeError, match="n_starts must be an integer"):
        calibrate(lambda q: {"y": q["a"]}, p, t, n_starts=2.0)
    with pytest.raises(TypeError, match="model must be callable"):
        calibrate("model", p, t)


def test_the_fit_parameter_is_not_the_study_input():
    import ipmc.analysis.calibration as calibration

    # one name, one meaning: a study input is a Domain of ipmc.study.experiments.PARAMETERS; the
    # calibration's is a FitParameter, and nothing there is called Parameter
    assert not hasattr(calibration, "Parameter")


# --------------------------------------------------------------------------------------------
# physics adapters
# --------------------------------------------------------------------------------------------


def test_refined_peak_is_exact_for_a_parabola():
    from ipmc.analysis.calibration import refined_peak

    x = np.linspace(0.0, 1.0, 11)
    y = np.stack([-((x - 0.37) ** 2) + 2.0, x])  # interior peak; increasing (edge)
    other = np.stack([3.0 * x, 3.0 * x])
    xp, yp, edge, op = refined_peak(x, y, other)
    assert xp[0] == pytest.approx(0.37) and yp[0] == pytest.approx(2.0)
    assert op[0] == pytest.approx(3 * 0.37)  # a linear curve is interpolated exactly
    assert edge.tolist() == [False, True] and xp[1] == 1.0 and yp[1] == 1.0 and op[1] == 3.0


def test_seed_targets_come_from_the_reproduction_table():
    from ipmc.physics.units import gram_force_to_newton
    from ipmc.seed import SEED_VALUES

    t = {x.name: x for x in seed_targets("aeshna_multicolor", {"frequency": 1.0})}
    seed = {(v.quantity, v.species): v.value for v in SEED_VALUES}
    assert t["frequency"].value == seed[("frequency of the peak", "aeshna_multicolor")]
    assert t["tip_deflection"].value == pytest.approx(1.12e-3)
    assert t["flapping_angle"].value == pytest.approx(math.radians(2.0))
    assert t["net_lift_pair"].value == pytest.approx(float(gram_force_to_newton(0.80)))
    assert t["net_lift_pair"].kind == "relative" and t["thrust_at_max_lift"].kind == "relative"
    assert t["max_lift"].weight == 0.0 and t["frequency"].weight == 1.0
    # default: structural targets fitted, the aerodynamic procedure's only reported
    d = {x.name: x.weight for x in seed_targets("aeshna_multicolor")}
    assert d["tip_deflection"] == 1.0 and d["thrust_at_max_lift"] == 0.0
    with pytest.raises(ValueError, match="unknown targets"):
        seed_targets("aeshna_multicolor", {"lift": 1.0})


@pytest.fixture(scope="module")
def reproduction_rows():
    from ipmc.analysis.reproduction import reproduce

    return {(r["quantity"], r["species"]): r["project"] for r in reproduce()}


@pytest.mark.parametrize("species", ["anax_parthenope_julius", "aeshna_multicolor"])
def test_seed_model_matches_the_reproduction(reproduction_rows, species):
    # same procedure, coarser sweeps + parabolic refinement: structure identical; peaks within
    # the reproduction's grid step (0.05 deg / 0.05 m/s) plus the parabola's error at the
    # stall kink (0.2 deg); forces at the same speed to 1e-3
    from ipmc.physics.units import newton_to_gram_force

    out = {k: float(v[0]) for k, v in seed_model(species)({"density": np.array([2000.0])}).items()}
    rows = reproduction_rows
    assert out["frequency"] == pytest.approx(rows[("frequency of the peak", species)], rel=1e-9)
    assert out["tip_deflection"] * 1e3 == pytest.approx(
        rows[("peak tip deflection at 1 V", species)], rel=1e-9
    )
    assert out["wing_mass"] * 1e6 == pytest.approx(rows[("wing mass", species)], rel=1e-12)
    assert math.degrees(out["pitch_of_max_lift"]) == pytest.approx(
        rows[("pitch of max lift at 3 m/s", species)], abs=0.2
    )
    assert out["speed_of_max_lift"] == pytest.approx(rows[("speed of max lift", species)], abs=0.05)
    assert float(newton_to_gram_force(out["max_lift"])) == pytest.approx(
        rows[("max lift vs speed at 6.5 deg", species)], rel=1e-3
    )
    assert out["thrust_at_max_lift"] == pytest.approx(
        rows[("thrust at the max-lift speed", species)], rel=1e-3
    )
    label = "net lift of a pair at 5 V" if species == "aeshna_multicolor" else "net lift of a pair"
    assert float(newton_to_gram_force(out["net_lift_pair"])) == pytest.approx(
        rows[(label, species)], rel=1e-3
    )


def test_seed_model_aero_parameters_per_set():

    model = seed_model("sympetrum_frequens")
    both = model({"suction_efficiency": np.array([0.5, 0.9])})
    one = model({"suction_efficiency": np.array([0.9])})
    assert both["thrust_at_max_lift"][1] == pytest.approx(one["thrust_at_max_lift"][0])
    assert both["thrust_at_max_lift"][0] < both["thrust_at_max_lift"][1]
    with pytest.raises(ValueError, match="operating conditions"):
        model({"speed": np.array([3.0])})


def test_structure_model_rejects_non_structural_inputs():

    with pytest.raises(ValueError, match="Wing/IPMC fields only"):
        structure_model(SPECIES["aeshna_multicolor"])({"suction_efficiency": np.array([0.5])})
    with pytest.raises(ValueError, match="unknown model inputs"):
        structure_model(SPECIES["aeshna_multicolor"])({"modulus": np.array([0.5])})


def test_seed_calibration_layout():
    # a tiny budget: this checks the plumbing and the output layout, not the fit
    from ipmc.analysis.calibration import DEFAULT_PARAMETERS, seed_calibration

    r = seed_calibration(["anax_parthenope_julius"], DEFAULT_PARAMETERS[:2], n_starts=1, max_nfev=3)
    per = r["per_species"]["anax_parthenope_julius"]
    assert set(per["parameters"]) == {"youngs_modulus", "loss_factor"}
    assert "frequency" in per["targets"] and per["targets"]["net_lift_pair"]["kind"] == "relative"
    assert set(per["diagnostics"]) == {
        "pitch_of_max_lift_at_sweep_edge",
        "speed_of_max_lift_at_sweep_edge",
    }
    joint = r["joint"]
    assert "verdict" in joint and "frequency_ratio_model_over_reported" in joint["verdict"]
    assert joint["setup"]["species"] == ["anax_parthenope_julius"]
    json.dumps(r, allow_nan=False)


def test_parameters_from_names():
    from ipmc.analysis.calibration import parameters_from_names

    ps = parameters_from_names(
        ["youngs_modulus", "zero_lift_angle"], {"youngs_modulus": [2e8, 2e9]}
    )
    assert [p.name for p in ps] == ["youngs_modulus", "zero_lift_angle"]
    assert (ps[0].lower, ps[0].upper, ps[0].scale) == (2e8, 2e9, "log")
    assert ps[1].scale == "linear"
    with pytest.raises(ValueError, match="unknown calibration parameters"):
        parameters_from_names(["modulus"])
    with pytest.raises(ValueError, match="not fitted"):
        parameters_from_names(["loss_factor"], {"strain_scale": [1e-6, 1e-4]})


def test_calibrated_reproduction_applies_the_fitted_material():
    from ipmc.stages.calibration import calibrated_reproduction

    def fit(y):
        return {"parameters": {"youngs_modulus": {"value": y}, "clamp_length": {"value": 0.0}}}

    result = {"joint": fit(9e8), "per_species": {"sympetrum_frequens": fit(1.2e9)}}
    out = calibrated_reproduction(result)
    assert out["applied"]["joint"] == {"youngs_modulus": 9e8}
    assert out["not_applied"]["sympetrum_frequens"] == {"clamp_length": 0.0}
    assert {r["species"] for r in out["per_species"]} == {"sympetrum_frequens"}
    f = {
        r["species"]: r["project"] for r in out["joint"] if r["quantity"] == "frequency of the peak"
    }
    # f ~ sqrt(Y): 0.9 GPa instead of 0.4546 GPa raises the frequency by ~sqrt(1.98)
    assert 1.3 < f["anax_parthenope_julius"] / 8.22 < 1.5
    json.dumps(out, allow_nan=False)
