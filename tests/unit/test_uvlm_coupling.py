"""Unit tests of ipmc.physics.uvlm_coupling and of the lattice's normal-force harmonic
(ipmc.physics.uvlm_lattice.PairLoads.normal_harmonic, project_normal_force), model.md sec. 6.12.

The UVLM runs use the coarsest meshes that the checked property allows (2-4 panels each way,
16 steps per cycle, 2 cycles, no time extrapolation): the identities checked hold on any
lattice and time step, and each run takes about a second.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ipmc.physics import uvlm, uvlm_lattice
from ipmc.physics.aero import AeroParams
from ipmc.physics.aeroelastic import coupled_operating_point, coupled_response, strip_impedance
from ipmc.physics.aeroelastic_balance import Flow, _attached_remainder, _Context
from ipmc.physics.aeroelastic_model import BalanceSettings, _impedance
from ipmc.physics.material import IPMC
from ipmc.physics.uvlm_coupling import (
    _budget,
    _Loads,
    _strip_problem,
    fixed_point,
    uvlm_coupled_motion,
)
from ipmc.seed import SPECIES

ANAX = SPECIES["anax_parthenope_julius"]
MATERIAL = IPMC()
PITCH = math.radians(6.5)
SPEED = 5.1
COARSE = {
    "n_chordwise": 2,
    "n_spanwise": 3,
    "steps_per_cycle": 16,
    "n_cycles": 2,
    "time_extrapolation": False,
}


def _strip_motion(aero=AeroParams()):  # noqa: B008 -- frozen, immutable default
    strip, found = coupled_operating_point(ANAX, MATERIAL, speed=SPEED, pitch=PITCH, aero=aero)
    assert bool(found) and bool(strip.converged)
    return strip, _strip_problem(ANAX, MATERIAL, strip, SPEED, PITCH, 1.0, aero)


# --------------------------------------------------------------------------------------------
# the lattice's normal force and its projection


def test_projection_of_a_known_load_distribution():
    # A uniform load n0 per unit span on n equal strips of width h over [0, Y]: N_i = n0 h.
    # The rule takes each strip's shape as the mean of its two stations, so it integrates
    # 1 and y exactly (n0 Y, n0 Y^2 / 2) and y^2 as the trapezoid rule, n0 (Y^3/3 + Y h^2/6)
    # (the trapezoid's error (Y h^2 / 12) f'' in closed form). 1e-13: rounding of 7 sums.
    n, span, n0 = 7, 0.053, 2.5 - 0.5j
    stations = uvlm_lattice.span_stations(span, n)
    h, top = stations[1], stations[-1]
    shapes = np.stack([np.ones_like(stations), stations, stations**2], axis=-1)
    p = uvlm_lattice.project_normal_force(np.full(n, n0 * h), shapes)
    expected = n0 * np.array([top, top**2 / 2, top**3 / 3 + top * h**2 / 6])
    np.testing.assert_allclose(p, expected, rtol=1e-13)


def test_projection_rejects_mismatched_shapes():
    with pytest.raises(ValueError, match=r"shapes must have shape \(n_spanwise \+ 1, K\)"):
        uvlm_lattice.project_normal_force(np.ones(3), np.ones((3, 2)))
    with pytest.raises(ValueError, match="must be finite"):
        uvlm_lattice.project_normal_force(np.ones(2), np.full((3, 1), np.nan))


def test_normal_force_is_the_lifts_harmonic_and_does_the_lattices_work():
    # Zero pitch: the wind axes' z is minus the geometry's z, so the wing's lift harmonic is
    # the sum of the strips' normal-force harmonics (the lift is the mean of the two mirror
    # images, the normal force the first wing's: equal by symmetry). 1e-12: rounding.
    span, chord, frequency = 0.053, 0.012, 8.0
    shape = 1e-3 * (0.8 + 0.6j)

    def deflection(y):
        return shape * (np.asarray(y) / span) ** 2

    loads = uvlm_lattice.flapping_pair(
        chord=chord, span=span, frequency=frequency, pitch=0.0, speed=3.0,
        deflection=deflection, **COARSE,
    )  # fmt: skip
    n = loads.normal_harmonic
    assert n.shape == (COARSE["n_spanwise"],) and not n.flags.writeable
    assert abs(np.sum(n) - loads.lift_harmonic) < 1e-12 * abs(loads.lift_harmonic)
    # The lattice's power is -sum F . (x_s - x_(s-1)) / dt over the last cycle; the panels
    # heave by the mean of their stations' W, whose backward difference has the first
    # harmonic W (1 - e^{-j w dt}) / dt, and the cycle mean of a product with a pure first
    # harmonic is exactly (1/2) Re(F_1 conj(V_1)) on the sampled cycle. So the power is
    # minus the work of the normal-force harmonic on that velocity, to rounding (1e-12): a
    # wrong sign, phase origin or strip order would be O(1).
    stations = uvlm_lattice.span_stations(span, COARSE["n_spanwise"])
    omega, dt = 2 * math.pi * frequency, loads.delta_time
    velocity = (1 - np.exp(-1j * omega * dt)) / dt
    heave = deflection(stations)
    work = np.sum(n * np.conj(0.5 * (heave[:-1] + heave[1:])))  # the panel centres' heave
    power = -0.5 * np.real(np.conj(velocity) * work)
    assert loads.power == pytest.approx(power, rel=1e-12)
    # the runs carry it too, and one run is the result itself
    assert np.array_equal(loads.runs[0]["normal_harmonic"], n)


# --------------------------------------------------------------------------------------------
# the fixed point's machinery without the UVLM


def _strip_loads(problem, aero=AeroParams()):  # noqa: B008 -- frozen, immutable default
    """The strip theory's own loads on a motion: its linear part and the harmonic balance's
    remainder (the lead's kernel path, ipmc.physics.aeroelastic_balance)."""
    beam = problem.beam
    flat = [np.array([v]) for v in (SPEED, ANAX.width, PITCH)]
    frequency = beam.omega / (2 * math.pi)
    z_aero, factors = _impedance(frequency, flat[0], flat[1], 2 * beam.length / flat[1],
                                 flat[2], aero)  # fmt: skip
    flow = Flow(*flat, aspect_ratio=2 * beam.length / flat[1])
    context = _Context(
        problem.basis, BalanceSettings(), flow, z_aero, factors, aero, {}, beam.omega
    )

    def evaluate(z):
        q, stalled = _attached_remainder(context, np.arange(1), beam, z[None])
        assert not stalled.any()  # the point's stations stay attached over the cycle
        return _Loads(q=problem.air[0] * z + q[0], power=math.nan, runs=0)

    return evaluate


def test_the_strip_theorys_own_loads_leave_the_strip_motion_where_it_is():
    # With the strip theory's loads in place of the UVLM's, the first update must return the
    # coupled strip motion itself: the preconditioner, the beam's constants, the feedback and
    # the state are the lead's. 1e-9: the strip balance stopped at a relative change of 1e-10
    # (model.md sec. 3.8.3); a wrong constant or sign would be O(1).
    strip, problem = _strip_motion()
    z0 = np.reshape(strip.coordinates, -1)
    z, loads, records, converged, runs = fixed_point(
        problem, z0, _strip_loads(problem), 1e-6, 3, "none"
    )
    assert converged and len(records) == 1 and runs == 0
    assert records[0]["change"] < 1e-9
    # and the energy budget on it is the strip solve's (the same products: rounding)
    (actuator, structural, aerodynamic), _, _ = _budget(problem, z, loads.q)
    assert actuator == pytest.approx(float(strip.power_actuator), rel=1e-9)
    assert structural == pytest.approx(float(strip.power_structural), rel=1e-9)
    assert aerodynamic == pytest.approx(float(strip.power_aerodynamic), rel=1e-9)


@pytest.mark.parametrize("relaxation", ["aitken", "none"])
def test_a_linear_aerodynamics_converges_to_the_coupled_solve_at_its_density(relaxation):
    # An 'aerodynamics' that is the strip's attached linear load at half the air density:
    # the fixed point must be the coupled solve at that density (all of Z is proportional to
    # rho), at the same frequency, computed independently by coupled_response. Tolerance
    # 1e-10 on the change; 1e-8 on the state: the state reported is the last evaluated one,
    # within (contraction / (1 - contraction)) x change of the fixed point.
    strip, problem = _strip_motion()
    half = AeroParams(air_density=0.5 * AeroParams().air_density)
    beam = problem.beam
    f = float(strip.frequency)
    z_half = strip_impedance(f, SPEED, ANAX.width, 2 * ANAX.length / ANAX.width, PITCH, half)
    air = (z_half * beam.length**4 / beam.bending)[0] * problem.basis.air_mass

    def evaluate(z):
        return _Loads(q=air * z, power=math.nan, runs=0)

    z0 = np.reshape(strip.coordinates, -1)
    z, _, records, converged, _ = fixed_point(problem, z0, evaluate, 1e-10, 60, relaxation)
    expected = coupled_response(
        ANAX, MATERIAL, f, speed=SPEED, pitch=PITCH, aero=half, nonlinear=False
    )
    assert converged
    np.testing.assert_allclose(z, expected.coordinates, rtol=1e-8, atol=1e-8 * np.abs(z).max())
    # the damping halved: the motion grows (the update's start is the full-density motion)
    assert abs(expected.tip_deflection) > 1.2 * abs(strip.tip_deflection)
    # The plain update contracts by about 0.43 per step here (the damping's half over the
    # whole); Aitken's factor removes the dominant mode's contraction, so its third evaluation
    # is already within 1e-5 (9e-7 measured, the other modes' share) where the plain one is
    # still above 1e-2 (5e-2 measured).
    if relaxation == "aitken":
        assert records[2]["change"] < 1e-5
    else:
        assert records[2]["change"] > 1e-2


# --------------------------------------------------------------------------------------------
# the UVLM path


def test_coarse_uvlm_fixed_point_is_consistent():
    r = uvlm_coupled_motion(
        ANAX, MATERIAL, pitch=PITCH, speed=SPEED, tolerance=0.01, max_iterations=5, **COARSE
    )
    assert r.converged and r.uvlm_runs == len(r.iterations) >= 2
    first = r.iterations[0]
    # the start is the coupled strip motion, the UVLM tier's default elastic kinematics
    assert first.tip_deflection == complex(r.strip.tip_deflection)
    default = uvlm.uvlm_performance(
        ANAX, MATERIAL, pitch=PITCH, speed=SPEED, kinematics="elastic", **COARSE
    )
    assert first.power_uvlm == pytest.approx(default.power_inviscid, rel=1e-12)  # same motion
    # The generalized forces do the lattice's work (single runs: the identity of the test
    # above, through the basis, L and EI): 1e-10, rounding of the projection.
    omega = 2 * math.pi * r.frequency
    dt = 1.0 / (r.frequency * COARSE["steps_per_cycle"])
    velocity = (1 - np.exp(-1j * omega * dt)) / dt
    work = np.sum(np.conj(r.coordinates) * r.generalized_forces)
    assert r.power_uvlm == pytest.approx(-0.5 * np.real(np.conj(velocity) * work), rel=1e-10)
    # with exact velocities it is the budget's aerodynamic power
    assert r.power_aerodynamic == pytest.approx(-0.5 * omega * np.imag(work), rel=1e-12)
    # The budget closes to the fixed point's accuracy: the reported state solves the
    # equations with its own loads to the last change (< tolerance); O(1) if a sign were off.
    assert abs(r.budget_residual) < r.settings["tolerance"]
    assert r.iterations[-1].change <= 0.01 and r.power_actuator > r.power_structural > 0
    assert r.tip_deflection == pytest.approx(complex(r.deflection(1.0)), rel=1e-12)
    assert r.flapping_angle == pytest.approx(math.atan(abs(r.tip_deflection) / ANAX.length))


@pytest.mark.parametrize(
    ("changes", "error", "match"),
    [
        ({"tolerance": 0.0}, ValueError, r"tolerance must lie in \[1e-06, 0.5\]"),
        ({"max_iterations": 0}, ValueError, "max_iterations"),
        ({"relaxation": "anderson"}, ValueError, "relaxation"),
        ({"voltage": 0.0}, ValueError, "voltage must not be 0"),
        ({"speed": -1.0}, ValueError, "speed must be finite and > 0"),
        ({"pitch": math.radians(50.0)}, ValueError, "pitch must lie in"),
        ({"steps_per_cycle": 15}, ValueError, "steps_per_cycle must be even"),
        ({"aero": AeroParams(zero_lift_angle=0.01)}, ValueError, "zero_lift_angle must be 0"),
        ({"wing": dataclasses.replace(ANAX, length=np.array([0.05, 0.06]))}, ValueError, "scalar"),
        ({"material": "IPMC"}, TypeError, "material must be an ipmc.physics.material.IPMC"),
    ],
)
def test_bad_input_is_rejected_with_a_clear_message(changes, error, match):
    arguments = {"wing": ANAX, "material": MATERIAL, "pitch": PITCH, "speed": SPEED,
                 "steps_per_cycle": 16, **changes}  # fmt: skip
    with pytest.raises(error, match=match):
        uvlm_coupled_motion(arguments.pop("wing"), arguments.pop("material"), **arguments)
