"""Clamped-free modes (seed eqs 9-10) against published values and quadrature.

Sources: the eigenvalues, sigma_n and L Phi_n'(L) values of model.md sec. 1 (standard tables,
e.g. Blevins, "Formulas for natural frequency and mode shape", table 8-1, quoted to 7 digits);
the closed forms Phi_n(L) = 2 (-1)^(n+1), int Phi_m Phi_n = L delta_mn, int Phi_n''^2 =
beta_n^4 L, int Phi_n'' = Phi_n'(L). The quadratures integrate the textbook form of seed
eq. 9 written out here, with eigenvalues from scipy's brentq on cos cosh + 1 = 0, so they do
not reuse the package's stable rewrite or its Newton solver.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from ipmc.physics.structure import cantilever_modes

# model.md sec. 1 (7 significant digits as published)
PUBLISHED_LAMBDA = [1.875104, 4.694091, 7.854757, 10.995541, 14.137168]
PUBLISHED_SIGMA = [0.7340955, 1.0184673, 0.9992245]
PUBLISHED_TIP_SLOPE = [2.75301, -9.56156, 15.69733, -21.99182, 28.27430]


def _textbook_lambda(n):
    """n-th root of cos(x) cosh(x) + 1 = 0 by bracketing around (n - 1/2) pi."""
    centre = (n - 0.5) * np.pi
    return brentq(lambda x: np.cos(x) * np.cosh(x) + 1.0, centre - 1.0, centre + 1.0, xtol=1e-15)


def _textbook(n, derivative=0):
    """Seed eq. 9 on L = 1 (x = xi), and its derivatives, in the textbook form."""
    lam = _textbook_lambda(n)
    sig = (np.sinh(lam) - np.sin(lam)) / (np.cosh(lam) + np.cos(lam))
    forms = {
        0: lambda x: (
            np.cosh(lam * x) - np.cos(lam * x) - sig * (np.sinh(lam * x) - np.sin(lam * x))
        ),
        1: lambda x: (
            lam * (np.sinh(lam * x) + np.sin(lam * x) - sig * (np.cosh(lam * x) - np.cos(lam * x)))
        ),
        2: lambda x: (
            lam**2
            * (np.cosh(lam * x) + np.cos(lam * x) - sig * (np.sinh(lam * x) + np.sin(lam * x)))
        ),
    }
    return forms[derivative]


def test_eigenvalues_match_published_values():
    # Published to 7 digits: agreement to 1e-6 relative (the required tolerance) is what the
    # rounding allows.
    modes = cantilever_modes(5)
    assert modes.eigenvalues == pytest.approx(PUBLISHED_LAMBDA, rel=1e-6)
    # the frequency equation divided by cosh (the product itself carries cosh * eps ~ 1e-10)
    residual = np.cos(modes.eigenvalues) + 1.0 / np.cosh(modes.eigenvalues)
    assert residual == pytest.approx(0.0, abs=1e-14)


def test_sigma_matches_published_values():
    # 7-8 significant digits published: 1e-6 relative.
    assert cantilever_modes(3).sigma == pytest.approx(PUBLISHED_SIGMA, rel=1e-6)


def test_sigma_equals_the_seed_eq10_form_at_the_roots():
    # Seed eq. 10 writes sigma = (cosh + cos)/(sinh + sin); at the roots of cos cosh = -1 it
    # equals (sinh - sin)/(cosh + cos). Both are O(1) ratios: 1e-12.
    lam = cantilever_modes(8).eigenvalues
    seed_form = (np.cosh(lam) + np.cos(lam)) / (np.sinh(lam) + np.sin(lam))
    assert cantilever_modes(8).sigma == pytest.approx(seed_form, rel=1e-12)


def test_tip_values_are_plus_minus_two():
    # Closed form Phi_n(L) = 2 (-1)^(n+1); the stable form keeps it for every n (1e-12).
    n = np.arange(1, 41)
    assert cantilever_modes(40).tip_value == pytest.approx(2.0 * (-1.0) ** (n + 1), abs=1e-12)


def test_tip_slope_matches_published_values_and_asymptote():
    # Published to 6-7 digits (rel 2e-6 covers the rounding of 2.75301); above n ~ 12 the
    # textbook form loses everything (model.md), the asymptote 2 lambda_n (-1)^(n+1) holds
    # to double precision there.
    modes = cantilever_modes(50)
    assert modes.tip_slope[:5] == pytest.approx(PUBLISHED_TIP_SLOPE, rel=2e-6)
    n = np.arange(13, 51)
    lam = modes.eigenvalues[12:]
    assert lam == pytest.approx((n - 0.5) * np.pi, rel=1e-14)
    assert modes.tip_slope[12:] == pytest.approx(2 * lam * (-1.0) ** (n + 1), rel=1e-12)
    assert np.all(np.isfinite(modes.shape(np.linspace(0, 1, 11))))


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_tip_value_and_slope_by_quadrature(n):
    # Phi_n(L) = int_0^L Phi_n' and L Phi_n'(L) = L int_0^L Phi_n'' (fundamental theorem),
    # by adaptive quadrature of the textbook form; quad's error is ~1e-12, the textbook form
    # keeps ~1e-10 for n <= 5 (cancellation of terms up to e^14), hence 1e-9.
    value, _ = quad(_textbook(n, 1), 0.0, 1.0, epsabs=1e-12, epsrel=1e-12)
    slope, _ = quad(_textbook(n, 2), 0.0, 1.0, epsabs=1e-12, epsrel=1e-12)
    modes = cantilever_modes(5)
    assert modes.tip_value[n - 1] == pytest.approx(value, rel=1e-9)
    assert modes.tip_slope[n - 1] == pytest.approx(slope, rel=1e-9)
    assert value == pytest.approx(2.0 * (-1) ** (n + 1), rel=1e-9)


def test_orthogonality_and_stiffness_integrals_by_quadrature():
    # int_0^L Phi_m Phi_n dx = L delta_mn and int Phi_n''^2 = beta_n^4 L (seed: diagonal M_s
    # and K_s). Quadrature of the package's stable shapes (the ones the response uses) on
    # L = 1, 1e-9 absolute (quad error ~1e-12, shapes O(1)).
    modes = cantilever_modes(5)
    for m in range(5):
        for k in range(5):
            mass, _ = quad(
                lambda x, m=m, k=k: modes.shape(x)[m] * modes.shape(x)[k],
                0,
                1,
                epsabs=1e-12,
                limit=200,
            )
            assert mass == pytest.approx(1.0 if m == k else 0.0, abs=1e-9)
        stiff, _ = quad(lambda x, m=m: modes.curvature(x)[m] ** 2, 0, 1, epsrel=1e-12, limit=200)
        assert stiff == pytest.approx(modes.eigenvalues[m] ** 4, rel=1e-9)


@pytest.mark.parametrize("derivative", [0, 1, 2])
def test_stable_shapes_equal_textbook_form_for_low_modes(derivative):
    # For n <= 5 the textbook form is accurate to ~1e-11 (its terms are at most e^14 times
    # larger than the result): the stable rewrite must agree to 1e-9 relative to its scale.
    modes = cantilever_modes(5)
    xi = np.linspace(0.0, 1.0, 101)
    package = {0: modes.shape, 1: modes.slope, 2: modes.curvature}[derivative](xi)
    for n in range(1, 6):
        reference = _textbook(n, derivative)(xi)
        scale = np.max(np.abs(reference))
        assert np.max(np.abs(package[:, n - 1] - reference)) <= 1e-9 * scale
