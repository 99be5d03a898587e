"""ipmc.analysis.design_search.robust: the Monte-Carlo inputs about a design and the statistics.

The known-probability case uses an identity of the model: the voltage enters the structure as
``d * V`` (the moment ``M_v = d c11 b h V / 2``, model.md sec. 1), and ``d`` is proportional to
``strain_scale`` (seed eq. 42), so a design with strain scale ``k`` behaves like the nominal
material at voltage ``k V`` (up to the coupling term ``kappa``, ~1e-7 of the response at
resonance). ``P(success)`` under a lognormal ``k`` is then a one-dimensional integral over
``k`` of the nominal design's success at voltage ``k V``, computed here by a midpoint rule in
probability (20000 quantiles), independently of the module's draws and material arrays.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from ipmc.analysis.design_search import robust
from ipmc.analysis.design_search.space import design_space, evaluate
from ipmc.study.experiments import sample_inputs

# the motion in vacuo (coupling="none"): the case must be informative (0.1 < P < 0.9), and in
# air (docs/model.md sec. 3.8) no design near this one is self-propelled
SPACE = design_space(n_phase=60, coupling="none")
# The Aeshna wing at 6 deg and 4.5 m/s is self-propelled and lifting only between ~5.35 V
# (thrust onset) and ~5.55 V (dynamic stall sets in; with n_phase = 60): a narrow window, so
# a 2 % scatter of the strain scale gives an informative probability.
DESIGN = {
    "length": np.array([0.040]),
    "width": np.array([0.010]),
    "thickness": np.array([3.0e-4]),
    "clamp_length": np.array([0.0]),
    "voltage": np.array([5.45]),
    "pitch": np.radians([6.0]),
    "speed": np.array([4.5]),
}


def test_inputs_follow_the_monte_carlo_mapping():
    params = {
        "length": {"distribution": "normal", "mean": 1.0, "cov": 0.01},
        "youngs_modulus": {"distribution": "lognormal", "mean": 1.0, "cov": 0.1},
        "suction_efficiency": {
            "distribution": "uniform",
            "lower": 0.5,
            "upper": 1.0,
            "relative": False,
        },
    }
    two = {k: np.concatenate([v, 1.5 * v]) for k, v in DESIGN.items()}
    values, overrides, ok = robust.uncertain_inputs(SPACE, two, params, n_samples=64, seed=3)
    draws = sample_inputs(params, 64, "sobol", 3)
    # relative geometry: the design's own value times the draw
    np.testing.assert_allclose(values["length"], np.outer(two["length"], draws["length"]))
    # relative material: the nominal times the draw, the same for every design
    np.testing.assert_allclose(overrides["youngs_modulus"][0], 4.546e8 * draws["youngs_modulus"])
    # absolute: the value itself
    np.testing.assert_allclose(overrides["suction_efficiency"][0], draws["suction_efficiency"])
    assert values["voltage"].shape == (2, 1) and ok.all()


def test_draws_outside_the_domain_are_excluded():
    params = {"thickness": {"distribution": "normal", "mean": 1.0, "cov": 0.6}}
    _, _, ok = robust.uncertain_inputs(SPACE, DESIGN, params, n_samples=256, seed=1)
    draws = sample_inputs(params, 256, "sobol", 1)["thickness"]
    np.testing.assert_array_equal(ok[0], draws > 0)  # a thickness must be > 0
    assert 0 < (~ok).sum() < 256
    ds = robust.robustness(SPACE, DESIGN, params, n_samples=256, seed=1)
    # thin draws flap further: those outside the strip theory's validity domain are excluded
    # too (the mask's own tests: test_study_validity.py)
    values, overrides, _ = robust.uncertain_inputs(SPACE, DESIGN, params, n_samples=256, seed=1)
    inside = evaluate(SPACE, values, overrides=overrides)["strip_validity"] == 0
    assert (ok & ~inside).any()  # premise: some draws leave the domain
    assert int(ds["n_valid"][0]) == int((ok & inside).sum())


def test_probability_of_success_matches_the_integral_over_the_strain_scale():
    params = {"strain_scale": {"distribution": "lognormal", "mean": 1.0, "cov": 0.02}}
    n = 4096
    ds = robust.robustness(SPACE, DESIGN, params, n_samples=n, seed=11)
    sigma = math.sqrt(math.log1p(0.02**2))
    k = stats.lognorm(s=sigma, scale=math.exp(-0.5 * sigma**2)).ppf(
        (np.arange(20000) + 0.5) / 20000
    )
    nominal = {**DESIGN, "voltage": DESIGN["voltage"] * k}
    out = evaluate(SPACE, {n_: np.broadcast_to(v, k.shape) for n_, v in nominal.items()})
    p_ref = np.mean((out["net_lift_pair"] > 0) & (out["thrust"] >= 0))
    assert 0.1 < p_ref < 0.9  # the case is informative, not a certain success or failure
    p = float(ds["p_success"][0])
    # a scrambled Sobol estimate errs less than a binomial one; 4 binomial standard errors
    # (0.03 at p = 0.5) plus the midpoint rule's error (~1 / 20000 per crossing) bound it
    assert abs(p - p_ref) < 4.0 * math.sqrt(p_ref * (1 - p_ref) / n) + 1e-3
    assert float(ds["p_success_lower"][0]) < p < float(ds["p_success_upper"][0])
    # the quantiles are ordered and bracket the median of the reference distribution
    q = ds["net_lift_pair_stats"].sel(statistic=["q05", "q50", "q95"]).values[:, 0]
    assert q[0] < q[1] < q[2]
    assert np.quantile(out["net_lift_pair"], 0.5) == pytest.approx(q[1], rel=0.05, abs=2e-5)
    assert ds["power_pair_stats"].attrs["units"] == "W"


def test_robustness_input_checks():
    with pytest.raises(ValueError, match="unknown uncertain inputs"):
        robust.robustness(SPACE, DESIGN, {"colour": {}}, seed=0)
    with pytest.raises(ValueError, match="lack the free variables"):
        robust.robustness(SPACE, {"length": DESIGN["length"]}, {}, seed=0)
    with pytest.raises(ValueError, match="n_samples"):
        robust.robustness(SPACE, DESIGN, {}, n_samples=1, seed=0)
