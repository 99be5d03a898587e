"""Nothing silently wrong: data faults, interrupted and repeated runs, through the real workflow.

Every test works in a *checkout*: a copy of the repository's Snakefile, workflow/ and config/
in a temporary folder, where Snakemake runs with the working directory as a user's (``cwd`` =
the checkout, relative paths, the README's command
``snakemake --profile workflow/profiles/default --configfile ...``). A small study
(the tiny study with frequency_response, operating_grid, monte_carlo, uncertainty, the seed
comparison and the report) is run once; each test edits a copy of it with real byte edits,
deletions and kills, reruns the documented command and compares with the clean run.
"""

from __future__ import annotations

import base64
import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from tests.workflow import fault_injection as fi

pytestmark = pytest.mark.slow
PROFILE = ["--profile", "workflow/profiles/default"]
SEED = 4242  # of the byte positions flipped below


def snakemake(wf, checkout: Path, *args: str, check: bool = True):
    """The README's command in ``checkout`` (plus ``args``), like a user types it."""
    proc = fi.snakemake(checkout, *args)
    if check:
        assert proc.returncode == 0, f"snakemake {args} failed:\n{proc.stdout}\n{proc.stderr}"
    return proc


def planned(proc) -> dict[str, int]:
    """Jobs a dry run plans, by rule ({} when there is nothing to be done)."""
    if "Nothing to be done" in proc.stdout + proc.stderr:
        return {}
    table = proc.stdout.split("Job stats:", 1)[1]
    counts = {k: int(v) for k, v in re.findall(r"^(\w+)\s+(\d+)$", table, re.MULTILINE)}
    counts.pop("total", None)
    return counts


def assert_same_results(got: dict, expected: dict) -> None:
    assert not fi.differences(got, expected)


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """A checkout with the small study run to the end by the documented command."""
    checkout, expected, seconds = fi.clean_run(tmp_path_factory.mktemp("clean") / "checkout")
    return checkout, expected, seconds


def clone(clean_checkout: Path, dest: Path) -> Path:
    """A copy with the same files, mtimes and Snakemake metadata (a finished run)."""
    shutil.copytree(clean_checkout, dest, symlinks=True)
    return dest


def rerun(wf, checkout: Path, check: bool = True):
    return snakemake(wf, checkout, *fi.COMMAND, check=check)


def _one_line_refusal(proc, path: str) -> str:
    output = proc.stdout + proc.stderr
    lines = [line for line in output.splitlines() if line.startswith(f"ERROR: {path}: ")]
    assert lines, f"no one-line refusal naming {path}:\n{output}"
    assert "delete this file and rerun snakemake" in lines[0]
    assert "Traceback" not in output, output
    return lines[0]


# -- data faults -------------------------------------------------------------------------------


def test_flipped_bytes_in_a_shard_are_named_and_the_shard_is_rebuilt(wf, clean, tmp_path):
    """Bytes flipped inside a shard (same size and mtime), cube deleted, rerun: the rerun must
    refuse the shard in one line and rebuild it. Before the seals: exit 0 and a cube with 30
    points invalid_reason=-127 and n_invalid=0."""
    checkout, expected, _ = clean
    run = clone(checkout, tmp_path / "run")
    shard = run / "results/shards/operating_grid/1.nc"
    data, stat = bytearray(shard.read_bytes()), shard.stat()
    rng = np.random.default_rng(SEED)
    for offset in rng.choice(len(data), 32, replace=False):  # bit rot all over the file
        data[offset] ^= int(rng.integers(1, 256))
    shard.write_bytes(bytes(data))
    os.utime(shard, ns=(stat.st_atime_ns, stat.st_mtime_ns))
    (run / "results/cubes/operating_grid.nc").unlink()

    failed = rerun(wf, run, check=False)
    assert failed.returncode != 0
    _one_line_refusal(failed, "results/shards/operating_grid/1.nc")
    assert not (run / "results/cubes/operating_grid.nc").exists()

    shard.unlink()  # what the message says
    rerun(wf, run)
    assert_same_results(fi.results(run), expected)


