"""Unit tests of ipmc.analysis.beam_validity: the limits from measured error curves (synthetic)."""

from __future__ import annotations

import pytest

from ipmc.analysis import beam_validity as validity


def _wing(name, levels, linear_errors, fast_errors, rod_angles):
    points = [
        {
            "linear_angle_deg": level,
            "rod": {"flapping_angle_deg": angle},
            "errors": {
                "linear_flapping_angle_corrected": lin,
                "linear_flapping_angle": lin,
                "fast_flapping_angle_corrected": fast,
                "fast_flapping_angle": fast,
                "fast_frequency_corrected": 0.0,
                "fast_frequency": 0.0,
            },
        }
        for level, lin, fast, angle in zip(
            levels, linear_errors, fast_errors, rod_angles, strict=True
        )
    ]
    return {"name": name, "points": points}


WINGS = [
    _wing("a", [10, 20, 30], [0.01, 0.03, 0.07], [0.0, 0.01, 0.03], [9.9, 19.5, 28.0]),
    _wing("b", [10, 20, 30], [0.01, 0.04, 0.06], [0.0, 0.005, 0.01], [9.9, 19.4, 28.5]),
]


def test_linear_limit_is_the_first_crossing_interpolated_on_the_worst_wing():
    # 0.05: wing a (0.03 at 20, 0.07 at 30) and wing b (0.04 at 20, 0.06 at 30) both at 25
    assert validity.linear_limit(WINGS, 0.05) == pytest.approx(25.0)
    # 0.035: wing a at 21.25, wing b (0.01 at 10, 0.04 at 20) at 10 + 10 * 0.025 / 0.03
    assert validity.linear_limit(WINGS, 0.035) == pytest.approx(10 + 10 * 0.025 / 0.03)
    assert validity.linear_limit(WINGS, 0.5) is None


def test_fast_limit_is_the_last_level_within_tolerance_on_every_wing():
    assert validity.fast_limit(WINGS, {"flapping_angle": 0.02}) == 20
    assert validity.fast_limit(WINGS, {"flapping_angle": 0.05}) == 30
    assert validity.fast_limit(WINGS, {"flapping_angle": 0.001}) == 10


def test_rod_angle_at_a_level_is_interpolated():
    assert validity.rod_angle_at(WINGS, 25.0) == pytest.approx(max(23.75, 23.95))
    assert validity.rod_angle_at(WINGS, None) is None
