"""Unit tests of ipmc.study.validity (the strip-validity mask) and of its use in the cubes.

The reference of every verdict is the closed form of the bound, computed here by hand:
``hd/U = 2 pi f |W(L_f)| / U`` against MAX_PLUNGE_RATIO, ``k = pi f c / U`` against
MAX_REDUCED_FREQUENCY, ``2 L_f / c`` against MIN_ASPECT_RATIO (docs/validity.md sec. 1).
"""

from __future__ import annotations

import copy
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr

from ipmc.analysis.design_search.front import Constraints
from ipmc.analysis.design_search.search import chunk_candidates
from ipmc.analysis.design_search.space import design_space, evaluate_sample, sample_unit
from ipmc.analysis.sensitivity import performance_model
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.validity import (
    MAX_PLUNGE_RATIO,
    MAX_REDUCED_FREQUENCY,
    MIN_ASPECT_RATIO,
    strip_validity,
)
from ipmc.physics.wing import performance
from ipmc.report.sections.sensitivity import _masked_points
from ipmc.seed import SPECIES
from ipmc.study import cube
from ipmc.study.config import check_config, study_spec
from ipmc.study.validity import (
    FIX_SPEEDS,
    NOT_JUDGED,
    OUTSIDE,
    lowest_speed_inside,
    valid_points,
)
from tests.fixtures.tiny_config import tiny_config

REPO = Path(__file__).resolve().parents[2]
WING = SPECIES["anax_parthenope_julius"]  # AR = 2 L_f / c well above the bound
F = 20.0  # [Hz]


def _tip_at(ratio, speed):
    """The tip amplitude [m] at which hd/U equals ``ratio`` at ``speed`` (closed form)."""
    return ratio * speed / (2.0 * math.pi * F)


def test_the_plunge_bound_is_drawn_where_its_closed_form_says_per_method():
    assert 2.0 * WING.length / WING.width > MIN_ASPECT_RATIO  # premise: only hd/U matters
    speed = 3.0
    # 1 % either side of each bound: far beyond the last bits of the closed form
    ratios = np.array([0.99, 1.01]) * MAX_PLUNGE_RATIO["section75"]
    v = valid_points(WING, frequency=F, tip_deflection=_tip_at(ratios, speed), speed=speed,
                     method="section75")  # fmt: skip
    np.testing.assert_array_equal(v.mask, [True, False])
    np.testing.assert_array_equal(v.reason, [0, 1])  # 1: plunge_ratio_too_high
    assert v.counts["valid"] == 1 and v.counts["plunge_ratio_too_high"] == 1
    assert v.n_outside == 1
    # hd/U = 0.6 is outside section75's bound (0.5), inside strip's (0.8): one method per point
    tip = _tip_at(0.6, speed)
    per_point = valid_points(WING, frequency=F, tip_deflection=tip, speed=speed,
                             method=np.array(["section75", "strip"]))  # fmt: skip
    np.testing.assert_array_equal(per_point.mask, [False, True])
    assert "hd/U (section75) <= 0.5" in per_point.message()


def test_the_reduced_frequency_and_aspect_ratio_bounds():
    # k = pi f c / U: the speed at which k equals the bound, then 1 % slower and faster
    u_k = math.pi * F * WING.width / MAX_REDUCED_FREQUENCY
    v = valid_points(WING, frequency=F, tip_deflection=0.0, speed=u_k * np.array([0.99, 1.01]),
                     method="strip")  # fmt: skip
    np.testing.assert_array_equal(v.reason, [2, 0])
    # a wing of AR 5 (< 5.4): outside at any speed; one of AR 6 inside
    wings = Wing(length=np.array([5.0, 6.0]) * 5e-3 / 2, width=5e-3, thickness=2e-4)
    v = valid_points(wings, frequency=F, tip_deflection=0.0, speed=5.0, method="section75")
    np.testing.assert_array_equal(v.reason, [3, 0])
    assert "AR = 2 L_f / c >= 5.4" in v.message()


def test_points_without_a_finite_motion_are_not_judged_and_counted_apart():
    tip = np.array([np.nan, _tip_at(2.0, 1.0), _tip_at(0.1, 1.0)])
    v = valid_points(WING, frequency=np.array([F, F, np.nan]), tip_deflection=tip, speed=1.0,
                     method="section75")  # fmt: skip
    np.testing.assert_array_equal(v.mask, [True, False, True])
    assert v.counts[NOT_JUDGED] == 2 and v.counts["plunge_ratio_too_high"] == 1
    assert v.counts["valid"] == 0
    assert valid_points(WING, frequency=F, tip_deflection=0.0, speed=3.0,
                        method="strip").message() == ""  # fmt: skip


def test_bad_input_is_refused_naming_the_parameter():
    with pytest.raises(ValueError, match="method must be one of"):
        valid_points(WING, frequency=F, tip_deflection=0.0, speed=3.0, method="uvlm")
    with pytest.raises(ValueError, match="speed"):
        valid_points(WING, frequency=F, tip_deflection=0.0, speed=0.0, method="strip")
    with pytest.raises(TypeError, match="Wing"):
        valid_points("wing", frequency=F, tip_deflection=0.0, speed=3.0, method="strip")


# -- the cubes: invalid_reason 5 ----------------------------------------------------------------


