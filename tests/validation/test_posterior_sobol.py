"""Posterior Sobol indices of GP surrogates (ipmc.analysis.sensitivity.posterior_sobol) and the
Q^2 gate (predictivity, gate, choose_source) on analytic functions with closed-form indices.

References (closed forms written out here, not computed with the tested code):

- Ishigami, T. and Homma, T. (1990): ``f = sin x1 + a sin^2 x2 + b x3^4 sin x1``, ``x_i ~
  U(-pi, pi)``, ``a = 7``, ``b = 0.1``; ``V = V1 + V2 + V13`` with ``V1 = (1 + b pi^4/5)^2 / 2``,
  ``V2 = a^2 / 8``, ``V13 = b^2 pi^8 (1/18 - 1/50)`` (tests/validation/test_ishigami_sobol.py).
- A function whose variance at a fixed slice is small against its global variance, like lift
  against voltage: ``F(x, c) = 3 c + (0.2 + c)^2 f_ishigami(x) / 10`` with ``c ~ U(0, 1)``. At
  the slice ``c = 0`` the output varies by ``0.004 f_ishigami`` (variance 5.5e-3), against a
  global variance of about 0.8; its Sobol indices over ``x`` at the slice are Ishigami's.
- An additive model and its perturbation, for the resolution bound: ``f = x1 + 2 x2``,
  ``g = f + e``, ``e = 0.3 x3 + 0.2 x1 x3``, ``x_i ~ U(-1, 1)`` (variance 1/3; the terms are
  orthogonal, so every variance is a sum of squares).

Why the thresholds are what they are:

- Coverage: the intervals are at 95 %; they must cover the true indices in at least 90 % of
  repetitions for a well-sampled surrogate (300 Latin-hypercube training points: Q^2 0.98-0.99
  on the Ishigami function). The repetitions differ in the training design, the optimiser's
  starts, the Sobol sample, the bootstrap and the realizations. Counts: 8 repetitions (48
  intervals) at N = 2^10, where the Monte-Carlo part dominates, and the same 8 surrogates
  (fitted once for both tests) at N = 2^12, where the GP part's standard deviation is 0.34-0.52
  of the Monte-Carlo part's (marked slow). Measured while writing: 100 % and 100 % (with 12
  repetitions at N = 2^12, 97 %: 70 of 72). Why 48 intervals: a calibrated 95 % interval passes
  the 90 % bar with probability 0.91 (scipy.stats.binom; 44 of 48 needed), one that covers 80 %
  of the time passes with probability 0.025 and one at 73 % with 0.0013 (72 intervals: 0.97,
  0.016, 0.0003; 36: 0.90, 0.05, 0.006, too weak). The intervals of one repetition share a
  surrogate, so the effective count is smaller and the statement is on the order of magnitude of
  these numbers, not their digits. For comparison, not asserted: with 200 training points (Q^2
  ~0.97) coverage falls to 88 %, with 120 (Q^2 ~0.9) to 73 % (intervals from the mean
  predictor's bootstrap alone: 70 % and 37 %): the posterior is conditioned on the fitted
  hyperparameters, which is why the gate exists.
- The gate at the default 0.9: the poorly sampled Ishigami surrogate (80 points) has Q^2
  0.72-0.82; the global surrogate of the slice function has a global R^2 of 0.98-0.99 and
  Q^2 of -4 to -1.5 at the slice.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from ipmc.analysis import surrogate as sur
from ipmc.analysis.sensitivity import (
    SurrogatePosterior,
    choose_source,
    gate,
    make_problem,
    posterior_sobol,
    predictivity,
    resolution_bounds,
)
from ipmc.study.experiments import unit_design

A, B = 7.0, 0.1
NAMES = ("x1", "x2", "x3")
BOX = dict.fromkeys(NAMES, (-math.pi, math.pi))
PROBLEM = make_problem(BOX)
Q2_MIN = 0.9  # the config's default gate
COVERAGE_MIN = 0.9  # the true index inside its 95 % interval in >= 90 % of repetitions


@pytest.fixture(autouse=True)
def _one_thread():
    with threadpool_limits(1):
        yield


def _truth() -> np.ndarray:
    """Ishigami's (S1, ST) per input, shape (3, 2)."""
    pi4, pi8 = math.pi**4, math.pi**8
    v1 = 0.5 * (1.0 + B * pi4 / 5.0) ** 2
    v2 = A**2 / 8.0
    v13 = B**2 * pi8 * (1.0 / 18.0 - 1.0 / 50.0)
    v = v1 + v2 + v13
    return np.stack([np.array([v1, v2, 0.0]) / v, np.array([v1 + v13, v2, v13]) / v], axis=-1)


def ishigami(x):
    return np.sin(x["x1"]) + A * np.sin(x["x2"]) ** 2 + B * x["x3"] ** 4 * np.sin(x["x1"])


def _points(u: np.ndarray) -> dict:
    return {n: -math.pi + 2.0 * math.pi * u[:, j] for j, n in enumerate(NAMES)}


def _check_points(seed: int, n: int = 256) -> dict:
    return _points(np.random.default_rng(seed).random((n, 3)))


def _ishigami_gp(n_train: int, rep: int):
    x = _points(unit_design("lhs", n_train, 3, 100 + rep))
    return sur.fit(x, ishigami(x), bounds=BOX, n_starts=2, seed=rep)


REPS = 8  # repetitions of the coverage tests (module docstring: 48 intervals)


