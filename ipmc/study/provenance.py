"""Provenance of every file the package writes: the package's version and git commit, the
versions of the packages that computed it, the command and the time of the run.

:func:`provenance` gives the CF global attributes ``source``, ``history``, ``date_created`` and
``package_versions`` of a cube or an analysis file; :func:`package_versions` the versions a JSON
document records; :data:`TIMESTAMP_ATTRS` the attributes that differ between two runs of the same
config (the tests of bit-for-bit reruns leave them out). Written through :mod:`ipmc.study.io`.
"""

from __future__ import annotations

import datetime as _dt
import importlib.metadata
import os
import platform
import subprocess
from collections.abc import Sequence
from pathlib import Path

import ipmc

__all__ = [
    "PROVENANCE_PACKAGES",
    "TIMESTAMP_ATTRS",
    "git_commit",
    "package_versions",
    "provenance",
]

PROVENANCE_PACKAGES = (
    "numpy",
    "scipy",
    "xarray",
    "netCDF4",
    "dask",
    "snakemake",
    "scikit-learn",
    "SALib",
    "matplotlib",
    "jinja2",
    "pyyaml",
)
"""Packages whose versions every output records (with Python and ipmc): cubes, analysis files,
stored surrogates and the report's provenance section. The one list of the package."""

TIMESTAMP_ATTRS = ("history", "date_created")
"""Global attrs that carry the time of the run (with the seal, the only ones that differ
between reruns)."""


def git_commit(directory: str | os.PathLike | None = None) -> str:
    """Commit of the git work tree holding ``directory`` (default: the ipmc package).

    ``<sha>`` or ``<sha>+dirty`` (tracked files modified); ``"unknown (not a git repository)"``
    or ``"unknown (no commit yet)"`` when there is none; never raises.
    """
    where = Path(directory) if directory is not None else Path(ipmc.__file__).resolve().parent

    def git(*args):
        return subprocess.run(
            ["git", "-C", str(where), *args], capture_output=True, text=True, timeout=20
        )

    try:
        inside = git("rev-parse", "--is-inside-work-tree")
        if inside.returncode != 0:
            return "unknown (not a git repository)"
        head = git("rev-parse", "--verify", "--quiet", "HEAD")
        if head.returncode != 0:
            return "unknown (no commit yet)"
        dirty = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return "unknown (git not available)"
    return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


def package_versions(names: Sequence[str] = PROVENANCE_PACKAGES) -> dict[str, str]:
    """Versions of Python, ipmc and the packages ``names`` (``"absent"`` if missing)."""
    versions = {"python": platform.python_version(), "ipmc": ipmc.__version__}
    for name in names:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "absent"
    return versions


def provenance(command: str | None = None) -> dict[str, str]:
    """Global provenance attrs of a cube (CF ``source``/``history`` plus versions)."""
    now = _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat()
    versions = package_versions()
    return {
        "source": f"ipmc {ipmc.__version__} (git {git_commit()})",
        "history": f"{now}: {command or 'ipmc.study.io.merge_shards'}",
        "date_created": now,
        "package_versions": " ".join(f"{k}={v}" for k, v in versions.items()),
    }
