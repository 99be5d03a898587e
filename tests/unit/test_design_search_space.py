"""ipmc.analysis.design_search.space: the box, the nested samples and the batched evaluation.

References: the evaluation is compared with direct calls of ipmc.physics.wing.performance
(the solver the module wraps, called here point by point with scalar inputs), and the chunked
evaluation with the unchunked one.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ipmc.analysis.design_search import space as sp
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.wing import performance


def small_space(**bounds):
    return sp.design_space(bounds, n_phase=32)


def test_defaults_edges_and_fixed_variables():
    space = sp.design_space()
    assert space.names == tuple(sp.VARIABLES)  # every default variable is free
    edges = space.bounds_at_edges()
    assert edges["pitch"] == pytest.approx((0.0, 15.0))  # degrees at the edges
    assert dict((n, (lo, hi)) for n, lo, hi in space.bounds)["pitch"][1] == pytest.approx(
        math.radians(15.0)
    )
    fixed = sp.design_space({"clamp_length": (0.0, 0.0), "pitch": (6.5, 6.5)})
    assert "clamp_length" not in fixed.names and "pitch" not in fixed.names
    assert fixed.fixed["pitch"] == pytest.approx(math.radians(6.5))
    assert fixed.geometry_names == ("length", "width", "thickness")
    assert fixed.condition_names == ("voltage", "speed")


def test_unit_box_round_trip():
    space = sp.design_space()
    u = np.random.default_rng(0).random((5, len(space.names)))
    values = space.from_unit(u)
    np.testing.assert_allclose(values["length"], 20e-3 + u[:, 0] * 60e-3)
    np.testing.assert_allclose(space.to_unit(values), u, atol=1e-12)
    with pytest.raises(ValueError, match="last axis of length 7"):
        space.from_unit(u[:, :3])
    with pytest.raises(ValueError, match=r"u must lie in \[0.0, 1.0\]"):
        space.from_unit(u + 1.0)


@pytest.mark.parametrize(
    ("bounds", "match"),
    [
        ({"span": (1, 2)}, "unknown design variables"),
        ({"length": (0.05, 0.04)}, "bounds\\['length'\\]"),
        ({"width": (0.0, 0.01)}, "bounds\\['width'\\]"),
        ({"pitch": (-100.0, 10.0)}, "bounds\\['pitch'\\]"),
        ({"voltage": (1.0,)}, "must be \\(lower, upper\\)"),
        ({"speed": (1.0, float("nan"))}, "must be finite"),
    ],
)
def test_bad_bounds(bounds, match):
    with pytest.raises(ValueError, match=match):
        sp.design_space(bounds)


def test_bad_model_objects():
    with pytest.raises(TypeError, match="material"):
        sp.design_space(material="nafion")
    with pytest.raises(ValueError, match="scalar fields"):
        sp.design_space(material=IPMC(density=np.array([2000.0, 2100.0])))
    with pytest.raises(TypeError, match="DesignSpace"):
        sp.evaluate({"length": 1}, {})
    with pytest.raises(ValueError, match="missing \\['length'"):
        sp.evaluate(sp.design_space(), {"width": 0.01})
    with pytest.raises(ValueError, match="overrides"):
        sp.evaluate(
            sp.design_space(),
            sp.design_space().from_unit(np.full(7, 0.5)),
            overrides={"color": 1.0},
        )


def test_evaluate_matches_the_solver_point_by_point():
    space = small_space()
    u = np.random.default_rng(1).random((4, len(space.names)))
    values = space.from_unit(u)
    out = sp.evaluate(space, values)
    for i in range(4):
        wing = Wing(
            values["length"][i],
            values["width"][i],
            values["thickness"][i],
            values["clamp_length"][i],
        )
        p = performance(
            wing,
            IPMC(),
            pitch=values["pitch"][i],
            speed=values["speed"][i],
            voltage=values["voltage"][i],
            n_phase=32,
        )
        # the batched call does the same arithmetic per point: agreement to rounding
        assert out["net_lift_pair"][i] == pytest.approx(p.net_lift_pair, rel=1e-12)
        assert out["power_pair"][i] == pytest.approx(2.0 * p.power, rel=1e-12)
        assert out["thrust"][i] == pytest.approx(p.thrust, rel=1e-12, abs=1e-18)
        assert out["flapping_angle"][i] == pytest.approx(p.flapping_angle, rel=1e-12)
        assert out["aspect_ratio"][i] == pytest.approx(2 * values["length"][i] / values["width"][i])


def test_overrides_change_the_material():
    space = small_space()
    values = space.from_unit(np.full((1, 7), 0.5))
    base = sp.evaluate(space, values)
    heavy = sp.evaluate(space, values, overrides={"density": np.array([4000.0])})
    assert heavy["wing_mass"][0] == pytest.approx(2.0 * base["wing_mass"][0], rel=1e-12)


def test_chunked_evaluation_equals_one_call(monkeypatch):
    space = small_space()
    u_g, u_c = sp.sample_unit(space, 8, 4, kind="lhs", seed=3)
    values, whole = sp.evaluate_sample(space, u_g, u_c)
    monkeypatch.setattr(sp, "_MAX_POINTS", 8)  # two geometries per solver call
    _, chunked = sp.evaluate_sample(space, u_g, u_c)
    for name in sp.OUTPUTS:
        np.testing.assert_array_equal(chunked[name], whole[name])
    # a chunk of geometries is the same as that slice of the whole sample
    _, part = sp.evaluate_sample(space, u_g[2:5], u_c[2:5])
    np.testing.assert_array_equal(part["net_lift_pair"], whole["net_lift_pair"][2:5])
    assert values["length"].shape == (8, 1) and values["voltage"].shape == (8, 4)


def test_nested_sample_structure():
    space = sp.design_space()
    u_g, u_c = sp.sample_unit(space, 16, 8, seed=5)
    assert u_g.shape == (16, 4) and u_c.shape == (16, 8, 3)
    again = sp.sample_unit(space, 16, 8, seed=5)
    np.testing.assert_array_equal(again[1], u_c)  # reproducible
    # every geometry sees a different rotation of the same condition set
    assert not np.allclose(u_c[0], u_c[1])
    shift = np.mod(u_c[1] - u_c[0], 1.0)
    np.testing.assert_allclose(shift, shift[:1].repeat(8, 0), atol=1e-12)
    assert np.all((u_c >= 0) & (u_c < 1))
    full = sp.nested_unit(u_g, u_c)
    np.testing.assert_array_equal(full[3, 5, :4], u_g[3])
    with pytest.raises(ValueError, match="power of two"):
        sp.sample_unit(space, 10, 8, seed=0)
    fixed = sp.design_space(
        {
            n: (lo, lo)
            for n, (lo, _) in sp.DEFAULT_BOUNDS.items()
            if sp.VARIABLES[n].group == "condition"
        }
    )
    with pytest.raises(ValueError, match="n_conditions must be 1"):
        sp.sample_unit(fixed, 4, 2, seed=0)
    assert sp.sample_unit(fixed, 4, 1, seed=0)[1].shape == (4, 1, 0)


def test_sample_dataset_units():
    space = small_space()
    u_g, u_c = sp.sample_unit(space, 4, 2, kind="random", seed=1)
    values, outputs = sp.evaluate_sample(space, u_g, u_c)
    ds = sp.sample_dataset(space, values, outputs, first_geometry=8)
    assert ds["length"].dims == ("geometry",) and ds["speed"].dims == ("geometry", "condition")
    assert ds["pitch"].attrs["units"] == "degree"
    assert ds["flapping_angle"].attrs["units"] == "degree"
    np.testing.assert_allclose(np.radians(ds["flapping_angle"].values), outputs["flapping_angle"])
    assert ds["geometry"].values.tolist() == [8, 9, 10, 11]
    for name in ds.data_vars:
        assert "units" in ds[name].attrs and "long_name" in ds[name].attrs


def _large_space(small_slope_deg=3.0, fast_limit_deg=12.0):
    base = small_space()
    return sp.design_space(
        base.bounds_at_edges(),
        n_phase=base.n_phase,
        structure="large_amplitude",
        small_slope_limit=math.radians(small_slope_deg),
        fast_limit=math.radians(fast_limit_deg),
    )


def test_large_amplitude_points_are_the_fast_models_and_beyond_its_reach_on_no_front():
    """Above the threshold the outputs are large_amplitude_performance's (called directly on
    the point, started from nothing), beyond the reach NaN; below it the linear solver's."""
    from ipmc.physics.nonlinear_air import large_amplitude_performance

    space, linear = _large_space(), small_space()
    u = np.random.default_rng(5).random((48, len(space.names)))
    values = space.from_unit(u)
    out, ref = sp.evaluate(space, values), sp.evaluate(linear, values)
    code = out["structure"]
    angle = np.degrees(ref["flapping_angle"])
    inside = np.isfinite(ref["net_lift_pair"])
    assert np.all(code[inside & (angle <= 3.0)] == 0)
    assert np.all(code[inside & (angle > 3.0) & (angle <= 12.0)] >= 1)
    assert np.all(code[inside & (angle > 12.0)] == 2)
    assert np.all(np.isnan(out["net_lift_pair"][code == 2]))
    below = code == 0
    np.testing.assert_array_equal(out["net_lift_pair"][below], ref["net_lift_pair"][below])
    redo = np.flatnonzero(code == 1)
    assert redo.size >= 3  # the test sees re-evaluated points
    for i in redo:
        wing = Wing(*(values[n][i] for n in ("length", "width", "thickness", "clamp_length")))
        fast = large_amplitude_performance(
            wing, IPMC(), pitch=values["pitch"][i], speed=values["speed"][i],
            voltage=values["voltage"][i], n_phase=space.n_phase,
        )  # fmt: skip
        # the same fixed point, started from the coupled solve here and from the linear
        # outputs in the search: both stop at a relative change of 1e-8 of the amplitude
        for name in ("net_lift_pair", "power", "flapping_angle", "frequency"):
            assert out[name][i] == pytest.approx(float(fast[name]), rel=1e-8), name
        assert out["flapping_angle"][i] < ref["flapping_angle"][i]  # the linear beam overstates


