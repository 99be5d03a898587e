"""Unit tests of ipmc.physics.nonlinear: shapes, broadcasting, the table, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from ipmc.physics import nonlinear as nl
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.seed import SPECIES


def test_resonance_broadcasts_wings_and_voltages_like_one_call_per_point():
    wing = Wing(length=np.array([0.03, 0.05, 0.07]), width=0.01, thickness=3e-4)
    voltage = np.array([[0.5], [2.0]])
    r = nl.resonance(wing, IPMC(), voltage)
    assert r.frequency.shape == r.tip_deflection.shape == (2, 3)
    assert r.coefficients.shape == (2, 3, nl.N_MODES + 1, len(nl.HARMONICS))
    one = nl.resonance(Wing(length=0.05, width=0.01, thickness=3e-4), IPMC(), 2.0)
    # a point's result does not depend on the other points of the call (interpolation only)
    assert float(one.tip_deflection) == pytest.approx(r.tip_deflection[1, 1], rel=1e-12)
    assert float(one.frequency) == pytest.approx(r.frequency[1, 1], rel=1e-12)


def test_the_response_is_linear_at_small_voltage_and_odd_in_the_voltage():
    wing = SPECIES["anax_parthenope_julius"]
    small = nl.resonance(wing, IPMC(), np.array([1e-3, 2e-3, -2e-3]))
    # below the table's first amplitude the response is linear by construction (rounding)
    assert small.tip_deflection[1] / small.tip_deflection[0] == pytest.approx(2.0, rel=1e-12)
    assert small.tip_deflection[2] == pytest.approx(small.tip_deflection[1], rel=1e-12)


def test_beyond_the_table_the_outputs_are_nan_and_flagged():
    r = nl.resonance(SPECIES["sympetrum_frequens"], IPMC(), np.array([1.0, 50.0]))
    assert bool(r.in_range[0]) and not bool(r.in_range[1])
    assert np.isfinite(r.tip_deflection[0]) and np.isnan(r.tip_deflection[1])


def test_backbone_hardens_and_the_table_converged():
    table = nl.response_table(0.045)
    centre = table.detunings.size // 2
    assert table.converged.all()
    assert np.all(np.diff(table.omega[:, centre]) >= -1e-12)  # the first mode hardens
    # the drive is in quadrature with the tip on the backbone (its definition)
    np.testing.assert_allclose(table.drive_phase[:, centre], np.pi / 2, atol=1e-9)


def test_tangent_angle_is_zero_at_the_clamp():
    r = nl.resonance(SPECIES["aeshna_multicolor"], IPMC(), 3.0)
    theta = r.tangent_angle(np.array([0.0, 0.02, 0.04]))
    assert theta.shape == (len(nl.HARMONICS), 3)
    assert np.all(np.abs(theta[:, 0]) < 1e-12)  # psi_n(0) = 0 up to rounding


def test_bad_input_is_refused_before_any_work():
    wing = SPECIES["aeshna_multicolor"]
    with pytest.raises(ValueError, match="voltage must be nonzero"):
        nl.resonance(wing, IPMC(), 0.0)
    with pytest.raises(ValueError, match="voltage must be finite"):
        nl.resonance(wing, IPMC(), np.nan)
    many = IPMC(loss_factor=np.linspace(0.01, 0.1, nl.MAX_LOSS_FACTORS + 1))
    with pytest.raises(ValueError, match=r"IPMC\.loss_factor: the fast model tabulates"):
        nl.resonance(wing, many, 1.0)
    with pytest.raises(ValueError, match="loss_factor must lie in"):
        nl.response_table(0.0)
    with pytest.raises(TypeError, match="wing must be"):
        nl.resonance("wing", IPMC(), 1.0)
    with pytest.raises(ValueError, match="curvature_length must be finite"):
        nl.static_tip(np.inf)
