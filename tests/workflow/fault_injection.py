"""Fault injection: corrupt, truncate, delete and kill at random points of a small study.

A *checkout* (a copy of the repository's Snakefile, workflow/ and config/) runs the small study
(:func:`small_config`: the tiny study with frequency_response, operating_grid, monte_carlo,
the uncertainty stage, the seed comparison and the report) with the README's command,
``snakemake --profile workflow/profiles/default --configfile config/small.yaml``. Each
repetition of :func:`campaign` then does one fault, drawn with a seeded generator:

- ``corrupt``: flip 1-64 random bytes of a random data file (shard, cube, uncertainty file,
  seed comparison), size and mtime kept (bit rot), and delete the output of a job that reads it
  (so that the rerun must read the damaged file);
- ``truncate``: cut a random data file at a random length (its mtime changes);
- ``delete``: delete 1-3 random files of results/ (data files, the report), or every shard of
  a study;
- ``kill``: delete a random part of results/, start the documented command and SIGKILL its
  process group at a random time while its jobs run; then ``snakemake --unlock``;
- ``foreign``: copy a random data file of the same small study built from another config
  (:func:`foreign_config`: another seed and phase count, so that every file differs; only
  that file's target is built, in a sibling checkout) over the checkout's own, sealed and
  valid (its mtime kept, or a new one: ``cp -a`` or ``cp``), and delete the output of a job
  that reads it;
- ``code_edit``: append a statement to a random module of the package that the small study's
  jobs import (the checkout runs its own copy, ``pkg/ipmc``, first on ``PYTHONPATH``): a real
  content change that leaves the numbers alone; the dry run must plan the jobs that run it.

Then it resumes the way the messages say: run the documented command; if it fails, the output
must hold a one-line refusal naming a damaged file (``ERROR: <file>: ...; delete this file and
rerun``): delete that file and run again (at most 3 times). Every finished run must leave
results equal to the clean run's (every netCDF and JSON file verified and compared, time
stamps aside), and no temporary behind. Anything else fails the campaign.

By hand: ``.venv/bin/python -m tests.workflow.fault_injection --repetitions 40 --seed 1``.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr
import yaml

from ipmc.study import io, lineage
from ipmc.study.codehash import PACKAGE_ROOT, closure
from ipmc.study.provenance import TIMESTAMP_ATTRS
from tests.fixtures.tiny_config import tiny_config

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
COMMAND = ["--profile", "workflow/profiles/default", "--configfile", "config/small.yaml"]
KINDS = ("corrupt", "truncate", "delete", "kill", "foreign", "code_edit")
REFUSAL = re.compile(r"^ERROR: (\S+): .*delete this file and rerun snakemake", re.MULTILINE)


def small_config() -> dict:
    """The tiny study without the material sweeps and the slow analysis stages (the design
    search too: its polishing and UVLM jobs are the slowest of the tiny study, and its final
    files sample.nc and lowest_voltage.nc are read by no job, so bit rot there could not be
    found by a rerun; its own reruns are tested in tests/workflow/test_design_rules.py, with a
    damaged UVLM pick file named and rebuilt). The fidelity stage is left out too: its 8 jobs
    of the tiny study (design, 3 UVLM blocks, merge, 2 fits, Sobol) would add their job time
    to the clean run and to every repetition that hits one of its files (with 6 blocks then:
    328 s against 170 s of the small study's jobs in one tiny-study run at load 10); its
    damaged files are named and rebuilt, and a killed UVLM run resumes, in
    tests/workflow/test_fidelity_rules.py."""
    config = tiny_config()
    config["design"]["enabled"] = False
    config["studies"]["material_sweeps"]["enabled"] = False
    config["studies"]["monte_carlo"]["chunk_size"] = 32  # 64 points: 2 shards
    for stage in ("surrogates", "sensitivity", "calibration", "fidelity"):
        config[stage]["enabled"] = False
    return config


def make_checkout(folder: Path) -> Path:
    """A copy of the workflow (no results) with config/small.yaml."""
    folder.mkdir(parents=True)
    shutil.copy2(REPO / "Snakefile", folder / "Snakefile")
    for sub in ("workflow", "config"):
        shutil.copytree(REPO / sub, folder / sub, ignore=shutil.ignore_patterns("__pycache__"))
    (folder / "config" / "small.yaml").write_text(yaml.safe_dump(small_config()))
    return folder


def environment(checkout: Path | None = None) -> dict:
    """The environment of a run; a checkout with its own copy of the package (``pkg/ipmc``,
    made by :func:`copy_package`) runs that copy (first on ``PYTHONPATH``)."""
    env = dict(os.environ)
    env.pop("IPMC_WORKFLOW_COMMAND", None)  # not the command of an outer Snakemake run
    if checkout is not None and (checkout / "pkg" / "ipmc").is_dir():
        env["PYTHONPATH"] = os.pathsep.join(
            p for p in (str(checkout / "pkg"), env.get("PYTHONPATH")) if p
        )
    return env


def copy_package(checkout: Path) -> Path:
    """A copy of the installed package in ``checkout/pkg/ipmc``, which the checkout's runs then
    import (for edits of the code that do not touch the repository's)."""
    target = checkout / "pkg" / "ipmc"
    if not target.is_dir():
        shutil.copytree(
            REPO / "ipmc", target, ignore=shutil.ignore_patterns("__pycache__")
        )  # fmt: skip
    return target


def snakemake(checkout: Path, *args: str, timeout: float = 900) -> subprocess.CompletedProcess:
    """``snakemake *args`` in ``checkout``, as a user types it."""
    return subprocess.run(
        [SNAKEMAKE, *args],
        cwd=checkout,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=environment(checkout),
    )


def results(checkout: Path) -> dict[str, object]:
    """Every data file under results/, verified and loaded, without time stamps and commit."""
    out: dict[str, object] = {}
    for path in sorted((checkout / "results").rglob("*")):
        rel = str(path.relative_to(checkout))
        if path.name.startswith("."):
            continue
        if path.suffix == ".nc":
            ds = io.load_netcdf(path)
            # the time stamps, `source`, whose git commit moves if one commits meanwhile, and
            # the job identity, which holds the code's hash (a code edit changes it, not the data)
            for key in (*TIMESTAMP_ATTRS, "source", lineage.JOB_ATTR, lineage.JOB_SHA_ATTR):
                ds.attrs.pop(key, None)
            out[rel] = ds
        elif path.suffix == ".json":
            doc = io.read_json(path)
            doc.pop("provenance", None)
            out[rel] = doc
    return out


def differences(got: dict, expected: dict) -> list[str]:
    """What differs between two :func:`results` (empty: equal)."""
    problems = [f"missing {k}" for k in sorted(set(expected) - set(got))]
    problems += [f"unexpected {k}" for k in sorted(set(got) - set(expected))]
    for key in sorted(set(got) & set(expected)):
        a, b = got[key], expected[key]
        if isinstance(b, dict):
            if a != b:
                problems.append(f"{key} differs")
        else:
            try:
                xr.testing.assert_identical(a, b)
            except AssertionError as exc:
                problems.append(f"{key} differs: {str(exc)[:200]}")
    return problems


# --------------------------------------------------------------------------------------------
# Faults
# --------------------------------------------------------------------------------------------

# who reads what: the outputs to delete so that a rerun reads a damaged file
_READERS = {
    "shards/frequency_response": ["results/cubes/frequency_response.nc"],
    "shards/operating_grid": ["results/cubes/operating_grid.nc"],
    "shards/monte_carlo": ["results/cubes/monte_carlo.nc"],
    "cubes/monte_carlo.nc": ["results/uncertainty/sympetrum_frequens.nc", "results/report"],
    "cubes": ["results/report"],
    "uncertainty": ["results/report"],
    "reproduction": ["results/report"],
}


def _data_files(checkout: Path) -> list[Path]:
    return sorted(
        p
        for p in (checkout / "results").rglob("*")
        if p.suffix in (".nc", ".json") and not p.name.startswith(".")
    )


def _readers_of(path: Path, checkout: Path) -> list[Path]:
    rel = str(path.relative_to(checkout / "results"))
    for prefix, outputs in _READERS.items():
        if rel.startswith(prefix):
            return [checkout / o for o in outputs]
    return [checkout / "results/report"]


def _remove(path: Path) -> None:
    if path.is_dir():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


def corrupt(checkout: Path, rng: np.random.Generator) -> str:
    files = _data_files(checkout)
    path = files[rng.integers(len(files))]
    data, stat = bytearray(path.read_bytes()), path.stat()
    n = int(rng.integers(1, 65))
    for offset in rng.choice(len(data), min(n, len(data)), replace=False):
        data[offset] ^= int(rng.integers(1, 256))
    path.write_bytes(bytes(data))
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))  # bit rot: same size and mtime
    readers = _readers_of(path, checkout)
    for reader in readers:
        _remove(reader)
    rel = path.relative_to(checkout)
    return f"{n} bytes flipped in {rel}; deleted {[str(r.relative_to(checkout)) for r in readers]}"