def test_large_amplitude_counts_and_its_choices_are_checked():
    from ipmc.analysis.design_search.front import Constraints
    from ipmc.analysis.design_search.search import _counts

    space = _large_space()
    values = space.from_unit(np.random.default_rng(5).random((48, len(space.names))))
    out = sp.evaluate(space, values)
    counts = _counts(out, Constraints(max_flapping_angle=math.radians(45.0)))
    assert counts["n_large_amplitude"] == np.count_nonzero(out["structure"] >= 1)
    assert counts["n_beyond_fast_model"] == np.count_nonzero(out["structure"] == 2)
    with pytest.raises(ValueError, match="structure must be one of"):
        sp.design_space(structure="nonlinear")
    with pytest.raises(ValueError, match="needs method 'section75'"):
        sp.design_space(structure="large_amplitude", method="strip")


def test_re_evaluated_points_stay_in_the_uvlm_level_search_and_fly_at_their_motion():
    """A point the fast model re-evaluated (structure 1) is in the multi-fidelity search's domain
    and its UVLM run is given the fast model's frequency and tip deflection; a point beyond the
    fast model's reach (structure 2) is left out (reason 5); a linear point keeps the UVLM's
    own motion."""
    from ipmc.stages.design_mf import _screened_motion, domain_reason

    space = _large_space()
    u = np.random.default_rng(5).random((48, len(space.names)))
    out = sp.evaluate(space, space.from_unit(u))
    reason = domain_reason(space, u, out)
    structure = out["structure"]
    assert np.any(structure == 1)
    assert np.all(reason[structure == 2] == 5)
    assert not np.any(reason[structure <= 1] == 5)
    i = int(np.flatnonzero(structure == 1)[0])
    (frequency, tip) = _screened_motion(space, u[i])["motion"]
    # the same point alone gives the batch's motion (evaluate is pointwise)
    assert frequency == pytest.approx(out["frequency"][i], rel=1e-12)
    assert tip == pytest.approx(out["tip_deflection"][i], rel=1e-12)
    j = int(np.flatnonzero(structure == 0)[0])
    assert _screened_motion(space, u[j]) == {}
