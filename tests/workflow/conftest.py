"""Shared fixtures of the workflow tests: Snakemake runs of the tiny study (config/test.yaml,
an overlay of config/config.yaml: ``--configfile`` names both) in temp folders.

Every run uses the repository's Snakefile with ``--directory <tmp>``, so nothing is written
into the repository (no results/, no .snakemake/). The tiny study is run once per session and
reused by several tests: once per session even with pytest-xdist's workers (the first worker
that needs it runs it in the session's shared temporary folder, under a file lock; the others
wait for it and read its results).
"""

from __future__ import annotations

import fcntl
import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import pytest
import xarray as xr

from ipmc.study.io import load_netcdf
from ipmc.study.provenance import TIMESTAMP_ATTRS
from tests.fixtures.tiny_config import TEST_CONFIGS, config_text, tiny_config, write_config

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
STUDIES = ("frequency_response", "operating_grid", "material_sweeps", "monte_carlo")


def snakemake_command(
    workdir: Path, *extra: str, configfile: Path | tuple[Path, ...] = TEST_CONFIGS, jobs: int = 2
):
    """The command line of a run of the repository's workflow in ``workdir``: the tiny study
    (both of :data:`TEST_CONFIGS`), or ``configfile``, one whole config (a changed copy of the
    tiny study written by :func:`write_config`) or several files merged in their order."""
    files = (configfile,) if isinstance(configfile, (str, Path)) else tuple(configfile)
    return [
        SNAKEMAKE,
        "--snakefile",
        str(REPO / "Snakefile"),
        "--directory",
        str(workdir),
        "--configfile",
        *map(str, files),
        "--workflow-profile",
        str(REPO / "workflow" / "profiles" / "default"),
        f"-j{jobs}",
        *extra,
    ]


def clean_env() -> dict:
    """The environment of a test run (no command inherited from an outer Snakemake run)."""
    env = dict(os.environ)
    env.pop("IPMC_WORKFLOW_COMMAND", None)
    return env


def run_snakemake(workdir: Path, *extra: str, check: bool = True, timeout: float = 1800, **kw):
    """Run Snakemake to completion; on failure show its output in the assertion. The timeout
    only stops a hung run: the tiny study takes about 2-3 min on 2 idle cores and 11 min beside
    other jobs at a load average of 12 (benchmarks/out/tiny_study.txt)."""
    proc = subprocess.run(
        snakemake_command(workdir, *extra, **kw),
        capture_output=True,
        text=True,
        timeout=timeout,
        env=clean_env(),
    )
    if check:
        assert proc.returncode == 0, f"snakemake failed:\n{proc.stdout}\n{proc.stderr}"
    return proc


def load_cube(path: Path) -> xr.Dataset:
    """A cube in memory, verified (checksums and content hash; the seal attr dropped)."""
    return load_netcdf(path)


def assert_same_cube(a: xr.Dataset, b: xr.Dataset) -> None:
    """Identical data, coordinates and attrs, except the time stamps of the run."""
    a, b = a.copy(), b.copy()
    for ds in (a, b):
        for key in TIMESTAMP_ATTRS:
            ds.attrs.pop(key, None)
    xr.testing.assert_identical(a, b)


@dataclass
class StudyRun:
    workdir: Path
    seconds: float
    repo_results_before: list[str]

    def cube(self, study: str) -> Path:
        return self.workdir / "results" / "cubes" / f"{study}.nc"


def _repo_results() -> list[str]:
    return sorted(str(p.relative_to(REPO)) for p in (REPO / "results").rglob("*"))


@pytest.fixture(scope="session")
def wf() -> SimpleNamespace:
    """The helpers of this file, for the workflow tests (tests/ is not a package)."""
    return SimpleNamespace(
        REPO=REPO,
        SNAKEMAKE=SNAKEMAKE,
        STUDIES=STUDIES,
        TEST_CONFIGS=TEST_CONFIGS,
        tiny_config=tiny_config,
        config_text=config_text,
        write_config=write_config,
        command=snakemake_command,
        run=run_snakemake,
        clean_env=clean_env,
        load_cube=load_cube,
        assert_same_cube=assert_same_cube,
    )


def _once_per_session(tmp_path_factory, name: str, build) -> dict:
    """``build(folder)`` (a JSON-able dict) run once per test session, in a new folder.

    Under pytest-xdist every worker has its own session fixtures; here the first worker that
    asks runs ``build`` in the workers' shared temporary folder while holding a file lock, and
    writes its result (or its failure) beside it; every other worker waits for the lock and
    reads that. Without xdist it is a plain ``build(tmp_path_factory.mktemp(name))``.
    """
    if not os.environ.get("PYTEST_XDIST_WORKER"):
        return build(tmp_path_factory.mktemp(name))
    shared = tmp_path_factory.getbasetemp().parent  # the same folder for every worker
    done, failed = shared / f"{name}.json", shared / f"{name}.failed"
    with open(shared / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
        if failed.exists():
            pytest.fail(f"{name} failed on another worker:\n{failed.read_text()}")
        if not done.exists():
            folder = shared / name
            folder.mkdir()
            try:
                result = build(folder)
            except BaseException as exc:
                failed.write_text(f"{type(exc).__name__}: {exc}")
                raise
            done.write_text(json.dumps(result))
        return json.loads(done.read_text())


def _run_tiny_study(workdir: Path) -> dict:
    before = _repo_results()
    start = time.perf_counter()
    run_snakemake(workdir, jobs=2)
    return {
        "workdir": str(workdir),
        "seconds": time.perf_counter() - start,
        "repo_results_before": before,
    }


@pytest.fixture(scope="session")
def tiny_study(tmp_path_factory) -> StudyRun:
    """The tiny study run end to end with -j2 (once per test session, xdist workers too)."""
    run = _once_per_session(tmp_path_factory, "tiny_study", _run_tiny_study)
    return StudyRun(Path(run["workdir"]), run["seconds"], run["repo_results_before"])
