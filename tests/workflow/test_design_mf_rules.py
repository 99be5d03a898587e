"""The multi-fidelity UVLM-level search of config/test.yaml: one job per block of UVLM runs and
round, the held-out runs never fitted on or selected (checked through the files), the verified
front judged on direct runs, and a run killed in the middle of round 0 resuming with only the
missing UVLM jobs."""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from ipmc.study.config import check_config
from ipmc.study.config.design_search import design_part, design_spec, mf_blocks
from ipmc.study.formats.design_search import VERIFIED_VARIABLES
from ipmc.study.io import load_netcdf, read_json
from ipmc.study.provenance import TIMESTAMP_ATTRS
from tests.fixtures.tiny_config import tiny_config

pytestmark = pytest.mark.slow
REPO = Path(__file__).resolve().parents[2]
CONFIG = check_config(
    tiny_config(),
    REPO / "workflow/schemas/config.schema.yaml",
)
SPEC = design_part(design_spec(CONFIG), "mf")
MF = SPEC["mf"]
AUDIT = "results/design/mf_audit.nc"


def _blocks(workdir: Path, round_: int | None = None) -> list[Path]:
    pattern = "*.json" if round_ is None else f"{round_}_*.json"
    return sorted((workdir / "results/design/mf/uvlm").glob(pattern))


def test_every_round_is_a_set_of_uvlm_jobs(tiny_study):
    for r in range(MF["rounds"] + 1):
        blocks = _blocks(tiny_study.workdir, r)
        assert len(blocks) == mf_blocks(SPEC, r) >= 1
        for path in blocks:
            doc = read_json(path)  # sealed
            assert doc["round"] == r
            assert len(doc["points"]) <= MF["points_per_job"]
    assert (tiny_study.workdir / f"results/design/mf/rounds/{MF['rounds']}.nc").exists()


def _records(workdir: Path) -> list[dict]:
    return [p for path in _blocks(workdir) for p in read_json(path)["points"]]


def test_held_out_runs_are_never_fitted_on_nor_selected(tiny_study):
    workdir = tiny_study.workdir
    audit = load_netcdf(workdir / AUDIT)
    records = _records(workdir)
    held = np.array([r["u"] for r in records if r["split"] == 1 and r["reason"] == 0])
    train = np.array([r["u"] for r in records if r["split"] != 1 and r["reason"] == 0])
    assert len(held) == audit.sizes["holdout"] == audit.attrs["n_holdout"]
    assert np.array_equal(np.sort(audit["u_holdout"].values, axis=0), np.sort(held, axis=0))
    assert np.array_equal(np.sort(audit["u_train"].values, axis=0), np.sort(train, axis=0))
    # no held-out point among the fitted ones, nor among any round's batch
    for u in held:
        assert not np.any(np.all(audit["u_train"].values == u, axis=1))
        for r in range(1, MF["rounds"] + 1):
            batch = load_netcdf(workdir / f"results/design/mf/rounds/{r}.nc")["u_batch"].values
            assert not np.any(np.all(batch == u, axis=1))
    assert set(audit["coverage_90"].dims) == {"target"}
    for name in ("rmse_mf", "rmse_strip", "rmse_uvlm_gp"):
        assert np.all(np.isfinite(audit[name].values))


def test_verified_front_holds_direct_runs_with_thrust_at_least_zero(tiny_study):
    search = load_netcdf(tiny_study.workdir / "results/design/mf/search.nc")
    front = search["verified_run"].values
    assert np.all(search["uvlm_thrust"].values[front] >= 0)
    assert np.all(search["uvlm_net_lift_pair"].values[front] > 0)
    assert np.all(search["split"].values[front] != 1)
    if not front.size:  # nothing flies: the closest design and its binding constraint
        assert search.attrs["closest_run"] >= 0
        assert search.attrs["binding_constraint"]


