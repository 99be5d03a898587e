"""The rod and the fast model against closed forms, the linear model and each other.

Sources: the elastica of a pure moment, a circular arc (tip rotation ``M L / (E I)``, tip at
``L sin(theta) / theta`` and ``L (1 - cos(theta)) / theta``); at small amplitude the project's
linear assumed-modes model (:func:`ipmc.physics.structure.operating_point`, itself checked
against an FE beam to 1e-4, model.md sec. 1.6); at large amplitude the PyElastica rod, the
reference in vacuo (docs/model.md sec. 9). The rod runs at coarse settings here (the suite's
time budget); its biases at these settings are measured in test_rod_convergence.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ipmc.physics import nonlinear, rod
from ipmc.physics.material import IPMC
from ipmc.physics.structure import operating_point
from ipmc.seed import DRAGONFLIES, SPECIES

pytestmark = pytest.mark.slow

COARSE = rod.RodSettings(n_elements=24, n_cycles=6)
ANAX = SPECIES["anax_parthenope_julius"]


def _voltage_for(wing, angle_deg):
    """The voltage at which the linear model's flapping angle is ``angle_deg``."""
    unit = operating_point(wing, IPMC(), 1.0)
    return math.tan(math.radians(angle_deg)) * wing.length / float(unit.tip_deflection)


@pytest.fixture(scope="module")
def small_amplitude():
    """The rod's resonance of Anax at a linear flapping angle of 0.5 deg, and the linear one."""
    voltage = _voltage_for(ANAX, 0.5)
    return rod.rod_resonance(ANAX, IPMC(), voltage, COARSE), operating_point(ANAX, IPMC(), voltage)


def test_rod_under_a_pure_moment_is_the_circular_arc():
    theta, L = math.pi / 2, ANAX.length  # the largest rotation the issue asks for
    settings = rod.RodSettings(n_elements=16)
    static = rod.rod_static(ANAX, IPMC(), theta / L, settings, periods=4.0)
    # the midpoint clamp makes the lumped rotations exact: what is left is the relaxation's
    # (5e-8 after 4 periods, measured; the first-order clamp would be 1/n = 6 % off)
    assert static.tip_rotation == pytest.approx(theta, abs=1e-6)
    # the chord of the discrete arc is the trapezoid rule of int cos, int sin over n - 1
    # intervals: its error is at most (kappa h)^2 / 12 of L (h the element length)
    bound = L * theta**2 / (12.0 * (settings.n_elements - 1) ** 2)
    assert static.tip_position[0] == pytest.approx(L * math.sin(theta) / theta, abs=bound)
    assert static.tip_position[1] == pytest.approx(L * (1 - math.cos(theta)) / theta, abs=bound)
    assert static.residual_speed < 1e-6  # at rest [m/s]


def test_fast_model_under_a_pure_moment_is_the_circular_arc():
    theta = np.linspace(0.05, math.pi / 2, 7)
    x, z, rotation = nonlinear.static_tip(theta)
    # the arc is in the basis (psi_0 = s / L): rounding and 24-node Gauss quadrature only
    np.testing.assert_allclose(rotation, theta, rtol=1e-12)
    np.testing.assert_allclose(x, np.sin(theta) / theta, rtol=1e-12)
    np.testing.assert_allclose(z, (1 - np.cos(theta)) / theta, rtol=1e-12)


def test_rod_at_small_amplitude_agrees_with_the_linear_model(small_amplitude):
    ref, lin = small_amplitude
    # the tolerances; measured at these settings: -0.35 % in frequency (the coarse
    # discretisation and the softened shear, test_rod_convergence.py), +0.6 % in amplitude
    assert ref.frequency == pytest.approx(float(lin.frequency), rel=5e-3)
    assert ref.tip_deflection == pytest.approx(float(lin.tip_deflection), rel=1e-2)
    # W against kappa_e = M_eff / (c11 I): arg(W / M_eff) + arg(c11)
    linear_phase = np.angle(lin.response.tip_deflection / lin.response.actuation_moment)
    linear_phase += np.angle(IPMC().complex_modulus)
    assert ref.phase == pytest.approx(float(linear_phase), rel=1e-2)


@pytest.mark.parametrize("name", DRAGONFLIES)
def test_fast_model_at_small_amplitude_agrees_with_the_linear_model(name):
    wing, material = SPECIES[name], IPMC()
    voltage = _voltage_for(wing, 0.5)
    fast, lin = (
        nonlinear.resonance(wing, material, voltage),
        operating_point(wing, material, voltage),
    )
    # the tolerances; measured: 1.1e-4 in frequency, 2.2e-4 in amplitude (4 mode
    # slopes and the arc against the linear model's 6 corrected modes)
    assert float(fast.frequency) == pytest.approx(float(lin.frequency), rel=5e-3)
    assert float(fast.tip_deflection) == pytest.approx(float(lin.tip_deflection), rel=1e-2)
    phase = np.angle(lin.response.tip_deflection / lin.response.actuation_moment)
    phase += np.angle(material.complex_modulus)  # against kappa_e = M_eff / (c11 I)
    assert float(fast.phase) == pytest.approx(float(phase), rel=1e-2)


def test_fast_model_agrees_with_the_rod_at_large_amplitude(small_amplitude):
    """Anax at a linear flapping angle of 30 deg: the rod's resonance against the fast model's.

    The rod's small-amplitude ratios to the linear model (its coarse-setting bias, the same at
    every amplitude to first order) are divided out, as in ipmc.analysis.beam_validity.
    """
    ref_small, lin_small = small_amplitude
    voltage = _voltage_for(ANAX, 30.0)
    ref = rod.rod_resonance(ANAX, IPMC(), voltage, COARSE)
    fast = nonlinear.resonance(ANAX, IPMC(), voltage)
    bias_f = ref_small.frequency / float(lin_small.frequency)
    bias_w = ref_small.tip_deflection / float(lin_small.tip_deflection)
    # ipmc.analysis.beam_validity.FAST_TOLERANCE (docs/model.md sec. 9.4: the fast model's
    # truncation to the harmonics 1, 3 and the rod's extrapolated steady state)
    assert float(fast.frequency) == pytest.approx(ref.frequency / bias_f, rel=5e-3)
    assert float(fast.flapping_angle) == pytest.approx(
        math.atan(ref.tip_deflection / bias_w / ANAX.length), rel=2e-2
    )
    # and the linear model is off by more than that: the check can fail
    assert float(operating_point(ANAX, IPMC(), voltage).flapping_angle) > 1.05 * ref.flapping_angle
