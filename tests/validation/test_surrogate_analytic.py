"""GP surrogates of analytic functions with known values: accuracy and interval coverage.

Functions (evaluated here in closed form, never with the tested code):

- Ishigami function (Ishigami, T. and Homma, T. (1990), "An importance quantification technique
  in uncertainty analysis for computer models", Proc. ISUMA '90, 398-403):
  ``f = sin x1 + a sin^2 x2 + b x3^4 sin x1``, ``a = 7``, ``b = 0.1``, ``x_i ~ U(-pi, pi)``.
- a smooth cubic polynomial of three inputs with interactions on ``[-1, 1]^3``.

Training designs: Latin hypercubes of :func:`ipmc.study.experiments.unit_design` (the pipeline's
space-filling designs), 400 points (Ishigami) and 200 points (polynomial), fixed seeds. Test sets:
1000 independent uniform random points, fixed seed.

Thresholds (what a surrogate must reach on a smooth known function): test R^2 > 0.99
(Ishigami) and > 0.999 (polynomial); a nominal 90 % predictive interval must cover 80-97 % of
the held-out points. With 1000 test points the binomial
standard error of a 0.90 coverage is sqrt(0.9 * 0.1 / 1000) = 0.0095, so sampling alone moves it
by up to ~0.03 (3 sigma); the rest of the band allows for the miscalibration of a GP on a
deterministic function, which is what the audit of the real surrogates measures.

Kernel choices (tuned kernel, not thresholds):

- Ishigami uses ``nu = inf`` (squared exponential): the function is analytic, and Matern-5/2
  sample paths are only twice differentiable. With ``nu = 2.5`` and 400 LHS points the test R^2
  is 0.987-0.994 over five design seeds (one below 0.99); with ``nu = inf`` it is 0.99992-0.99998
  and the 90 % coverage 0.87-0.89 (measured when this test was written).
- The polynomial uses the default ``nu = 2.5``: with ``nu = inf`` its kernel matrix is so
  ill-conditioned that the predictive std is partly rounding (the audit's
  ``std_numerically_unreliable``).
- Both use the default leave-one-out variance calibration. The last test shows why: plain
  maximum likelihood gives the polynomial 90 % intervals that cover ~99 % of test points (the
  intervals are several times too wide), and the audit flags exactly that.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from ipmc.analysis import surrogate as sur
from ipmc.study.experiments import unit_design

NAMES = ("x1", "x2", "x3")


@pytest.fixture(autouse=True)
def _one_thread():
    with threadpool_limits(1):
        yield


def ishigami(x, a=7.0, b=0.1):
    return np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])


def cubic(x):
    x1, x2, x3 = x.T
    return 1.0 + x1 + 2.0 * x2**2 - x1 * x3 + 0.5 * x3**3 + x1 * x2 * x3


def _case(f, low, high, n_train, seed, **fit_kwargs):
    x = low + (high - low) * unit_design("lhs", n_train, 3, seed)
    bounds = dict.fromkeys(NAMES, (low, high))
    s = sur.fit(
        dict(zip(NAMES, x.T, strict=True)),
        f(x),
        bounds=bounds,
        n_starts=3,
        seed=seed,
        **fit_kwargs,
    )
    x_test = np.random.default_rng(1000 + seed).uniform(low, high, (1000, 3))
    return sur.audit(s, dict(zip(NAMES, x_test.T, strict=True)), f(x_test))


@pytest.mark.parametrize("seed", [1, 2])
def test_ishigami_400_points(seed):
    report = _case(ishigami, -math.pi, math.pi, 400, seed, nu=math.inf)
    assert report["r2"] > 0.99
    assert 0.80 <= report["coverage"]["0.9"] <= 0.97
    assert report["trusted"]


@pytest.mark.parametrize("seed", [1, 2])
def test_smooth_polynomial_200_points(seed):
    report = _case(cubic, -1.0, 1.0, 200, seed)
    assert report["r2"] > 0.999
    assert 0.80 <= report["coverage"]["0.9"] <= 0.97
    assert not report["flags"]["std_numerically_unreliable"]


def test_maximum_likelihood_variance_is_too_wide_and_flagged():
    report = _case(cubic, -1.0, 1.0, 200, 1, variance_calibration="ml")
    assert report["r2"] > 0.999  # the mean is unchanged: only the variance differs
    assert report["coverage"]["0.9"] > 0.97
    assert report["flags"]["coverage_90_out_of_range"] and not report["trusted"]
