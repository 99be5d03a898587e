"""Stage `reproduction` (ipmc.stages.reproduction): the comparison JSON and the mode-shape file.

References for the mode shapes: the published clamped-free eigenvalues (Blevins, "Formulas for
natural frequency and mode shape", table 8-1, as quoted in model.md sec. 1, 7 digits); the
textbook form of seed eq. 9 written out here with eigenvalues from scipy's brentq on
cos cosh + 1 = 0 (not the package's Newton solver or its stable rewrite), normalised by
|Phi_n(L)| = 2; the natural frequencies from the Euler-Bernoulli formula
f_n = lambda_n^2 / (2 pi L^2) sqrt(Y h^2 / (12 rho)) with those eigenvalues and the seed's
geometry.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from scipy.optimize import brentq

from ipmc.analysis.reproduction import ROW_KEYS
from ipmc.physics.material import IPMC
from ipmc.seed import DRAGONFLIES, SPECIES
from ipmc.stages.reproduction import mode_shapes, run_reproduction
from ipmc.study.formats.reproduction import (
    COMPARISON_ROWS,
    EIGENVALUE,
    MODE,
    MODE_SHAPE,
    NATURAL_FREQUENCY,
    SPAN_FRACTION,
)
from tests.fixtures.tiny_config import tiny_config

PUBLISHED_LAMBDA = [1.875104, 4.694091, 7.854757]
REPO = Path(__file__).resolve().parents[2]


def _lambda(n: int) -> float:
    """n-th root (n = 1, 2, ...) of cos(x) cosh(x) + 1 = 0, bracketed around (n - 1/2) pi."""
    centre = (n - 0.5) * np.pi
    return brentq(lambda x: np.cos(x) * np.cosh(x) + 1.0, centre - 1.0, centre + 1.0, xtol=1e-15)


def _textbook_shape(n: int, x: np.ndarray) -> np.ndarray:
    lam = _lambda(n)
    sig = (np.sinh(lam) - np.sin(lam)) / (np.cosh(lam) + np.cos(lam))
    phi = np.cosh(lam * x) - np.cos(lam * x) - sig * (np.sinh(lam * x) - np.sin(lam * x))
    return phi / 2.0  # |Phi_n(L)| = 2


def test_mode_shapes_match_the_textbook_form():
    ds = mode_shapes(IPMC())
    x = ds[SPAN_FRACTION].values
    assert ds[MODE].values.tolist() == [1, 2, 3]
    assert ds["species"].values.tolist() == list(DRAGONFLIES)
    np.testing.assert_allclose(ds[EIGENVALUE].values, PUBLISHED_LAMBDA, rtol=1e-6)  # 7 digits
    for n in (1, 2, 3):
        for s in DRAGONFLIES:
            shape = ds[MODE_SHAPE].sel(species=s, mode=n).values
            # 1e-11: the textbook form cancels terms of size cosh(lambda_3) ~ 1.3e3 (1e-13
            # of rounding); the rest is the eigenvalue's 1e-15 bracket
            np.testing.assert_allclose(shape, _textbook_shape(n, x), rtol=0, atol=1e-11)
            assert abs(shape[0]) < 1e-15 and abs(shape[-1]) == pytest.approx(1.0, abs=1e-12)


def test_natural_frequencies_match_euler_bernoulli():
    material = IPMC()
    ds = mode_shapes(material)
    for s in DRAGONFLIES:
        w = SPECIES[s]
        c = np.sqrt(material.youngs_modulus * w.thickness**2 / (12.0 * material.density))
        lam = np.array([_lambda(n) for n in (1, 2, 3)])
        expected = lam**2 / (2 * np.pi * w.length**2) * c
        # 1e-12: the same closed form evaluated in another order (a few ulps)
        np.testing.assert_allclose(
            ds[NATURAL_FREQUENCY].sel(species=s).values, expected, rtol=1e-12
        )


def test_mode_shapes_bad_input():
    with pytest.raises(TypeError, match="material"):
        mode_shapes({"youngs_modulus": 1e9})
    with pytest.raises(ValueError, match="species"):
        mode_shapes(IPMC(), ["dragon"])


def test_run_reproduction_writes_both_files_cf_labelled(tmp_path):
    model = tiny_config()["model"]
    model["n_phase"] = 16  # the comparison's numbers are not what this test checks
    comparison, modes = tmp_path / "seed_comparison.json", tmp_path / "mode_shapes.nc"
    run_reproduction(model, comparison, mode_shapes_output=modes, command="pytest")
    rows = json.loads(comparison.read_text())[COMPARISON_ROWS]
    assert rows and all(tuple(r) == ROW_KEYS for r in rows)
    with xr.open_dataset(modes) as ds:
        assert ds.attrs["Conventions"] == "CF-1.8" and "pytest" in ds.attrs["history"]
        assert ds.attrs["config_sha256"] and ds.attrs["source"].startswith("ipmc ")
        for name, var in ds.variables.items():
            assert var.attrs.get("long_name"), name
            if var.dtype.kind in "fiu":
                assert var.attrs.get("units"), name
