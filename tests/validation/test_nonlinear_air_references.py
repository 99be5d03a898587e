"""The in-air fast large-amplitude model against independent references (docs/model.md 9.8).

(a) at small amplitude: the coupled model of ipmc.physics.aeroelastic; (b) with the air
switched off: the in-vacuo elastica of ipmc.physics.nonlinear (its amplitude peak, with the
linear beam's own peak-to-phase-resonance gap taken out); (c) a Duffing oscillator of one mode,
whose harmonic-balance amplitude-frequency equation at its phase resonance is solved here by
brentq, in vacuo and in air (the strip impedance as the air's added mass and damping).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from ipmc.physics import nonlinear
from ipmc.physics.aero import AeroParams
from ipmc.physics.aeroelastic import coupled_operating_point, strip_impedance
from ipmc.physics.material import IPMC, seed_strain_transfer
from ipmc.physics.modes import cantilever_modes
from ipmc.physics.nonlinear_air import air_resonance, duffing_backbone, large_amplitude_performance
from ipmc.physics.structure import frequency_response, natural_frequencies, operating_point
from ipmc.physics.wing import performance
from ipmc.seed import DRAGONFLIES, SPECIES

MATERIAL = IPMC()
PITCH = math.radians(6.5)
VACUUM = AeroParams(air_density=1e-9)  # Z scales with the density: 1e-9 of the air's


def _voltage(wing, degrees):
    """The voltage whose linear in-vacuo flapping angle is ``degrees``."""
    op = operating_point(wing, MATERIAL, 1.0)
    return math.tan(math.radians(degrees)) * wing.length / float(op.tip_deflection)


@pytest.mark.parametrize("name", DRAGONFLIES)
def test_at_small_amplitude_it_is_the_coupled_model(name):
    wing = SPECIES[name]
    for voltage in (0.02, 0.3):  # a = |W_1| / L_f below and above the table's first 1e-3
        ref, _ = coupled_operating_point(wing, MATERIAL, speed=3.0, pitch=PITCH, voltage=voltage)
        fast = air_resonance(wing, MATERIAL, speed=3.0, pitch=PITCH, voltage=voltage)
        assert fast.converged and fast.in_range
        a = float(fast.first_harmonic) / wing.length
        if a < nonlinear.AMPLITUDES[0]:  # beta = zeta = 1: the same solve, the same numbers
            assert float(fast.first_harmonic) == float(np.abs(ref.tip_deflection))
            assert float(fast.frequency) == float(ref.frequency)
        else:
            # the elastica's hardening at a ~ 5e-3: zeta - 1 = 1.9e-3 (a / 0.1)^2 ~ 5e-6 and
            # beta - 1 ten times less (ipmc.physics.nonlinear's table): 1e-4 bounds both
            assert float(fast.first_harmonic) == pytest.approx(
                float(np.abs(ref.tip_deflection)), rel=1e-4
            )
            assert float(fast.frequency) == pytest.approx(float(ref.frequency), rel=1e-4)


@pytest.mark.parametrize("name", DRAGONFLIES)
def test_without_air_it_is_the_elastica_at_its_phase_resonance(name):
    """The elastica's amplitude peak (nonlinear.resonance) lies below the phase resonance by
    the gap of any lightly damped resonance; the linear beam's own gap (its peak against its
    phase resonance f_1) is taken out, so the comparison is of the large-amplitude physics."""
    wing = SPECIES[name]
    op = operating_point(wing, MATERIAL, 1.0)
    f_1 = natural_frequencies(wing, MATERIAL, 1)[..., 0]
    gap_f = float(f_1 / op.frequency - 1.0)
    gap_w = float(np.abs(frequency_response(wing, MATERIAL, f_1, 1.0).tip_deflection))
    gap_w = gap_w / float(op.tip_deflection) - 1.0
    for degrees in (10.0, 30.0, 45.0):  # up to the fast model's measured reach
        voltage = _voltage(wing, degrees)
        ref = nonlinear.resonance(wing, MATERIAL, voltage)
        fast = air_resonance(wing, MATERIAL, speed=3.0, pitch=0.0, voltage=voltage, aero=VACUUM)
        assert fast.converged and fast.in_range
        # 3e-4: the elastica's Galerkin resonance is 1.1e-4 below the linear beam's and its
        # |W| 2e-4 above (docs/model.md sec. 9.5), which the gap of the linear beam keeps
        assert float(fast.frequency / ref.frequency) - 1.0 == pytest.approx(gap_f, abs=3e-4)
        ratio = float(fast.tip_deflection / ref.tip_deflection) - 1.0
        assert ratio == pytest.approx(gap_w, abs=3e-4)
    assert 30.0 < math.degrees(float(ref.flapping_angle)) < 45.0  # large amplitude reached


def _single_mode():
    modes = cantilever_modes(1)
    return float(modes.eigenvalues[0] ** 4), float(modes.tip_slope[0]), float(modes.tip_value[0])


@pytest.mark.parametrize("air", [False, True])
def test_a_duffing_oscillator_meets_its_harmonic_balance_at_phase_resonance(air):
    """One mode (no static shape, no feedback), a Duffing backbone ``beta = 1 + (3/4) c a^2``:
    at the phase resonance ``lambda^4 beta = Omega^2 + Re z`` and
    ``a = |psi(1) g m_v| |1 + j eta| / |lambda^4 (beta + j eta) - Omega^2 - z|``
    (``Omega^2 = w^2 rho b h L^4 / (Y I)``, ``z = Z L^4 / (Y I)`` the strip's added mass and
    damping; ``z = 0`` in vacuo): the harmonic-balance amplitude equation
    ``[(lambda^4 beta - Omega^2 - Re z)^2 + (eta lambda^4 - Im z)^2] a^2 = |F|^2``."""
    wing = SPECIES["anax_parthenope_julius"]
    cubic = 30.0 if air else 3.0  # the air's damping keeps a ~ 0.1, in vacuo a ~ 0.4
    aero = AeroParams() if air else VACUUM
    speed, voltage = 2.0, 4.0
    lam4, g, tip = _single_mode()
    eta, modulus = MATERIAL.loss_factor, MATERIAL.youngs_modulus
    L, b, h = wing.length, wing.width, wing.thickness
    mass, inertia = MATERIAL.density * b * h, b * h**3 / 12.0
    f_1 = float(natural_frequencies(wing, MATERIAL, 1)[..., 0])

    def z_of(f):
        z = strip_impedance(f, speed, b, 2.0 * L / b, PITCH, aero)
        return complex(z) * L**4 / (modulus * inertia)

    def frequency_at(a):
        beta = 1.0 + 0.75 * cubic * a * a
        target = (2 * math.pi * f_1) ** 2 * mass * beta

        def real_stiffness(f):
            w = 2 * math.pi * f
            return target - (w * w * mass + z_of(f).real * modulus * inertia / L**4)

        return brentq(real_stiffness, 0.5 * f_1, 2.0 * f_1, xtol=1e-14, rtol=1e-14)

    def amplitude_residual(a):
        f = frequency_at(a)
        w = 2 * math.pi * f
        m_v = 6.0 * MATERIAL.strain_scale * seed_strain_transfer(w) * voltage * L / h**2
        omega2 = w * w * mass * L**4 / (modulus * inertia)
        beta = 1.0 + 0.75 * cubic * a * a
        den = lam4 * (beta + 1j * eta) - omega2 - z_of(f)
        return abs(tip * g * m_v) * abs(1 + 1j * eta) / abs(den) - a

    top = 0.3 if air else 0.9  # beta <= 3: the frequency stays in brentq's bracket
    a_ref = brentq(amplitude_residual, 1e-4, top, xtol=1e-15, rtol=1e-14)
    fast = air_resonance(
        wing, MATERIAL, speed=speed, pitch=PITCH, voltage=voltage, aero=aero, n_modes=1,
        static_correction=False, coupling=False, nonlinear=False,
        backbone=duffing_backbone(cubic), tolerance=1e-12,
    )  # fmt: skip
    assert fast.converged and fast.iterations <= 10
    # the fixed point stops at a relative change of 1e-12; the backbone table is
    # interpolated linearly in a^2, in which the Duffing backbone is linear: exact
    assert float(fast.first_harmonic) / L == pytest.approx(a_ref, rel=1e-8)
    assert float(fast.frequency) == pytest.approx(frequency_at(a_ref), rel=1e-9)
    assert float(fast.stiffness_ratio) - 1.0 > 0.1  # the cubic term matters


def test_the_loads_on_the_small_motion_are_the_wings_section75_loads():
    """At small amplitude the motion is the coupled model's (first test), so the cycle means
    on it are wing.performance's (section75, the same kernels): to the motion's 1e-4."""
    wings = [SPECIES[n] for n in DRAGONFLIES]
    for wing in wings:
        ref = performance(wing, MATERIAL, pitch=PITCH, speed=4.0, voltage=0.3)
        fast = large_amplitude_performance(wing, MATERIAL, pitch=PITCH, speed=4.0, voltage=0.3)
        assert fast["converged"]
        # lift and power are quadratic in the 1e-4 motion difference at most; the thrust sits
        # near zero (drag against flapping thrust), so it is compared to the drag's scale
        for name in ("lift", "power", "net_lift_pair", "frequency", "flapping_angle"):
            assert float(fast[name]) == pytest.approx(float(getattr(ref, name)), rel=3e-4), name
        scale = abs(float(ref.lift)) + abs(float(ref.thrust))
        assert abs(float(fast["thrust"]) - float(ref.thrust)) <= 3e-4 * scale
