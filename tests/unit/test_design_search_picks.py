"""ipmc.analysis.design_search.picks (and search.front_dataset) on a hand-made front whose
picks and flags are known by construction."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ipmc.analysis.design_search import picks
from ipmc.analysis.design_search.front import Constraints
from ipmc.analysis.design_search.search import Fronts, front_dataset
from ipmc.analysis.design_search.space import OUTPUTS, design_space

SPACE = design_space(n_phase=32)
CONSTRAINTS = Constraints()

# five designs, columns (length, width, thickness, clamp_length, voltage, pitch, speed)
U = np.array(
    [
        [0.5, 0.5, 1.0, 0.0, 0.9, 0.5, 0.5],  # thickness at upper, clamp at lower (physical)
        [0.5, 0.5, 0.5, 0.3, 0.2, 0.5, 0.5],  # lowest voltage
        [0.0005, 0.5, 0.5, 0.3, 0.6, 0.5, 0.5],  # length at lower (within 1e-3)
        [0.5, 0.5, 0.5, 0.3, 0.7, 0.5, 0.9995],  # speed at upper; most lift but invalid
        [0.5, 0.5, 0.5, 0.3, 0.8, 0.5, 0.002],  # nothing at a bound (0.002 > 1e-3)
    ]
)
NET_LIFT = np.array([3e-3, 1e-3, 2e-3, 9e-3, 2.5e-3])
POWER = np.array([6e-3, 4e-3, 2e-3, 1e-3, 5e-3])


def hand_front():
    outputs = {name: np.zeros(5) for name in OUTPUTS}
    outputs.update(
        net_lift_pair=NET_LIFT,
        power_pair=POWER,
        thrust=np.array([1e-6, 0.0, 2e-6, 1e-6, 3e-6]),
        flapping_angle=np.radians([15.0, 10.0, 19.0, 25.0, 20.0]),
    )
    fronts = Fronts(
        {"self_propelled": U},
        {"self_propelled": outputs},
        {"self_propelled": np.array([0, 2, 2, 1, 3], dtype=np.int8)},
    )
    return front_dataset(SPACE, fronts, CONSTRAINTS)


def test_front_dataset_in_edge_units():
    ds = hand_front()
    assert ds["pitch"].attrs["units"] == "degree"
    assert ds["pitch"].values[0] == pytest.approx(7.5)  # the middle of 0-15 deg
    assert ds["flapping_angle"].values[3] == pytest.approx(25.0)
    assert ds["valid"].values.tolist() == [1, 1, 1, 0, 1]  # 20 deg is within the limit
    assert ds.attrs["max_flapping_angle_deg"] == pytest.approx(20.0)
    assert ds["origin"].attrs["flag_meanings"].split()[2] == "epsilon_search"


def test_picks_and_flags():
    ds = hand_front()
    robust = ds[[]].assign(
        p_success=("design", np.array([0.2, 0.5, 0.4, 0.9, 0.5])),
        p_success_lower=("design", np.array([0.1, 0.45, 0.3, 0.85, 0.45])),
    )
    chosen = picks.pick_designs(SPACE, ds, robust)
    index = dict(zip(chosen["pick"].values, chosen["design"].values.tolist(), strict=True))
    # design 3 has the most lift and the least power but is outside validity: never picked
    assert index["most_net_lift"] == 0
    assert index["least_power"] == 2
    assert index["best_lift_per_power"] == 2  # 2e-3 / 2e-3 = 1 N/W, the largest valid
    assert index["lowest_voltage"] == 1
    # p_success_lower ties between 1 and 4 (0.45), and p_success too: more net lift wins
    assert index["most_robust"] == 4
    assert chosen["outside_validity"].values.tolist() == [0] * 5
    at = chosen["at_bound"].sel(pick="most_net_lift").values.tolist()
    assert at == [0, 0, 1, -1, 0, 0, 0]
    phys = chosen["physical_limit"].sel(pick="most_net_lift").values.tolist()
    assert phys == [0, 0, 0, 1, 0, 0, 0]
    assert str(chosen["bound_summary"].sel(pick="most_net_lift").values) == (
        "thickness at upper bound; clamp_length at lower bound (physical limit)"
    )
    assert str(chosen["bound_summary"].sel(pick="least_power").values) == ("length at lower bound")
    assert chosen["at_bound"].sel(pick="most_robust").values.tolist() == [0] * 7


def test_negative_power_flag_and_no_robust():
    ds = hand_front()
    ds["power_pair"].values[1] = -1e-3
    chosen = picks.pick_designs(SPACE, ds)
    assert "most_robust" not in chosen["pick"].values
    assert int(chosen["negative_power"].sel(pick="least_power")) == 1
    assert "flow does work on the wing" in chosen["negative_power"].attrs["comment"]
    # lift per power only counts positive power
    assert int(chosen["design"].sel(pick="best_lift_per_power")) == 2


def test_bound_flags_tolerance():
    at, phys = picks.bound_flags(SPACE, np.array([[0.0, 1.0, 0.0011, 0.0, 0.5, 0.999, 0.5]]))
    assert at.tolist() == [[-1, 1, 0, -1, 0, 1, 0]]
    assert phys.tolist() == [[0, 0, 0, 1, 0, 0, 0]]
    with pytest.raises(ValueError, match="tol"):
        picks.bound_flags(SPACE, U, tol=0.7)


def test_compare_points_against_the_front():
    ds = hand_front()
    species = {
        "inside": {
            "length": 0.04,
            "width": 0.01,
            "thickness": 3e-4,
            "clamp_length": 0.0,
            "voltage": 1.0,
            "pitch": math.radians(6.5),
            "speed": 4.0,
        },
        "outside": {
            "length": 0.1,
            "width": 0.01,
            "thickness": 3e-4,
            "clamp_length": 0.0,
            "voltage": 1.0,
            "pitch": math.radians(6.5),
            "speed": 4.0,
        },
    }
    cmp = picks.compare_points(SPACE, species, ds, constraints=CONSTRAINTS)
    assert cmp["in_box"].values.tolist() == [1, 0]
    power = cmp["power_pair"].values
    lift = cmp["net_lift_pair"].values
    for i in range(2):
        # the front's best net lift among its designs with power <= this point's (all five
        # count: validity is the picks' business, not the front's)
        at_power = NET_LIFT[POWER <= power[i]]
        expected = at_power.max() if at_power.size else np.nan
        np.testing.assert_equal(cmp["front_net_lift_at_power"].values[i], expected)
        at_lift = POWER[NET_LIFT >= lift[i]]
        np.testing.assert_equal(
            cmp["front_power_at_net_lift"].values[i], at_lift.min() if at_lift.size else np.nan
        )
    assert cmp["pitch"].attrs["units"] == "degree"
