"""Unit tests of ipmc.physics.rod: PyElastica's frames, inputs, the state and the extrapolation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ipmc.physics import rod, rod_elastica
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC

WING = Wing(length=0.04, width=0.01, thickness=3e-4)
COARSE = rod.RodSettings(n_elements=8, n_cycles=4)

RELAX_PERIODS = 3.0
"""Relaxation time of :func:`_relaxed_tip_under_torque` [first-mode periods]. The damper is
critical for the first mode (rate 2 omega_1), so every mode decays at least like
exp(-omega_1 t): at 3 periods omega_1 t = 6 pi. Measured with 8 elements (tip rotation under
the bending moment, relative to M L / B): 2.2e-6 after 3 periods, 1.9e-4 after 2, 1.6e-12
after 6, against the assertion's 1e-3 (a margin of 450); the twist of the tip element under the
axial torque, d1 . y = -2.99e-3, is the same after 2, 3 and 6 periods (3 times the asserted
1e-3). The former 6 periods cost 0.2 s more; the test's time is PyElastica's import and,
on a cold numba cache, its compilation (34 s, which no step count changes)."""


def _relaxed_tip_under_torque(axis: int, torque: float):
    """A tip torque on PyElastica's ``external_torques[axis]`` of the last element, relaxed."""
    ea = rod_elastica._import_elastica()
    sec = rod._section(WING, IPMC())
    settings = rod.RodSettings(n_elements=8, rotary_ratio=0.01)
    dt = rod_elastica._stable_step(sec, settings)

    class TipTorque(ea.NoForces):
        def apply_torques(self, system, time=0.0):
            system.external_torques[axis, -1] += torque

    f1 = rod.first_natural_frequency(WING, IPMC())
    damping = 4.0 * math.pi * f1  # critical for the first mode (as rod_static)
    sim, body = rod_elastica._simulator(ea, sec, settings, lambda t: (0.0, 0.0), 0.0, dt, damping)
    sim.add_forcing_to(body).using(TipTorque)
    sim.finalize()
    stepper = ea.PositionVerlet()
    t = 0.0
    for _ in range(math.ceil(RELAX_PERIODS / f1 / dt)):
        t = stepper.step(sim, t, dt)
    return np.array(body.position_collection), np.array(body.director_collection)


def test_a_tip_torque_about_the_rod_axis_twists_it_without_moving_it():
    """PyElastica's torques are in the material frame: index 2 is about d3, the rod's axis.

    Why a tip torque may seem not to move the rod: a torque that is, in the material frame,
    about the rod's own axis twists the last element (its d1 turns) and moves no node; the
    same torque on index 1 (about d2) bends the rod (its tip rotates by about M L / B).
    """
    moment = 1e-6  # [N m]
    positions, directors = _relaxed_tip_under_torque(2, moment)
    assert np.max(np.abs(positions[1:])) < 1e-12  # no node left the x axis
    assert abs(directors[0, 1, -1]) > 1e-3  # d1 of the tip element turned about x (twist)
    positions, directors = _relaxed_tip_under_torque(1, moment)
    bending = 4.546e8 * 0.01 * (3e-4) ** 3 / 12.0
    rotation = math.atan2(directors[2, 2, -1], directors[2, 0, -1])
    # the follower moment on the last element of the midpoint-clamped rod: kappa = M / B over
    # the free length (rod.py docstring); 1e-3: the rod's shear and extension under no force
    assert rotation == pytest.approx(moment * WING.length / bending, rel=1e-3)
    assert positions[2, -1] > 0.0  # about d2 = -y, a positive moment bends towards +z


def test_settings_and_inputs_are_checked_before_any_work():
    with pytest.raises(ValueError, match=r"RodSettings\.n_elements"):
        rod.RodSettings(n_elements=3)
    with pytest.raises(ValueError, match=r"RodSettings\.courant"):
        rod.RodSettings(courant=1.5)
    with pytest.raises(ValueError, match="exactly one of voltage"):
        rod.rod_response(WING, IPMC(), 10.0, settings=COARSE)
    with pytest.raises(ValueError, match=r"Wing\.length must be a scalar"):
        rod.rod_response(Wing(length=[0.04, 0.05], width=0.01, thickness=3e-4), IPMC(), 10.0, 1.0)
    with pytest.raises(ValueError, match="frequency must be finite and > 0"):
        rod.rod_response(WING, IPMC(), -1.0, 1.0)
    with pytest.raises(ValueError, match="initial must be"):
        rod.rod_response(WING, IPMC(), 10.0, 1.0, settings=COARSE, initial=((1,), np.zeros(3)))
    with pytest.raises(TypeError, match="wing must be"):
        rod.rod_static("wing", IPMC(), 1.0)


def test_element_centres_span_the_free_length():
    s = rod.element_centres(WING, COARSE)
    assert s.shape == (8,) and s[0] == 0.0 and s[-1] == pytest.approx(WING.length)


def test_set_state_places_the_arc_of_a_constant_angle_rate():
    """Nodes, directors and rates of a state given by tangent angles (an exact arc here)."""
    ea = rod_elastica._import_elastica()
    sec = rod._section(WING, IPMC())
    body = rod_elastica._build_rod(ea, sec, COARSE)
    dl = WING.length / 7
    angle = 0.3 * np.arange(8)
    rod_elastica._set_state(body, angle, 2.0 * np.ones(8), dl)
    d = np.diff(body.position_collection, axis=1)
    np.testing.assert_allclose(np.arctan2(d[2], d[0]), angle, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(d, axis=0), dl, rtol=1e-12)
    np.testing.assert_allclose(body.director_collection[2, 0], np.cos(angle), atol=1e-12)
    np.testing.assert_allclose(body.omega_collection[1], 2.0)


def test_extrapolation_recovers_a_geometric_sequence():
    """Aitken's limit of ``Z_n = Z + B mu^n`` is ``Z`` exactly (the steady-state reading)."""
    mu, limit, b = 0.8 * np.exp(0.3j), 1.0 - 0.5j, 0.4 + 0.1j
    n = np.arange(6)
    cycles = np.zeros((6, 3, rod._HARMONICS), dtype=complex)
    cycles[:, 1, 1] = limit + b * mu**n
    cycles[:, 1, 3] = 0.1 * (limit + b * mu**n)  # another harmonic with the same ratio
    extrapolated, change = rod._extrapolate(cycles)
    assert extrapolated[1, 1] == pytest.approx(limit, abs=1e-12)
    assert extrapolated[1, 3] == pytest.approx(0.1 * limit, abs=1e-12)
    assert change == pytest.approx(abs(b * mu**5) / abs(limit), rel=1e-9)
