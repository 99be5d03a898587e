"""ipmc.physics.material: the IPMC dataclass and its material laws (model.md sec. 1)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ipmc.physics.material import IPMC, seed_strain_dc


def test_defaults_are_model_md_values():
    m = IPMC()
    assert (m.density, m.youngs_modulus, m.loss_factor, m.strain_scale, m.permittivity) == (
        2000.0,
        4.546e8,
        0.045,
        1e-5,
        3e-2,
    )
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.density = 1.0


def test_strain_coefficient_is_scaled_seed_eq42():
    # seed eq. 42 written out here with numpy's polynomial evaluation, 1e-13 relative.
    f = np.array([0.0, 0.1, 1.0, 16.0, 100.0, 2000.0])
    s = 2j * np.pi * f
    expected = 1e-5 * (-216 * (s + 15)) / np.polyval(np.poly([-0.6, -14, -11000]), s)
    assert IPMC().strain_coefficient(f) == pytest.approx(expected, rel=1e-13)


def test_dc_strain_coefficient_is_a_typical_ipmc_value():
    # model.md: DC |d| = 3.5e-7 m/V with k_d = 1e-5; -216 * 15 / (0.6 * 14 * 11000).
    assert IPMC().static_strain_coefficient == pytest.approx(-216 * 15 / 92400 * 1e-5, rel=1e-14)
    assert abs(IPMC().static_strain_coefficient) == pytest.approx(3.5e-7, rel=0.01)
    assert seed_strain_dc() == pytest.approx(IPMC(strain_scale=1.0).strain_coefficient(0.0))


def test_strain_coefficient_falls_with_frequency():
    # seed Fig. 3: |d| decreases monotonically with frequency
    f = np.geomspace(0.01, 1000, 200)
    assert np.all(np.diff(np.abs(IPMC().strain_coefficient(f))) < 0)


def test_complex_modulus_and_coupling():
    m = IPMC(youngs_modulus=np.array([1e8, 2e8]), loss_factor=0.1)
    assert m.complex_modulus == pytest.approx([1e8 + 1e7j, 2e8 + 2e7j])
    h13 = m.coupling_coefficient(10.0)
    assert h13 == pytest.approx(m.strain_coefficient(10.0) * m.complex_modulus / 3e-2)


def test_array_fields_broadcast_with_frequency():
    m = IPMC(strain_scale=np.array([[1e-5], [2e-5]]))
    d = m.strain_coefficient(np.array([1.0, 2.0, 3.0]))
    assert d.shape == (2, 3)
    assert d[1] == pytest.approx(2 * d[0])
    assert m.shape == (2, 1)


@pytest.mark.parametrize(
    ("field", "bad", "pattern"),
    [
        ("density", 0.0, r"IPMC\.density must be finite and > 0, got 0\.0 kg/m\^3"),
        ("density", -1.0, r"IPMC\.density must be finite and > 0, got -1\.0"),
        (
            "youngs_modulus",
            -4e8,
            r"IPMC\.youngs_modulus must be finite and > 0, got -400000000\.0 Pa",
        ),
        ("youngs_modulus", np.nan, r"IPMC\.youngs_modulus must be finite and > 0, got nan"),
        (
            "loss_factor",
            -0.01,
            r"IPMC\.loss_factor must be finite and >= 0, got -0\.01.*\[0, inf\)",
        ),
        ("strain_scale", 0.0, r"IPMC\.strain_scale must be finite and > 0, got 0\.0"),
        ("permittivity", np.inf, r"IPMC\.permittivity must be finite and > 0, got inf F/m"),
    ],
)
def test_bad_material_is_rejected(field, bad, pattern):
    with pytest.raises(ValueError, match=pattern):
        IPMC(**{field: bad})


def test_zero_loss_factor_is_allowed():
    assert IPMC(loss_factor=0.0).complex_modulus == 4.546e8


@pytest.mark.parametrize("bad", [-1.0, np.nan, np.inf])
def test_bad_frequency_is_rejected(bad):
    with pytest.raises(ValueError, match=r"frequency must be finite and >= 0"):
        IPMC().strain_coefficient(bad)
