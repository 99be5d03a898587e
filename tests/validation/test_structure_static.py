"""Static (f -> 0) limits of the IPMC cantilever against beam-theory closed forms.

Source: model.md sec. 1 "Closed-form checks" (Euler-Bernoulli cantilever under the uniform
actuation moment M_v = d c11 b h V / 2): tip deflection 3 d V L^2 / h^2, tip slope
6 d V L / h^2, blocked force 3 d Y b h V / (4 L); and the plain modal sum's fractions of the
static tip deflection, 0.8908, 0.9695, 0.9860, 0.9921 for 1-4 modes. The coupled static values
follow from the same closed forms and the rank-one electrical balance (derived by hand here,
not by the package): W = W_0 / (1 - 3 d^2 c11 L_f / (eps33 L_t)) for the free beam and
F = F_0 / (1 - 3 d^2 c11 L_f / (4 eps33 L_t)) for the blocked one.
"""

from __future__ import annotations

import numpy as np
import pytest

from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.structure import blocked_force, frequency_response
from ipmc.seed import SPECIES

LOW = 1e-7  # Hz: Omega^2 ~ (f/f_1)^2 lambda_1^4 ~ 1e-15, so the dynamics are gone


def seed_d(material: IPMC, frequency):
    """Seed eq. 42 times the strain scale, evaluated here from the polynomial coefficients."""
    s = 2j * np.pi * np.asarray(frequency)
    num = -216.0 * np.polyval([1.0, 15.0], s)
    den = np.polyval(np.poly([-0.6, -14.0, -11000.0]), s)
    return material.strain_scale * num / den


GEOMETRIES = [*SPECIES.items(), ("clamped_beam", Wing(38e-3, 3e-3, 0.3e-3, clamp_length=5e-3))]


@pytest.mark.parametrize(("name", "wing"), GEOMETRIES)
def test_uncoupled_static_tip_deflection_and_slope_are_exact(name, wing):
    # With the static correction the f -> 0 modal response is the exact beam answer for any
    # mode count: agreement to 1e-9 (rounding, and Omega^2 ~ 1e-15 at LOW).
    material = IPMC()
    d = seed_d(material, LOW)
    r = frequency_response(wing, material, LOW, voltage=1.7, coupling=False)
    assert r.tip_deflection == pytest.approx(
        3 * d * 1.7 * wing.length**2 / wing.thickness**2, rel=1e-9
    )
    assert r.tip_slope == pytest.approx(6 * d * 1.7 * wing.length / wing.thickness**2, rel=1e-9)


@pytest.mark.parametrize(("name", "wing"), GEOMETRIES)
def test_coupled_static_tip_deflection(name, wing):
    # Physically scaled d (defaults): the coupled limit is within 1 % of 3 d V L^2/h^2 (the
    # coupling term 3 d^2 c11 / eps33 is ~0.55 %), and equals the hand-derived coupled closed
    # form to 1e-9.
    material = IPMC()
    d = seed_d(material, LOW)
    c11 = material.youngs_modulus * (1 + 1j * material.loss_factor)
    total = wing.length + wing.clamp_length
    w0 = 3 * d * wing.length**2 / wing.thickness**2
    coupled = w0 / (1 - 3 * d**2 * c11 * wing.length / (material.permittivity * total))
    r = frequency_response(wing, material, LOW)
    assert abs(r.tip_deflection / w0 - 1) < 0.01
    assert r.tip_deflection == pytest.approx(coupled, rel=1e-9)
    # charge: q = C v + (d c11 b h / 2) Theta (seed eq. 26, second row)
    cap = material.permittivity * wing.width * total / wing.thickness
    theta = 2 * coupled / wing.length  # static slope / deflection = 2 / L for a uniform moment
    q = cap + 0.5 * d * c11 * wing.width * wing.thickness * theta
    assert r.charge == pytest.approx(q, rel=1e-9)


def test_static_limit_converges_as_frequency_falls():
    # "tends to": the ratio to the closed form approaches 1 as f -> 0 (d(s) itself drifts by
    # |s| / 0.6 rad/s, hence evaluate d at the same frequency and look at the Omega^2 term).
    wing, material = SPECIES["validation_beam"], IPMC()
    f = np.array([1e-1, 1e-2, 1e-3, 1e-5])
    r = frequency_response(wing, material, f, coupling=False)
    ratio = r.tip_deflection / (3 * seed_d(material, f) * wing.length**2 / wing.thickness**2)
    err = np.abs(ratio - 1)
    assert np.all(np.diff(err) < 0)
    assert err[-1] < 1e-12


@pytest.mark.parametrize(
    ("n_modes", "fraction"), [(1, 0.8908), (2, 0.9695), (3, 0.9860), (4, 0.9921)]
)
def test_plain_modal_sum_fractions(n_modes, fraction):
    # model.md sec. 1: coupling off, plain (seed) modal sum. Published to 4 digits: 6e-5.
    wing, material = SPECIES["validation_beam"], IPMC()
    r = frequency_response(
        wing, material, LOW, n_modes=n_modes, static_correction=False, coupling=False
    )
    w0 = 3 * seed_d(material, LOW) * wing.length**2 / wing.thickness**2
    assert (r.tip_deflection / w0).real == pytest.approx(fraction, abs=6e-5)
    assert abs((r.tip_deflection / w0).imag) < 1e-12


def test_plain_sum_is_within_one_percent_at_six_modes():
    # Required: the seed's plain sum (tip deflection) within 1 % of the static value at 6 modes.
    wing, material = SPECIES["aeshna_multicolor"], IPMC()
    r = frequency_response(wing, material, LOW, static_correction=False, coupling=False)
    w0 = 3 * seed_d(material, LOW) * wing.length**2 / wing.thickness**2
    assert abs(r.tip_deflection / w0 - 1) < 0.01


@pytest.mark.parametrize(("name", "wing"), GEOMETRIES)
def test_static_blocked_force(name, wing):
    # 3 d Y b h V / (4 L): exact (1e-12) with loss factor 0 and coupling off; with coupling
    # the hand-derived factor 1/(1 - 3 d^2 Y L_f/(4 eps L_t)) (~0.14 % here); with the default
    # loss factor c11 = Y (1 + j eta) enters, |1 + j 0.045| - 1 = 0.1 %: within 0.5 %.
    material = IPMC(loss_factor=0.0)
    d0 = seed_d(material, 0.0).real
    total = wing.length + wing.clamp_length
    f0 = 3 * d0 * material.youngs_modulus * wing.width * wing.thickness * 2.0 / (4 * wing.length)
    assert blocked_force(wing, material, voltage=2.0, coupling=False) == pytest.approx(
        f0, rel=1e-12
    )
    factor = 1 - 3 * d0**2 * material.youngs_modulus * wing.length / (
        4 * material.permittivity * total
    )
    assert blocked_force(wing, material, voltage=2.0) == pytest.approx(f0 / factor, rel=1e-12)
    lossy = blocked_force(wing, IPMC(), voltage=2.0)
    assert abs(abs(lossy) / abs(f0) - 1) < 5e-3


def test_dynamic_blocked_force_tends_to_static():
    # The frequency-dependent blocked force at 1e-10 Hz equals the static one to 1e-8 (d
    # drifts by |s| / 0.6 rad/s ~ 1e-9 there).
    wing, material = SPECIES["anax_parthenope_julius"], IPMC()
    static = blocked_force(wing, material)
    assert blocked_force(wing, material, 1e-10) == pytest.approx(static, rel=1e-8)