def truncate(checkout: Path, rng: np.random.Generator) -> str:
    files = _data_files(checkout)
    path = files[rng.integers(len(files))]
    data = path.read_bytes()
    keep = int(rng.integers(0, len(data)))
    path.write_bytes(data[:keep])
    return f"{path.relative_to(checkout)} cut to {keep} of {len(data)} bytes"


def delete(checkout: Path, rng: np.random.Generator) -> str:
    if rng.random() < 0.25:
        study = ["frequency_response", "operating_grid", "monte_carlo"][rng.integers(3)]
        _remove(checkout / "results" / "shards" / study)
        return f"every shard of {study} deleted"
    files = [*_data_files(checkout), checkout / "results/report/index.html"]
    chosen = [files[i] for i in rng.choice(len(files), int(rng.integers(1, 4)), replace=False)]
    for path in chosen:
        path.unlink()
    return f"deleted {[str(p.relative_to(checkout)) for p in chosen]}"


def kill(checkout: Path, rng: np.random.Generator, duration: float) -> str:
    """Delete a random part of the results, run, SIGKILL the process group mid-run."""
    what = delete(checkout, rng) if rng.random() < 0.7 else "everything deleted"
    if what == "everything deleted":
        _remove(checkout / "results")
    delay = float(rng.uniform(0.5, duration))
    proc = subprocess.Popen(
        [SNAKEMAKE, *COMMAND],
        cwd=checkout,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=environment(checkout),
        start_new_session=True,  # its own process group: the kill takes its jobs along
    )
    try:
        proc.wait(timeout=delay)
        outcome = "finished before the kill"
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        outcome = "killed"
    unlock = snakemake(checkout, "--unlock", *COMMAND)
    assert unlock.returncode == 0, unlock.stderr
    return f"{what}; run {outcome} after {delay:.1f} s"


