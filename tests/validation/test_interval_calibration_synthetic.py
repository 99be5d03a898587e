"""The interval calibration of the multi-fidelity surrogates
(:mod:`ipmc.analysis.fidelity.calibration`) on a synthetic two-fidelity problem with the design
of the UVLM-level search: space-filling runs plus a cluster of acquired ones, audited on fresh
space-filling points.

``y_high = 1.2 f_low + 0.3 + delta`` over the unit square, ``delta`` smooth everywhere plus a
ripple that vanishes at the corner (0.8, 0.8) where the cluster sits (the acquisition's front
lies where the surrogate already does well). Each of ``R`` replications draws 32 scrambled-Sobol
runs and 16 clustered ones (normal, s.d. 0.06, about the corner), fits the surrogate on all 48,
calibrates on the 32 space-filling runs only and audits the 90 % interval on 256 fresh Sobol
points of another seed. What is known: for scores exchangeable with the held-out ones, the
conformal factor's expected coverage is ``k / (n + 1)`` = 30/33 = 0.909 (``n`` = 32,
``k = ceil(33 x 0.9)``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ipmc.analysis import fidelity
from ipmc.analysis.design_search.mf import Z90
from ipmc.study.experiments import unit_design

pytestmark = pytest.mark.slow  # 12 fits of 48 points: ~20 s, ~2 min at a load of 6 per core

R, N_SF, N_CL, M = 12, 32, 16, 256
CORNER = np.array([0.8, 0.8])
BOX = {"a": (0.0, 1.0), "b": (0.0, 1.0)}


def f_low(x):
    return 2.0 * np.sin(3.0 * x[:, 0]) + x[:, 1] ** 2 + x[:, 0] * x[:, 1]


def y_high(x):
    r = np.hypot(x[:, 0] - CORNER[0], x[:, 1] - CORNER[1])
    delta = 0.05 * np.sin(2 * np.pi * x[:, 0]) * np.cos(np.pi * x[:, 1])
    delta += 0.04 * np.tanh(4.0 * r) ** 2 * np.sin(11.0 * x[:, 0] + 7.0 * x[:, 1])
    return 1.2 * f_low(x) + 0.3 + delta


def _replication(seed: int) -> dict:
    rng = np.random.default_rng(seed)
    x = np.vstack(
        [
            unit_design("sobol", N_SF, 2, 100 + seed),
            np.clip(CORNER + 0.06 * rng.standard_normal((N_CL, 2)), 0.0, 1.0),
        ]
    )
    space_filling = np.arange(N_SF + N_CL) < N_SF
    s = fidelity.fit(
        {"a": x[:, 0], "b": x[:, 1]},
        y_high(x),
        f_low(x),
        bounds=BOX,
        n_starts=1,
        seed=0,
        max_iterations=3,
    )
    s_cal, _, z = fidelity.calibrate(s, calibration=space_filling)
    xt = unit_design("sobol", M, 2, 5000 + seed)
    p = fidelity.predict(s_cal, {"a": xt[:, 0], "b": xt[:, 1]}, low_fidelity=f_low(xt))
    inside = np.abs(y_high(xt) - p.mean) <= Z90 * p.std
    return {"coverage": float(np.mean(inside)), "z": z, "space_filling": space_filling}


@pytest.fixture(scope="module")
def replications():
    return [_replication(seed) for seed in range(R)]


def test_held_out_coverage_of_the_calibrated_interval(replications):
    cov = np.array([r["coverage"] for r in replications])
    # The band: a conformal interval's coverage given its n = 32 scores is Beta(k, n + 1 - k),
    # s.d. sqrt(k (n + 1 - k) / ((n + 1)^2 (n + 2))) = 0.049, and 256 test points add a binomial
    # s.d. sqrt(0.09 / 256) = 0.019; the mean of R = 12: s.d. 0.015. Lower end 3 of those below
    # 30/33 (a false failure 1e-3); upper end the 0.97 beyond which an interval is uselessly wide
    # (the space-filling scores are conservative: a left-out Sobol run sits in a hole, a fresh
    # point rarely does).
    n, k = N_SF, math.ceil((N_SF + 1) * 0.9)
    sd = math.sqrt(k * (n + 1 - k) / ((n + 1) ** 2 * (n + 2)) + 0.09 / M) / math.sqrt(R)
    assert k / (n + 1) - 3 * sd <= cov.mean() <= 0.97, (cov.mean(), cov)


def test_clustered_scores_are_not_exchangeable_with_the_space_filling_ones(replications):
    # The premise of scoring the space-filling runs only: where the runs cluster the
    # leave-one-out scores are smaller (the neighbours are dense); with all 48 pooled the
    # conformal factor would come out smaller. One-sided rank test per replication.
    from scipy.stats import mannwhitneyu

    for r in replications:
        a, sf = np.abs(r["z"]), r["space_filling"]
        assert mannwhitneyu(a[~sf], a[sf], alternative="less").pvalue < 0.01
        assert fidelity.interval_scale(r["z"]) < fidelity.interval_scale(r["z"][sf])
