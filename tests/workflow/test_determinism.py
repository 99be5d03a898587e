"""The same config gives the same cubes: a second run of the tiny study is identical."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.slow


def test_rerun_gives_identical_cubes(wf, request, tmp_path):
    wf.run(tmp_path, jobs=2)  # another run in another working directory
    # the session's run asked for only now: under pytest-xdist, another worker may be running it
    # meanwhile (tests/conftest.py starts it first), and the two runs overlap
    tiny_study = request.getfixturevalue("tiny_study")
    for name in wf.STUDIES:
        first = wf.load_cube(tiny_study.cube(name))
        second = wf.load_cube(tmp_path / "results" / "cubes" / f"{name}.nc")
        wf.assert_same_cube(first, second)  # bit-identical data; only time stamps differ
        assert first.attrs["history"] != "" and first.attrs["date_created"]