def foreign_config() -> dict:
    """The small study with another Monte-Carlo seed and phase count: every file it makes has
    another job identity than the small study's (the model enters every study's spec)."""
    config = small_config()
    config["studies"]["monte_carlo"]["seed"] += 1
    config["model"]["n_phase"] += 8
    return config


def foreign_file(checkout: Path, rel: Path) -> Path:
    """The file ``rel`` (under the checkout) of :func:`foreign_config`, built in a sibling
    checkout with the documented command for that target alone (what it needs, once)."""
    other = checkout.parent / f"{checkout.name}_foreign"
    if not other.is_dir():
        make_checkout(other)
        (other / "config" / "small.yaml").write_text(yaml.safe_dump(foreign_config()))
    if not (other / rel).is_file():
        proc = snakemake(other, str(rel), *COMMAND)  # targets first (README)
        assert proc.returncode == 0, proc.stdout + proc.stderr
    return other / rel


def foreign(checkout: Path, rng: np.random.Generator) -> str:
    files = _data_files(checkout)
    path = files[rng.integers(len(files))]
    rel = path.relative_to(checkout)
    keep_mtime = bool(rng.integers(2))
    (shutil.copy2 if keep_mtime else shutil.copyfile)(foreign_file(checkout, rel), path)
    readers = _readers_of(path, checkout)
    for reader in readers:
        _remove(reader)
    how = "cp -a" if keep_mtime else "cp"
    deleted = [str(r.relative_to(checkout)) for r in readers]
    return f"{rel} replaced by another config's ({how}); deleted {deleted}"


_SCRIPTS = ("solve_chunk", "merge_cube", "uncertainty_summary", "reproduce", "report")
"""The small study's scripts (workflow/scripts/<name>.py)."""


