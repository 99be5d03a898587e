"""A run killed during the fan-out resumes: only the missing chunks are recomputed, and the cube
is the same as the one of an uninterrupted run."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import time

import pytest
import yaml

pytestmark = pytest.mark.slow
TARGET = "results/cubes/operating_grid.nc"  # 3 chunks in config/test.yaml
DELAY_S = 2.0  # execution.debug_delay_s, the config's test aid: each chunk job sleeps first


def _shards(workdir):
    return sorted((workdir / "results" / "shards" / "operating_grid").glob("[0-9]*.nc"))


def test_killed_run_resumes_with_only_the_missing_chunks(wf, request, tmp_path):
    config = wf.tiny_config()
    config["execution"]["debug_delay_s"] = DELAY_S
    slow = tmp_path / "slow.yaml"
    slow.write_text(yaml.safe_dump(config, sort_keys=False))
    workdir = tmp_path / "run"
    workdir.mkdir()

    # -j1: chunk jobs run one after the other, each sleeping DELAY_S before solving
    proc = subprocess.Popen(
        wf.command(workdir, TARGET, configfile=slow, jobs=1),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=wf.clean_env(),
        start_new_session=True,  # its own process group: the kill takes the jobs with it
    )
    try:
        deadline = time.monotonic() + 120
        while not _shards(workdir):
            assert proc.poll() is None, "the run ended before the first shard appeared"
            assert time.monotonic() < deadline, "no shard after 120 s"
            time.sleep(0.05)
        # The first job has finished; the second is starting up or sleeping, far from writing.
        time.sleep(DELAY_S / 2)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    done = {p.name: p.stat().st_mtime_ns for p in _shards(workdir)}
    assert 1 <= len(done) < 3, done
    assert not (workdir / TARGET).exists()

    wf.run(workdir, "--unlock", TARGET, configfile=slow)
    dry = wf.run(workdir, "-n", TARGET, configfile=slow, jobs=1)
    planned = int(re.search(r"^solve_operating_grid\s+(\d+)$", dry.stdout, re.MULTILINE)[1])
    assert planned == 3 - len(done)  # only the missing chunks

    wf.run(workdir, TARGET, configfile=slow, jobs=1)
    assert {p.name: p.stat().st_mtime_ns for p in _shards(workdir) if p.name in done} == done
    assert len(_shards(workdir)) == 3
    tiny_study = request.getfixturevalue("tiny_study")  # only now: see test_determinism.py
    wf.assert_same_cube(
        wf.load_cube(workdir / TARGET), wf.load_cube(tiny_study.cube("operating_grid"))
    )
