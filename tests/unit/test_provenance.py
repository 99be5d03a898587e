"""Unit tests of ipmc.study.provenance: the attrs every file records, the git commit."""

from __future__ import annotations

import subprocess

from ipmc.study import provenance


def test_provenance_attrs():
    attrs = provenance.provenance("snakemake -j2")
    assert attrs["source"].startswith("ipmc ")
    assert "git " in attrs["source"]
    assert attrs["history"].endswith(": snakemake -j2")
    for package in ("numpy=", "scipy=", "xarray=", "netCDF4=", "dask=", "snakemake=", "python="):
        assert package in attrs["package_versions"]
    assert set(provenance.TIMESTAMP_ATTRS) <= set(attrs)


def test_git_commit_outside_a_repository(tmp_path):
    assert provenance.git_commit(tmp_path) == "unknown (not a git repository)"


def test_git_commit_of_a_repository(tmp_path):
    def git(*args):
        subprocess.run(["git", "-C", str(tmp_path), *args], check=True, capture_output=True)

    git("init", "-q")
    assert provenance.git_commit(tmp_path) == "unknown (no commit yet)"
    (tmp_path / "f").write_text("1")
    git("add", "f")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "c")
    sha = provenance.git_commit(tmp_path)
    assert len(sha) == 40
    (tmp_path / "f").write_text("2")
    assert provenance.git_commit(tmp_path) == sha + "+dirty"
