"""The tiny study through a real Slurm, with the project's profile (workflow/profiles/slurm).

A single-node Slurm is started on this machine by tests/cluster/slurm_local.sh (Debian's
slurm-wlm and munge, all on localhost, no accounting database). The study runs with
``--profile workflow/profiles/slurm`` plus the overrides a one-node test cluster needs; the test
then checks Slurm's own record of finished jobs (``JobCompLoc``, jobcomp/filetxt) for every job
Snakemake submitted, and that the cubes equal those of a local run.

Opt-in locally (``pytest --run-cluster tests/cluster`` or ``IPMC_RUN_CLUSTER=1``); needs root.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr

from ipmc.study.io import load_netcdf
from ipmc.study.provenance import TIMESTAMP_ATTRS
from tests.fixtures.tiny_config import write_config

pytestmark = pytest.mark.cluster

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "tests" / "cluster" / "slurm_local.sh"
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
STATE = Path(os.environ.get("IPMC_SLURM_STATE", "/tmp/ipmc-slurm"))
STUDIES = ("frequency_response", "operating_grid", "material_sweeps", "monte_carlo")

# What a one-node test cluster needs on top of the profile (a real site needs none of these):
SLURM_OVERRIDES = (
    # no accounting database here, so no sacct: squeue answers (MinJobAge=600 keeps finished
    # jobs visible to it)
    "--slurm-status-command",
    "squeue",
    # first status query 2 s after submission instead of 40 s
    "--slurm-init-seconds-before-status-checks",
    "2",
    # every chunk job of the tiny study (9) in one Slurm job, the 4 merges in another, the
    # fidelity stage's 3 UVLM jobs (12 points) in one more (the command line replaces the
    # profile's map)
    "--group-components",
    "solve=16",
    "merge=4",
    "uvlm=16",
)


def _script(command: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["bash", str(SCRIPT), command],
        capture_output=True,
        text=True,
        timeout=900,
        env={**os.environ, "IPMC_SLURM_STATE": str(STATE)},
    )


@pytest.fixture(scope="session")
def slurm():
    """A running local Slurm (started here and stopped afterwards, unless already running)."""
    if os.geteuid() != 0:
        pytest.skip("the local Slurm needs root (apt-get, munged, slurmd)")
    was_running = _script("status").returncode == 0
    t0 = time.perf_counter()
    started = _script("start")
    assert started.returncode == 0, f"Slurm did not start:\n{started.stdout}\n{started.stderr}"
    print(f"local Slurm up in {time.perf_counter() - t0:.1f} s")
    yield {"SLURM_CONF": str(STATE / "slurm.conf"), "jobcomp": STATE / "jobcomp.txt"}
    if not was_running:
        stopped = _script("stop")
        assert stopped.returncode == 0, stopped.stderr


def _copy_workflow(dest: Path) -> Path:
    """The repository's workflow in ``dest``, with the tiny study (config/config.yaml and its
    overlay config/test.yaml, merged) written as its whole config/config.yaml (the tiny study
    alone, whatever the default study holds)."""
    dest.mkdir(parents=True)
    ignore = shutil.ignore_patterns("__pycache__", ".snakemake")
    shutil.copy2(REPO / "Snakefile", dest / "Snakefile")
    shutil.copytree(REPO / "workflow", dest / "workflow", ignore=ignore)
    shutil.copytree(REPO / "config", dest / "config", ignore=ignore)
    write_config(dest / "config" / "config.yaml")
    return dest


def _env(**extra: str) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("SLURM_")}
    env.pop("IPMC_WORKFLOW_COMMAND", None)
    env.update(extra)
    return env


def _run(workdir: Path, args: list[str], env: dict, timeout: float) -> subprocess.CompletedProcess:
    t0 = time.perf_counter()
    proc = subprocess.run(
        [SNAKEMAKE, "--configfile", "config/config.yaml", *args],
        cwd=workdir,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )
    (workdir / "snakemake.out").write_text(proc.stdout + proc.stderr)
    print(f"{args[:2]} in {time.perf_counter() - t0:.1f} s")
    assert proc.returncode == 0, f"snakemake failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-8000:]}"
    return proc


def _group_mem_mb() -> int:
    """Memory [MB] of one group job: 8 GB, or half the machine if that is less."""
    with open("/proc/meminfo") as fh:
        total_kb = int(next(line for line in fh if line.startswith("MemTotal")).split()[1])
    return min(8000, total_kb // 2048)


def _load(path: Path) -> xr.Dataset:
    """A cube in memory, without the attrs that record when it was made: the time stamps and
    ``source``, whose git commit moves if the lead commits between the two runs."""
    ds = load_netcdf(path)  # verified; without its seal (it hashes the time stamps too)
    for key in (*TIMESTAMP_ATTRS, "source"):
        ds.attrs.pop(key, None)
    return ds


def _jobcomp(path: Path) -> list[dict[str, str]]:
    """Slurm's completed-job records (jobcomp/filetxt): one ``Key=Value ...`` line per job."""
    if not path.exists():
        return []
    return [
        dict(re.findall(r"(\w+)=(\S*)", line)) for line in path.read_text().splitlines() if line
    ]


