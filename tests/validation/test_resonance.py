"""First-mode resonance and natural frequencies against the closed form and the seed.

Sources: f_n = lambda_n^2 / (2 pi L_f^2) sqrt(Y h^2 / (12 rho)) (Euler-Bernoulli cantilever,
model.md sec. 1); the seed's 16 Hz resonance of its 38 x 3 x 0.3 mm validation beam (seed
sec. 4, Fig. 4), which the default modulus reproduces; the first-mode frequencies of the three
wings that follow from the same defaults (14.44, 8.22, 5.15 Hz, the values the project's
specification gives for them); the seed's wing
masses (sec. 4: 240, 382 and 265 mg).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from ipmc.physics.material import IPMC
from ipmc.physics.structure import (
    frequency_response,
    natural_frequencies,
    operating_point,
    wing_mass,
)
from ipmc.seed import SPECIES

# lambda_n of the clamped-free beam (published, model.md sec. 1)
LAMBDA = np.array([1.875104, 4.694091, 7.854757, 10.995541, 14.137168])

RESONANCE_HZ = {
    "validation_beam": 16.00,
    "aeshna_multicolor": 14.44,
    "anax_parthenope_julius": 8.22,
    "sympetrum_frequens": 5.15,
}


@pytest.mark.parametrize("name", sorted(SPECIES))
def test_natural_frequencies_match_closed_form(name):
    # lambda_n published to 7 digits enter squared: 2e-6 relative.
    wing, material = SPECIES[name], IPMC()
    expected = (
        LAMBDA**2
        / (2 * np.pi * wing.length**2)
        * np.sqrt(material.youngs_modulus * wing.thickness**2 / (12 * material.density))
    )
    assert natural_frequencies(wing, material, 5) == pytest.approx(expected, rel=2e-6)


@pytest.mark.parametrize(("name", "expected"), sorted(RESONANCE_HZ.items()))
def test_operating_frequency_matches_reported_resonance(name, expected):
    # +-0.5 % (the required agreement): the numbers are rounded to 3-4 digits, and the peak of
    # |W| sits below f_1 by eta^2/4 plus the 1/f fall of |d| (~0.06 %), well inside the band.
    point = operating_point(SPECIES[name], IPMC())
    assert point.frequency == pytest.approx(expected, rel=5e-3)
    assert bool(point.peak_found)


@pytest.mark.parametrize("name", ["validation_beam", "sympetrum_frequens"])
def test_operating_frequency_is_the_peak_to_1e6(name):
    # An independent search (scipy's bounded Brent on the scalar -|W(f)|, xatol 1e-10 f_1)
    # finds the same peak to 1e-6 relative (the accuracy required of the operating point).
    wing, material = SPECIES[name], IPMC()
    f1 = natural_frequencies(wing, material, 1)[0]
    res = minimize_scalar(
        lambda f: -abs(frequency_response(wing, material, f).tip_deflection),
        bounds=(0.9 * f1, 1.1 * f1),
        method="bounded",
        options={"xatol": 1e-10 * f1},
    )
    point = operating_point(wing, material)
    assert point.frequency == pytest.approx(res.x, rel=1e-6)
    assert point.tip_deflection == pytest.approx(-res.fun, rel=1e-9)


def test_operating_point_flapping_angles():
    # Definitions (model.md sec. 1): atan(|W| / L_f) and atan(|Theta|), exact.
    wing, material = SPECIES["anax_parthenope_julius"], IPMC()
    point = operating_point(wing, material, voltage=3.0)
    r = point.response
    assert point.flapping_angle == pytest.approx(np.arctan(np.abs(r.tip_deflection) / wing.length))
    assert point.tip_slope_angle == pytest.approx(np.arctan(np.abs(r.tip_slope)))
    assert np.asarray(r.frequency) == pytest.approx(point.frequency)


def test_peak_frequency_converges_with_mode_count():
    # 4, 6, 10 modes: the peak moves by < 1e-5 from 6 to 10 modes, less than from 4 to 10.
    wing, material = SPECIES["aeshna_multicolor"], IPMC()
    f = {n: float(operating_point(wing, material, n_modes=n).frequency) for n in (4, 6, 10)}
    assert abs(f[6] / f[10] - 1) < abs(f[4] / f[10] - 1) + 1e-12
    assert abs(f[6] / f[10] - 1) < 1e-5


@pytest.mark.parametrize(
    ("name", "mass_mg"),
    [("aeshna_multicolor", 240), ("anax_parthenope_julius", 382), ("sympetrum_frequens", 265)],
)
def test_wing_mass_matches_seed(name, mass_mg):
    # Seed sec. 4, rounded to 1 mg: +-0.5 mg (382 is 381.6, 265 is 265.3).
    assert wing_mass(SPECIES[name], IPMC()) * 1e6 == pytest.approx(mass_mg, abs=0.5)