def _probe_spec():
    config = tiny_config()
    config = copy.deepcopy(config)
    config["studies"] = {"probe": {"kind": "operating_grid"}}
    for stage in ("uncertainty", "sensitivity", "surrogates", "design", "fidelity"):
        config[stage] = {"enabled": False}
    return study_spec(check_config(config, REPO / "workflow/schemas/config.schema.yaml"), "probe")


def test_a_cube_point_outside_the_domain_gets_reason_5_and_nan_outputs():
    assert cube.REASONS[5] == OUTSIDE == "outside_strip_validity"
    spec = _probe_spec()
    # the point at 1e-9 m/s (inside the schema's (0, 100] m/s) and at 5.1 m/s
    points = {
        "species": "anax_parthenope_julius",
        "aero_method": "section75",
        "voltage": 1.0,
        "pitch": 6.5,
        "speed": np.array([1e-9, 5.1]),
    }
    out, reason = cube.evaluate_points(points, spec)
    np.testing.assert_array_equal(reason, [5, 0])
    for name in cube.PERFORMANCE_OUTPUTS:
        assert np.isnan(out[name][0]), name
    assert np.isfinite(out["lift"][1]) and np.isfinite(out["thrust"][1])


# -- the design search and the sensitivity models apply the same mask ---------------------------


def _reference(space_or_wing, perf, speed, method):
    """The physics' verdict (ipmc.physics.validity, tested against its closed forms)."""
    return strip_validity(
        space_or_wing, frequency=perf.frequency, speed=speed,
        tip_deflection=perf.tip_deflection, method=method,
    )  # fmt: skip


def test_the_design_search_masks_its_sample_and_counts_the_points_outside():
    space = design_space({"clamp_length": (0.0, 0.0)}, n_phase=32)
    u_g, u_c = sample_unit(space, 32, 16, seed=1)
    values, outputs = evaluate_sample(space, u_g, u_c)
    wing = Wing(**{n: values[n] for n in ("length", "width", "thickness", "clamp_length")})
    perf = performance(
        wing, space.material, pitch=values["pitch"], speed=values["speed"],
        voltage=values["voltage"], method=space.method, n_phase=32, coupling=space.coupling,
    )  # fmt: skip
    ref = _reference(wing, perf, values["speed"], space.method)
    outside = ~ref.valid & perf.coupling_converged
    assert outside.any() and not outside.all()  # premise: the 1-10 m/s box reaches outside
    np.testing.assert_array_equal(outputs["strip_validity"][outside], ref.reason[outside])
    for name in ("net_lift_pair", "thrust", "power_pair", "frequency"):
        assert np.isnan(outputs[name][outside]).all(), name
    assert np.isfinite(outputs["net_lift_pair"][ref.valid & perf.coupling_converged]).all()
    counts = chunk_candidates(space, u_g, u_c, constraints=Constraints()).attrs
    assert counts["n_outside_strip_validity"] == int((outputs["strip_validity"] != 0).sum())
    assert counts["n_outside_strip_validity"] >= int(outside.sum())


def test_the_sensitivity_model_has_no_number_outside_the_domain():
    wing = SPECIES["anax_parthenope_julius"]
    speed = np.array([1e-3, 5.1])
    model = performance_model(wing, pitch=np.radians(6.5), voltage=1.0, n_phase=32)
    out = model({"speed": speed})
    perf = performance(wing, IPMC(), pitch=np.radians(6.5), speed=speed, n_phase=32)
    ref = _reference(wing, perf, speed, "section75")
    np.testing.assert_array_equal(ref.valid, [False, True])  # premise
    assert np.isnan(out["lift"][0]) and np.isfinite(out["lift"][1])


def test_the_sensitivity_section_states_the_masked_points_and_the_rule():
    ds = xr.Dataset(
        {"n_nonfinite": ("target", np.array([0, 12]))},
        coords={"target": ["lift", "thrust"]},
        attrs={"nonfinite_policy": "drop_blocks"},
    )
    text = _masked_points("Sympetrum", ds).text
    assert "per output: lift 0, thrust 12." in text
    assert "conditional on the valid domain" in text
    ds.attrs["nonfinite_policy"] = "nan"
    assert "refused, not estimated" in _masked_points("Sympetrum", ds).text
    assert _masked_points("Sympetrum", ds.drop_vars("n_nonfinite")) is None


def test_the_lowest_speed_inside_is_the_closed_form_bound_rounded_up():
    # a motion that does not change with the speed: inside for U >= 2 pi f W / 0.5
    tip = 1e-3
    speeds = FIX_SPEEDS
    scan = SimpleNamespace(
        frequency=np.full(speeds.shape, F),
        tip_deflection=np.full(speeds.shape, tip),
        coupling_converged=np.ones(speeds.shape, bool),
    )
    bound = 2.0 * math.pi * F * tip / MAX_PLUNGE_RATIO["section75"]  # 0.251 m/s
    got = lowest_speed_inside(WING, scan, speeds, "section75")
    grid = speeds[speeds >= bound][0]  # the first scanned speed inside
    assert got == math.ceil(grid * 100) / 100 and got >= bound
    # a point that does not converge at the fastest speed has no fix
    scan.coupling_converged[-1] = False
    assert lowest_speed_inside(WING, scan, speeds, "section75") is None
    v = valid_points(WING, frequency=F, tip_deflection=tip, speed=0.2, method="section75")
    what, value, limit = v.bound()
    assert (what, limit) == ("hd/U (section75)", "<= 0.5")
    assert value == pytest.approx(2.0 * math.pi * F * tip / 0.2, rel=1e-12)
