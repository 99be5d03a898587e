"""ipmc.physics.structure: closed-form coupled solution, broadcasting, shapes, bad input,
properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ipmc.physics import structure
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.structure import (
    blocked_force,
    cantilever_modes,
    capacitance,
    frequency_response,
    natural_frequencies,
    operating_point,
    wing_mass,
)
from ipmc.seed import SPECIES

WING = SPECIES["anax_parthenope_julius"]
STRONG = IPMC(strain_scale=1e-4, permittivity=0.1)  # 3 d^2 c11 / eps ~ 17 % at DC


def _direct_solve(wing, material, frequency, voltage, n_modes):
    """The seed's eq. 26 assembled as an (n_modes+1) complex system, batched linalg.solve."""
    modes = cantilever_modes(n_modes)
    L, b, h, Lt = wing.length, wing.width, wing.thickness, wing.total_length
    f = np.atleast_1d(frequency)
    omega = 2 * np.pi * f
    c11 = material.complex_modulus
    h13 = material.coupling_coefficient(f)
    beta = modes.eigenvalues / L
    k = c11 * b * h**3 * L * beta**4 / 12  # K_nn
    m = material.density * b * h * L  # M_nn
    psi = -h13[:, None] * h**2 / (2 * Lt) * (modes.tip_slope / L)  # Psi_n
    n = n_modes
    A = np.zeros((f.size, n + 1, n + 1), dtype=complex)
    idx = np.arange(n)
    A[:, idx, idx] = k - omega[:, None] ** 2 * m
    A[:, :n, n] = psi
    A[:, n, :n] = psi
    A[:, n, n] = h / (material.permittivity * b * Lt)
    rhs = np.zeros((f.size, n + 1), dtype=complex)
    rhs[:, n] = voltage
    x = np.linalg.solve(A, rhs[..., None])[..., 0]
    amps, q = x[:, :n], x[:, n]
    return amps, amps @ modes.tip_value, amps @ (modes.tip_slope / L), q


@pytest.mark.parametrize("material", [IPMC(), STRONG], ids=["default", "strong_coupling"])
def test_closed_form_equals_direct_solve_of_seed_system(material):
    # Sherman-Morrison is exact: agreement to rounding (1e-10; the system's condition number
    # is ~ (lambda_6 / lambda_1)^4 ~ 1e4).
    wing = Wing(53e-3, 12e-3, 0.3e-3, clamp_length=4e-3)
    f = np.array([0.05, 1.0, 8.0, 8.2, 30.0, 51.0, 300.0])
    amps, w, theta, q = _direct_solve(wing, material, f, 1.3, 6)
    r = frequency_response(wing, material, f, voltage=1.3, static_correction=False)
    assert r.tip_deflection == pytest.approx(w, rel=1e-10)
    assert r.tip_slope == pytest.approx(theta, rel=1e-10)
    assert r.charge == pytest.approx(q, rel=1e-10)
    assert r.current == pytest.approx(2j * np.pi * f * q, rel=1e-10)
    scale = np.max(np.abs(amps), axis=-1, keepdims=True)
    assert np.max(np.abs(r.modal_amplitudes - amps) / scale) < 1e-10


def test_broadcasting_of_every_input():
    wing = Wing(length=np.array([0.04, 0.05, 0.06]).reshape(3, 1, 1), width=0.01, thickness=3e-4)
    material = IPMC(youngs_modulus=np.array([4e8, 5e8]).reshape(1, 1, 2, 1))
    f = np.linspace(1, 30, 7)
    r = frequency_response(wing, material, f, voltage=2.0)
    assert r.shape == (1, 3, 2, 7)
    assert r.modal_amplitudes.shape == (1, 3, 2, 7, 6)
    single = frequency_response(Wing(0.05, 0.01, 3e-4), IPMC(youngs_modulus=5e8), f[4], voltage=2.0)
    assert r.tip_deflection[0, 1, 1, 4] == pytest.approx(single.tip_deflection, rel=1e-14)
    assert r.charge[0, 1, 1, 4] == pytest.approx(single.charge, rel=1e-14)
    assert natural_frequencies(wing, material).shape == (1, 3, 2, 1, 6)


def test_block_evaluation_matches_small_calls():
    # More points than one evaluation block: the blocked iteration must not mix points.
    f = np.geomspace(0.1, 500, 3 * structure._BLOCK + 17)
    r = frequency_response(WING, IPMC(), f)
    picks = [0, structure._BLOCK - 1, structure._BLOCK, f.size - 1]
    small = frequency_response(WING, IPMC(), f[picks])
    assert r.tip_deflection[picks] == pytest.approx(small.tip_deflection, rel=1e-14)


