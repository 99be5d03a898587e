"""The UVLM tier (ipmc.physics.uvlm) against independent references and limit cases.

- steady limit: no flapping (0 V) against PteraSoftware's own steady ring-vortex solver on the
  same lattice (an independent solver of the same discretised problem);
- Garrick (1936): the thrust of a plate in slow, small plunge, at large aspect ratio, against
  ``C_T = pi k^2 (h0/b)^2 (F^2 + G^2)`` with the exact Theodorsen function (scipy's Hankel
  functions written out here, docs/model.md sec. 4);
- rigid vs elastic kinematics: a linear deflection shape ``W = Gamma_max y`` given as the
  sections' heave against the rotation about the root hinge by ``Gamma_max``.

Meshes are the coarsest at which each check is meaningful (reasons at each test); the whole
file runs in about 20 s on an idle core.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import hankel2

from ipmc.physics import uvlm, uvlm_lattice
from ipmc.physics.material import IPMC
from ipmc.seed import SPECIES

RHO = 1.225


def _steady_reference_lift(chord, span, pitch, speed, n_chordwise, n_spanwise):
    """Lift of one wing of the pair from PteraSoftware's SteadyRingVortexLatticeMethodSolver,
    the lattice built here from PteraSoftware's API (same stations, root gap and panels)."""
    ps, _ = uvlm_lattice._pterasoftware()
    from pterasoftware import steady_ring_vortex_lattice_method as srvlm

    airfoil = ps.geometry.airfoil.Airfoil(name="naca0012")
    stations = uvlm_lattice.span_stations(span, n_spanwise)
    sections = [
        ps.geometry.wing_cross_section.WingCrossSection(
            airfoil=airfoil,
            num_spanwise_panels=None if i == n_spanwise else 1,
            chord=chord,
            Lp_Wcsp_Lpp=(0.0, stations[i] - stations[i - 1] if i else 0.0, 0.0),
            spanwise_spacing=None if i == n_spanwise else "uniform",
            control_surface_symmetry_type="symmetric",
        )
        for i in range(n_spanwise + 1)
    ]
    wing = ps.geometry.wing.Wing(
        wing_cross_sections=sections,
        Ler_Gs_Cgs=(0.0, uvlm_lattice.ROOT_GAP * span, 0.0),
        symmetric=True,
        symmetryNormal_G=(0.0, 1.0, 0.0),
        symmetryPoint_G_Cg=(0.0, 0.0, 0.0),
        num_chordwise_panels=n_chordwise,
        chordwise_spacing="uniform",
    )
    airplane = ps.geometry.airplane.Airplane(wings=[wing])
    operating_point = ps.operating_point.OperatingPoint(
        rho=RHO, vCg__E=speed, alpha=math.degrees(pitch), beta=0.0
    )
    problem = ps.problems.SteadyProblem(airplanes=[airplane], operating_point=operating_point)
    srvlm.SteadyRingVortexLatticeMethodSolver(problem).run()
    lifts = [-np.sum([p.forces_W for p in np.ravel(w.panels)], axis=0)[2] for w in airplane.wings]
    return 0.5 * sum(lifts)


def test_steady_limit_matches_the_steady_solver():
    # Anax at 0 V: no flapping, the default discretisation. Tolerance 3 % (required of the
    # unsteady solver's steady limit): the
    # unsteady solver regularises its bound vortices with a core of 3 % of the chord (the
    # steady solver has none), which raises the lift by about 1-2 % at 4 chordwise panels and
    # more on finer chordwise meshes; its trailing-edge ring ends a quarter of a time step's
    # travel behind the trailing edge (the steady one a quarter panel), which the time-step
    # extrapolation takes to its dt -> 0 limit.
    wing, pitch, speed = SPECIES["anax_parthenope_julius"], math.radians(6.5), 3.0
    r = uvlm.uvlm_performance(wing, IPMC(), pitch=pitch, speed=speed, voltage=0.0)
    reference = _steady_reference_lift(
        wing.width, wing.length, pitch, speed,
        uvlm.DEFAULTS["n_chordwise"], uvlm.DEFAULTS["n_spanwise"],
    )  # fmt: skip
    assert r.lift_inviscid == pytest.approx(reference, rel=0.03)
    assert r.power == 0.0 and r.lift_harmonic == 0j


