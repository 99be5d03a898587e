"""Validation of the two-way aeroelastic coupling (docs/model.md sec. 3.8) against independent
references: the energy balance through the strip kernel's own power, the in-vacuo beam, the
still-air apparent mass, and Theodorsen's typical section in plunge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.special import hankel2

from ipmc.physics import structure
from ipmc.physics.aero import AeroParams
from ipmc.physics.aeroelastic import coupled_response, phase_resonance
from ipmc.physics.aeroelastic_balance import Flow, solve
from ipmc.physics.aeroelastic_model import BalanceSettings, _Beam
from ipmc.physics.material import IPMC
from ipmc.physics.ritz import RitzBasis
from ipmc.physics.wing import performance
from ipmc.seed import DRAGONFLIES, SPECIES

MATERIAL = IPMC()
PITCH = math.radians(6.5)


@pytest.mark.parametrize("species", DRAGONFLIES)
def test_energy_budget_closes_through_the_strip_kernels_power(species):
    # The actuator's power must equal the material dissipation plus the aerodynamic input
    # power that the strip kernel itself computes on the coupled motion (20 Gauss strips, 180
    # phases: an independent path, time-domain products of dN and hd), at 1 and 3 V and 1, 3
    # and 5.1 m/s, where the flow stays attached. 1e-9: the balance stops at a relative change
    # of 1e-10, and the quadratures of the remainder (the series, 8 stations) are converged
    # far below it (model.md sec. 3.8.5); a wrong sign or factor of 2 would be O(1).
    wing = SPECIES[species]
    speed = np.array([1.0, 3.0, 5.1])[None, :]
    voltage = np.array([1.0, 3.0])[:, None]
    r = performance(wing, MATERIAL, pitch=PITCH, speed=speed, voltage=voltage, method="strip")
    attached = r.attached_fraction > 1.0 - 1e-12  # a Gauss-weighted sum of ones: 1 to rounding
    assert attached.sum() >= 4 and r.coupling_converged.all()
    budget = r.power_actuator - r.power_structural - r.power
    assert np.max(np.abs(budget[attached] / r.power_actuator[attached])) < 1e-9
    rel = np.abs(r.power_aeroelastic - r.power) / r.power
    assert np.max(rel[attached]) < 1e-9
    # and from 3 m/s on the air takes more than the material dissipates (model.md 3.8)
    fast = attached & (speed >= 3.0)
    assert np.all(r.power[fast] > r.power_structural[fast])


def test_zero_air_density_gives_the_beam_in_vacuo():
    # With no air the coupled solve is the in-vacuo beam of ipmc.physics.structure: the same
    # Ritz model written as the statically corrected modal sums. 1e-12: rounding of two
    # arithmetic paths of a sum of 7 terms (condition ~1 away from the antiresonance).
    wing = SPECIES["anax_parthenope_julius"]
    f = np.array([2.0, 6.0, 8.2, 8.3, 12.0])
    thin = AeroParams(air_density=1e-300)
    air = coupled_response(wing, MATERIAL, f, speed=3.0, pitch=PITCH, voltage=2.0, aero=thin)
    vac = structure.frequency_response(wing, MATERIAL, f, voltage=2.0)
    np.testing.assert_allclose(air.tip_deflection, vac.tip_deflection, rtol=1e-12)
    np.testing.assert_allclose(air.tip_slope, vac.tip_slope, rtol=1e-12)
    xi = np.linspace(0.05, 1.0, 9)
    np.testing.assert_allclose(
        air.deflection(xi), vac.deflection(xi * wing.length), rtol=1e-11, atol=1e-15
    )
    assert np.all(np.abs(air.power_aerodynamic) < 1e-250 * air.power_actuator)
    # the phase resonance is then the natural frequency (closed form, model.md sec. 1.5)
    frequency, found = phase_resonance(wing, MATERIAL, speed=3.0, pitch=PITCH, aero=thin)
    lam1 = 1.875104068711961  # root of cos(l) cosh(l) = -1 (Blevins)
    f1 = (
        lam1**2
        / (2 * math.pi * wing.length**2)
        * math.sqrt(MATERIAL.youngs_modulus * wing.thickness**2 / (12 * MATERIAL.density))
    )
    assert found and float(frequency) == pytest.approx(f1, rel=1e-12)


@pytest.mark.parametrize("species", DRAGONFLIES)
def test_still_air_lowers_the_frequency_by_the_apparent_mass(species):
    # In still air (U -> 0, attached) the only load is the apparent mass of the flat plate,
    # per unit span rho pi c^2 / 4 (2-D, Theodorsen's pi rho b^2; DeLaurier's dNa), uniform
    # over the span, so it projects on the first mode as itself: f = f_1 / sqrt(1 + m_a/m).
    # 1e-9: the circulatory terms left at U = 1e-5 m/s are of order (C1 C2 / k^2) ~ 1e-10.
    wing = SPECIES[species]
    frequency, found = phase_resonance(wing, MATERIAL, speed=1e-5, pitch=0.0)
    f1 = float(structure.natural_frequencies(wing, MATERIAL, 1)[0])
    m = MATERIAL.density * wing.width * wing.thickness
    m_a = 1.225 * math.pi * wing.width**2 / 4.0
    assert found and float(frequency) == pytest.approx(f1 / math.sqrt(1 + m_a / m), rel=1e-9)
    # the apparent mass does no work: the linear coupling takes no power from the beam (the
    # full strip theory would not be attached here: hd / U -> infinity, model.md sec. 3.8.6)
    r = coupled_response(wing, MATERIAL, frequency, speed=1e-5, pitch=0.0, nonlinear=False)
    assert abs(float(r.power_aerodynamic)) < 1e-4 * float(r.power_actuator)


@dataclass(frozen=True)
class _Rigid(RitzBasis):
    """One rigid plunge shape psi = 1 (a typical section on a spring)."""

    def _evaluate(self, xi, derivative):
        xi = np.asarray(xi, dtype=float)
        return np.full((*xi.shape, 1), 0.0 if derivative else 1.0)


def _theodorsen(k):
    h1, h0 = hankel2(1, k), hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def test_typical_section_in_plunge_reproduces_theodorsens_forced_response():
    # A rigid plate of mass m per span on a plunge spring k_s (1 + j eta), forced by F0, in
    # Theodorsen's 2-D flow (Bisplinghoff, Ashley & Halfman eq. 5-311, pure plunge, h down):
    #   lift = pi rho b^2 hdd + 2 pi rho U b C(k) hd,  b = c/2, k = omega b / U,
    # so the deflection (up, W = -h) is W = F0 / (k_s (1 + j eta) - omega^2 m - Z_T) with
    #   Z_T = pi rho b^2 omega^2 - 2 j omega pi rho U b C(k).
    # The coupled solve runs on the one rigid shape with the exact Theodorsen function at an
    # aspect ratio of 1e6. 1e-5: Jones' factor AR/(2 + AR) differs from 1 by 2e-6, and the
    # nonlinear remainder at 1e-4 of the chord is of order (1e-4)^2.
    rho, c, u, m, k_s, eta = 1.225, 0.02, 5.0, 0.05, 400.0, 0.045
    omega = 2 * math.pi * np.array([4.0, 12.0, 14.0, 20.0, 60.0])  # k = 0.05 .. 0.75
    f0 = 1e-4 * k_s * c  # a small forcing: amplitudes ~1e-4 of the chord
    n = omega.size
    bending = np.full(n, 1.0 + 1j * eta)  # EI/L = 1 + j eta with L = 1 m
    beam = _Beam(
        length=np.ones(n),
        omega=omega,
        bending=bending,
        storage_bending=np.ones(n),
        omega2=omega**2 * m / bending,
        static_slope=np.full(n, f0) / bending,  # (EI/L) m_v g = F0 with g = 1
        feedback=np.zeros(n, dtype=complex),
    )
    one = np.ones(1)
    basis = _Rigid(1, False, np.array([k_s]), one, one, one, one)
    flow = Flow(speed=np.full(n, u), chord=np.full(n, c), pitch=np.zeros(n),
                aspect_ratio=np.full(n, 1e6))  # fmt: skip
    aero = AeroParams(exact_theodorsen=True, air_density=rho, stall_angle_max=math.inf)
    state, _, _, change, power = solve(beam, basis, flow, aero, True, BalanceSettings())
    b = c / 2
    z_t = math.pi * rho * b**2 * omega**2 - 2j * omega * math.pi * rho * u * b * _theodorsen(
        omega * b / u
    )
    expected = f0 / (k_s * (1 + 1j * eta) - omega**2 * m - z_t)
    np.testing.assert_allclose(state[:, 0], expected, rtol=1e-5)
    assert np.all(change <= 1e-10)
    # the energy budget of the section: input = spring loss + aerodynamic work, to a few
    # times the balance's stopping tolerance (1e-10 on the relative change)
    np.testing.assert_allclose(power[0], power[1] + power[2], rtol=1e-9)