def test_killed_round_resumes_with_only_the_missing_uvlm_jobs(wf, tiny_study, tmp_path):
    """A copy of the finished tiny study (files, mtimes, Snakemake's records) with the search's
    UVLM jobs and what follows them deleted: the stage starts again from its points file,
    is killed in the middle of round 0, and resumes; the audit it ends with is the one of the
    uninterrupted run (the same UVLM runs, bit for bit)."""
    workdir = tmp_path / "run"
    shutil.copytree(tiny_study.workdir, workdir, symlinks=True)
    mf = workdir / "results/design/mf"
    for folder in (mf / "uvlm", mf / "rounds"):
        shutil.rmtree(folder)
    for path in (workdir / AUDIT, mf / "search.nc"):
        path.unlink()
    n0 = mf_blocks(SPEC, 0)
    proc = subprocess.Popen(
        wf.command(workdir, AUDIT, jobs=1),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=wf.clean_env(),
        start_new_session=True,  # its own process group: the kill takes the jobs with it
    )
    try:
        deadline = time.monotonic() + 300
        while len(_blocks(workdir, 0)) < 2:
            assert proc.poll() is None, "the run ended before two UVLM jobs of round 0 finished"
            assert time.monotonic() < deadline, "fewer than two UVLM jobs after 300 s"
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    done = {p.name: p.stat().st_mtime_ns for p in _blocks(workdir)}
    assert 2 <= len(done) < n0, done  # killed in the middle of round 0
    assert not (workdir / AUDIT).exists()

    wf.run(workdir, "--unlock", AUDIT)
    dry = wf.run(workdir, "-n", AUDIT, jobs=1)
    planned = _planned_uvlm(dry.stdout)
    count = int(re.search(r"^design_mf_uvlm\s+(\d+)$", dry.stdout, re.MULTILINE)[1])
    assert count == len(planned), dry.stdout  # one job block per planned UVLM job
    total = sum(mf_blocks(SPEC, r) for r in range(MF["rounds"] + 1))
    names = {f"{r}_{b}.json" for r in range(MF["rounds"] + 1) for b in range(mf_blocks(SPEC, r))}
    # every missing UVLM job is planned, by name
    assert names - set(done) <= set(planned) <= names, (planned, done)
    # of the finished ones at most the one in flight at the kill (-j1), and only as incomplete:
    # its file is written (atomically) before Snakemake records the job as finished, so a kill
    # in between leaves a whole file that Snakemake rightly reruns (the profile's
    # rerun-incomplete adds the incomplete file to the forced ones: reason "Forced execution")
    rerun = {n: why for n, why in planned.items() if n in done}
    incomplete = ("Forced execution", "Incomplete output files")
    assert len(rerun) <= 1 and all(why.startswith(incomplete) for why in rerun.values()), rerun
    assert not re.search(r"^design_mf_points\s+\d+$", dry.stdout, re.MULTILINE)

    wf.run(workdir, AUDIT, jobs=2)
    rewritten = {
        n for n, mtime in done.items() if (_blocks_dir(workdir) / n).stat().st_mtime_ns != mtime
    }
    assert rewritten == set(rerun), (rewritten, rerun)  # every other finished job was kept
    assert len(_blocks(workdir)) == total
    expected = load_netcdf(tiny_study.workdir / AUDIT)
    got = load_netcdf(workdir / AUDIT)
    for ds in (expected, got):
        for key in TIMESTAMP_ATTRS:
            ds.attrs.pop(key, None)
    xr.testing.assert_identical(got, expected)


def _blocks_dir(workdir: Path) -> Path:
    return workdir / "results/design/mf/uvlm"


def _planned_uvlm(stdout: str) -> dict[str, str]:
    """The design_mf_uvlm jobs of a dry run: each one's block file name and Snakemake's reason."""
    jobs = re.findall(r"rule design_mf_uvlm:\n(.*?)\n\s*Shell command", stdout, re.DOTALL)
    out = {}
    for job in jobs:
        name = re.search(r"output: results/design/mf/uvlm/(\S+\.json)", job)[1]
        out[name] = re.search(r"reason: (.*)", job)[1]
    return out


def test_front_file_holds_the_verified_front_beside_the_strip_screening(tiny_study):
    front = load_netcdf(tiny_study.workdir / "results/design/front.nc")
    search = load_netcdf(tiny_study.workdir / "results/design/mf/search.nc")
    for name in VERIFIED_VARIABLES:
        assert front[name].dims == ("verified",)
    assert front.sizes["verified"] == search.sizes["verified"] == front.attrs["n_verified"]
    assert np.all(front["thrust_uvlm"].values >= 0)
    assert np.all(front["thrust_mf_lower"].values <= front["thrust_mf_upper"].values)
    assert "screening" in front.attrs["strip_front_label"]
    assert "strip_front_refuted_fraction" in front.attrs
    if not front.sizes["verified"]:  # nothing flies: the closest design is named
        c = search.attrs["closest_run"]
        assert float(front["closest_thrust_uvlm"]) == search["uvlm_thrust"].values[c]
        assert front.attrs["binding_constraint"] == search.attrs["binding_constraint"]
