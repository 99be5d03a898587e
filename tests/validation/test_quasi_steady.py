"""Quasi-steady limit of DeLaurier's model against lifting-line theory.

Source: Prandtl's lifting line for an elliptic wing (e.g. Anderson, *Fundamentals of
Aerodynamics*, sec. 5.3): lift slope ``2 pi AR/(2 + AR)`` with a 2-D slope of ``2 pi``, induced
drag ``C_Di = C_L^2 / (pi AR)``. DeLaurier (1993) built his finite-span correction to reproduce
exactly these (his eqs 2-3), so a steady wing (no plunge, ``w -> 0``) must give
``Cn / (2 pi theta_bar) = AR/(2+AR)``, and with full leading-edge suction (``eta_s = 1``) the
streamwise force must be minus the induced drag (model.md section 4).

Tolerances: 1e-3 for the normal-force slope (the required agreement), because the model's dynamic
pressure uses ``V = U sqrt(cos^2 theta + alpha'^2)`` where lifting-line theory uses ``U``: a
relative difference below 1e-4 at theta = 1 deg. 2 % for the induced drag (the required agreement),
because DeLaurier resolves the forces with ``cos theta, sin theta`` where the linear theory uses 1
and theta, differences of relative order theta^2 ~ 1e-3 at 2 deg, plus the V/U factor.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ipmc.physics.aero import AeroParams, section_loads

RHO = 1.225
SPEED = 3.0
CHORD = 0.01
STEADY = 1e-9  # [Hz]: frequency must be > 0; the steady wing has no motion anyway


def _steady(theta, aspect_ratio, params):
    return section_loads(
        SPEED, CHORD, STEADY, 0.0, 0.0, theta, 0.0, 0.0, theta, theta, aspect_ratio, params
    )


@pytest.mark.parametrize("aspect_ratio", [4.0, 8.0, 14.0])
def test_normal_force_slope(aspect_ratio):
    theta = math.radians(1.0)
    loads = _steady(theta, aspect_ratio, AeroParams(friction=0.0))
    cn = loads.normal / (0.5 * RHO * SPEED**2 * CHORD)
    assert cn / (2 * math.pi * theta) == pytest.approx(aspect_ratio / (2 + aspect_ratio), rel=1e-3)


@pytest.mark.parametrize("aspect_ratio", [4.0, 8.0, 14.0])
@pytest.mark.parametrize("exact", [False, True])
def test_induced_drag(aspect_ratio, exact):
    theta = math.radians(2.0)
    params = AeroParams(friction=0.0, suction_efficiency=1.0, exact_theodorsen=exact)
    loads = _steady(theta, aspect_ratio, params)
    q = 0.5 * RHO * SPEED**2 * CHORD
    cl = float(loads.lift) / q
    assert loads.attached
    assert -float(loads.thrust) / q == pytest.approx(cl**2 / (math.pi * aspect_ratio), rel=0.02)


def test_two_dimensional_section_has_no_induced_drag():
    # finite_span=False: the 2-D flat plate with full suction has Cn = 2 pi theta and, in
    # linear theory, zero drag (d'Alembert); what remains is O(theta^3) from the force
    # resolution, here < 1e-3 of the lift.
    theta = math.radians(2.0)
    params = AeroParams(friction=0.0, suction_efficiency=1.0, finite_span=False)
    loads = _steady(theta, np.inf, params)
    q = 0.5 * RHO * SPEED**2 * CHORD
    assert float(loads.normal) / q / (2 * math.pi * theta) == pytest.approx(1.0, rel=1e-3)
    assert abs(float(loads.thrust)) < 1e-3 * abs(float(loads.lift))


def test_sign_sanity_no_flapping_thrust_is_negative_induced_drag():
    # With no flapping and no friction the only streamwise force is the (negative) induced drag
    # (partial suction, eta_s = 0.98, makes it slightly larger, still negative).
    theta = math.radians(5.0)
    loads = _steady(theta, 8.0, AeroParams(friction=0.0))
    assert loads.thrust < 0
    assert loads.lift > 0


def test_sign_sanity_flapping_with_suction_raises_thrust():
    # Plunging at k = 0.3 with the default suction adds a positive mean thrust (Knoller-Betz);
    # without suction (eta_s = 0) the chordwise force cannot produce it.
    theta = math.radians(5.0)
    freq, amp = 15.0, 0.004
    omega = 2 * np.pi * freq
    phase = np.arange(180) * 2 * np.pi / 180
    hd = amp * omega * np.sin(phase)
    hdd = amp * omega**2 * np.cos(phase)

    def mean_thrust(params, amplitude):
        return section_loads(
            SPEED,
            CHORD,
            freq,
            amplitude * hd,
            amplitude * hdd,
            theta,
            0.0,
            0.0,
            theta,
            theta,
            8.0,
            params,
        ).thrust.mean()

    still = mean_thrust(AeroParams(friction=0.0), 0.0)
    flapping = mean_thrust(AeroParams(friction=0.0), 1.0)
    assert flapping > still
    assert flapping > 0
    no_suction = mean_thrust(AeroParams(friction=0.0, suction_efficiency=0.0), 1.0)
    assert no_suction < flapping
