"""A full disk and a read-only results/ through the real ``snakemake`` entry point: one line
naming the path and the cause, no traceback, nothing half-written (issue 20).

Each run happens in a private mount namespace (``unshare -m``): ``results/`` becomes a tiny
tmpfs (full after a few kilobytes) or a read-only bind mount of itself, for that process tree
only. Where namespaces are not allowed (an unprivileged CI container) the tests skip.
"""

from __future__ import annotations

import shlex
import shutil
import subprocess

import pytest

TARGET = "results/shards/frequency_response/0.nc"  # one cheap job of the tiny study


def _namespaces_work(tmp_path) -> bool:
    if shutil.which("unshare") is None:
        return False
    probe = tmp_path / "probe"
    probe.mkdir()
    cmd = f"mount -t tmpfs -o size=64k tmpfs {shlex.quote(str(probe))}"
    return subprocess.run(["unshare", "-m", "sh", "-c", cmd], capture_output=True).returncode == 0


@pytest.fixture
def isolated(tmp_path):
    if not _namespaces_work(tmp_path):
        pytest.skip("no mount namespaces here (unshare -m and mount need CAP_SYS_ADMIN)")
    return tmp_path


def _run_mounted(wf, workdir, mount: str, *extra: str) -> subprocess.CompletedProcess:
    """Snakemake on TARGET in ``workdir`` after the shell command ``mount`` (in a namespace)."""
    command = shlex.join(wf.command(workdir, TARGET, *extra, jobs=1))
    return subprocess.run(
        ["unshare", "-m", "sh", "-c", f"{mount} && exec {command}"],
        capture_output=True,
        text=True,
        timeout=600,
        env=wf.clean_env(),
    )


def _one_line(proc, path: str, cause: str) -> None:
    output = proc.stdout + proc.stderr
    assert proc.returncode != 0, output
    lines = [line for line in output.splitlines() if line.startswith(f"ERROR: {path}: ")]
    assert lines, output
    assert f"cannot be written: {cause}" in lines[0], lines[0]
    assert "Traceback" not in output, output


def test_a_full_disk_is_named_in_one_line_and_leaves_nothing_half_written(wf, isolated):
    results = isolated / "results"
    results.mkdir()
    # 24 kB: room for Snakemake's folders and the job's log, not for the shard
    proc = _run_mounted(wf, isolated, f"mount -t tmpfs -o size=24k tmpfs {results}")
    _one_line(proc, TARGET, "no space left on the device")
    assert "nothing was replaced" in proc.stdout + proc.stderr
    # the tmpfs is gone with the namespace; on the real disk below nothing was written either
    assert not any(results.rglob("*.nc")) and not any(results.rglob(".*.tmp"))
    wf.run(isolated, TARGET)  # with room again, the documented command builds it
    wf.load_cube(isolated / TARGET)  # sealed and verified


def test_a_read_only_results_folder_is_named_in_one_line_before_any_job(wf, isolated):
    """Snakemake removes a job's old outputs before running it, with a traceback of its own on a
    read-only folder: the Snakefile's onstart tries results/ first (io.check_writable)."""
    results = isolated / "results"
    (results / "shards" / "frequency_response").mkdir(parents=True)
    ro = f"mount --bind {results} {results} && mount -o remount,ro,bind {results}"
    proc = _run_mounted(wf, isolated, ro)
    output = proc.stdout + proc.stderr
    assert proc.returncode != 0, output
    assert "results: cannot be written: read-only file system; nothing was replaced" in output
    assert "Traceback" not in output and "localrule" not in output, output  # no job started