def test_incompatible_shapes_are_rejected():
    with pytest.raises(ValueError, match=r"Wing\.length \(3,\).*frequency \(4,\)"):
        frequency_response(Wing(np.ones(3) * 0.04, 0.01, 3e-4), IPMC(), np.ones(4))


def test_deflection_and_slope_shapes_meet_tip_values():
    r = frequency_response(WING, IPMC(), np.array([1.0, 8.2, 25.0, 60.0]))
    x = np.linspace(0, WING.length, 5)
    w, s = r.deflection(x), r.slope(x)
    assert w.shape == s.shape == (4, 5)
    assert w[:, 0] == pytest.approx(0.0, abs=1e-18)
    assert s[:, 0] == pytest.approx(0.0, abs=1e-15)
    assert w[:, -1] == pytest.approx(r.tip_deflection, rel=1e-12)
    assert s[:, -1] == pytest.approx(r.tip_slope, rel=1e-12)
    plain = frequency_response(WING, IPMC(), np.array([1.0, 8.2]), static_correction=False)
    assert plain.deflection([WING.length])[:, 0] == pytest.approx(plain.tip_deflection, rel=1e-12)


def test_deflection_rejects_positions_off_the_wing():
    r = frequency_response(WING, IPMC(), 5.0)
    with pytest.raises(ValueError, match=r"x must lie in \[0, Wing.length\], got 0\.06"):
        r.deflection([0.01, 0.06])
    with pytest.raises(ValueError, match=r"x must lie in \[0, Wing.length\], got -0\.001"):
        r.slope(-0.001)


def test_one_way_coupling_charge_is_capacitive():
    f = np.array([0.5, 8.0])
    r = frequency_response(WING, STRONG, f, voltage=2.0, coupling=False)
    assert r.charge == pytest.approx(2.0 * capacitance(WING, STRONG), rel=1e-14)
    d = STRONG.strain_coefficient(f)
    assert r.actuation_moment == pytest.approx(
        d * STRONG.complex_modulus * WING.width * WING.thickness * 2.0 / 2, rel=1e-14
    )


def test_zero_voltage_gives_zero_response():
    r = frequency_response(WING, IPMC(), [1.0, 10.0], voltage=0.0)
    assert np.all(r.tip_deflection == 0) and np.all(r.charge == 0)


def test_many_modes_are_finite_and_converged():
    # The stable mode forms (model.md numerics) keep 50 modes finite; with the static
    # correction 10 and 50 modes agree to 2e-5 below 40 Hz (10 modes vs the FE: ~5e-6).
    f = np.linspace(0.5, 40, 20)
    r50 = frequency_response(WING, IPMC(), f, n_modes=50)
    r10 = frequency_response(WING, IPMC(), f, n_modes=10)
    assert np.all(np.isfinite(r50.tip_deflection))
    assert np.all(np.isfinite(r50.deflection(np.linspace(0, WING.length, 7))))
    assert np.max(np.abs(r50.tip_deflection / r10.tip_deflection - 1)) < 2e-5


# ---- bad input ------------------------------------------------------------------------------


@pytest.fixture
def no_computation(monkeypatch):
    """Fail if the evaluation kernel is reached: errors must come before any computation."""

    def refuse(*args, **kwargs):
        raise AssertionError("computation started before input validation")

    monkeypatch.setattr(structure, "_run", refuse)


@pytest.mark.parametrize("bad", [0.0, -2.0, np.nan, np.inf, -np.inf])
def test_bad_frequency_is_rejected_before_computation(bad, no_computation):
    with pytest.raises(ValueError, match=r"frequency must be finite and > 0, got .* Hz"):
        frequency_response(WING, IPMC(), np.array([1.0, bad]))
    with pytest.raises(ValueError, match=r"frequency must be finite and > 0"):
        blocked_force(WING, IPMC(), bad)


@pytest.mark.parametrize("bad", [0, -3])
def test_bad_mode_count_is_rejected(bad, no_computation):
    with pytest.raises(ValueError, match=rf"n_modes must be an integer >= 1, got {bad}"):
        frequency_response(WING, IPMC(), 1.0, n_modes=bad)
    with pytest.raises(ValueError, match=r"n_modes must be an integer >= 1"):
        operating_point(WING, IPMC(), n_modes=bad)
    with pytest.raises(ValueError, match=r"n_modes must be an integer >= 1"):
        natural_frequencies(WING, IPMC(), n_modes=bad)


