"""ipmc.analysis.design_search.front: exact non-dominated sets, constraints, front measures.

The reference for the non-dominated sets is a brute-force O(n^2) check written here from the
definition (the module's rule: a point leaves the front when another point is <= in every
objective; of identical points the lowest index stays), independent of the module's sorting
and blocking algorithms.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ipmc.analysis.design_search import front as fr


def brute_force(F, feasible=None):
    F = np.asarray(F, dtype=float)
    ok = np.all(np.isfinite(F), axis=1)
    if feasible is not None:
        ok &= feasible
    keep = set()
    index = np.arange(len(F))
    for i in np.flatnonzero(ok):
        # every other feasible j: <= in all objectives, and better in one or an earlier copy
        le = np.all(F <= F[i], axis=1)
        better = np.any(F < F[i], axis=1) | (index < i)
        if not np.any(ok & le & better & (index != i)):
            keep.add(int(i))
    return keep


@pytest.mark.parametrize("m", [1, 2, 3, 4])
def test_nondominated_matches_brute_force_with_ties_and_duplicates(m):
    rng = np.random.default_rng(m)
    # integers on a coarse grid: many ties in single objectives and exact duplicates
    F = rng.integers(0, 6, size=(700, m)).astype(float)
    F[::7] = F[3]  # more duplicates of one row
    feasible = rng.random(700) < 0.8
    got = fr.nondominated(F, feasible)
    assert set(got.tolist()) == brute_force(F, feasible)
    assert len(set(got.tolist())) == len(got)


def test_nondominated_continuous_block_boundaries():
    # 3 objectives, more points than one block (512) so blocks meet the running front
    rng = np.random.default_rng(0)
    F = rng.random((1500, 3))
    F[:, 2] = 1.0 - F[:, 0] - 0.3 * F[:, 1] + 0.05 * rng.random(1500)  # a thick front
    assert set(fr.nondominated(F).tolist()) == brute_force(F)


def test_duplicate_point_is_not_dominated_by_itself():
    F = np.array([[1.0, 2.0], [1.0, 2.0], [2.0, 1.0], [2.0, 3.0]])
    # rows 0 and 1 are copies: one (the first) stays; row 3 is dominated by row 0
    assert fr.nondominated(F).tolist() == [0, 2]
    assert fr.nondominated(F[1:]).tolist() == [0, 1]  # a lone copy is on the front


def test_weakly_dominated_point_is_removed():
    # equal in the first objective, worse in the second: weakly dominated
    F = np.array([[1.0, 3.0], [1.0, 2.0], [0.0, 5.0]])
    assert sorted(fr.nondominated(F).tolist()) == [1, 2]


def test_nondominated_order_and_nonfinite():
    F = np.array([[3.0, 0.0], [np.nan, -1.0], [0.0, 3.0], [1.0, 1.0], [2.0, np.inf]])
    assert fr.nondominated(F).tolist() == [2, 3, 0]  # increasing f1
    assert fr.nondominated(np.empty((0, 2))).size == 0
    assert fr.nondominated(F, np.zeros(5, dtype=bool)).size == 0


def test_nondominated_bad_input():
    with pytest.raises(ValueError, match="2-D"):
        fr.nondominated(np.ones(3))
    with pytest.raises(ValueError, match="feasible must be a boolean array"):
        fr.nondominated(np.ones((3, 2)), np.ones(3))
    with pytest.raises(ValueError, match="feasible must be a boolean array"):
        fr.nondominated(np.ones((3, 2)), np.ones(2, dtype=bool))


def test_objectives_and_constraints():
    outputs = {
        "net_lift_pair": np.array([1e-3, -1e-3, 2e-3, np.nan]),
        "power_pair": np.array([1e-2, 1e-2, -1e-3, 1e-2]),
        "thrust": np.array([0.0, 1e-5, -1e-6, 1e-5]),
        "flapping_angle": np.radians([20.0, 5.0, 5.0, 5.0]),
    }
    F = fr.objective_matrix(outputs)
    np.testing.assert_array_equal(F[:, 0], -outputs["net_lift_pair"])  # maximised: negated
    np.testing.assert_array_equal(F[:, 1], outputs["power_pair"])
    checks = fr.Constraints().check(outputs)
    # thrust == 0 is self-propelled; 20 deg is within the 20 deg limit (<=); NaN fails
    assert checks["feasible"].tolist() == [True, False, False, False]
    assert fr.Constraints().towed().check(outputs)["feasible"].tolist() == [
        True,
        False,
        True,
        False,
    ]
    g = fr.Constraints().margins(outputs, force_scale=1e-3)
    assert g.shape == (4, 3)
    np.testing.assert_allclose(g[0], [0.0, 1.0, 0.0], atol=1e-12)  # thrust, lift, validity
    assert fr.Constraints(self_propelled=False).margins(outputs, 1e-3).shape == (4, 2)
    with pytest.raises(ValueError, match=r"Objective\.sense"):
        fr.Objective("power_pair", "down")
    with pytest.raises(ValueError, match=r"Objective\.name"):
        fr.Objective("weight", "min")
    with pytest.raises(ValueError, match="max_flapping_angle"):
        fr.Constraints(max_flapping_angle=2.0)
    with pytest.raises(TypeError, match="self_propelled"):
        fr.Constraints(self_propelled=1)


def test_dominates_by_margin():
    front = np.array([[-1.0, 1.0], [-2.0, 2.0]])
    points = np.array(
        [
            [-1.02, 0.98],  # 2 % better in both than front point 0
            [-1.005, 0.98],  # 0.5 % better in the first only
            [-0.5, 0.5],  # not better in the first
        ]
    )
    assert fr.dominates_by(front, points, 0.01).tolist() == [True, False, False]
    assert fr.dominates_by(front, points, 0.0).tolist() == [True, True, False]


def test_front_gap_and_hypervolume():
    front = np.array([[-3.0, 3.0], [-2.0, 1.0], [-1.0, 0.5]])
    best1, best2 = fr.front_gap(front, np.array([[-1.5, 2.0], [0.0, 0.1]]))
    np.testing.assert_array_equal(best1, [-2.0, np.nan])  # at f2 <= 2: best f1 is -2
    np.testing.assert_array_equal(best2, [1.0, 0.5])  # at f1 <= -1.5: best f2 is 1
    # staircase area to (0, 4), by hand: [-3,-2] x 1 + [-2,-1] x 3 + [-1,0] x 3.5
    assert math.isclose(fr.hypervolume_2d(front, [0.0, 4.0]), 1.0 + 3.0 + 3.5)
    assert fr.hypervolume_2d(front, [-5.0, 0.0]) == 0.0
