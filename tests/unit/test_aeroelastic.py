"""Unit tests of ipmc.physics.aeroelastic, ritz and aeroelastic_balance (model.md sec. 3.8)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import ipmc.physics.aeroelastic_balance as balance_module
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


def test_arcs_describing_function_converges_to_a_dense_phase_average():
    # At a station that separates over part of the cycle, the first harmonic on the arcs
    # between the stall crossings (8 Gauss nodes each) against 200000 uniform phases of the
    # same kernel: 1e-4, the dense rule's O(1/N) error at the two jumps.
    u, c, ar, f = 2.0, 0.01, 10.0, 6.0
    aero = AeroParams()
    z, (a_v, a_a, *_rest) = balance_module._impedance(
        np.array([f]), np.array([u]), np.array([c]), np.array([ar]), np.array([PITCH]), aero
    )
    omega = 2 * math.pi * f
    kappa = omega**2 * a_a[0] - 1j * omega * a_v[0]
    amplitude = 0.2  # rad: a_0 + A crosses 13 deg
    magnitude = amplitude / abs(kappa)
    phase = np.arange(200000) * 2 * math.pi / 200000
    w = magnitude * np.exp(1j * 0.3)
    hd = omega * (w.real * np.sin(phase) + w.imag * np.cos(phase))
    hdd = omega**2 * (w.real * np.cos(phase) - w.imag * np.sin(phase))
    normal = _section_normal(f, u, c, ar, hd, hdd)
    dense = 2 / phase.size * np.sum(normal * np.exp(-1j * phase))
    context = balance_module._Context(
        ritz_basis(6), BalanceSettings(), np.array([u]), np.array([c]), np.array([PITCH]), z,
        _factors(f, u, c, ar), aero, {},
    )  # fmt: skip
    beam = type("B", (), {"omega": np.array([omega])})()
    remainder, stalled = balance_module._station_remainder(
        context, np.array([0]), beam, np.array([[w]])
    )
    assert stalled[0]
    assert complex(remainder[0, 0] + z[0] * w) == pytest.approx(dense, rel=1e-4)


def _factors(f, u, c, ar):
    return balance_module._impedance(
        np.array([f]), np.array([u]), np.array([c]), np.array([ar]), np.array([PITCH]),
        AeroParams(),
    )[1]  # fmt: skip


def test_a_point_is_a_function_of_itself_alone():
    # the coupled solve of a point does not depend on the other points of the call (a
    # converged point stops where it converged), bit for bit
    speed = np.array([1.0, 2.0, 4.0, 8.0])
    voltage = np.array([7.0, 3.0, 1.0, 5.0])
    both = coupled_operating_point(ANAX, MATERIAL, speed=speed, pitch=PITCH, voltage=voltage)[0]
    for i in range(4):
        one = coupled_operating_point(
            ANAX, MATERIAL, speed=speed[i], pitch=PITCH, voltage=voltage[i]
        )[0]
        assert one.coordinates.tolist() == both.coordinates[i].tolist()
        assert one.iterations == both.iterations[i]


def test_the_stall_threshold_can_leave_the_balance_without_a_solution():
    # Sympetrum pitched so that its mean angle of attack sits on the stall switch: the first
    # harmonic of the jumping load does not vanish with the amplitude (a relay), Newton stalls
    # and the point is reported as not converged, within the iteration budget
    wing = SPECIES["sympetrum_frequens"]
    pitch = math.radians(13.0) * (2 + 2 * wing.length / wing.width) / (2 * wing.length / wing.width)
    r, found = coupled_operating_point(wing, MATERIAL, speed=3.0, pitch=pitch, voltage=1.0)
    settings = BalanceSettings()
    assert found and r.iterations <= settings.max_iterations
    if not r.converged:
        assert r.change > settings.tolerance


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        (dict(n_stations=0), r"n_stations must be an integer >= 1, got 0"),
        (dict(n_phase=4), r"n_phase must be an integer >= 8, got 4"),
        (dict(n_arc=1), r"n_arc must be an integer >= 2, got 1"),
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