def test_tiny_study_through_slurm(slurm, tmp_path):
    local = _copy_workflow(tmp_path / "local")
    _run(
        local,
        ["--workflow-profile", "workflow/profiles/default", "-j2"],
        _env(),
        timeout=600,
    )

    cluster = _copy_workflow(tmp_path / "cluster")
    env = _env(
        SLURM_CONF=slurm["SLURM_CONF"],
        IPMC_SLURM_PARTITION="debug",
        IPMC_SLURM_GROUP_CORES=str(os.cpu_count() or 1),
        IPMC_SLURM_GROUP_MEM_MB=str(_group_mem_mb()),
    )
    proc = _run(cluster, ["--profile", "workflow/profiles/slurm", *SLURM_OVERRIDES], env, 900)
    log = proc.stdout + proc.stderr

    # the jobs went through Slurm: every job Snakemake submitted is in Slurm's own record of
    # completed jobs, under this run's job name, completed, in this working directory
    run_id = re.search(r"SLURM run ID: (\S+)", log).group(1)
    submitted = set(re.findall(r"submitted with SLURM jobid (\d+)", log))
    assert submitted, f"no job was submitted to Slurm:\n{log[-4000:]}"
    records = {r["JobId"]: r for r in _jobcomp(slurm["jobcomp"]) if r.get("Name") == run_id}
    print(f"Slurm jobs of run {run_id}: {sorted(records, key=int)}")
    assert set(records) == submitted
    for job_id, record in records.items():
        assert record["JobState"] == "COMPLETED", record
        assert record["Partition"] == "debug", record
        assert Path(record["WorkDir"]).resolve() == cluster.resolve(), record
        # Slurm's log of the job (kept by the profile) names the rules it ran
        slurm_logs = list((cluster / ".snakemake" / "slurm_logs").rglob(f"{job_id}.log"))
        assert slurm_logs, f"no Slurm log of job {job_id}"
    ran = "".join(p.read_text() for p in (cluster / ".snakemake" / "slurm_logs").rglob("*.log"))
    for study_rule in ("solve_monte_carlo", "merge_monte_carlo", "merge_sweep", "fidelity_uvlm"):
        assert f"rule {study_rule}:" in ran

    # the same cubes as the local run (all but the time stamps of the run)
    for study in STUDIES:
        xr.testing.assert_identical(
            _load(cluster / "results" / "cubes" / f"{study}.nc"),
            _load(local / "results" / "cubes" / f"{study}.nc"),
        )
    # and the same UVLM results (all but their wall times)
    cubes = [p for p in (local / "results" / "fidelity").glob("*.nc") if "_sobol" not in p.stem]
    assert cubes, "the local run wrote no fidelity cube"
    for path in cubes:  # the species' UVLM cubes ({species}_sobol.nc: analysis of them)
        cluster_cube = _load(cluster / "results" / "fidelity" / path.name)
        local_cube = _load(path)
        for cube in (cluster_cube, local_cube):
            cube.attrs.pop("uvlm_run_time_total")
        xr.testing.assert_identical(
            cluster_cube.drop_vars("uvlm_run_time"), local_cube.drop_vars("uvlm_run_time")
        )