def _theodorsen(k):
    h1, h0 = hankel2(1, k), hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def _plunge_thrust_ratio(aspect_ratio, n_spanwise, k=0.2, h0_over_c=0.05):
    """UVLM thrust coefficient of a pair of aspect ratio ``aspect_ratio`` (pair span / chord) in
    pure plunge at zero pitch, over Garrick's 2-D value."""
    chord, speed = 0.012, 3.0
    span = 0.5 * aspect_ratio * chord  # one wing
    frequency = speed * k / (math.pi * chord)  # k = omega c / (2 U)
    h0 = h0_over_c * chord
    loads = uvlm.flapping_pair(
        chord=chord, span=span, frequency=frequency, pitch=0.0, speed=speed,
        plunge_amplitude=h0, n_chordwise=4, n_spanwise=n_spanwise, steps_per_cycle=32,
        n_cycles=2,
    )  # fmt: skip
    c_t = loads.thrust / (0.5 * RHO * speed**2 * chord * span)
    b = 0.5 * chord
    garrick = math.pi * k**2 * (h0 / b) ** 2 * abs(_theodorsen(k)) ** 2
    return c_t / garrick


def test_plunge_thrust_approaches_garrick_at_large_aspect_ratio():
    # k = 0.2, h0 = 0.05 c (k h0/b = 0.02: linear), zero pitch (no steady induced drag, so the
    # thrust is all flapping thrust). 4 x 10 panels per wing (1.5-chord strips: the 3-D
    # effects live on the span scale), 32 steps per cycle extrapolated with 16, 2 cycles.
    # Tolerance 3 %, from measurements: the same wing gives 0.994 with these settings, 0.9985
    # with 32/64 steps (discretisation 0.4 %), 0.9925 with 3 cycles (the start-up wake,
    # 0.2 %); 3-D effects lower the thrust by 12 % at aspect ratio 10 and by 4 % at k = 0.1
    # (where the wake's 31-chord wavelength makes the flow most three-dimensional), so at
    # AR 30 and k = 0.2 they may account for a few per cent.
    ratio_30 = _plunge_thrust_ratio(30.0, 10)
    assert ratio_30 == pytest.approx(1.0, abs=0.03)
    # ... and the approach: at aspect ratio 10 the 3-D deficit is several times larger
    ratio_10 = _plunge_thrust_ratio(10.0, 4)
    assert 0.75 < ratio_10 < ratio_30 - 0.05


def _rigid_and_elastic(pitch, gamma_max):
    common = dict(
        chord=0.012, span=0.053, frequency=8.2, pitch=pitch, speed=3.0, n_chordwise=3,
        n_spanwise=4, steps_per_cycle=16, n_cycles=2, time_extrapolation=False,
    )  # fmt: skip
    static = uvlm.flapping_pair(**common)
    rigid = uvlm.flapping_pair(**common, rotation_amplitude=gamma_max)
    elastic = uvlm.flapping_pair(**common, deflection=lambda y: gamma_max * y)
    return static, rigid, elastic


def test_elastic_path_with_a_linear_shape_equals_the_rigid_path():
    # Same lattice and time steps for both (coarse: the comparison is of the kinematics, which
    # the discretisation treats alike). The rotation moves the sections on arcs
    # (y cos Gamma, y sin Gamma), the heave on verticals (y, Gamma_max y cos wt): they agree to
    # first order and differ at O(Gamma_max^2) = 1.2e-3 at 2 deg (measured: 5e-5 relative at
    # 1 deg, 2e-4 at 4 deg in the thrust increment; 2e-5 and 3e-4 in the power).
    gamma_max = math.radians(2.0)
    static, rigid, elastic = _rigid_and_elastic(0.0, gamma_max)
    increment = rigid.thrust - static.thrust
    assert increment > 0.0
    assert elastic.thrust - static.thrust == pytest.approx(increment, rel=2e-3)
    assert elastic.power == pytest.approx(rigid.power, rel=2e-3)
    assert abs(elastic.lift_harmonic - rigid.lift_harmonic) < 2e-3 * abs(rigid.lift_harmonic)


def test_elastic_and_rigid_lift_agree_at_pitch():
    # At 6.5 deg the mean lift agrees to O(Gamma^2) too (measured 3.8e-4 at 2 deg). The thrust
    # increment does not (0.5 % at any small amplitude): the rotation's span shortening
    # (1 - cos Gamma, second order) changes the steady wing's induced drag by as much as the
    # flapping thrust (itself second order) -- a real difference of the two kinematics,
    # absent at zero pitch (test above).
    _, rigid, elastic = _rigid_and_elastic(math.radians(6.5), math.radians(2.0))
    assert elastic.lift == pytest.approx(rigid.lift, rel=2e-3)
    assert elastic.lift != rigid.lift