def code_edit(checkout: Path, rng: np.random.Generator) -> str:
    package = copy_package(checkout)
    modules = sorted({
        p.relative_to(PACKAGE_ROOT)
        for script in _SCRIPTS
        for p in closure(REPO / "workflow" / "scripts" / f"{script}.py")
    })  # fmt: skip
    module = modules[rng.integers(len(modules))]
    with open(package / module, "a") as fh:
        fh.write(f"\n\n_FAULT_INJECTION_EDIT_{rng.integers(1 << 30)} = None  # a code edit\n")
    dry = snakemake(checkout, *COMMAND, "-n")
    assert dry.returncode == 0, dry.stdout + dry.stderr
    planned = "Nothing to be done" not in dry.stdout + dry.stderr
    assert planned, f"an edit of ipmc/{module} planned no job"
    return f"ipmc/{module} edited (the dry run plans its jobs)"


# --------------------------------------------------------------------------------------------
# The campaign
# --------------------------------------------------------------------------------------------


@dataclass
class Repetition:
    index: int
    kind: str
    fault: str
    runs: list[str] = field(default_factory=list)
    seconds: float = 0.0

    def __str__(self) -> str:
        runs = "; ".join(self.runs)
        return f"#{self.index} {self.kind}: {self.fault} -> {runs} ({self.seconds:.0f} s)"


def resume(checkout: Path, expected: dict, rep: Repetition) -> None:
    """Run the documented command until it finishes, deleting each file it names; then the
    results must equal the clean run's. Raises AssertionError otherwise."""
    for _ in range(4):
        proc = snakemake(checkout, *COMMAND)
        if proc.returncode == 0:
            rep.runs.append("exit 0")
            break
        output = proc.stdout + proc.stderr
        named = REFUSAL.findall(output)
        assert named, f"{rep}: failed without naming a file:\n{output[-3000:]}"
        target = checkout / named[0]
        assert target.exists(), f"{rep}: names {named[0]}, which does not exist"
        rep.runs.append(f"refused {named[0]}, deleted it")
        target.unlink()
    else:
        raise AssertionError(f"{rep}: still failing after 3 deletions")
    problems = differences(results(checkout), expected)
    assert not problems, f"{rep}: finished with results unlike the clean run's: {problems}"
    leftovers = [str(p) for p in (checkout / "results").rglob(".*.tmp")]
    assert not leftovers, f"{rep}: temporaries left behind: {leftovers}"


def campaign(
    checkout: Path,
    expected: dict,
    repetitions: int,
    seed: int,
    duration: float,
    report=print,
) -> list[Repetition]:
    """``repetitions`` faults on the finished run in ``checkout`` (each kind in turn, in a
    seeded random order; the fault's file, bytes and time drawn from ``seed``)."""
    rng = np.random.default_rng(seed)
    order = [KINDS[i] for i in rng.permutation(len(KINDS))]
    done = []
    for index in range(repetitions):
        kind = order[index % len(KINDS)]
        t0 = time.perf_counter()
        if kind == "kill":
            fault = kill(checkout, rng, duration)
        else:
            faults = {"corrupt": corrupt, "truncate": truncate, "delete": delete}
            faults.update(foreign=foreign, code_edit=code_edit)
            fault = faults[kind](checkout, rng)
        rep = Repetition(index, kind, fault)
        resume(checkout, expected, rep)
        rep.seconds = time.perf_counter() - t0
        report(f"fault injection (seed {seed}) {rep}")
        done.append(rep)
    return done


def clean_run(folder: Path) -> tuple[Path, dict, float]:
    """A checkout in ``folder`` with the small study run to the end: (checkout, results,
    seconds of the run)."""
    checkout = make_checkout(folder)
    t0 = time.perf_counter()
    proc = snakemake(checkout, *COMMAND)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return checkout, results(checkout), time.perf_counter() - t0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repetitions", type=int, default=8)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--workdir", type=Path, default=None)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(dir=args.workdir) as tmp:
        checkout, expected, seconds = clean_run(Path(tmp) / "checkout")
        print(f"clean run: {seconds:.0f} s")
        reps = campaign(checkout, expected, args.repetitions, args.seed, seconds)
    kinds = {k: sum(r.kind == k for r in reps) for k in KINDS}
    refusals = sum("refused" in run for r in reps for run in r.runs)
    print(f"{len(reps)} repetitions passed {kinds}; {refusals} refusals named a file")
    return 0


if __name__ == "__main__":
    sys.exit(main())
