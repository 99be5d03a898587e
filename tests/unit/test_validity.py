"""Unit tests of ipmc.physics.validity: the codes at and across each bound, batched, bad input.

The variables are written out here from their definitions (docs/validity.md sec. 2):
``hd/U = 2 pi f |W(L_f)| / U``, ``k = pi f c / U``, ``AR = 2 L_f / c``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ipmc.physics import validity
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.validity import (
    MAX_PLUNGE_RATIO,
    MAX_REDUCED_FREQUENCY,
    MIN_ASPECT_RATIO,
    REASONS,
    strip_validity,
)
from ipmc.physics.wing import performance
from ipmc.seed import SPECIES

ANAX = SPECIES["anax_parthenope_julius"]
F = 8.0  # [Hz]
# Just inside and just outside a bound: 1e-9 relative is far above the rounding of the
# three-factor products (a few 1e-16) and far below any physical margin.
IN, OUT = 1.0 - 1e-9, 1.0 + 1e-9


def _speed_for_ratio(ratio, tip, frequency=F):
    return 2 * math.pi * frequency * tip / ratio


def test_reason_codes_are_the_documented_ones():
    assert dict(REASONS) == {
        0: "valid",
        1: "plunge_ratio_too_high",
        2: "reduced_frequency_too_high",
        3: "aspect_ratio_too_low",
    }


@pytest.mark.parametrize("method", ["section75", "strip"])
def test_plunge_ratio_bound_at_and_across(method):
    tip, bound = 2e-3, MAX_PLUNGE_RATIO[method]
    # the speed that puts hd/U just inside and just outside the bound; k stays small
    speed = np.array([_speed_for_ratio(bound * IN, tip), _speed_for_ratio(bound * OUT, tip)])
    v = strip_validity(ANAX, frequency=F, speed=speed, tip_deflection=tip, method=method)
    assert v.reduced_frequency.max() < MAX_REDUCED_FREQUENCY
    assert v.reason.tolist() == [0, 1]
    np.testing.assert_allclose(v.plunge_ratio, 2 * math.pi * F * tip / speed, rtol=1e-15)


def test_the_section75_bound_is_the_default_and_the_lower():
    # docs/validity.md sec. 4.1: the representative section departs first
    assert MAX_PLUNGE_RATIO["section75"] < MAX_PLUNGE_RATIO["strip"]
    middle = 0.5 * (MAX_PLUNGE_RATIO["section75"] + MAX_PLUNGE_RATIO["strip"])
    speed = _speed_for_ratio(middle, 2e-3)
    kwargs = {"frequency": F, "speed": speed, "tip_deflection": 2e-3}
    assert int(strip_validity(ANAX, **kwargs).reason) == 1
    assert int(strip_validity(ANAX, **kwargs, method="section75").reason) == 1
    assert int(strip_validity(ANAX, **kwargs, method="strip").reason) == 0


def test_reduced_frequency_bound_at_and_across():
    # tip 0: hd/U = 0, so only k decides
    speed = math.pi * F * ANAX.width / (MAX_REDUCED_FREQUENCY * np.array([IN, OUT]))
    v = strip_validity(ANAX, frequency=F, speed=speed, tip_deflection=0.0)
    assert v.reason.tolist() == [0, 2]
    np.testing.assert_allclose(v.reduced_frequency, math.pi * F * ANAX.width / speed, rtol=1e-15)


def test_aspect_ratio_bound_at_and_across():
    width = 0.012
    wing = Wing(length=0.5 * MIN_ASPECT_RATIO * width * np.array([OUT, IN]), width=width,
                thickness=3e-4)  # fmt: skip
    v = strip_validity(wing, frequency=F, speed=5.0, tip_deflection=0.0)
    assert v.reason.tolist() == [0, 3]
    np.testing.assert_allclose(v.aspect_ratio, 2 * wing.length / width, rtol=1e-15)


def test_a_point_breaking_several_bounds_gets_the_lowest_code():
    short = Wing(length=0.01, width=0.012, thickness=3e-4)  # AR 1.67
    assert 2 * short.length / short.width < MIN_ASPECT_RATIO
    slow = math.pi * F * short.width / (2 * MAX_REDUCED_FREQUENCY)  # k twice the bound
    tip = 2 * MAX_PLUNGE_RATIO["strip"] * slow / (2 * math.pi * F)  # hd/U twice either bound
    v = strip_validity(short, frequency=F, speed=slow, tip_deflection=np.array([tip, 0.0]))
    assert v.reason.tolist() == [1, 2]
    v = strip_validity(short, frequency=F, speed=100.0, tip_deflection=0.0)
    assert int(v.reason) == 3


def test_batched_over_a_broadcast_grid_equals_point_by_point():
    wing = Wing(length=np.array([0.02, 0.05, 0.08])[:, None, None], width=0.008, thickness=3e-4)
    speed = np.geomspace(0.01, 10.0, 7)[None, :, None]
    tip = np.array([0.0, 1e-3, 5e-3, 2e-2])[None, None, :]
    v = strip_validity(wing, frequency=F, speed=speed, tip_deflection=tip)
    assert v.shape == (3, 7, 4) and v.reason.dtype == np.int8
    assert set(np.unique(v.reason)) <= set(REASONS)
    for i, j, m in np.ndindex(v.shape):
        one = strip_validity(
            Wing(length=float(wing.length[i, 0, 0]), width=0.008, thickness=3e-4),
            frequency=F, speed=float(speed[0, j, 0]), tip_deflection=float(tip[0, 0, m]),
        )  # fmt: skip
        assert one.reason == v.reason[i, j, m]
    # each code from the definitions written out here
    ratio = 2 * math.pi * F * tip / speed
    k = math.pi * F * 0.008 / speed
    ar = 2 * wing.length / 0.008
    expected = np.where(
        ratio > MAX_PLUNGE_RATIO["section75"], 1, np.where(k > MAX_REDUCED_FREQUENCY, 2,
                                              np.where(ar < MIN_ASPECT_RATIO, 3, 0)))  # fmt: skip
    np.testing.assert_array_equal(v.reason, np.broadcast_to(expected, v.shape))
    assert sum(v.counts().values()) == v.reason.size
    assert 0 < v.counts()["valid"] < v.reason.size


def test_flapping_angle_is_the_same_as_its_tip_deflection():
    angle = np.radians([1.0, 10.0, 30.0])
    a = strip_validity(ANAX, frequency=F, speed=0.5, flapping_angle=angle)
    b = strip_validity(ANAX, frequency=F, speed=0.5, tip_deflection=ANAX.length * np.tan(angle))
    np.testing.assert_array_equal(a.reason, b.reason)
    np.testing.assert_allclose(a.plunge_ratio, b.plunge_ratio, rtol=1e-15)


def test_minimum_speed_puts_the_motion_on_its_bound():
    tip = np.array([0.0, 1e-3, 1e-2])
    u_min = validity.minimum_speed(F, tip, ANAX.width)
    above = strip_validity(ANAX, frequency=F, speed=u_min * OUT, tip_deflection=tip)
    below = strip_validity(ANAX, frequency=F, speed=u_min * IN, tip_deflection=tip)
    assert above.valid.all() and not below.valid.any()
    np.testing.assert_array_equal(above.minimum_speed, validity.minimum_speed(F, tip, ANAX.width))


def test_the_refusal_names_the_bound_the_value_the_speed_and_the_fix():
    tip, speed = 5e-3, 0.05
    v = strip_validity(ANAX, frequency=F, speed=speed, tip_deflection=tip)
    ratio = 2 * math.pi * F * tip / speed
    line = v.message()
    bound = MAX_PLUNGE_RATIO["section75"]
    assert line.startswith(f"the strip theory holds for hd/U (section75) <= {bound:g} ")
    assert f"(here {ratio:.3g} at speed {speed:.3g} m/s)" in line
    assert f"fly faster than {2 * math.pi * F * tip / bound:.3g} m/s" in line
    assert "docs/validity.md" in line and "\n" not in line
    k_line = strip_validity(ANAX, frequency=F, speed=0.01, tip_deflection=0.0).message()
    assert k_line.startswith(
        f"the strip theory holds for k = pi f c / U <= {MAX_REDUCED_FREQUENCY:g}"
    )
    short = Wing(length=0.005, width=0.012, thickness=3e-4)
    ar_line = strip_validity(short, frequency=F, speed=5.0, tip_deflection=0.0).message()
    assert ar_line.startswith(f"the strip theory holds for AR = 2 L_f / c >= {MIN_ASPECT_RATIO:g}")
    assert strip_validity(ANAX, frequency=F, speed=5.0, tip_deflection=1e-4).message() == ""
    grid = strip_validity(ANAX, frequency=F, speed=np.array([5.0, speed]), tip_deflection=tip)
    assert grid.message(0) == "" and grid.message(1) == line


def test_the_issues_point_is_refused():
    # issue 20: Anax at 6.5 deg and 1e-9 m/s, 1 V, the default (coupled) motion
    perf = performance(ANAX, IPMC(), pitch=math.radians(6.5), speed=1e-9)
    v = strip_validity(
        ANAX, frequency=perf.frequency, speed=1e-9, tip_deflection=perf.tip_deflection
    )
    assert int(v.reason) == 1 and v.plunge_ratio > 1e6
    # and the seed's cruise point of Anax, 5.1 m/s, is inside
    perf = performance(ANAX, IPMC(), pitch=math.radians(6.5), speed=5.1)
    v = strip_validity(
        ANAX, frequency=perf.frequency, speed=5.1, tip_deflection=perf.tip_deflection
    )
    assert int(v.reason) == 0


@pytest.mark.parametrize(
    ("kwargs", "error", "fragment"),
    [
        ({"speed": 0.0}, ValueError, r"speed must be finite and > 0, got 0\.0 m/s"),
        ({"speed": -1.0}, ValueError, r"speed must be finite and > 0, got -1\.0 m/s"),
        ({"frequency": np.nan}, ValueError, r"frequency must be finite and > 0, got nan Hz"),
        ({"tip_deflection": -1e-3}, ValueError, r"tip_deflection must be finite and >= 0"),
        ({"tip_deflection": None}, TypeError, r"exactly one of tip_deflection"),
        ({"flapping_angle": 0.1}, TypeError, r"exactly one of tip_deflection"),
        ({"tip_deflection": None, "flapping_angle": 2.0}, ValueError,
         r"flapping_angle must lie in \[0, pi/2\) rad, got 2\.0"),
        ({"speed": np.ones(3), "tip_deflection": np.ones(2) * 1e-3}, ValueError,
         r"must broadcast together.*speed \(3,\).*tip \(2,\)"),
        ({"speed": "fast"}, ValueError, r"speed must be a real number or array of numbers"),
        ({"method": "uvlm"}, ValueError,
         r"method must be one of \['section75', 'strip'\], got 'uvlm'"),
    ],
)  # fmt: skip
def test_bad_input_is_refused_naming_the_parameter(kwargs, error, fragment):
    args = {"frequency": F, "speed": 1.0, "tip_deflection": 1e-3, **kwargs}
    with pytest.raises(error, match=fragment):
        strip_validity(ANAX, **args)


def test_a_wing_of_another_type_is_refused():
    with pytest.raises(TypeError, match=r"wing must be an ipmc.physics.geometry.Wing, got dict"):
        strip_validity({"length": 0.05}, frequency=F, speed=1.0, tip_deflection=1e-3)
    with pytest.raises(TypeError, match=r"wing must be an ipmc.physics.geometry.Wing"):
        validity.aspect_ratio(None)


def test_the_helpers_check_their_inputs():
    with pytest.raises(ValueError, match=r"chord must be finite and > 0, got 0\.0 m"):
        validity.reduced_frequency(F, 0.0, 1.0)
    with pytest.raises(ValueError, match=r"speed must be finite and > 0, got inf m/s"):
        validity.plunge_ratio(F, 1e-3, np.inf)
    with pytest.raises(ValueError, match=r"must broadcast together"):
        validity.minimum_speed(np.ones(2) * F, np.ones(3) * 1e-3, 0.01)
