"""Unit tests of ipmc.physics.wing.performance: coupling, broadcasting, chunking, bad input.

The fast (harmonic, no-torsion) path of ``performance`` is checked against the general
:func:`ipmc.physics.aero.section_loads` driven by kinematics written out here from model.md sec. 3.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import ipmc.physics.wing as wing_module
from ipmc.physics import structure
from ipmc.physics.aero import AeroParams, section_loads
from ipmc.physics.aeroelastic import coupled_operating_point, phase_resonance
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.units import STANDARD_GRAVITY
from ipmc.physics.wing import Performance, performance
from ipmc.seed import SPECIES

AESHNA = SPECIES["aeshna_multicolor"]
SYMPETRUM = SPECIES["sympetrum_frequens"]
MATERIAL = IPMC()
PITCH = math.radians(6.5)


def _phases(n):
    return np.arange(n) * 2 * np.pi / n


def _motion(wing, voltage, speed, coupling, y=None):
    """Frequency, flapping angle and (at ``y``) W(y), W'(y) of the motion ``performance``
    must use: the in-vacuo operating point, or the coupled one (model.md sec. 3.8)."""
    if coupling == "none":
        op = structure.operating_point(wing, MATERIAL, voltage=voltage)
        shape = None if y is None else (op.response.deflection(y), op.response.slope(y))
        return float(op.frequency), float(op.flapping_angle), shape
    op, found = coupled_operating_point(wing, MATERIAL, speed=speed, pitch=PITCH, voltage=voltage)
    assert found and op.converged
    xi = None if y is None else y / wing.length
    shape = None if y is None else (op.deflection(xi), op.slope(xi))
    return float(op.frequency), float(op.flapping_angle), shape


@pytest.mark.parametrize("coupling", ["none", "aeroelastic"])
def test_section75_matches_section_loads(coupling):
    # model.md sec. 3: rigid flapping Gamma = Gamma_max cos(wt), strip at y = 0.75 L_f,
    # loads per unit span times L_f, lift times cos(Gamma). Rounding-level agreement.
    for wing, speed, voltage in ((AESHNA, 3.0, 1.0), (SYMPETRUM, 2.0, 3.0)):
        f, gamma_max, _ = _motion(wing, voltage, speed, coupling)
        length = wing.length
        omega = 2 * np.pi * f
        phase = _phases(180)
        y = 0.75 * length
        loads = section_loads(
            speed,
            wing.width,
            f,
            y * gamma_max * omega * np.sin(phase),
            y * gamma_max * omega**2 * np.cos(phase),
            PITCH,
            0.0,
            0.0,
            PITCH,
            PITCH,
            2 * length / wing.width,
        )
        result = performance(
            wing, MATERIAL, pitch=PITCH, speed=speed, voltage=voltage, coupling=coupling
        )
        lift = length * np.mean(loads.lift * np.cos(gamma_max * np.cos(phase)))
        assert float(result.lift) == pytest.approx(lift, rel=1e-12)
        assert float(result.thrust) == pytest.approx(length * loads.thrust.mean(), rel=1e-12)
        assert float(result.power) == pytest.approx(length * loads.power.mean(), rel=1e-12)
        assert float(result.attached_fraction) == pytest.approx(loads.attached.mean())


@pytest.mark.parametrize("coupling", ["none", "aeroelastic"])
def test_strip_matches_section_loads(coupling):
    # model.md sec. 3: w(y,t) = Re[W(y) e^{jwt}], hd = -dw/dt, hdd = -d2w/dt2,
    # Gamma = atan(dw/dy), strips at the Gauss-Legendre nodes of the free length.
    n_strips, n_phase, speed, voltage = 7, 64, 2.5, 2.0
    wing = SYMPETRUM
    nodes, gauss_weights = np.polynomial.legendre.leggauss(n_strips)
    y = 0.5 * (1 + nodes) * wing.length
    f, _, (shape, slope) = _motion(wing, voltage, speed, coupling, y)
    omega = 2 * np.pi * f
    shape, slope = shape[:, None], slope[:, None]  # complex W(y), W'(y) at the voltage
    rotating = np.exp(1j * _phases(n_phase))[None, :]
    w_dot = np.real(1j * omega * shape * rotating)
    w_ddot = np.real(-(omega**2) * shape * rotating)
    gamma = np.arctan(np.real(slope * rotating))
    loads = section_loads(
        speed,
        wing.width,
        f,
        -w_dot,
        -w_ddot,
        PITCH,
        0,
        0,
        PITCH,
        PITCH,
        2 * wing.length / wing.width,
    )
    dy = 0.5 * wing.length * gauss_weights  # strip widths of the Gauss rule
    result = performance(
        wing,
        MATERIAL,
        pitch=PITCH,
        speed=speed,
        voltage=voltage,
        method="strip",
        n_strips=n_strips,
        n_phase=n_phase,
        coupling=coupling,
    )
    assert float(result.lift) == pytest.approx(
        np.sum(dy * np.mean(loads.lift * np.cos(gamma), axis=-1)), rel=1e-12
    )
    assert float(result.thrust) == pytest.approx(
        np.sum(dy * np.mean(loads.thrust, axis=-1)), rel=1e-12
    )
    assert float(result.power) == pytest.approx(
        np.sum(dy * np.mean(loads.power, axis=-1)), rel=1e-12
    )


def test_broadcasting_shapes_and_fields():
    species = [SPECIES[n] for n in ("aeshna_multicolor", "anax_parthenope_julius")]
    wing = Wing(
        length=np.array([w.length for w in species])[:, None],
        width=np.array([w.width for w in species])[:, None],
        thickness=0.3e-3,
    )
    voltage = np.array([1.0, 2.0, 3.0])[:, None, None]
    result = performance(wing, MATERIAL, pitch=PITCH, speed=np.linspace(2, 6, 4), voltage=voltage)
    assert isinstance(result, Performance)
    for field in dataclasses.fields(Performance):
        assert np.shape(getattr(result, field.name)) == (3, 2, 4), field.name
    # each entry equals the single-point call (the coupled solve is a function of the point
    # alone, so bit for bit; model.md sec. 3.8.3)
    single = performance(
        species[1], MATERIAL, pitch=PITCH, speed=np.linspace(2, 6, 4)[2], voltage=2.0
    )
    assert result.lift[1, 1, 2] == float(single.lift)
    frequency, _ = phase_resonance(species[0], MATERIAL, speed=2.0, pitch=PITCH)
    assert result.frequency[0, 0, 0] == float(frequency)
    vacuum = performance(wing, MATERIAL, pitch=PITCH, speed=2.0, voltage=1.0, coupling="none")
    assert vacuum.frequency[0, 0] == pytest.approx(
        float(structure.operating_point(species[0], MATERIAL).frequency), rel=1e-12
    )


def test_monte_carlo_material_sample():
    moduli = np.array([3.5e8, 4.5e8, 5.5e8])
    sample = performance(
        AESHNA, IPMC(youngs_modulus=moduli), pitch=PITCH, speed=3.0, method="strip", n_strips=5
    )
    for i, modulus in enumerate(moduli):
        one = performance(
            AESHNA, IPMC(youngs_modulus=modulus), pitch=PITCH, speed=3.0, method="strip", n_strips=5
        )
        assert sample.lift[i] == pytest.approx(float(one.lift), rel=1e-12)
        assert sample.frequency[i] == pytest.approx(float(one.frequency), rel=1e-12)


@pytest.mark.parametrize("method", ["section75", "strip"])
def test_chunking_does_not_change_results(monkeypatch, method):
    kwargs = dict(pitch=np.radians(np.linspace(0, 15, 13))[:, None], speed=np.linspace(1, 10, 7))
    whole = performance(SYMPETRUM, MATERIAL, method=method, n_strips=4, **kwargs)
    monkeypatch.setattr(wing_module, "_CHUNK_ELEMENTS", 1)  # one point per chunk
    pieces = performance(SYMPETRUM, MATERIAL, method=method, n_strips=4, **kwargs)
    # equal up to rounding (BLAS may sum the harmonic products in another order per size)
    np.testing.assert_array_equal(whole.attached_fraction, pieces.attached_fraction)
    for field in ("lift", "thrust", "power"):
        a, b = getattr(whole, field), getattr(pieces, field)
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.max(np.abs(a)))


@pytest.mark.parametrize("coupling", ["none", "aeroelastic"])
def test_voltage_linearity_and_sign(coupling):
    kwargs = dict(pitch=PITCH, speed=3.0, coupling=coupling)
    one = performance(AESHNA, MATERIAL, voltage=1.0, **kwargs)
    two = performance(AESHNA, MATERIAL, voltage=2.0, **kwargs)
    minus = performance(AESHNA, MATERIAL, voltage=-2.0, **kwargs)
    if coupling == "none":  # in vacuo the motion is linear in the voltage
        assert float(two.tip_deflection) == pytest.approx(2 * float(one.tip_deflection), rel=1e-14)
        assert float(two.flapping_angle) == pytest.approx(
            math.atan(2 * math.tan(float(one.flapping_angle))), rel=1e-14
        )
        assert float(two.power_actuator) == pytest.approx(4 * float(one.power_actuator), rel=1e-14)
    # a voltage of opposite sign is the same motion half a period later: same cycle means
    assert float(minus.lift) == pytest.approx(float(two.lift), rel=1e-12)
    assert float(minus.power) == pytest.approx(float(two.power), rel=1e-12)
    assert float(minus.power_actuator) == pytest.approx(float(two.power_actuator), rel=1e-12)


@pytest.mark.parametrize("method", ["section75", "strip"])
def test_wing_held_still_is_the_steady_section_times_span(method):
    # 0 V: no flapping, the lift of the steady section per unit span times L_f
    result = performance(AESHNA, MATERIAL, pitch=PITCH, speed=4.0, voltage=0.0, method=method)
    steady = section_loads(
        4.0, AESHNA.width, 1.0, 0, 0, PITCH, 0, 0, PITCH, PITCH, 2 * AESHNA.length / AESHNA.width
    )
    assert float(result.lift) == pytest.approx(AESHNA.length * float(steady.lift), rel=1e-12)
    assert float(result.thrust) == pytest.approx(AESHNA.length * float(steady.thrust), rel=1e-12)
    assert float(result.power) == 0.0


def test_efficiency_mass_and_net_lift():
    # in vacuo (the seed's motion): 1 V, 3 m/s: net drag; 5 V, 4 m/s: the flapping wing
    # produces thrust
    speed = np.array([3.0, 4.0])
    result = performance(
        SYMPETRUM, MATERIAL, pitch=PITCH, speed=speed, voltage=[1.0, 5.0], coupling="none"
    )
    assert result.thrust[0] < 0 and np.isnan(result.efficiency[0])
    assert result.thrust[1] > 0 and result.power[1] > 0
    assert result.efficiency[1] == pytest.approx(
        result.thrust[1] * speed[1] / result.power[1], rel=1e-14
    )
    mass = float(structure.wing_mass(SYMPETRUM, MATERIAL))
    np.testing.assert_allclose(result.wing_mass, mass, rtol=1e-15)
    np.testing.assert_allclose(
        result.net_lift_pair, 2 * (result.lift - mass * STANDARD_GRAVITY), rtol=1e-14
    )


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        (dict(speed=0.0), r"speed must be finite and > 0, got 0\.0"),
        (dict(speed=-1.0), r"speed must be finite and > 0, got -1\.0"),
        (dict(pitch=math.nan), r"pitch must be finite, got nan"),
        (dict(pitch=math.inf), r"pitch must be finite, got inf"),
        (dict(voltage=math.nan), r"voltage must be finite"),
        (dict(n_phase=15), r"n_phase must be an integer >= 16, got 15"),
        (dict(n_strips=0), r"n_strips must be an integer >= 1, got 0"),
        (dict(method="rigid"), r"method must be one of \['section75', 'strip'\], got 'rigid'"),
        (dict(speed=np.ones(3), pitch=np.ones(4)), r"must broadcast together"),
    ],
)
def test_bad_input(kwargs, fragment):
    arguments = dict(pitch=PITCH, speed=3.0) | kwargs
    with pytest.raises(ValueError, match=fragment):
        performance(AESHNA, MATERIAL, **arguments)


def test_non_integer_phase_count_is_a_type_error():
    with pytest.raises(TypeError, match=r"n_phase must be an integer >= 16, got 180\.0"):
        performance(AESHNA, MATERIAL, pitch=PITCH, speed=3.0, n_phase=180.0)


def test_aero_of_the_wrong_type_is_a_type_error():
    with pytest.raises(TypeError, match=r"aero must be an ipmc.physics.aero.AeroParams"):
        performance(AESHNA, MATERIAL, pitch=PITCH, speed=3.0, aero="default")


@pytest.mark.parametrize("method", ["section75", "strip"])
@pytest.mark.parametrize(
    "aero",
    [
        AeroParams(friction=0.01, finite_span=False),
        AeroParams(exact_theodorsen=True, zero_lift_angle=0.01, stall_angle_min=-0.1),
    ],
)
def test_non_default_aero_parameters(method, aero):
    # scalar per-point coefficients (constant friction, no Jones factor) and the exact C(k)
    speeds = np.array([2.0, 5.0])
    result = performance(AESHNA, MATERIAL, pitch=PITCH, speed=speeds, aero=aero, method=method)
    one = performance(AESHNA, MATERIAL, pitch=PITCH, speed=5.0, aero=aero, method=method)
    assert result.lift.shape == (2,)
    assert result.lift[1] == pytest.approx(float(one.lift), rel=1e-13)
    assert result.lift[1] != pytest.approx(
        float(performance(AESHNA, MATERIAL, pitch=PITCH, speed=5.0, method=method).lift),
        rel=1e-6,
    )


def test_unknown_friction_is_rejected_with_the_allowed_values():
    with pytest.raises(ValueError, match=r"friction must be one of \['laminar'\], got 'turbulent'"):
        performance(AESHNA, MATERIAL, pitch=PITCH, speed=3.0, aero=AeroParams(friction="turbulent"))


# --------------------------------------------------------------------------------------------
# Array-valued aero parameters (a Monte-Carlo sample of AeroParams is one call)
# --------------------------------------------------------------------------------------------

N_SAMPLE = 7
_RNG = np.random.default_rng(5)
AERO_SAMPLE = dict(
    suction_efficiency=_RNG.uniform(0.5, 1.0, N_SAMPLE),
    zero_lift_angle=_RNG.uniform(-0.03, 0.03, N_SAMPLE),
    air_density=_RNG.uniform(1.0, 1.3, N_SAMPLE),
    friction=_RNG.uniform(0.0, 0.02, N_SAMPLE),
    stall_angle_max=_RNG.uniform(0.1, 0.3, N_SAMPLE),
    stall_angle_min=_RNG.uniform(-0.3, -0.1, N_SAMPLE),
    crossflow_drag=_RNG.uniform(1.5, 2.0, N_SAMPLE),
)
MODULI = _RNG.uniform(3.5e8, 5.5e8, N_SAMPLE)


@pytest.mark.parametrize("coupling", ["none", "aeroelastic"])
@pytest.mark.parametrize("friction", ["constant", "laminar"])
@pytest.mark.parametrize("method", ["section75", "strip"])
def test_aero_sample_equals_the_loop_of_scalar_calls(method, friction, coupling):
    # One call with arrays of 7 aero parameters and a material sample against 7 calls with
    # scalar AeroParams. Bit-identical: the reference calls keep the same material array (so
    # the structure and the chunk, 7 points, are the same; the vectorised operating point
    # itself differs from a one-point call at ~1e-9, a matter of ipmc.physics.structure), and the
    # parameters enter the kernel only element-wise with the same operations in the same
    # order whether they are floats or per-point columns.
    sample = dict(AERO_SAMPLE)
    if friction == "laminar":
        sample.pop("friction")
        sample["kinematic_viscosity"] = _RNG.uniform(1e-5, 2e-5, N_SAMPLE)
    material = IPMC(youngs_modulus=MODULI)
    # points that separate over part of the cycle: 4 V at 3 m/s in vacuo; the motion in air is
    # smaller (model.md sec. 3.8), 7 V at 2 m/s
    condition = dict(speed=3.0, voltage=4.0) if coupling == "none" else dict(speed=2.0, voltage=7.0)
    kwargs = dict(pitch=0.15, method=method, n_strips=6, coupling=coupling, **condition)
    result = performance(SYMPETRUM, material, aero=AeroParams(**sample), **kwargs)
    assert result.lift.shape == (N_SAMPLE,)
    assert np.all((result.attached_fraction > 0) & (result.attached_fraction < 1))
    for i in range(N_SAMPLE):
        one = performance(
            SYMPETRUM, material, aero=AeroParams(**{k: v[i] for k, v in sample.items()}), **kwargs
        )
        for field in dataclasses.fields(Performance):
            a, b = getattr(result, field.name)[i], getattr(one, field.name)[i]
            np.testing.assert_array_equal(a, b, err_msg=field.name)
    # and against one-point calls (single material, single aero): up to the structure's
    # vectorisation (~1e-9 relative in the operating point)
    for i in (0, N_SAMPLE - 1):
        one = performance(
            SYMPETRUM,
            IPMC(youngs_modulus=MODULI[i]),
            aero=AeroParams(**{k: v[i] for k, v in sample.items()}),
            **kwargs,
        )
        for field in ("lift", "thrust", "power"):
            assert getattr(result, field)[i] == pytest.approx(float(getattr(one, field)), rel=1e-7)


@pytest.mark.parametrize("method", ["section75", "strip"])
def test_aero_arrays_broadcast_with_the_design(method):
    eta = np.array([0.5, 0.75, 1.0])[:, None]
    speed = np.array([2.0, 3.0, 5.0, 8.0])
    aero = AeroParams(suction_efficiency=eta, stall_angle_max=0.25)
    result = performance(SYMPETRUM, MATERIAL, pitch=PITCH, speed=speed, aero=aero, method=method)
    for field in dataclasses.fields(Performance):
        assert np.shape(getattr(result, field.name)) == (3, 4), field.name
    for i, j in ((0, 0), (1, 3), (2, 1)):
        one = performance(
            SYMPETRUM,
            MATERIAL,
            pitch=PITCH,
            speed=speed[j],
            aero=AeroParams(suction_efficiency=float(eta[i, 0]), stall_angle_max=0.25),
            method=method,
        )
        assert result.thrust[i, j] == pytest.approx(float(one.thrust), rel=1e-13)
        assert result.power[i, j] == pytest.approx(float(one.power), rel=1e-13)
    # more suction, more thrust
    assert np.all(np.diff(result.thrust, axis=0) > 0)
    with pytest.raises(ValueError, match=r"must broadcast together.*aero \(3, 1\)"):
        performance(SYMPETRUM, MATERIAL, pitch=np.ones(2), speed=speed, aero=aero)


@pytest.mark.parametrize("method", ["section75", "strip"])
def test_chunking_does_not_change_results_with_aero_arrays(monkeypatch, method):
    aero = AeroParams(**{k: v[:, None] for k, v in AERO_SAMPLE.items()})
    kwargs = dict(pitch=PITCH, speed=np.linspace(1, 10, 5), method=method, n_strips=4, aero=aero)
    whole = performance(SYMPETRUM, MATERIAL, **kwargs)
    monkeypatch.setattr(wing_module, "_CHUNK_ELEMENTS", 1)  # one point per chunk
    pieces = performance(SYMPETRUM, MATERIAL, **kwargs)
    np.testing.assert_array_equal(whole.attached_fraction, pieces.attached_fraction)
    for field in ("lift", "thrust", "power"):
        a, b = getattr(whole, field), getattr(pieces, field)
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.max(np.abs(a)))
