"""The same config gives the same cubes: a second run of the tiny study's cubes is identical.

The second run builds only the cubes (the shards, their merge and nothing downstream): the
cubes are what this test compares, and the stages downstream read them (each stage's own
reproducibility is checked by its rerun tests: tests/workflow/test_fidelity_rules.py,
test_design_rules.py, test_design_mf_rules.py rebuild files and compare them)."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.slow


def test_rerun_gives_identical_cubes(wf, request, tmp_path):
    cubes = [f"results/cubes/{name}.nc" for name in wf.STUDIES]
    wf.run(tmp_path, *cubes, jobs=2)  # another run in another working directory
    # the session's run asked for only now: under pytest-xdist, another worker may be running it
    # meanwhile (tests/conftest.py starts it first), and the two runs overlap
    tiny_study = request.getfixturevalue("tiny_study")
    for name in wf.STUDIES:
        first = wf.load_cube(tiny_study.cube(name))
        second = wf.load_cube(tmp_path / "results" / "cubes" / f"{name}.nc")
        wf.assert_same_cube(first, second)  # bit-identical data; only time stamps differ
        assert first.attrs["history"] != "" and first.attrs["date_created"]