@pytest.mark.parametrize("bad", [2.5, "6", True])
def test_non_integer_mode_count_is_rejected(bad):
    with pytest.raises(TypeError, match=r"n_modes must be an integer >= 1"):
        frequency_response(WING, IPMC(), 1.0, n_modes=bad)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_bad_voltage_is_rejected(bad, no_computation):
    with pytest.raises(ValueError, match=r"voltage must be finite, got (nan|inf) V"):
        frequency_response(WING, IPMC(), 1.0, voltage=bad)
    with pytest.raises(ValueError, match=r"voltage must be finite"):
        operating_point(WING, IPMC(), voltage=[1.0, bad])


def test_wrong_model_types_are_rejected():
    with pytest.raises(TypeError, match=r"wing must be an ipmc\.physics\.geometry\.Wing"):
        frequency_response(IPMC(), IPMC(), 1.0)
    with pytest.raises(TypeError, match=r"material must be an ipmc\.physics\.material\.IPMC"):
        wing_mass(WING, WING)


# ---- operating point, blocked force, mass -----------------------------------------------------


def test_operating_point_is_vectorized_and_independent_of_voltage():
    lengths = np.array([0.03, 0.045, 0.06])
    wing = Wing(length=lengths, width=0.01, thickness=3e-4)
    material = IPMC(loss_factor=np.array([[0.02], [0.1]]))
    voltage = np.array([[[1.0]], [[-2.5]]])  # (2, 1, 1)
    point = operating_point(wing, material, voltage=voltage)
    assert point.frequency.shape == point.tip_deflection.shape == (2, 2, 3)
    assert point.frequency[0] == pytest.approx(point.frequency[1], rel=0)  # voltage-free
    assert point.tip_deflection[1] == pytest.approx(2.5 * point.tip_deflection[0], rel=1e-12)
    one = operating_point(Wing(0.045, 0.01, 3e-4), IPMC(loss_factor=0.1))
    assert point.frequency[0, 1, 1] == pytest.approx(one.frequency, rel=1e-12)
    assert point.response.shape == (2, 2, 3)


def test_operating_point_flags_missing_peak():
    # With eta > 1/sqrt(3) the first-mode peak of |d(f)| |H(f)| disappears (|d| ~ 1/f).
    point = operating_point(WING, IPMC(loss_factor=np.array([0.045, 1.5])))
    assert point.peak_found.tolist() == [True, False]


def test_blocked_force_shapes_and_voltage_linearity():
    f = np.array([1.0, 8.0, 30.0])
    force = blocked_force(WING, IPMC(), f, voltage=np.array([[1.0], [2.0]]))
    assert force.shape == (2, 3)
    assert force[1] == pytest.approx(2 * force[0], rel=1e-14)
    assert np.shape(blocked_force(WING, IPMC())) == ()


def test_wing_mass_and_capacitance():
    wing = Wing(0.05, 0.01, 3e-4, clamp_length=np.array([0.0, 0.01]))
    assert wing_mass(wing, IPMC()) == pytest.approx(2000 * 0.01 * 3e-4 * np.array([0.05, 0.06]))
    assert capacitance(wing, IPMC()) == pytest.approx(3e-2 * 0.01 * np.array([0.05, 0.06]) / 3e-4)


# ---- properties -------------------------------------------------------------------------------

positive = {
    "length": st.floats(5e-3, 0.2),
    "width": st.floats(1e-3, 0.05),
    "thickness": st.floats(5e-5, 2e-3),
    "clamp_length": st.floats(0.0, 0.02),
    "density": st.floats(500.0, 5000.0),
    "youngs_modulus": st.floats(1e7, 1e10),
    "loss_factor": st.floats(1e-3, 1.0),
    "strain_scale": st.floats(1e-7, 1e-4),
    "permittivity": st.floats(1e-3, 1.0),
    "frequency": st.floats(1e-3, 1e3),
    "voltage": st.floats(-10.0, 10.0).filter(lambda v: abs(v) > 1e-3),
}


@settings(max_examples=60, deadline=None)
@given(**positive)
def test_random_valid_inputs_give_finite_linear_results(
    length,
    width,
    thickness,
    clamp_length,
    density,
    youngs_modulus,
    loss_factor,
    strain_scale,
    permittivity,
    frequency,
    voltage,
):
    wing = Wing(length, width, thickness, clamp_length)
    material = IPMC(density, youngs_modulus, loss_factor, strain_scale, permittivity)
    unit = frequency_response(wing, material, frequency)
    scaled = frequency_response(wing, material, frequency, voltage=voltage)
    for name in ("tip_deflection", "tip_slope", "charge", "current"):
        one, many = getattr(unit, name), getattr(scaled, name)
        assert np.isfinite(one) and np.isfinite(many)
        assert many == pytest.approx(voltage * one, rel=1e-12, abs=0)
    assert np.all(np.isfinite(scaled.deflection(np.linspace(0, length, 4))))
    assert np.isfinite(blocked_force(wing, material, frequency, voltage))
