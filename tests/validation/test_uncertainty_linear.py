"""Uncertainty statistics of a linear model with independent normal inputs (closed form).

``Y = c0 + sum_i a_i X_i`` with ``X_i ~ N(mu_i, s_i^2)`` is normal with mean
``c0 + sum a_i mu_i`` and standard deviation ``sqrt(sum a_i^2 s_i^2)``; its quantiles are
``mean + sd * z_p`` and ``P(Y > 0) = Phi(mean / sd)``.

Tolerance: 3 standard errors of each estimator (a two-sided 99.7 % band for a normal
estimator, so a correct implementation fails with probability ~0.3 % per check for a random
seed; the seed is fixed, so the test is deterministic). Standard errors: mean ``sd/sqrt(n)``;
std ``sd/sqrt(2(n-1))`` (normal data); quantile ``sqrt(p(1-p)/n) / pdf(z_p)``; for the
probability the Wilson 95 % interval itself is checked to contain the truth.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from ipmc.analysis.uncertainty import analyze_monte_carlo

N = 20_000
C0 = 0.3
A = np.array([2.0, -1.5, 0.5])
MU = np.array([0.1, 0.4, -1.0])
SD = np.array([0.5, 0.2, 1.0])
SPEEDS = np.array([1.0, 2.0])  # operating dim: Y is scaled by the speed
TOL = 0.02  # CoV target of the mean estimate


@pytest.fixture(scope="module")
def result():
    rng = np.random.default_rng(12345)
    x = rng.normal(MU, SD, size=(N, 3))
    y = (C0 + x @ A)[:, None] * SPEEDS[None, :]
    cube = xr.Dataset(
        {"y": (("sample", "speed"), y, {"units": "N"})},
        coords={"speed": SPEEDS},
    ).chunk({"sample": 5000})
    return analyze_monte_carlo(cube, positive=("y",), tol=TOL).compute()


def _truth():
    mean = C0 + A @ MU
    sd = math.sqrt(float((A**2) @ (SD**2)))
    return mean * SPEEDS, sd * SPEEDS


def test_mean_within_3_se(result):
    mean, sd = _truth()
    est = result["y"].sel(statistic="mean").values
    assert np.all(np.abs(est - mean) < 3 * sd / math.sqrt(N))
    # the stored sem is the same standard error
    np.testing.assert_allclose(
        result["y"].sel(statistic="sem").values, sd / math.sqrt(N), rtol=0.05
    )


def test_std_within_3_se(result):
    _, sd = _truth()
    est = result["y"].sel(statistic="std").values
    assert np.all(np.abs(est - sd) < 3 * sd / math.sqrt(2 * (N - 1)))


@pytest.mark.parametrize(("label", "p"), [("q05", 0.05), ("q50", 0.5), ("q95", 0.95)])
def test_quantiles_within_3_se(result, label, p):
    mean, sd = _truth()
    z = stats.norm.ppf(p)
    se = math.sqrt(p * (1 - p) / N) / stats.norm.pdf(z) * sd
    est = result["y"].sel(statistic=label).values
    assert np.all(np.abs(est - (mean + z * sd)) < 3 * se)


def test_probability_positive_interval_contains_truth(result):
    mean, sd = _truth()
    truth = stats.norm.cdf(mean / sd)
    lo = result["y_p_positive_lower"].values
    hi = result["y_p_positive_upper"].values
    assert np.all((lo <= truth) & (truth <= hi))


def test_convergence_rule(result):
    mean, sd = _truth()
    # mean = -0.6, sd = 1.158: se/|mean| at the full N is sd/(|mean| sqrt(N)) = 0.0136 < TOL
    assert np.all(result["y_converged"].values == 1)
    n_conv = result["y_n_converged"].values
    # the closed form says the rule holds once n > (sd / (TOL |mean|))^2 ~ 9,300; the first
    # checkpoint (power of 2) after that at which it holds for good is 16,384 or N
    n_needed = (sd / (TOL * np.abs(mean))) ** 2
    assert np.all(n_conv >= 0.5 * n_needed) and np.all(n_conv <= N)