def test_a_truncated_shard_is_named_and_rebuilt_after_deletion(wf, clean, tmp_path):
    checkout, expected, _ = clean
    run = clone(checkout, tmp_path / "run")
    shard = run / "results/shards/monte_carlo/0.nc"
    data = shard.read_bytes()
    shard.write_bytes(data[: len(data) // 3])  # newer than the cube: the merge reruns

    failed = rerun(wf, run, check=False)
    assert failed.returncode != 0
    _one_line_refusal(failed, "results/shards/monte_carlo/0.nc")

    shard.unlink()
    rerun(wf, run)
    assert_same_results(fi.results(run), expected)


def test_a_foreign_cube_copied_over_is_refused_naming_what_differs(wf, clean, tmp_path):
    """The fault (issue 20): a sealed monte_carlo.nc built in another clone with another seed,
    copied over the study's own: exit 0, and the uncertainty stage and the report ran on it.
    Now the uncertainty job refuses it in one line naming the file and the seed, and after
    the deletion the message asks for, the rerun gives the clean run's results."""
    checkout, expected, _ = clean
    other = fi.make_checkout(tmp_path / "other")
    config = yaml.safe_load((other / "config" / "small.yaml").read_text())
    config["studies"]["monte_carlo"]["seed"] += 1
    (other / "config" / "small.yaml").write_text(yaml.safe_dump(config))
    snakemake(wf, other, "results/cubes/monte_carlo.nc", *fi.COMMAND)
    run = clone(checkout, tmp_path / "run")
    cube = run / "results/cubes/monte_carlo.nc"
    shutil.copy(other / "results/cubes/monte_carlo.nc", cube)  # sealed, valid, foreign

    failed = rerun(wf, run, check=False)
    assert failed.returncode != 0
    line = _one_line_refusal(failed, "results/cubes/monte_carlo.nc")
    seed = config["studies"]["monte_carlo"]["seed"]
    assert "a foreign file, made from another config or code than asked for" in line
    assert f"params.spec.seed: {seed} in the file, {seed - 1} asked for" in line

    cube.unlink()
    rerun(wf, run)
    assert_same_results(fi.results(run), expected)


def test_deleted_shards_and_leftover_temporaries(wf, clean, tmp_path):
    """Deleting a shard, or every shard of a study, rebuilds them (results/README.md); the
    temporaries of killed writers are deleted by the next run."""
    checkout, expected, _ = clean
    run = clone(checkout, tmp_path / "run")
    (run / "results/shards/operating_grid/2.nc").unlink()
    shutil.rmtree(run / "results/shards/monte_carlo")
    # a killed merge's temporary (a dead writer) and one of the old naming
    stale = [
        run / "results/cubes/.monte_carlo.nc.host.999999999.0123456789ab.tmp",
        run / "results/cubes/.frequency_response.nc.0123456789abcdef.tmp",
    ]
    for tmp in stale:
        tmp.write_bytes(b"\x89HDF\r\n\x1a\n partial")
    dry = snakemake(wf, run, *PROFILE, "--configfile", "config/small.yaml", "-n")
    assert planned(dry)["solve_operating_grid"] == 1 and planned(dry)["solve_monte_carlo"] == 2
    rerun(wf, run)
    assert not any(t.exists() for t in stale)
    assert_same_results(fi.results(run), expected)


# -- repeated runs: rerun triggers -----------------------------------------------------------------


def _variant(checkout: Path, name: str, edit) -> str:
    config = yaml.safe_load((checkout / "config" / "small.yaml").read_text())
    edit(config)
    (checkout / "config" / name).write_text(yaml.safe_dump(config))
    return f"config/{name}"


@pytest.mark.parametrize(
    "variant",
    ["debug_delay", "axis_form", "chunk_size_same_chunks", "key_order"],
)
def test_what_does_not_change_a_result_reruns_no_solver_job(wf, clean, variant):
    checkout, _, _ = clean

    def edit(c):
        og, fr = c["studies"]["operating_grid"], c["studies"]["frequency_response"]
        if variant == "debug_delay":
            c["execution"]["debug_delay_s"] = 2.0
        elif variant == "axis_form":
            og["pitch"] = {"values": [0.0, 6.0, 12.0]}  # was {min: 0, max: 12, step: 6}
            og["speed"] = {"min": 2.0, "max": 6.0, "num": 3}
        elif variant == "chunk_size_same_chunks":
            fr["chunk_size"] = 101  # 30 points: still one chunk
        else:
            c["studies"]["operating_grid"] = dict(reversed(list(og.items())))

    configfile = _variant(checkout, f"{variant}.yaml", edit)
    dry = snakemake(wf, checkout, *PROFILE, "--configfile", configfile, "-n")
    jobs = planned(dry)
    # the report shows the config (and its file name), so it alone may rerun
    assert set(jobs) <= {"all", "report"}, jobs


def test_a_changed_result_reruns_exactly_its_jobs(wf, clean):
    checkout, _, _ = clean

    def edit(c):
        c["studies"]["operating_grid"]["chunk_size"] = 40  # 72 points: 2 chunks, not 3

    dry = snakemake(
        wf, checkout, *PROFILE, "--configfile", _variant(checkout, "rechunk.yaml", edit), "-n"
    )
    jobs = planned(dry)
    assert jobs.get("solve_operating_grid") == 2 and jobs.get("merge_sweep") == 1, jobs
    assert "solve_monte_carlo" not in jobs and "solve_frequency_response" not in jobs


def test_a_moved_or_copied_checkout_reruns_nothing(wf, clean, tmp_path):
    """Before: the report reran (its params held the config file's absolute path). (A git clone
    is another matter: its scripts are newer than any copied results, and Snakemake reruns a
    script rule whose script is newer than its outputs.)"""
    checkout, _, _ = clean
    copied = clone(checkout, tmp_path / "copy")  # cp -a: files and mtimes
    moved = tmp_path / "elsewhere" / "checkout"
    moved.parent.mkdir()
    shutil.move(clone(checkout, tmp_path / "to_move"), moved)
    for where in (copied, moved):
        dry = snakemake(wf, where, *PROFILE, "--configfile", "config/small.yaml", "-n")
        assert planned(dry) == {}, dry.stdout


CODE_EDITS = [
    # (file of the package, the jobs the dry run must plan by rule): each edit adds to the
    # ones before it, from the top of the layers down
    ("report/build.py", {"report": 1}),
    ("analysis/uncertainty.py", {"uncertainty": 1, "report": 1}),
    ("physics/aero.py", {
        "solve_frequency_response": 1, "solve_operating_grid": 3, "solve_monte_carlo": 2,
        "merge_frequency_response": 1, "merge_sweep": 1, "merge_monte_carlo": 1,
        "uncertainty": 1, "reproduction": 1, "report": 1,
    }),
]  # fmt: skip


def test_a_code_edit_reruns_exactly_the_jobs_that_run_it(wf, clean, tmp_path):
    """The fault (issue 20): after an edit of ipmc/physics/aero.py, `snakemake -n` said
    "Nothing to be done". Each rule's params hold the hash of the package modules its script
    imports (ipmc.study.codehash): a report edit reruns the report alone, an analysis edit its
    stage and the report, a physics edit every solver job and all downstream. The clone runs
    its own copy of the package (PYTHONPATH), edited for real."""
    checkout, _, _ = clean
    run = clone(checkout, tmp_path / "run")
    package = fi.copy_package(run)
    dry = snakemake(wf, run, *fi.COMMAND, "-n")
    assert planned(dry) == {}, dry.stdout  # a copy of the same code: nothing to do
    for path, expected in CODE_EDITS:
        with open(package / path, "a") as fh:
            fh.write("\n\nEDITED_BY_THE_TEST = 1  # a real change of the module\n")
        jobs = planned(snakemake(wf, run, *fi.COMMAND, "-n"))
        jobs.pop("all", None)
        assert jobs == expected, path


# -- the printed commands work as printed ----------------------------------------------------------


def test_the_tiny_study_command_without_replace_works(wf, clean):
    """The README's `snakemake -j2 --configfile config/config.yaml config/test.yaml` works:
    the overlay merged over the default study (once, Snakemake's merge of the two kept both
    `values` and `min/max` in one axis; the overlay's `_replace: true` mappings now replace)."""
    checkout, _, _ = clean
    tiny = ("--configfile", "config/config.yaml", "config/test.yaml")
    dry = snakemake(wf, checkout, "-j2", *tiny, "-n")
    jobs = planned(dry)
    # the tiny study alone: its material sweeps (off in small.yaml) and analysis stages are to
    # do, its operating grid (the same section in both) is done
    assert jobs["solve_material_sweeps"] == 2 and jobs["surrogate_fit"] == 3, jobs
    assert "solve_operating_grid" not in jobs


def test_the_reports_reproduce_command_works_as_printed(wf, clean):
    checkout, _, _ = clean
    html = (checkout / "results/report/index.html").read_text()
    (command,) = set(re.findall(r"snakemake -j2 --profile [^<\"]+", html))
    assert command == "snakemake -j2 --profile workflow/profiles/default --configfile " + (
        "config/small.yaml"
    )
    dry = snakemake(wf, checkout, *command.split()[1:], "-n")
    assert planned(dry) == {}  # it is the run that made the report


# -- interrupted runs ------------------------------------------------------------------------------


def _incomplete_existing(checkout: Path) -> list[str]:
    """Outputs Snakemake marked incomplete that exist (the state --rerun-incomplete is for)."""
    found = []
    for marker in (checkout / ".snakemake" / "incomplete").glob("*"):
        try:
            name = base64.urlsafe_b64decode(marker.name.encode()).decode()
        except ValueError:
            continue
        if (checkout / name).exists():
            found.append(name)
    return found


def test_a_killed_tiny_study_resumes_with_the_documented_command(wf, request, tmp_path):
    """SIGKILL of the process group right after a job's output appears (before Snakemake
    records the job as finished), `snakemake --unlock`, the same command: it resumes. The
    control shows that the kill left an output marked incomplete, which stops a run without
    rerun-incomplete (IncompleteFilesException, the reported failure)."""
    target = "results/cubes/operating_grid.nc"
    tiny = ["--configfile", "config/config.yaml", "config/test.yaml"]
    command = [*PROFILE, target, *tiny]  # targets first (README)
    for attempt in range(5):
        run = fi.make_checkout(tmp_path / f"run{attempt}")
        proc = subprocess.Popen(
            [wf.SNAKEMAKE, *command],
            cwd=run,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            env=wf.clean_env(),
            start_new_session=True,
        )
        shards = run / "results/shards/operating_grid"
        deadline = time.monotonic() + 300
        while not list(shards.glob("[0-9].nc")) and proc.poll() is None:
            assert time.monotonic() < deadline, "no shard after 300 s"
            time.sleep(0.002)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        if _incomplete_existing(run):
            break
    else:
        pytest.fail("5 kills did not land between an output's rename and the job's end")

    control = snakemake(wf, run, "-j2", "-n", target, *tiny, check=False)
    assert control.returncode != 0 and "IncompleteFilesException" in control.stdout + control.stderr

    snakemake(wf, run, *PROFILE, "--unlock", target, *tiny)
    snakemake(wf, run, *command)
    tiny_study = request.getfixturevalue("tiny_study")  # only now: see test_determinism.py
    wf.assert_same_cube(wf.load_cube(run / target), wf.load_cube(tiny_study.cube("operating_grid")))


# -- fault injection -------------------------------------------------------------------------------

FAULT_REPETITIONS = int(os.environ.get("IPMC_FAULT_REPETITIONS", "4"))
"""Faults of the campaign in the test suite: one of each kind (about 2 minutes on 2 idle cores;
more by hand: `IPMC_FAULT_REPETITIONS=40 pytest -k campaign` or
`python -m tests.workflow.fault_injection --repetitions 40`)."""
FAULT_SEED = int(os.environ.get("IPMC_FAULT_SEED", "20261215"))


def test_fault_injection_campaign(clean, tmp_path):
    """Random corruption, truncation, deletion and kills: every finished run equals the clean
    run, or the run failed naming the damaged file (then deleting it and rerunning does)."""
    checkout, expected, seconds = clean
    run = clone(checkout, tmp_path / "run")
    reps = fi.campaign(run, expected, FAULT_REPETITIONS, FAULT_SEED, seconds)
    assert len(reps) == FAULT_REPETITIONS
