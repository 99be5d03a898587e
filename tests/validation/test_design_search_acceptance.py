"""The design search on the solver: its acceptance checks on a small problem.

- the reported front contains no dominated design (brute force over its designs);
- every constraint holds at every front design (re-evaluated with the solver);
- no feasible design inside the bounds, drawn at random (independently of the search's sample,
  seed and design kind) and evaluated with the solver, dominates a front design by more than
  1 % in both objectives;
- and, on the same problem, the polished front is not worse than the unpolished sample front
  anywhere and better in hypervolume.

The box is a part of the default one around its self-propelled front (where ~0.2 % of the
box is feasible instead of ~2e-5 of the default box, so 2^16 random designs hold ~100 feasible
ones), with 60 phases per cycle: the search, not the solver's resolution, is under test.
The wing's motion is the one in vacuo (``coupling="none"``): in air (docs/model.md sec. 3.8)
no design of this box is self-propelled, and an empty front tests no search.
"""

from __future__ import annotations

import numpy as np
import pytest

from ipmc.analysis.design_search.front import (
    Constraints,
    dominates_by,
    hypervolume_2d,
    objective_matrix,
)
from ipmc.analysis.design_search.search import run_search
from ipmc.analysis.design_search.space import design_space, evaluate
from ipmc.study.experiments import unit_design

SPACE = design_space(
    {
        "length": (25e-3, 60e-3),
        "width": (5e-3, 12e-3),
        "thickness": (0.15e-3, 0.45e-3),
        "clamp_length": (0.0, 0.0),
        "voltage": (3.0, 7.0),
        "pitch": (3.0, 8.0),
        "speed": (3.5, 7.0),
    },
    n_phase=60,
    coupling="none",
)
CONSTRAINTS = Constraints()
BUDGET = {  # a reduced polishing budget that runs in seconds
    "rounds": 1,
    "max_centers": 24,
    "max_starts": 2,
    "refine_options": {"rounds": 12, "n_local": 64},
    "epsilon_options": {"rounds": 30, "n_local": 32},
}


pytestmark = pytest.mark.slow  # ~30 s of solver runs


@pytest.fixture(scope="module")
def fronts():
    polished = run_search(SPACE, n_geometries=1024, n_conditions=32, seed=4, **BUDGET)
    raw = run_search(SPACE, n_geometries=1024, n_conditions=32, seed=4, polish=False)
    return polished, raw


def test_front_is_nondominated_and_feasible(fronts):
    polished, _ = fronts
    u = polished.u["self_propelled"]
    assert len(u) >= 5
    out = evaluate(SPACE, SPACE.from_unit(u))  # re-evaluated, not the stored outputs
    F = objective_matrix(out)
    for i in range(len(F)):
        others = np.delete(F, i, axis=0)
        assert not np.any(np.all(others <= F[i], axis=1)), i
    checks = CONSTRAINTS.check(out)
    assert checks["feasible"].all()
    assert np.all(out["thrust"] >= 0.0) and np.all(out["net_lift_pair"] > 0.0)
    assert np.all(out["flapping_angle"] <= CONSTRAINTS.max_flapping_angle)
    towed = evaluate(SPACE, SPACE.from_unit(polished.u["towed"]))
    assert CONSTRAINTS.towed().check(towed)["feasible"].all()


def test_no_random_feasible_design_dominates_the_front_by_more_than_one_percent(fronts):
    polished, _ = fronts
    u = unit_design("random", 1 << 16, len(SPACE.names), seed=987)
    out = evaluate(SPACE, SPACE.from_unit(u))
    feasible = CONSTRAINTS.check(out)["feasible"]
    assert feasible.sum() >= 30  # the check is not vacuous
    front_F = objective_matrix(polished.outputs["self_propelled"])
    assert not dominates_by(front_F, objective_matrix(out)[feasible], 0.01).any()


def test_polishing_improves_the_sample_front(fronts):
    polished, raw = fronts
    F = objective_matrix(polished.outputs["self_propelled"])
    F0 = objective_matrix(raw.outputs["self_propelled"])
    ref = np.array([0.0, max(F[:, 1].max(), F0[:, 1].max())])
    assert hypervolume_2d(F, ref) > 1.2 * hypervolume_2d(F0, ref)
    # no sample front design is better in both objectives than every polished design nearby:
    # each is weakly dominated by a polished one (the sample front is among the starts)
    assert all(np.any(np.all(F <= f + 1e-15, axis=1)) for f in F0)
