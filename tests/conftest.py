"""Shared pytest configuration for all test layers (unit, validation, workflow, cluster)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def pytest_addoption(parser):
    parser.addoption(
        "--run-cluster",
        action="store_true",
        default=os.environ.get("IPMC_RUN_CLUSTER") == "1",
        help="also run the tests marked `cluster` (a real local Slurm; run by .ci/run)",
    )


def pytest_collection_modifyitems(config, items):
    if config.getoption("--run-cluster"):
        return
    skip = pytest.mark.skip(reason="cluster test: opt-in with --run-cluster or IPMC_RUN_CLUSTER=1")
    for item in items:
        if "cluster" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository's top-level folder."""
    return REPO
