"""Lift deficiency and apparent mass against Theodorsen (1935) and its published tables.

Sources
-------
- Theodorsen, T. (1935), NACA Report 496: ``C(k) = H1(k) / (H1(k) + i H0(k))`` (Hankel functions
  of the second kind), ``C(0) = 1``, ``C(inf) = 1/2``; non-circulatory lift of a plunging plate
  ``pi rho b^2 hdd`` (h positive down, lift positive up, b the semichord).
- Tabulated F(k), G(k) to 4 decimals, e.g. Bisplinghoff, Ashley & Halfman (1955),
  *Aeroelasticity*, Table 5-1; model.md section 4 quotes F(0.1) = 0.832, G(0.1) = -0.172.
- Scherer's rational form (Scherer 1968, as used by DeLaurier 1993, eqs 4-6) is a one-pole fit
  ``C ~ 1 - C1 k / (k - i C2)`` with ``C1 = 0.5, C2 = 0.181`` in 2-D. A single pole cannot follow
  the logarithmic behaviour of the exact ``G`` at small ``k``; its error is known to be a few
  hundredths. No published bound was at hand to cite, so the envelope tested below is this
  project's own measurement of the fit against scipy's Hankel functions over k in [0.01, 5]:
  max |dF| = 0.059 (near k = 0.07), max |dG| = 0.061 (near k = 0.18), rounded up to 0.065. It
  pins the fit's quality: a wrong C1/C2 (e.g. 0.5/0.3) or a sign slip fails it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import hankel2

from ipmc.physics.aero import AeroParams, lift_deficiency, section_loads

# (k, F, G), 4 decimals, Theodorsen / Bisplinghoff-Ashley-Halfman Table 5-1.
TABLE = [
    (0.05, 0.9090, -0.1306),
    (0.10, 0.8319, -0.1723),
    (0.20, 0.7276, -0.1886),
    (0.30, 0.6650, -0.1793),
    (0.50, 0.5979, -0.1507),
    (0.80, 0.5541, -0.1165),
    (1.00, 0.5394, -0.1003),
]


def theodorsen_reference(k):
    """The exact C(k) written out independently of ipmc.physics.aero (scipy Hankel functions)."""
    h1 = hankel2(1, k)
    h0 = hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def test_limits_exact():
    # C(0) = 1 and C(inf) = 1/2 are Theodorsen's limits; exact equality is implemented at the
    # end points, and the approach to them is checked at k = 1e-6 and 1e6 (errors ~ k ln k and
    # ~ 1/k there: 1e-5 and 1e-6 respectively, hence the tolerances).
    np.testing.assert_allclose(lift_deficiency(0.0, exact=True), 1.0, atol=0)
    np.testing.assert_allclose(lift_deficiency(np.inf, exact=True), 0.5, atol=0)
    assert abs(lift_deficiency(1e-6, exact=True) - 1.0) < 2e-5
    assert abs(lift_deficiency(1e6, exact=True) - 0.5) < 1e-6


def test_model_md_values_three_decimals():
    c = lift_deficiency(0.1, exact=True)
    assert round(c.real, 3) == 0.832
    assert round(c.imag, 3) == -0.172


@pytest.mark.parametrize(("k", "f_table", "g_table"), TABLE)
def test_published_table(k, f_table, g_table):
    # tolerance: half a unit of the table's 4th decimal, plus rounding slack
    c = lift_deficiency(k, exact=True)
    assert abs(c.real - f_table) < 6e-5
    assert abs(c.imag - g_table) < 6e-5


def test_scherer_limits_and_coefficients():
    # Scherer's form at k = 0 is 1; at k -> inf it is 1 - C1 (C1 = 0.5 for AR = inf, so the
    # exact 1/2). For finite AR: C1 = 0.5 AR/(2.32 + AR) (DeLaurier eq. 4).
    assert lift_deficiency(0.0) == 1.0
    assert lift_deficiency(np.inf) == 0.5
    ar = 8.0
    c1 = 0.5 * ar / (2.32 + ar)
    c2 = 0.181 + 0.772 / ar
    assert lift_deficiency(np.inf, aspect_ratio=ar) == pytest.approx(1 - c1, rel=1e-15)
    # at k = C2 the one-pole form gives F = 1 - C1/2, G = -C1/2 (hand algebra)
    c = lift_deficiency(c2, aspect_ratio=ar)
    assert c.real == pytest.approx(1 - c1 / 2, rel=1e-14)
    assert c.imag == pytest.approx(-c1 / 2, rel=1e-14)


def test_scherer_against_exact_envelope():
    k = np.geomspace(0.01, 5.0, 400)
    exact = theodorsen_reference(k)
    approx = lift_deficiency(k)  # Scherer, AR = inf: C1 = 0.5, C2 = 0.181
    assert np.max(np.abs(approx.real - exact.real)) < 0.065
    assert np.max(np.abs(approx.imag - exact.imag)) < 0.065
    # and the fit is good at the ends of the range (errors of the one-pole fit there)
    assert abs(approx[-1] - exact[-1]) < 0.02


def test_exact_matches_independent_reference():
    k = np.geomspace(0.01, 50.0, 50)
    np.testing.assert_allclose(lift_deficiency(k, exact=True), theodorsen_reference(k), rtol=1e-13)


# --------------------------------------------------------------------------------------------
# Apparent mass and the full Theodorsen plunge lift
# --------------------------------------------------------------------------------------------

RHO = 1.225
TWO_D = AeroParams(
    suction_efficiency=1.0,
    friction=0.0,
    stall_angle_max=math.inf,
    finite_span=False,
    exact_theodorsen=True,
)


def _plunge(k, amplitude_over_b, speed=5.0, chord=0.02, n=64):
    """h = -h0 cos(wt) (positive down): hd = h0 w sin wt, hdd = h0 w^2 cos wt."""
    omega = 2.0 * speed * k / chord
    h0 = amplitude_over_b * chord / 2.0
    phase = np.arange(n) * 2.0 * np.pi / n
    return omega, h0, phase, h0 * omega * np.sin(phase), h0 * omega**2 * np.cos(phase)


@pytest.mark.parametrize("k", [0.1, 0.5, 2.0])
def test_apparent_mass_is_theodorsen_noncirculatory_lift(k):
    # Theodorsen: L_nc = pi rho b^2 hdd for pure plunge (theta = 0); DeLaurier's dNa with
    # v2_dot = U alpha_dot = hdd must be the same expression (exact, up to rounding).
    speed, chord = 5.0, 0.02
    omega, _, _, hd, hdd = _plunge(k, 0.2, speed, chord)
    loads = section_loads(speed, chord, omega / (2 * np.pi), hd, hdd, 0, 0, 0, 0, 0, np.inf, TWO_D)
    b = chord / 2.0
    np.testing.assert_allclose(loads.normal_apparent, np.pi * RHO * b**2 * hdd, rtol=1e-13)


@pytest.mark.parametrize("k", [0.05, 0.2, 1.0])
def test_total_plunge_lift_is_theodorsen(k):
    # Theodorsen's lift of a plunging plate, h = Re[h_c e^{iwt}] (positive down):
    #   L = pi rho b^2 hdd + 2 pi rho U b Re[C(k) hd_c e^{iwt}].
    # DeLaurier's normal force reduces to it when V -> U, i.e. for small amplitude: with
    # k h0/b = 1e-4 the relative error O(alpha'^2) is ~1e-8, so 1e-6 of the amplitude is a
    # safe tolerance that still catches any O(1) factor or phase error.
    speed, chord = 5.0, 0.02
    b = chord / 2.0
    omega, h0, phase, hd, hdd = _plunge(k, 1e-4 / k, speed, chord)
    loads = section_loads(speed, chord, omega / (2 * np.pi), hd, hdd, 0, 0, 0, 0, 0, np.inf, TWO_D)
    h_c = -h0  # h = Re[-h0 e^{iwt}]
    hd_c = 1j * omega * h_c
    reference = np.pi * RHO * b**2 * hdd + 2 * np.pi * RHO * speed * b * np.real(
        theodorsen_reference(k) * hd_c * np.exp(1j * phase)
    )
    scale = np.max(np.abs(reference))
    np.testing.assert_allclose(loads.normal, reference, atol=1e-6 * scale, rtol=0)
