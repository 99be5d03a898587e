"""ipmc.analysis.design_search.voltage against a brute-force fine voltage sweep (the same
solver on a 0.01 V grid, searched here by a plain first-feasible scan)."""

from __future__ import annotations

import numpy as np
import pytest

from ipmc.analysis.design_search.space import design_space, evaluate
from ipmc.analysis.design_search.voltage import lowest_voltage

SPACE = design_space(n_phase=60)
GEOMETRIES = {  # Aeshna, Sympetrum, a stiff stub that never flies, a thin wing
    "length": np.array([0.040, 0.067, 0.020, 0.050]),
    "width": np.array([0.010, 0.0066, 0.015, 0.012]),
    "thickness": np.array([3e-4, 3e-4, 5e-4, 1e-4]),
}
GRID = {"n_pitch": 4, "n_speed": 5}


def feasible_any(voltage, geometry_index):
    pitch = np.linspace(0.0, np.radians(15.0), GRID["n_pitch"])
    speed = np.linspace(1.0, 10.0, GRID["n_speed"])
    values = {n: v[geometry_index] for n, v in GEOMETRIES.items()}
    values.update(
        clamp_length=0.0,
        voltage=np.asarray(voltage)[:, None, None],
        pitch=pitch[None, :, None],
        speed=speed[None, None, :],
    )
    out = evaluate(SPACE, values)
    ok = (out["net_lift_pair"] >= 0) & (out["thrust"] >= 0)
    return ok.reshape(len(voltage), -1).any(axis=1)


def test_lowest_voltage_matches_a_fine_sweep():
    ds = lowest_voltage(SPACE, GEOMETRIES, **GRID)
    fine = np.round(np.arange(0.5, 7.0 + 1e-9, 0.01), 10)
    resolution = ds.attrs["voltage_resolution"]
    assert resolution == pytest.approx((7.0 - 0.5) / 65 / 2**12)
    for i in range(4):
        ok = feasible_any(fine, i)
        found = bool(ds["found"][i])
        assert found == bool(ok.any()), i
        if not found:
            assert np.isnan(float(ds["lowest_voltage"][i]))
            continue
        v = float(ds["lowest_voltage"][i])
        first = fine[np.argmax(ok)]
        if bool(ds["at_lower_bound"][i]):
            assert v == 0.5 and first == 0.5
            continue
        # the bisection bracket is [v - resolution, v]: the fine grid's first feasible voltage
        # lies within one fine step (plus the resolution) of it
        assert abs(first - v) <= 0.01 + resolution, (i, first, v)
        assert feasible_any(np.array([v]), i)[0]
        assert not feasible_any(np.array([v - 2 * resolution]), i)[0]
    assert ds["lowest_voltage"].attrs["units"] == "V"
    assert ds["pitch"].attrs["units"] == "degree"
    # the flapping angle grows with the voltage, the validity flag follows it
    valid = ds["valid"].values == 1
    assert np.all(ds["flapping_angle"].values[valid] <= 20.0)


def test_lowest_voltage_input_checks():
    with pytest.raises(ValueError, match="one length"):
        lowest_voltage(SPACE, {"length": np.ones(2) * 0.04, "width": np.ones(3) * 0.01})
    with pytest.raises(ValueError, match="n_voltage"):
        lowest_voltage(SPACE, GEOMETRIES, n_voltage=1)