@pytest.fixture(scope="module")
def well_sampled() -> list[tuple[SurrogatePosterior, float]]:
    """The REPS well-sampled surrogates (300 training points) and their Q^2: both coverage
    tests use them (the fits are deterministic, so sharing them changes no number)."""
    out = []
    with threadpool_limits(1):
        for rep in range(REPS):
            post = SurrogatePosterior(_ishigami_gp(300, rep))
            xc = _check_points(rep)
            out.append((post, predictivity(post, xc, ishigami(xc), n_samples=50, seed=rep)["q2"]))
    return out


def _coverage(n_base: int, well_sampled) -> tuple[float, list[float], list[float]]:
    truth, covered, q2s, shares = _truth(), [], [], []
    for rep, (post, q2) in enumerate(well_sampled):
        q2s.append(q2)
        ds = posterior_sobol(
            post, PROBLEM, n_base, n_realizations=40, n_bootstrap=50, seed=rep, sample_seed=rep
        )
        covered.append((ds["lower"].values <= truth) & (truth <= ds["upper"].values))
        shares.append(float(np.median(np.sqrt(ds["var_gp"] / ds["var_mc"]))))
    return float(np.mean(covered)), q2s, shares


def test_well_sampled_posterior_intervals_cover_ishigami(well_sampled):
    coverage, q2s, _ = _coverage(2**10, well_sampled)
    assert min(q2s) >= Q2_MIN, q2s  # every one passes the gate
    assert coverage >= COVERAGE_MIN, coverage


@pytest.mark.slow
def test_well_sampled_posterior_intervals_cover_ishigami_with_the_gp_error_visible(well_sampled):
    coverage, q2s, shares = _coverage(2**12, well_sampled)
    assert min(q2s) >= Q2_MIN, q2s
    assert np.median(shares) > 0.25, shares  # the GP part matters at this N: not MC alone
    assert coverage >= COVERAGE_MIN, coverage


def test_gate_rejects_the_poorly_sampled_surrogate():
    for rep in range(3):
        post = SurrogatePosterior(_ishigami_gp(80, rep))
        xc = _check_points(rep)
        stats = predictivity(post, xc, ishigami(xc), n_samples=50, seed=rep)
        passed, reason = gate(stats["q2"], Q2_MIN, 256)
        assert not passed and "< 0.9" in reason, stats


def _slice_function(x):
    return 3.0 * x["c"] + (0.2 + x["c"]) ** 2 * ishigami(x) / 10.0


def test_the_gate_rejects_a_global_surrogate_at_a_slice_and_the_local_one_passes():
    truth, c0 = _truth(), 0.0
    for rep in range(2):
        xg = {
            **_points(unit_design("lhs", 400, 4, rep)[:, :3]),
            "c": unit_design("lhs", 400, 4, rep)[:, 3],
        }
        glob = sur.fit(
            xg, _slice_function(xg), bounds={**BOX, "c": (0.0, 1.0)}, n_starts=2, seed=rep
        )
        xt = {**_check_points(99, 1000), "c": np.random.default_rng(98).random(1000)}
        yt = _slice_function(xt)
        r2 = 1.0 - np.mean((yt - sur.predict_mean(glob, xt)) ** 2) / np.var(yt)
        assert r2 > 0.97  # the global surrogate looks good on its own box
        xl = _points(unit_design("lhs", 300, 3, 50 + rep))
        local = sur.fit(
            xl, _slice_function({**xl, "c": np.full(300, c0)}), bounds=BOX, n_starts=2, seed=rep
        )
        xc = _check_points(rep)
        yc = _slice_function({**xc, "c": np.full(256, c0)})
        candidates = {
            "global": SurrogatePosterior(glob, fixed={"c": c0}),
            "local": SurrogatePosterior(local),
        }
        stats = {k: predictivity(p, xc, yc, n_samples=50, seed=rep) for k, p in candidates.items()}
        assert not gate(stats["global"]["q2"], Q2_MIN, 256)[0], stats
        assert gate(stats["local"]["q2"], Q2_MIN, 256)[0], stats
        assert choose_source({k: v["q2"] for k, v in stats.items()}, "auto")[0] == "local"
        ds = posterior_sobol(
            candidates["local"], PROBLEM, 2**10, n_realizations=40, n_bootstrap=50, seed=rep
        )
        covered = (ds["lower"].values <= truth) & (truth <= ds["upper"].values)
        assert covered.all(), (ds["lower"].values, ds["upper"].values)


def test_resolution_bound_holds_and_is_tight():
    # f = x1 + 2 x2, e = 0.3 x3 + 0.2 x1 x3 on U(-1, 1)^3 (module docstring): variances
    v1, v2, v3, v13 = 1 / 3, 4 / 3, 0.09 / 3, 0.04 / 9
    var_g, var_e = v1 + v2 + v3 + v13, v3 + v13
    r = var_e / var_g  # 1 - Q^2 of the surrogate f of g (E e = 0, e orthogonal to f)
    s_f = {"S1": np.array([0.2, 0.8, 0.0]), "ST": np.array([0.2, 0.8, 0.0])}
    s_g = {
        "S1": np.array([v1, v2, v3]) / var_g,
        "ST": np.array([v1 + v13, v2, v3 + v13]) / var_g,
    }
    for key in ("S1", "ST"):
        lo, hi = resolution_bounds(s_f[key], s_f[key], r)
        assert np.all(lo <= s_g[key]) and np.all(s_g[key] <= hi * (1 + 1e-12)), key
    # x3's total index equals the bound: all of e's variance is x3's (rounding: 1e-12)
    assert s_g["ST"][2] == pytest.approx(resolution_bounds(0.0, 0.0, r)[1], rel=1e-12)
