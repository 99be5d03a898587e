"""SALib route of :func:`ipmc.analysis.sensitivity.sobol_indices` on the Ishigami function.

Source: Ishigami, T. and Homma, T. (1990), "An importance quantification technique in
uncertainty analysis for computer models", Proc. ISUMA '90, 398-403;
``f = sin x1 + a sin^2 x2 + b x3^4 sin x1``, ``x_i ~ U(-pi, pi)``, ``a = 7``, ``b = 0.1``.
The analytic indices (written out here from the closed-form variance decomposition, Sobol' &
Levitan 1999 / Saltelli et al. 2008, not computed with the tested code):
``V = a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2``, ``V1 = (1 + b pi^4/5)^2 / 2``, ``V2 = a^2/8``,
``V3 = 0``, ``V13 = b^2 pi^8 (1/18 - 1/50)``.

Tolerance: each estimate must lie within its own 95 % bootstrap half-width of the analytic
index (the estimator's interval must hold the truth), with N = 2^12 base samples and a fixed
seed. For a fixed seed the check is
deterministic; a failure would be fixed by raising N, never by widening the interval.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ipmc.analysis.sensitivity import make_problem, sobol_indices

A, B = 7.0, 0.1


def _analytic():
    pi4, pi8 = math.pi**4, math.pi**8
    v1 = 0.5 * (1.0 + B * pi4 / 5.0) ** 2
    v2 = A**2 / 8.0
    v13 = B**2 * pi8 * (1.0 / 18.0 - 1.0 / 50.0)
    v = v1 + v2 + v13
    s1 = np.array([v1, v2, 0.0]) / v
    st = np.array([v1 + v13, v2, v13]) / v
    return s1, st


def ishigami(p):
    x1, x2, x3 = p["x1"], p["x2"], p["x3"]
    return {"y": np.sin(x1) + A * np.sin(x2) ** 2 + B * x3**4 * np.sin(x1)}


@pytest.fixture(scope="module")
def indices():
    problem = make_problem({n: (-math.pi, math.pi) for n in ("x1", "x2", "x3")})
    return sobol_indices(ishigami, problem, 2**12, seed=0, n_bootstrap=200).sel(target="y")


def test_analytic_values_are_the_published_ones():
    s1, st = _analytic()
    np.testing.assert_allclose(s1, [0.3139, 0.4424, 0.0], atol=5e-5)
    np.testing.assert_allclose(st, [0.5576, 0.4424, 0.2437], atol=5e-5)


@pytest.mark.parametrize("index", ["S1", "ST"])
def test_recovered_within_bootstrap_interval(indices, index):
    s1, st = _analytic()
    expected = s1 if index == "S1" else st
    estimate = indices[index].values
    conf = indices[f"{index}_conf"].values
    assert np.all(conf > 0)
    assert np.all(np.abs(estimate - expected) <= conf), (estimate, expected, conf)


def test_intervals_are_informative(indices):
    # the intervals must be able to separate the inputs at this N, or the check above is empty
    assert float(indices["ST_conf"].max()) < 0.06
    assert indices.attrs["n_evaluations"] == 2**12 * 5
