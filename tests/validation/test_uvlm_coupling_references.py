"""The fixed point with the UVLM's loads (ipmc.physics.uvlm_coupling, model.md sec. 6.12)
against an independent reference: Theodorsen's typical section in plunge.

A rigid plate on a plunge spring with material loss, forced harmonically, in Theodorsen's 2-D
flow has the closed-form response ``W = F0 / (k_s (1 + j eta) - omega^2 m - Z_T)`` with
``Z_T = pi rho b^2 omega^2 - 2 j omega pi rho U b C(k)`` (Bisplinghoff, Ashley & Halfman eq.
5-311, pure plunge, deflection up; ``C`` from scipy's Hankel functions, written out here).
The fixed point iterates the same section with the UVLM's normal force on a plunging pair of
large aspect ratio (its generalized force on the one rigid shape, per unit span), so it must
land on that response within the UVLM's own 3-D and discretisation error, measured below.
The whole file runs in about 10 s of CPU.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import hankel2

from ipmc.physics import uvlm_lattice
from ipmc.physics.aeroelastic_model import _Beam
from ipmc.physics.ritz import RitzBasis
from ipmc.physics.uvlm_coupling import _Loads, _problem, fixed_point

RHO, CHORD, SPEED, K = 1.225, 0.012, 3.0, 0.2  # k = omega b / U
B = CHORD / 2
OMEGA = 2 * SPEED * K / CHORD
MASS = 10 * math.pi * RHO * B**2  # mass ratio 10 [kg/m]
ETA = 0.02


@dataclass(frozen=True)
class _Rigid(RitzBasis):
    """One rigid plunge shape psi = 1 (a typical section on a spring)."""

    def _evaluate(self, xi, derivative):
        xi = np.asarray(xi, dtype=float)
        return np.full((*xi.shape, 1), 0.0 if derivative else 1.0)


def _theodorsen(k):
    h1, h0 = hankel2(1, k), hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def _section():
    """Theodorsen's impedance, the spring at the section's phase resonance in Theodorsen's
    flow, the forcing and the closed-form response (per unit span, L = 1 m)."""
    z_t = math.pi * RHO * B**2 * OMEGA**2 - 2j * OMEGA * math.pi * RHO * SPEED * B * _theodorsen(K)
    spring = OMEGA**2 * MASS + z_t.real  # Re(den) = 0: the phase resonance [N/m^2]
    force = 0.05 * CHORD * abs(spring * (1 + 1j * ETA) - OMEGA**2 * MASS - z_t)  # |W| = 0.05 c
    response = force / (spring * (1 + 1j * ETA) - OMEGA**2 * MASS - z_t)
    return z_t, spring, force, response


def _uvlm_section(aspect_ratio, n_spanwise):
    """The fixed point of the section with the UVLM's loads on a plunging pair of
    ``aspect_ratio`` (pair span / chord), from the Theodorsen response."""
    z_t, spring, force, response = _section()
    bending = np.array([1.0 + 1j * ETA])  # EI / L = 1 + j eta with L = 1 m
    beam = _Beam(
        length=np.ones(1),
        omega=np.array([OMEGA]),
        bending=bending,
        storage_bending=np.ones(1),
        omega2=OMEGA**2 * MASS / bending,
        static_slope=force / bending,  # (EI/L) m_v g = F0 with g = 1
        feedback=np.zeros(1, dtype=complex),
    )
    one = np.ones(1)
    problem = _problem(beam, _Rigid(1, False, np.array([spring]), one, one, one, one), z_t)
    span = 0.5 * aspect_ratio * CHORD  # one wing

    def evaluate(z):
        loads = uvlm_lattice.flapping_pair(
            chord=CHORD, span=span, frequency=OMEGA / (2 * math.pi), pitch=0.0, speed=SPEED,
            plunge_amplitude=complex(z[0]), n_chordwise=3, n_spanwise=n_spanwise,
            steps_per_cycle=32, n_cycles=2,
        )  # fmt: skip
        per_span = np.sum(loads.normal_harmonic) / span  # the generalized force of psi = 1
        return _Loads(q=np.array([per_span]) / bending, power=loads.power, runs=2)

    z, _, records, converged, _ = fixed_point(
        problem, np.array([response]), evaluate, 0.01, 4, "aitken"
    )
    assert converged
    return complex(z[0]) / response, records


def test_plunging_section_with_the_uvlms_loads_lands_on_theodorsens_response():
    # Mass ratio 10, eta = 0.02 at the phase resonance, k = 0.2, |W| = 0.05 c (linear): the
    # air's damping is 97.6 % of the whole, so the amplitude measures the UVLM's damping.
    # Tolerance 8 %, from measurements of the UVLM's plunge impedance on this lattice (3 x 6
    # panels per wing, 32 steps per cycle extrapolated with 16, 2 cycles) at aspect ratio 30:
    # 1.051 + 0.025j times Theodorsen's, which lowers the amplitude by about 5 %; with 48 and
    # 64 steps it is 1.027 + 0.066j and 1.019 + 0.086j (the time step's error), with 4 x 10
    # panels 1.054 + 0.008j; the 3-D deficit at aspect ratio 30 lowers it by a few per cent
    # (at aspect ratio 10: 0.968 + 0.071j). A wrong sign, factor or phase origin of the
    # UVLM's load would be O(1); the 2 UVLM evaluations of the fixed point are the Aitken
    # iteration's (its contraction here is the few per cent by which the UVLM differs).
    ratio_30, records = _uvlm_section(30.0, 6)
    assert abs(ratio_30 - 1.0) < 0.08
    assert len(records) == 2
    # ... and the approach to 2-D: at aspect ratio 10 the 3-D deficit lowers the UVLM's
    # damping by about 8 % against aspect ratio 30 (measured above), so the amplitude is
    # larger by more than 3 %
    ratio_10, _ = _uvlm_section(10.0, 4)
    assert abs(ratio_10) > abs(ratio_30) * 1.03
