"""ipmc.analysis.design_search.search: chunks compose exactly; empty fronts; the Dataset.

Reference for the chunking: the front of one chunk holding the whole sample (a point is on the
front of a union iff it is on the front of its own chunk and not dominated by another chunk's
front), and for the front itself a brute-force filter of the evaluated sample.
"""

from __future__ import annotations

import numpy as np
import pytest

from ipmc.analysis.design_search.front import Constraints, objective_matrix
from ipmc.analysis.design_search.search import (
    COUNTS,
    chunk_candidates,
    front_dataset,
    merge_candidates,
    run_search,
)
from ipmc.analysis.design_search.space import design_space, evaluate_sample, sample_unit

SPACE = design_space(
    {"clamp_length": (0.0, 0.0), "thickness": (0.2e-3, 0.4e-3), "pitch": (3.0, 8.0)},
    n_phase=32,
)


def test_chunked_fronts_equal_the_unchunked_front():
    one = run_search(SPACE, n_geometries=256, n_conditions=16, seed=2, polish=False)
    four = run_search(SPACE, n_geometries=256, n_conditions=16, seed=2, polish=False, n_chunks=4)
    for name in ("self_propelled", "towed"):
        np.testing.assert_array_equal(one.u[name], four.u[name])
    assert one.counts == four.counts
    # the front equals a brute-force filter of the whole evaluated sample
    u_g, u_c = sample_unit(SPACE, 256, 16, seed=2)
    _, outputs = evaluate_sample(SPACE, u_g, u_c)
    flat = {k: v.ravel() for k, v in outputs.items()}
    ok = Constraints().check(flat)["feasible"]
    F = objective_matrix(flat)[ok]
    front = [f for f in F if not np.any(np.all(F <= f, axis=1) & np.any(F < f, axis=1))]
    got = objective_matrix(one.outputs["self_propelled"])
    assert sorted(map(tuple, got)) == sorted(set(map(tuple, front)))
    assert one.counts["n_points"] == 256 * 16
    assert one.counts["n_feasible"] == int(ok.sum())


def test_candidates_carry_counts_and_merge():
    u_g, u_c = sample_unit(SPACE, 64, 8, seed=1)
    parts = [
        chunk_candidates(SPACE, u_g[s], u_c[s], constraints=Constraints())
        for s in (slice(0, 32), slice(32, 64))
    ]
    merged = merge_candidates(parts)
    assert merged.sizes["candidate"] == sum(p.sizes["candidate"] for p in parts)
    for key in COUNTS:
        assert merged.attrs[key] == parts[0].attrs[key] + parts[1].attrs[key]
    assert list(merged["variable"].values) == list(SPACE.names)
    with pytest.raises(ValueError, match="at least one"):
        merge_candidates([])


def test_no_feasible_design_gives_empty_fronts():
    # a thick, short wing at half a volt never flaps enough to propel itself, even in vacuo
    # (in air the flapping is smaller still; the front bookkeeping does not depend on the
    # motion, and in vacuo the polishing does not spend minutes on separated-flow balances)
    space = design_space(
        {
            "length": (0.02, 0.021),
            "thickness": (0.5e-3, 0.5e-3),
            "voltage": (0.5, 0.5),
            "clamp_length": (0.0, 0.0),
        },
        n_phase=32,
        coupling="none",
    )
    # Polishing an empty front returns at once, but the towed front of this sample is not empty
    # (20 feasible towed points): its default polishing took 15 of the test's 15 s, for nothing
    # asserted here (polishing itself: tests/validation/test_design_search_acceptance.py). The
    # smallest polishing still runs both fronts through every round.
    cheap = dict(
        max_starts=0,
        max_centers=1,
        refine_options={"rounds": 1, "n_local": 8},
        epsilon_options={"rounds": 1, "n_local": 8},
    )
    fronts = run_search(space, n_geometries=16, n_conditions=8, seed=0, **cheap)
    assert fronts.counts["n_points"] == 128 and fronts.counts["n_self_propelled"] == 0
    assert len(fronts.u["self_propelled"]) == 0
    assert len(fronts.u["towed"]) > 0  # the towed front (thrust not required) was polished
    ds = front_dataset(space, fronts, Constraints())
    assert ds.sizes["design"] == 0 and "net_lift_pair" in ds
