"""Pure plunge of a 2-D section against Garrick (1936), thrust and power.

Source: Garrick, I.E. (1936), NACA Report 567, "Propulsion of a flapping and oscillating
airfoil": for a plate plunging as ``h = -h0 cos(wt)`` in a stream ``U`` the mean thrust
coefficient per ``rho U^2 c / 2`` is ``C_T = pi k^2 (h0/b)^2 (F^2 + G^2)`` and the mean input
power coefficient per ``rho U^3 c / 2`` is ``C_P = pi k^2 (h0/b)^2 F`` (``b = c/2``,
``k = c w/(2U)``), so the propulsive efficiency is ``(F^2 + G^2) / F``. Garrick's thrust is the
full leading-edge suction of linear theory, hence the test runs DeLaurier's model with
``eta_s = 1``, no friction, no stall, no finite-span correction, ``theta = 0`` (model.md sec. 4).

Tolerance 1e-4 relative (required against Garrick's closed form): DeLaurier's dynamic pressure uses
``V = U sqrt(1 + alpha'^2)`` where linear theory has ``U``; with ``k h0 / b = 1e-3`` that is a
relative change of order 1e-6, and the 64-phase mean of a trigonometric polynomial of degree < 64 is
exact. For the exact case the reference ``F, G`` come from scipy's Hankel functions written out
here; for Scherer's form they come from :func:`ipmc.physics.aero.lift_deficiency`, which is
legitimate only for the claim "the thrust is Garrick's with the same F, G" (the F, G themselves are
checked in test_theodorsen.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import hankel2

from ipmc.physics.aero import AeroParams, lift_deficiency, section_loads

RHO = 1.225
SPEED = 4.0
CHORD = 0.012
N_PHASE = 64
K_VALUES = [0.05, 0.1, 0.2, 0.5, 1.0, 2.0]


def theodorsen_reference(k):
    h1 = hankel2(1, k)
    h0 = hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def _params(exact):
    return AeroParams(
        suction_efficiency=1.0,
        friction=0.0,
        stall_angle_max=math.inf,
        finite_span=False,
        exact_theodorsen=exact,
    )


def _plunge_loads(k, exact, ka=1e-3):
    omega = 2.0 * SPEED * k / CHORD
    b = CHORD / 2.0
    h0 = ka * b / k
    phase = np.arange(N_PHASE) * 2.0 * np.pi / N_PHASE
    hd = h0 * omega * np.sin(phase)  # h = -h0 cos(wt), positive down
    hdd = h0 * omega**2 * np.cos(phase)
    loads = section_loads(
        SPEED, CHORD, omega / (2 * np.pi), hd, hdd, 0.0, 0.0, 0.0, 0.0, 0.0, np.inf, _params(exact)
    )
    return loads, h0 / b, hd


@pytest.mark.parametrize("k", K_VALUES)
def test_thrust_exact_theodorsen(k):
    loads, h0_b, _ = _plunge_loads(k, exact=True)
    c = theodorsen_reference(k)
    garrick = math.pi * k**2 * h0_b**2 * abs(c) ** 2
    ct = loads.thrust.mean() / (0.5 * RHO * SPEED**2 * CHORD)
    assert ct == pytest.approx(garrick, rel=1e-4)


@pytest.mark.parametrize("k", K_VALUES)
def test_thrust_scherer(k):
    loads, h0_b, _ = _plunge_loads(k, exact=False)
    c = lift_deficiency(k)  # same F, G as the model uses (see module docstring)
    garrick = math.pi * k**2 * h0_b**2 * abs(c) ** 2
    ct = loads.thrust.mean() / (0.5 * RHO * SPEED**2 * CHORD)
    assert ct == pytest.approx(garrick, rel=1e-4)


@pytest.mark.parametrize("k", [0.1, 0.5, 2.0])
def test_power_garrick(k):
    # Garrick's mean input power, same conditions and the same 1e-4 tolerance.
    loads, h0_b, _ = _plunge_loads(k, exact=True)
    f = theodorsen_reference(k).real
    cp = loads.power.mean() / (0.5 * RHO * SPEED**3 * CHORD)
    assert cp == pytest.approx(math.pi * k**2 * h0_b**2 * f, rel=1e-4)


@pytest.mark.parametrize("exact", [True, False])
def test_power_is_minus_force_times_velocity(exact):
    # Pure plunge, attached, theta = theta_a = 0: the only moving point force is the normal
    # force N (positive up) on a plate moving with velocity hd (positive down), so the power the
    # wing puts into the air is -(force on the wing) . (wing velocity) = -(N)(-hd) = N hd, at
    # every instant (not only on average). Suction acts along the chord, which does not move.
    # Tolerance: rounding only.
    for suction in (0.0, 1.0):
        params = AeroParams(
            suction_efficiency=suction,
            friction=0.0,
            stall_angle_max=math.inf,
            exact_theodorsen=exact,
        )
        omega = 2 * np.pi * 20.0
        phase = np.arange(90) * 2 * np.pi / 90
        h0 = 0.004
        hd = h0 * omega * np.sin(phase)
        hdd = h0 * omega**2 * np.cos(phase)
        loads = section_loads(3.0, 0.01, 20.0, hd, hdd, 0.0, 0.0, 0.0, 0.0, 0.0, 8.0, params)
        np.testing.assert_allclose(loads.power, loads.normal * hd, rtol=1e-12, atol=1e-18)


def test_efficiency_garrick():
    # Garrick's efficiency (F^2 + G^2)/F at k = 0.5 (exact C), 1e-4 relative as above.
    k = 0.5
    loads, _, _ = _plunge_loads(k, exact=True)
    c = theodorsen_reference(k)
    efficiency = loads.thrust.mean() * SPEED / loads.power.mean()
    assert efficiency == pytest.approx(abs(c) ** 2 / c.real, rel=1e-4)
