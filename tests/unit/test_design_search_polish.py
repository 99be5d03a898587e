"""ipmc.analysis.design_search.polish and .local on a problem with a known front.

Two quadratic objectives in x in [-1, 2]^3 (the unit box u = (x + 1) / 3):
f1 = x1^2 + x2^2 + x3^2, f2 = (x1 - 1)^2 + x2^2 + x3^2, with the constraint x2 >= 0.1
(active along the whole front, like the thrust constraint of the wing). Its front is
x = (t, 0.1, 0), t in [0, 1]: f1 = t^2 + c, f2 = (1 - t)^2 + c, c = 0.01. Any point has
t = (f1 - f2 + 1) / 2 and lies on the front iff its excess e = f1 - t^2 - c (= x2^2 - c + x3^2)
is 0, so e >= 0 measures the distance to the front in objective units.
"""

from __future__ import annotations

import numpy as np
import pytest

from ipmc.analysis.design_search.front import nondominated
from ipmc.analysis.design_search.local import converge_points, front_normals, refine_points
from ipmc.analysis.design_search.polish import _Stencil, polish_points

C = 0.01


def problem(u):
    x = -1.0 + 3.0 * np.asarray(u)
    r2 = x[:, 1] ** 2 + x[:, 2] ** 2
    F = np.stack([x[:, 0] ** 2 + r2, (x[:, 0] - 1.0) ** 2 + r2], axis=-1)
    G = (x[:, 1] - 0.1)[:, None]
    return F, G


def excess(F):
    t = (F[:, 0] - F[:, 1] + 1.0) / 2.0
    return F[:, 0] - t**2 - C, t


def coarse_front(n=200, seed=0):
    u = np.random.default_rng(seed).random((n, 3))
    F, G = problem(u)
    return u[nondominated(F, G[:, 0] >= 0)]


def test_stencil_gradient_matches_the_analytic_gradient():
    u0 = np.array([0.5, 0.4, 0.6])
    _, _, dF, dG = _Stencil(problem, 1e-5).at(u0)
    x = -1.0 + 3.0 * u0
    # d f1 / d u = 3 * 2 x, d f2 / d u = 3 * 2 (x - e1), d g / d u = (0, 3, 0); central
    # differences of quadratics are exact up to rounding (~1e-16 / 1e-5)
    np.testing.assert_allclose(dF[0], 6.0 * x, atol=1e-8)
    np.testing.assert_allclose(dF[1], 6.0 * (x - [1.0, 0.0, 0.0]), atol=1e-8)
    np.testing.assert_allclose(dG[0], [0.0, 3.0, 0.0], atol=1e-8)
    # one-sided next to a bound: the stencil stays inside the box
    _, _, dF_edge, _ = _Stencil(problem, 1e-5).at(np.array([1.0, 0.4, 0.0]))
    np.testing.assert_allclose(
        dF_edge[0], 6.0 * (-1.0 + 3.0 * np.array([1.0, 0.4, 0.0])), atol=1e-4
    )


def test_slsqp_polishing_reaches_the_analytic_front():
    starts = coarse_front()
    F0 = problem(starts)[0]
    assert excess(F0)[0].max() > 1e-2  # the coarse sample is far from the front
    res = polish_points(problem, starts)
    F, G = problem(res.u)
    e, t = excess(F)
    # SLSQP converges on the smooth problem to its tolerance; the margin 1e-9 on g costs
    # ~2 * 0.1 * 1e-9 / 3 in f: e below 1e-7 is the front to plotting accuracy
    assert np.all(e < 1e-7)
    assert np.all(G >= 0.0)  # the constraint holds strictly at every polished point
    # every polished point weakly dominates its start (up to the cap tolerance)
    assert np.all(F <= F0[res.start] + 1e-9 * np.abs(F0[res.start]) + 1e-12)
    assert np.all((t > -1e-6) & (t < 1 + 1e-6))


def test_refinement_moves_a_coarse_front_toward_the_analytic_one():
    starts = coarse_front(seed=1)
    e0 = excess(problem(starts)[0])[0]
    u = refine_points(problem, starts, seed=2, n_local=64)
    F, G = problem(u)
    e, t = excess(F)
    assert np.all(G >= 0.0)
    # the refined front is non-dominated (brute force from the definition)
    for i in range(len(F)):
        others = np.delete(F, i, axis=0)
        assert not np.any(np.all(others <= F[i], axis=1))
    # it is dense along the whole analytic front and much closer to it: its points between
    # the centres of the last rounds are less converged, hence a median, not a maximum
    assert np.median(e) < 1e-2 * np.median(e0)
    assert t.min() < 0.02 and t.max() > 0.98


def test_converge_points_reach_the_analytic_front():
    starts = coarse_front(seed=1)
    F0 = problem(starts)[0]
    weights = front_normals(F0)
    assert np.all(weights > 0) and np.allclose(weights.sum(axis=1), 1.0)
    u = converge_points(problem, starts, weights=weights, seed=3, rounds=80)
    F, G = problem(u)
    e, _ = excess(F)
    assert np.all(G >= 0.0)
    # the final box (1e-4 of the range, 3e-4 in x) leaves x2 - 0.1 and x3 of that order:
    # e = (x2^2 - c) + x3^2 ~ 2 * 0.1 * 3e-4 + 1e-7 ~ 6e-5 at most; measured ~1e-6
    assert e.max() < 6e-5
    assert np.median(e) < 1e-3 * np.median(excess(F0)[0])
    # each weighted sum only improved: the converged point is no worse in it than its start
    assert np.all(np.sum(weights * F, axis=1) <= np.sum(weights * F0, axis=1))
    # one objective alone: the front's end t = 0 (x = (0, 0.1, 0), f1 = c). Here the gradient
    # of f1 is nearly the normal of the active constraint, so the improving feasible region is
    # a wedge of angle ~|(x1, x3)| / 0.1 and random steps stall when it is ~1e-2 (f1 - c ~
    # 1e-5, measured 7.7e-6) -- against f1 - c ~ 0.1 at the start
    start_gap = problem(starts[:1])[0][0, 0] - C
    end = converge_points(problem, starts[:1], objective=0, seed=4, rounds=80)
    assert 0.0 <= problem(end)[0][0, 0] - C < min(2e-5, 1e-3 * start_gap)
    with pytest.raises(ValueError, match="exactly one of weights and objective"):
        converge_points(problem, starts)


def test_polish_input_checks():
    with pytest.raises(ValueError, match="u_start"):
        polish_points(problem, np.ones(3))
    with pytest.raises(ValueError, match="max_iter"):
        polish_points(problem, np.full((1, 3), 0.5), max_iter=0)
    with pytest.raises(ValueError, match="step"):
        polish_points(problem, np.full((1, 3), 0.5), step=1.0)
    with pytest.raises(ValueError, match="shrink"):
        refine_points(problem, np.full((1, 3), 0.5), shrink=1.0)
    empty = polish_points(problem, np.empty((0, 3)))
    assert empty.u.shape == (0, 3) and empty.start.size == 0
