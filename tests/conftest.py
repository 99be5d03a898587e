"""Shared pytest configuration for all test layers (unit, regression, validation, workflow,
cluster)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

# One BLAS thread per test process: pyproject's addopts run two pytest-xdist workers on the two
# cores, and OpenBLAS's default (a thread per core in each worker) puts four busy threads on two
# cores, whose spin-waiting on the small matrices of the tests costs more than it computes
# (the analytic front search of tests/unit/test_design_search_mf.py: 54 s wall and 5.7 s CPU with
# the default, 4.2 s wall and 0.36 s CPU with one thread, at a load of 12). The stages limit
# their own threads (threadpoolctl, the rule's `threads`); this covers the tests' own calls and
# the commands they start. An environment that sets these variables keeps its values, so the
# suite can still be run with other thread counts (docs/reliability.md).
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
# (not OMP_NUM_THREADS: `nproc` honours it, and the local Slurm of tests/cluster sizes its node
# with nproc; numpy's OpenBLAS here is the pthreads build, which reads OPENBLAS_NUM_THREADS)
for _name in BLAS_THREADS:
    if not os.environ.get(_name, "").strip().isdigit():
        os.environ[_name] = "1"


def pytest_configure(config):
    """Apply the limit to a BLAS already loaded before this file (a plugin importing numpy)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=int(os.environ["OPENBLAS_NUM_THREADS"]), user_api="blas")


def pytest_addoption(parser):
    parser.addoption(
        "--run-cluster",
        action="store_true",
        default=os.environ.get("IPMC_RUN_CLUSTER") == "1",
        help="also run the tests marked `cluster` (a real local Slurm; run by .ci/run)",
    )


@pytest.hookimpl(tryfirst=True)  # before pytest-xdist reads the xdist_group marks
def pytest_collection_modifyitems(config, items):
    _group_for_xdist(items)
    if os.environ.get("PYTEST_XDIST_WORKER"):
        items[:] = _slowest_first(items)
    if config.getoption("--run-cluster"):
        return
    skip = pytest.mark.skip(reason="cluster test: opt-in with --run-cluster or IPMC_RUN_CLUSTER=1")
    for item in items:
        if "cluster" in item.keywords:
            item.add_marker(skip)


# -- pytest-xdist (`-n 2 --dist loadgroup` in pyproject's addopts) ---------------------------


def _module_scoped(item) -> bool:
    """Whether the test uses a module- or class-scoped fixture (directly or through another)."""
    defs = getattr(getattr(item, "_fixtureinfo", None), "name2fixturedefs", {})
    return any(d and d[-1].scope in ("module", "class") for d in defs.values())


def _group_for_xdist(items) -> None:
    """Keep on one xdist worker what must not be split: the tests of a module that share a
    module-scoped fixture (it would be rebuilt on each worker, and a test may read what an
    earlier one made, as test_large_cube's control does), and the cluster tests (one Slurm)."""
    for item in items:
        if "cluster" in item.keywords:
            item.add_marker(pytest.mark.xdist_group("cluster"))
        elif _module_scoped(item):
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::")[0]))


def _groups(item) -> list[str]:
    return [mark.args[0] for mark in item.iter_markers("xdist_group")]


def _slowest_first(items) -> list:
    """The order in which xdist's workers take the tests (`--no-loadscope-reorder` keeps it),
    longest first: one test that needs the session's tiny study (it starts the shared run at
    once), the workflow tests that share a module-scoped run (test_reliability's clean run,
    test_large_cube's shards), the other workflow tests that run Snakemake themselves, those
    that read the tiny study (finished by then), the validation tests, and the unit and
    regression tests (many short ones, which fill the end). Stable: the tests of a module keep
    their order, and the tests of an xdist group all take the highest rank among them (a group
    that reads the tiny study waits for it), so that the group stays in one piece."""
    first_tiny = next((i for i in items if "tiny_study" in i.fixturenames and not _groups(i)), None)

    def rank(item) -> int:
        if item is first_tiny:
            return 0
        try:
            layer = item.path.relative_to(REPO / "tests").parts[0]
        except ValueError:  # a test file outside tests/
            return 6
        if layer == "workflow":
            reads_tiny = {"tiny_study", "tiny_study_report"} & set(item.fixturenames)
            return 3 if reads_tiny else 1 if _groups(item) else 2
        return {"validation": 4, "unit": 5, "regression": 5}.get(layer, 6)

    group_rank: dict[str, int] = {}
    for item in items:
        for name in _groups(item):
            group_rank[name] = max(group_rank.get(name, 0), rank(item))
    return sorted(items, key=lambda i: max([group_rank[g] for g in _groups(i)], default=rank(i)))


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository's top-level folder."""
    return REPO
