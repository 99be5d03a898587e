"""The same config gives the same cubes: a second run of the tiny study is identical."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.slow


def test_rerun_gives_identical_cubes(wf, tiny_study, tmp_path):
    wf.run(tmp_path, jobs=2)  # another run in another working directory
    for name in wf.STUDIES:
        first = wf.load_cube(tiny_study.cube(name))
        second = wf.load_cube(tmp_path / "results" / "cubes" / f"{name}.nc")
        wf.assert_same_cube(first, second)  # bit-identical data; only time stamps differ
        assert first.attrs["history"] != "" and first.attrs["date_created"]
