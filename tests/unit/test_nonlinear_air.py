"""ipmc.physics.nonlinear_air: shapes, convergence flags, out of range, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.nonlinear import AMPLITUDES
from ipmc.physics.nonlinear_air import (
    LOSS_GRID,
    Backbone,
    air_resonance,
    duffing_backbone,
    elastica_backbone,
    large_amplitude_performance,
)
from ipmc.seed import SPECIES

WING = SPECIES["anax_parthenope_julius"]
PITCH = math.radians(6.5)


def test_the_elastica_backbone_starts_linear_and_hardens():
    b = elastica_backbone(0.045)
    assert b.amplitudes[0] == AMPLITUDES[0] and b.largest == AMPLITUDES[-1]
    assert b.stiffness_ratio[0] == 1.0 and b.damping_ratio[0] == 1.0
    assert np.all(np.diff(b.stiffness_ratio) > 0)  # the first mode hardens (model.md 9.4)
    beta, zeta, ratio = b.at(np.array([0.0, 5e-4, 0.5]))
    assert beta[0] == beta[1] == zeta[1] == 1.0  # below the first amplitude: linear
    assert beta[2] > 1.0 and zeta[2] > 1.0 and ratio[2] < 1.0
    assert 0.045 in LOSS_GRID  # the nominal loss factor is tabulated, not interpolated


def test_shapes_broadcast_and_a_point_is_a_function_of_itself_alone():
    voltage = np.array([[1.0], [4.0], [7.0]])
    speed = np.array([1.5, 3.0, 6.0, 9.0])
    r = air_resonance(WING, IPMC(), speed=speed, pitch=PITCH, voltage=voltage)
    assert r.frequency.shape == (3, 4) and r.converged.shape == (3, 4)
    assert r.converged.all() and np.all(r.iterations <= 10)
    alone = air_resonance(WING, IPMC(), speed=3.0, pitch=PITCH, voltage=4.0)
    assert float(alone.tip_deflection) == r.tip_deflection[1, 1]  # bit for bit
    assert float(alone.frequency) == r.frequency[1, 1]
    # more voltage, more amplitude; more speed, more aerodynamic damping
    assert np.all(np.diff(r.flapping_angle, axis=0) > 0)
    assert np.all(np.diff(r.flapping_angle, axis=1) < 0)


def test_beyond_the_table_the_point_is_out_of_range_with_nan_outputs():
    # a short Duffing table: the amplitude leaves it at a large voltage in near vacuum
    from ipmc.physics.aero import AeroParams

    short = duffing_backbone(0.0, largest=0.05)
    r = air_resonance(
        WING, IPMC(), speed=3.0, pitch=0.0, voltage=np.array([0.1, 5.0]),
        aero=AeroParams(air_density=1e-9), backbone=short,
    )  # fmt: skip
    assert r.in_range.tolist() == [True, False]
    assert np.isfinite(r.tip_deflection[0]) and np.isnan(r.tip_deflection[1])
    assert not r.converged[1]
    out = large_amplitude_performance(
        Wing(WING.length, WING.width, WING.thickness * np.array([1.0, 0.2])),
        IPMC(), pitch=PITCH, speed=1.0, voltage=7.0,
    )  # fmt: skip
    assert out["lift"].shape == (2,) and out["converged"].dtype == bool
    assert np.all(np.isnan(out["lift"][~out["converged"]]))


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"voltage": np.nan}, ValueError, "voltage"),
        ({"speed": 0.0}, ValueError, "speed"),
        ({"tolerance": 0.1}, ValueError, "tolerance"),
        ({"max_iterations": 0}, ValueError, "max_iterations"),
        ({"backbone": "elastica"}, TypeError, "backbone"),
        ({"start": -1.0}, ValueError, "start"),
    ],
)
def test_bad_input_is_refused_naming_the_parameter(kwargs, error, match):
    args = {"speed": 3.0, "pitch": PITCH, "voltage": 1.0} | kwargs
    with pytest.raises(error, match=match):
        air_resonance(WING, IPMC(), **args)


def test_bad_coupling_and_objects_are_refused():
    with pytest.raises(ValueError, match="coupling"):
        large_amplitude_performance(WING, IPMC(), pitch=PITCH, speed=3.0, coupling="one-way")
    with pytest.raises(TypeError, match="wing"):
        air_resonance("wing", IPMC(), speed=3.0, pitch=PITCH)
    assert isinstance(duffing_backbone(1.0), Backbone)
