"""Unit tests of ipmc.physics.aeroelastic, ritz and aeroelastic_balance (model.md sec. 3.8)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.optimize import brentq

import ipmc.physics.aeroelastic_balance as balance_module
import ipmc.physics.aeroelastic_describing as describing
import ipmc.physics.aeroelastic_model as aeroelastic_model
import ipmc.physics.aeroelastic_table as aeroelastic_table
from ipmc.physics import structure
from ipmc.physics.aero import AeroParams, section_loads
from ipmc.physics.aeroelastic import (
    BalanceSettings,
    coupled_operating_point,
    coupled_response,
    phase_resonance,
    strip_impedance,
    vacuum_budget,
)
from ipmc.physics.aeroelastic_newton import STATUS, newton
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.modes import cantilever_modes
from ipmc.physics.ritz import ritz_basis
from ipmc.seed import SPECIES

MATERIAL = IPMC()
ANAX = SPECIES["anax_parthenope_julius"]
PITCH = math.radians(6.5)


def test_ritz_basis_is_orthogonal_in_mass_and_stiffness():
    # Independent check by 200-point Gauss quadrature of the shapes and of their curvature
    # (the residual's curvature r'' = 1 - sum phi_n'' c_n / lambda^4 written out here).
    basis = ritz_basis(6)
    x, w = np.polynomial.legendre.leggauss(200)
    xi, w = 0.5 * (1 + x), 0.5 * w
    shapes = basis.shape(xi)
    gram = (shapes * w[:, None]).T @ shapes
    np.testing.assert_allclose(gram, np.diag(basis.air_mass), atol=1e-13)
    modes = cantilever_modes(6)
    curv_modes = modes.curvature(xi)
    r_curv = 1.0 - curv_modes @ (modes.tip_slope / modes.eigenvalues**4)
    curv = np.concatenate([r_curv[:, None], curv_modes], axis=1)
    stiff = (curv * w[:, None]).T @ curv
    np.testing.assert_allclose(stiff, np.diag(basis.stiffness), rtol=1e-10, atol=1e-9)
    # the tip values and slopes are the shapes' own
    np.testing.assert_allclose(basis.shape(1.0), basis.tip_value, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(basis.slope(1.0), basis.tip_slope, rtol=1e-12, atol=1e-15)
    plain = ritz_basis(6, static_correction=False)
    assert plain.size == 6 and not plain.residual


def test_vacuum_budget_balances():
    # in vacuo the actuator's power is the material's dissipation (two independent sums)
    op = structure.operating_point(ANAX, MATERIAL, voltage=np.array([1.0, 3.0]))
    actuator, structural = vacuum_budget(op.response)
    np.testing.assert_allclose(actuator, structural, rtol=1e-12)
    assert np.all(actuator > 0)


def test_strip_impedance_is_the_kernels_linearisation():
    # Z W is the first harmonic of the kernel's normal force for a small plunge W (attached):
    # the kernel at W = 1e-7 of the chord over 64 phases, differenced against W = 0.
    f, u, c, ar = 8.0, 3.0, ANAX.width, 2 * ANAX.length / ANAX.width
    z = complex(strip_impedance(f, u, c, ar, PITCH, AeroParams()))
    omega = 2 * math.pi * f
    phase = np.arange(64) * 2 * math.pi / 64
    amplitude = 1e-7 * c
    hd = omega * amplitude * np.sin(phase)  # w = amplitude cos(phase), hd = -dw/dt
    hdd = omega**2 * amplitude * np.cos(phase)
    loads = _section_normal(f, u, c, ar, hd, hdd)
    first = 2 / 64 * np.sum(loads * np.exp(-1j * phase))
    assert first / amplitude == pytest.approx(z, rel=1e-6)  # O(amplitude) remainder


def _section_normal(f, u, c, ar, hd, hdd):
    return section_loads(u, c, f, hd, hdd, PITCH, 0.0, 0.0, PITCH, PITCH, ar).normal


def test_phase_resonance_is_the_root_of_the_first_modes_real_stiffness():
    # Re(den_1) = Y I lambda_1^4 / L^4 - omega^2 m - Re Z(omega) = 0, solved here by brentq
    f, found = phase_resonance(ANAX, MATERIAL, speed=4.0, pitch=PITCH)
    lam1 = cantilever_modes(1).eigenvalues[0]
    b, h, length = ANAX.width, ANAX.thickness, ANAX.length
    stiffness = MATERIAL.youngs_modulus * b * h**3 / 12 * lam1**4 / length**4
    mass = MATERIAL.density * b * h

    def real_stiffness(freq):
        z = strip_impedance(freq, 4.0, b, 2 * length / b, PITCH, AeroParams())
        return stiffness - (2 * math.pi * freq) ** 2 * mass - float(np.real(z))

    root = brentq(real_stiffness, 4.0, 12.0, xtol=1e-14)
    assert found and float(f) == pytest.approx(root, rel=1e-11)


def test_series_describing_function_equals_the_kernels():
    # Attached stations use the series of the circulatory force's first harmonic; the kernel
    # on 64 uniform phases (exponentially convergent here) must give the same remainder.
    wing = Wing(length=0.05, width=0.008, thickness=0.25e-3)
    kwargs = dict(speed=2.0, pitch=math.radians(4.0), voltage=5.0)
    series = coupled_operating_point(wing, MATERIAL, **kwargs)[0]
    saved = balance_module._SERIES_RADIUS
    try:
        balance_module._SERIES_RADIUS = 0.0  # every station through the kernel
        kernel = coupled_operating_point(
            wing, MATERIAL, settings=BalanceSettings(n_phase=64), **kwargs
        )[0]
    finally:
        balance_module._SERIES_RADIUS = saved
    assert series.converged and kernel.converged
    assert float(series.flapping_angle) > math.radians(3)  # a remainder worth testing
    np.testing.assert_allclose(series.coordinates, kernel.coordinates, rtol=1e-10, atol=1e-14)


def _context(f, u, c, ar, pitch, aero, settings=None):
    """The balance's context of points (arrays) with the separated points' series."""
    f, u, c, ar, pitch = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (f, u, c, ar, pitch))
    z, factors = balance_module._impedance(f, u, c, ar, pitch, aero)
    flow = balance_module.Flow(speed=u, chord=c, pitch=pitch, aspect_ratio=ar)
    ctx = balance_module._Context(
        ritz_basis(6), settings or BalanceSettings(), flow, z, factors, aero, {}, 2 * math.pi * f
    )
    index = np.arange(f.size)
    terms, fraction = balance_module._TABLE_SERIES_TERMS, balance_module._TABLE_SERIES_RADIUS
    return ctx.subset(index, terms, fraction), z


def _reference_harmonic(f, u, c, ar, pitch, w, aero):
    """First harmonic of the normal force of ``section_loads`` (public API) on the motion of
    deflection ``w``: Gauss-Legendre (64 nodes) on each phase interval between the switches
    of its own ``attached`` flag, located by bisection (to 1e-15 rad): ~1e-13."""
    omega = 2 * math.pi * f

    def loads(phase):
        phase = np.atleast_1d(phase)
        hd = omega * (w.real * np.sin(phase) + w.imag * np.cos(phase))
        hdd = omega**2 * (w.real * np.cos(phase) - w.imag * np.sin(phase))
        return section_loads(u, c, f, hd, hdd, pitch, 0.0, 0.0, pitch, pitch, ar, aero)

    grid = np.linspace(0.0, 2 * math.pi, 4097)
    attached = loads(grid).attached
    edges = [0.0]
    for m in np.flatnonzero(attached[1:] != attached[:-1]):
        low, high = grid[m], grid[m + 1]
        for _ in range(60):
            mid = 0.5 * (low + high)
            low, high = (mid, high) if loads(mid).attached[0] == attached[m] else (low, mid)
        edges.append(0.5 * (low + high))
    edges.append(2 * math.pi)
    x, weights = np.polynomial.legendre.leggauss(64)
    total = 0j
    for a, b in itertools.pairwise(edges):
        phase = 0.5 * (a + b) + 0.5 * (b - a) * x
        total += 0.5 * (b - a) * np.sum(loads(phase).normal * np.exp(-1j * phase) * weights)
    return total / math.pi


@pytest.mark.parametrize(
    ("aero", "amplitudes"),
    [
        (AeroParams(), (0.06, 0.2, 0.6, 1.0)),  # attached, one crossing; beyond the series
        (AeroParams(stall_angle_max=math.radians(3.0)), (0.02, 0.2)),  # separated at A -> 0
        (AeroParams(stall_angle_min=math.radians(-4.0)), (0.3,)),  # both stall angles crossed
    ],
)
def test_describing_function_equals_the_kernels_first_harmonic(aero, amplitudes):
    # The decomposed rule (the base state over the cycle plus the arcs where the flow
    # differs, model.md sec. 3.8.3) against an independent quadrature of section_loads
    # between its own stall switches. 1e-6 of |N_1|: 8 Gauss nodes per arc (< pi wide) and
    # 16 trapezoid phases leave below 1e-9 up to 0.6 rad and ~1e-7 at 1 rad (near the branch
    # points of sqrt(C^2 + angle^2), model.md sec. 3.8.3); a lost arc or sign is O(1).
    u, c, ar, f = 2.0, 0.01, 10.0, 6.0
    context, z = _context(f, u, c, ar, PITCH, aero)
    for amplitude in amplitudes:
        w = amplitude / context.kappa_abs[0] * np.exp(0.3j)
        gain = describing.gain(context, np.array([0]), np.array([amplitude]))[0]
        reference = _reference_harmonic(f, u, c, ar, PITCH, w, aero)
        assert abs((gain + z[0]) * w - reference) < 1e-6 * abs(reference), amplitude


def test_table_reproduces_the_describing_function():
    # The table of a separated point's gain (Chebyshev nodes in v, local pieces, model.md
    # sec. 3.8.3) against the rule itself at random amplitudes up to the cap, on 40 points of
    # the design box (a_0 from 0 to 14.5 deg). 1e-6 of |Z| + |D|: the interpolation error
    # measured over 3333 box points is at most 1.7e-7 (benchmarks/bench_aeroelastic.py --part
    # table); a wrong segment or map would be O(1).
    rng = np.random.default_rng(3)
    n = 40
    length, width = rng.uniform(0.02, 0.08, n), rng.uniform(0.003, 0.015, n)
    f, u, pitch = rng.uniform(3.0, 30.0, n), rng.uniform(1.0, 10.0, n), rng.uniform(0, 0.26, n)
    context, z = _context(f, u, width, 2 * length / width, pitch, AeroParams())
    cap = math.pi / 2
    table = aeroelastic_table.build_table(context, cap, BalanceSettings().n_table)
    amplitude = cap * rng.uniform(0.0, 1.0, (n, 12)) ** 2
    rows = np.arange(n)
    value, slope, valid = aeroelastic_table.table_gain(context, table, rows, amplitude, True)
    exact = describing.gain(context, np.repeat(rows, 12), amplitude.ravel()).reshape(n, 12)
    assert valid.all()
    scale = np.abs(z)[:, None] + np.abs(exact)
    assert np.max(np.abs(value - exact) / scale) < 1e-6
    # A dD/dA against a central difference of the rule (step 1e-5 of A: error ~1e-9 of the
    # scale); away from the crossings (the derivative is infinite there)
    h = 1e-5
    up, down = (
        describing.gain(context, np.repeat(rows, 12), (amplitude * (1 + e)).ravel()).reshape(n, 12)
        for e in (h, -h)
    )
    crossing = np.abs(context.stall_max - context.a_0)[:, None]
    far = np.abs(amplitude / crossing - 1.0) > 0.05
    difference = (up - down) / (2 * h)
    assert np.max(np.abs(slope - difference)[far] / (scale + np.abs(difference))[far]) < 1e-4


# Points of the design box (benchmarks/bench_aeroelastic.py, seed 1) whose balance the
# Newton of the previous solver, from the linear solution, did not find: the first needs the
# continuation of fixed-amplitude balances, the second Newton in the station amplitudes.
HARD = {
    "continuation": dict(
        wing=Wing(length=0.06448817159771848, width=0.012359861656166975,
                  thickness=0.0001555025308402601),
        voltage=5.505816856950221, pitch=0.23824065166852723, speed=3.563620690731397,
    ),
    "amplitudes": dict(
        wing=Wing(length=0.06358841661874223, width=0.0032640722763495654,
                  thickness=0.00039788868983610734),
        voltage=2.144645139066881, pitch=0.25144193195735653, speed=5.5075336198228335,
    ),
}  # fmt: skip


def _separated_problem(wing, voltage, pitch, speed):
    """The separated-flow balance of one point as the solver sets it up: context, beam,
    denominators, linear state, table."""
    frequency, _ = phase_resonance(wing, MATERIAL, speed=speed, pitch=pitch)
    fields = {n: np.atleast_1d(float(getattr(wing, n))) for n in balance_module._WING_FIELDS}
    fields.update(
        {n: np.atleast_1d(float(getattr(MATERIAL, n))) for n in balance_module._MATERIAL_FIELDS}
    )
    beam = aeroelastic_model._beam(fields, np.atleast_1d(frequency), np.atleast_1d(voltage), True)
    ar = 2 * wing.length / wing.width
    context, z_aero = _context(frequency, speed, wing.width, ar, pitch, AeroParams())
    den = aeroelastic_model._denominators(beam, ritz_basis(6), z_aero)
    state, _ = aeroelastic_model._linear_state(beam, ritz_basis(6), den)
    table = aeroelastic_table.build_table(context, math.pi / 2, BalanceSettings().n_table)
    return context, beam, den, state, table, frequency, z_aero


def _kernel_residual(wing, voltage, pitch, speed, z):
    """``|F(z)| / |q(z)|`` of the balance with the remainder recomputed from section_loads
    (:func:`_reference_harmonic` at the 8 Gauss stations), independently of the solver's rule
    and table."""
    _, beam, den, _, _, frequency, z_aero = _separated_problem(wing, voltage, pitch, speed)
    length, ar = wing.length, 2 * wing.length / wing.width
    x, weights = np.polynomial.legendre.leggauss(8)
    psi = ritz_basis(6).shape(0.5 * (1 + x))
    w = length * psi @ z
    first = [
        _reference_harmonic(float(frequency), speed, wing.width, ar, pitch, wj, AeroParams())
        for wj in w
    ]
    remainder = np.array(first) - z_aero[0] * w
    q = (length**3 / beam.bending[0]) * (psi.T @ (0.5 * weights * remainder))
    g = ritz_basis(6).tip_slope
    m_act = beam.static_slope[0] + beam.feedback[0] * (g @ z)
    f = den[0] * z - m_act * g - q
    return np.linalg.norm(f) / np.linalg.norm(q)


@pytest.mark.parametrize("case", sorted(HARD))
def test_hard_points_converge_where_newton_from_the_linear_state_stalls(case):
    # Newton (Armijo on |F|, the table's exact Jacobian) from the linear solution stalls at
    # these points; the solver's globalisation (amplitude equation, Newton in the station
    # amplitudes, continuation of fixed-amplitude balances) converges. The balance is then
    # checked with the remainder recomputed from section_loads between its stall switches:
    # |F| <= 1e-6 |q|, the table's accuracy (its error <= 1e-6 of |Z| + |D|; the reference's
    # ~1e-13); the linear state misses by O(1).
    p = HARD[case]
    context, beam, den, state, table, *_ = _separated_problem(**p)
    settings = BalanceSettings()
    plain = newton(context, beam, den, table, np.array([0]), state, settings.max_iterations,
                   settings.tolerance)  # fmt: skip
    assert not plain[4][0]
    r, found = coupled_operating_point(p["wing"], MATERIAL, voltage=p["voltage"],
                                       pitch=p["pitch"], speed=p["speed"])  # fmt: skip
    assert found and r.converged and r.status == STATUS["converged"]
    assert _kernel_residual(**p, z=r.coordinates) < 1e-6
    assert _kernel_residual(**p, z=state[0]) > 1e-2


def test_a_point_is_a_function_of_itself_alone():
    # the coupled solve of a point does not depend on the other points of the call (a
    # converged point stops where it converged), bit for bit: attached points, and separated
    # ones through each stage of the globalisation
    speed = np.array([1.0, 2.0, 4.0, 8.0])
    voltage = np.array([7.0, 3.0, 1.0, 5.0])
    both = coupled_operating_point(ANAX, MATERIAL, speed=speed, pitch=PITCH, voltage=voltage)[0]
    for i in range(4):
        one = coupled_operating_point(
            ANAX, MATERIAL, speed=speed[i], pitch=PITCH, voltage=voltage[i]
        )[0]
        assert one.coordinates.tolist() == both.coordinates[i].tolist()
        assert one.iterations == both.iterations[i]
    cases = [HARD[k] for k in sorted(HARD)] + [
        dict(wing=ANAX, voltage=7.0, pitch=math.radians(14.0), speed=2.0),  # separated
        dict(wing=ANAX, voltage=7.0, pitch=math.radians(14.0), speed=6.0),  # attached
    ]
    wing = Wing(**{n: np.array([getattr(c["wing"], n) for c in cases])
                   for n in ("length", "width", "thickness")})  # fmt: skip
    kwargs = {k: np.array([c[k] for c in cases]) for k in ("voltage", "pitch", "speed")}
    batch = coupled_operating_point(wing, MATERIAL, **kwargs)[0]
    assert (batch.status == STATUS["converged"]).all() and (batch.iterations > 1).all()
    for i, c in enumerate(cases):
        one = coupled_operating_point(c["wing"], MATERIAL, voltage=c["voltage"],
                                      pitch=c["pitch"], speed=c["speed"])[0]  # fmt: skip
        assert one.coordinates.tolist() == batch.coordinates[i].tolist()
        assert one.iterations == batch.iterations[i]


def test_separated_balance_closes_the_energy_budget():
    # actuator = material + aerodynamic power on the loads at the reported state (model.md
    # sec. 3.8.5), for separated points too (the first two separate at the tip over part of
    # the cycle): 1e-9, ten times the stopping step (1e-10 of the coordinates), as in attached
    # flow (tests/validation/test_aeroelastic_references.py)
    r = coupled_operating_point(
        ANAX, MATERIAL, speed=np.array([2.0, 4.0, 6.0]), pitch=math.radians(14.0), voltage=7.0
    )[0]
    assert r.converged.all()
    budget = r.power_actuator - r.power_structural - r.power_aerodynamic
    assert np.max(np.abs(budget / r.power_actuator)) < 1e-9


def test_the_stall_threshold_can_leave_the_balance_without_a_solution():
    # Sympetrum pitched so that its mean angle of attack sits on the stall switch: the first
    # harmonic of the jumping load does not vanish with the amplitude (a relay); the point is
    # reported as not converged, with the status that says so
    wing = SPECIES["sympetrum_frequens"]
    pitch = math.radians(13.0) * (2 + 2 * wing.length / wing.width) / (2 * wing.length / wing.width)
    r, found = coupled_operating_point(wing, MATERIAL, speed=3.0, pitch=pitch, voltage=1.0)
    assert found and not r.converged
    assert r.status == STATUS["switch"] and r.change > BalanceSettings().tolerance


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        (dict(n_stations=0), r"n_stations must be an integer >= 1, got 0"),
        (dict(n_phase=4), r"n_phase must be an integer >= 8, got 4"),
        (dict(n_arc=1), r"n_arc must be an integer >= 2, got 1"),
        (dict(n_table=4), r"n_table must be an integer >= 8, got 4"),
        (dict(tolerance=0.5), r"tolerance must lie in \[1e-15, 0.01\], got 0.5"),
        (dict(max_iterations=0), r"max_iterations must be an integer >= 1, got 0"),
    ],
)
def test_bad_settings_are_refused_by_name(kwargs, fragment):
    with pytest.raises(ValueError, match=fragment):
        BalanceSettings(**kwargs)


def test_bad_inputs_are_refused_by_name():
    with pytest.raises(ValueError, match=r"speed must be finite and > 0, got 0\.0"):
        coupled_response(ANAX, MATERIAL, 8.0, speed=0.0, pitch=PITCH)
    with pytest.raises(ValueError, match=r"frequency must be finite and > 0"):
        coupled_response(ANAX, MATERIAL, -1.0, speed=3.0, pitch=PITCH)
    with pytest.raises(TypeError, match=r"settings must be an aeroelastic.BalanceSettings"):
        coupled_response(ANAX, MATERIAL, 8.0, speed=3.0, pitch=PITCH, settings={})
    with pytest.raises(TypeError, match=r"aero must be an ipmc.physics.aero.AeroParams"):
        phase_resonance(ANAX, MATERIAL, speed=3.0, pitch=PITCH, aero=None)
