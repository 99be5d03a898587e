"""Shared fixtures of the workflow tests: Snakemake runs of config/test.yaml in temp folders.

Every run uses the repository's Snakefile with ``--directory <tmp>``, so nothing is written
into the repository (no results/, no .snakemake/). The tiny study is run once per session and
reused by several tests.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import pytest
import xarray as xr

from ipmc.study.io import TIMESTAMP_ATTRS, load_netcdf

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
TEST_CONFIG = REPO / "config" / "test.yaml"
STUDIES = ("frequency_response", "operating_grid", "material_sweeps", "monte_carlo")


def snakemake_command(workdir: Path, *extra: str, configfile: Path = TEST_CONFIG, jobs: int = 2):
    """The command line of a run of the repository's workflow in ``workdir``."""
    return [
        SNAKEMAKE,
        "--snakefile",
        str(REPO / "Snakefile"),
        "--directory",
        str(workdir),
        "--configfile",
        str(configfile),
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


def run_snakemake(workdir: Path, *extra: str, check: bool = True, timeout: float = 600, **kw):
    """Run Snakemake to completion; on failure show its output in the assertion."""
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
        TEST_CONFIG=TEST_CONFIG,
        command=snakemake_command,
        run=run_snakemake,
        clean_env=clean_env,
        load_cube=load_cube,
        assert_same_cube=assert_same_cube,
    )


@pytest.fixture(scope="session")
def tiny_study(tmp_path_factory) -> StudyRun:
    """config/test.yaml run end to end with -j2 (once per test session)."""
    workdir = tmp_path_factory.mktemp("tiny_study")
    before = _repo_results()
    start = time.perf_counter()
    run_snakemake(workdir, jobs=2)
    return StudyRun(workdir, time.perf_counter() - start, before)
