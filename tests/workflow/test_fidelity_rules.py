"""The fidelity stage of config/test.yaml: one job (and log) per block of UVLM points, the CF
cube with both fidelities, the stored multi-fidelity surrogates, the UVLM-level Sobol file,
resumption after a kill, and which jobs a changed setting reruns."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from ipmc.analysis import fidelity
from ipmc.study.config import check_config
from ipmc.study.io import load_netcdf, open_netcdf, read_json
from ipmc.study.provenance import TIMESTAMP_ATTRS
from tests.fixtures.tiny_config import tiny_config

pytestmark = pytest.mark.slow
REPO = Path(__file__).resolve().parents[2]
CONFIG = check_config(
    tiny_config(),
    REPO / "workflow/schemas/config.schema.yaml",
)
SETTINGS = CONFIG["fidelity"]
SPECIES = SETTINGS["species"] or CONFIG["studies"][SETTINGS["study"]]["species"]
N_POINTS = SETTINGS["design"]["n_train"] + SETTINGS["design"]["n_test"]
N_BLOCKS = -(-N_POINTS // SETTINGS["points_per_job"])
WALL_TIME_VARIABLES = ("uvlm_run_time",)  # wall times differ between two runs
WALL_TIME_ATTRS = (*TIMESTAMP_ATTRS, "uvlm_run_time_total")


def _dir(workdir: Path) -> Path:
    return workdir / "results" / "fidelity"


def _cube(path: Path) -> xr.Dataset:
    """The cube in memory without what records when and how fast it was made."""
    ds = load_netcdf(path)  # verified: sealed and checksummed
    for key in WALL_TIME_ATTRS:
        ds.attrs.pop(key, None)
    return ds.drop_vars(list(WALL_TIME_VARIABLES))


@pytest.mark.parametrize("species", SPECIES)
def test_every_block_of_uvlm_points_is_a_job_with_its_log(tiny_study, species):
    blocks = sorted((_dir(tiny_study.workdir) / species / "uvlm").glob("*.json"))
    assert len(blocks) == N_BLOCKS > 1
    logs = tiny_study.workdir / "results" / "logs" / "fidelity_uvlm"
    seen = []
    for path in blocks:
        block = read_json(path)
        assert block["block"] == int(path.stem)
        log = (logs / f"{species}_{block['block']}.log").read_text()
        for record in block["points"]:
            assert record["reason"] == 0, record["message"]
            assert "pterasoftware" in record["versions"]
            assert f"point {record['point']} ({record['split']}): ok" in log
            seen.append(record["point"])
    assert sorted(seen) == list(range(N_POINTS))
    bench = tiny_study.workdir / "results" / "benchmarks" / "fidelity_uvlm"
    assert len(list(bench.glob(f"{species}_*.tsv"))) == N_BLOCKS


@pytest.mark.parametrize("species", SPECIES)
def test_the_cube_has_both_fidelities_and_cf_metadata(tiny_study, species):
    with open_netcdf(_dir(tiny_study.workdir) / f"{species}.nc") as cube:
        assert cube.attrs["Conventions"] == "CF-1.8"
        assert cube.sizes["point"] == N_POINTS
        for name, var in cube.variables.items():
            assert var.attrs.get("long_name"), name
            if var.dtype.kind in "fiu" and name not in ("lower", "upper"):  # input units vary
                assert var.attrs.get("units"), name
            assert var.dtype != np.int64, name  # CF-1.8 lists no 64-bit integer type
        for name in ("lift", "thrust", "power", "net_lift_pair"):
            assert np.isfinite(cube[f"uvlm_{name}"].values).all()
            assert np.isfinite(cube[f"strip_{name}"].values).all()
        assert (
            json.loads(cube.attrs["uvlm_settings"])["n_spanwise"] == SETTINGS["uvlm"]["n_spanwise"]
        )
        assert "snakemake" in cube.attrs["history"]


@pytest.mark.parametrize("species", SPECIES)
@pytest.mark.parametrize("target", SETTINGS["targets"])
def test_the_surrogates_are_stored_audited_and_reload(tiny_study, species, target):
    nc = _dir(tiny_study.workdir) / species / f"{target}.nc"
    s = fidelity.load(nc)  # verifies: sha256, coefficients, predictions, the strip solver
    meta = read_json(nc.with_suffix(".json"))
    audit = meta["audit"]
    for key in ("multi_fidelity", "low_fidelity", "high_fidelity_gp"):
        assert audit[key]["rmse"] is not None, key
    assert audit["bias"]["rho"] == s.rho and audit["bias"]["rho_se"] > 0
    assert audit["counts"]["train"] == s.n_train >= fidelity.MIN_TRAIN
    assert meta["meta"]["kinematics"] == SETTINGS["kinematics"]
    assert not list(nc.parent.glob("*.pkl"))


@pytest.mark.parametrize("species", SPECIES)
def test_the_uvlm_level_sobol_file_sits_at_the_sensitivity_point(tiny_study, species):
    ds = load_netcdf(_dir(tiny_study.workdir) / f"{species}_sobol.nc")  # sealed
    op = CONFIG["sensitivity"]["operating_point"]
    assert (ds.attrs["voltage"], ds.attrs["pitch_deg"]) == (op["voltage"], op["pitch"])
    assert ds.attrs["speed"] == op["speed"][species]
    assert list(ds["target"].values) == SETTINGS["sobol"]["targets"]
    assert list(ds["index"].values) == ["S1", "ST"]
    assert set(ds["interval_status"].values) <= {"coverage met", "intervals optimistic"}
    assert np.all(ds["lower"] <= ds["upper"])
    log = tiny_study.workdir / "results" / "logs" / "fidelity_sobol" / f"{species}.log"
    assert "held-out coverage" in log.read_text()


def test_a_killed_run_reruns_only_the_missing_blocks(wf, request, tmp_path):
    species = SPECIES[0]
    target = f"results/fidelity/{species}.nc"
    workdir = tmp_path / "run"
    workdir.mkdir()
    points = workdir / "results" / "fidelity" / species / "uvlm"
    proc = subprocess.Popen(
        wf.command(workdir, target, jobs=1),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=wf.clean_env(),
        start_new_session=True,  # its own process group: the kill takes the jobs with it
    )
    try:
        deadline = time.monotonic() + 300
        while len(list(points.glob("*.json"))) < 2:
            assert proc.poll() is None, "the run ended before two blocks were done"
            assert time.monotonic() < deadline, "fewer than two UVLM blocks after 300 s"
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    done = {p.name: p.stat().st_mtime_ns for p in points.glob("*.json")}
    assert 2 <= len(done) < N_BLOCKS
    wf.run(workdir, "--unlock", target)
    dry = wf.run(workdir, "-n", target, jobs=1)
    planned = int(re.search(r"^fidelity_uvlm\s+(\d+)$", dry.stdout, re.MULTILINE)[1])
    # the missing blocks, and at most the one job in flight at the kill (-j1): its file may
    # be written while Snakemake had not yet recorded the job as finished, so it is rerun
    assert N_BLOCKS - len(done) <= planned <= N_BLOCKS - len(done) + 1
    wf.run(workdir, target, jobs=2)
    kept = {p.name for p in points.glob("*.json") if done.get(p.name) == p.stat().st_mtime_ns}
    assert len(kept) == N_BLOCKS - planned  # every finished block was kept, none recomputed
    # the resumed cube is the uninterrupted one (but for wall times and time stamps)
    tiny_study = request.getfixturevalue("tiny_study")  # only now: see test_determinism.py
    xr.testing.assert_identical(
        _cube(workdir / target), _cube(_dir(tiny_study.workdir) / f"{species}.nc")
    )


def test_a_changed_gp_setting_refits_without_rerunning_the_uvlm(wf, tiny_study, tmp_path):
    config = wf.tiny_config()
    config["fidelity"]["gp"]["n_starts"] += 1
    changed = tmp_path / "changed.yaml"
    changed.write_text(yaml.safe_dump(config, sort_keys=False))
    dry = wf.run(tiny_study.workdir, "-n", configfile=changed)
    jobs = dict(re.findall(r"^(\w+)\s+(\d+)$", dry.stdout, re.MULTILINE))
    assert int(jobs["fidelity_fit"]) == len(SPECIES) * len(SETTINGS["targets"])
    assert "fidelity_uvlm" not in jobs and "fidelity_design" not in jobs
    assert "fidelity_merge" not in jobs


# -- damaged files: named, then rebuilt ----------------------------------------------------------

SP = SPECIES[0]
FAULTS = {
    # id: (damaged file, fault, the output deleted so that a rerun reads it, the rerun's target)
    "block_flipped": (
        f"results/fidelity/{SP}/uvlm/1.json",
        "flip",
        f"results/fidelity/{SP}.nc",
        f"results/fidelity/{SP}.nc",
    ),
    "design_truncated": (
        f"results/fidelity/{SP}/design.nc",
        "truncate",
        f"results/fidelity/{SP}/uvlm/0.json",
        f"results/fidelity/{SP}/uvlm/0.json",
    ),
    "cube_flipped": (
        f"results/fidelity/{SP}.nc",
        "flip",
        f"results/fidelity/{SP}/lift.nc",
        f"results/fidelity/{SP}/lift.nc",
    ),
    "audit_flipped": (
        f"results/fidelity/{SP}/thrust.json",
        "flip",
        f"results/fidelity/{SP}_sobol.nc",
        f"results/fidelity/{SP}_sobol.nc",
    ),
    "surrogate_truncated": (
        f"results/fidelity/{SP}/thrust.nc",
        "truncate",
        f"results/fidelity/{SP}_sobol.nc",
        f"results/fidelity/{SP}_sobol.nc",
    ),
    "sobol_flipped": (
        f"results/fidelity/{SP}_sobol.nc",
        "flip",
        "results/report/index.html",
        "results/report/index.html",
    ),
    "operating_points_flipped": (
        f"results/fidelity/{SP}/operating_points.nc",
        "flip",
        "results/report/index.html",
        "results/report/index.html",
    ),
}
FAULT_SEED = 4243  # of the byte positions flipped
SUITE_FAULTS = ("block_flipped", "design_truncated", "surrogate_truncated")
"""The faults of the test suite (each 10-12 s on the 2 shared cores at load 4-5, 20-30 s
at load 6-10: two Snakemake runs and the jobs that rebuild; the suite is over its time
budget): a UVLM block, the design every block reads, a surrogate the Sobol job reads. All seven:
``IPMC_FIDELITY_FAULTS=all pytest tests/workflow/test_fidelity_rules.py -k damaged``."""


def _without_wall_times(obj):
    """A JSON document without what records when and how fast it was made."""
    if isinstance(obj, dict):
        drop = {"provenance", "run_time", "timings", "created", "fit_time", "elapsed"}
        return {k: _without_wall_times(v) for k, v in obj.items() if k not in drop}
    if isinstance(obj, list):
        return [_without_wall_times(v) for v in obj]
    return obj


def _content(path: Path):
    """A result file verified (sealed, checksummed) and loaded, wall times aside."""
    if path.suffix == ".json":
        return _without_wall_times(read_json(path))
    ds = load_netcdf(path)
    for key in (*WALL_TIME_ATTRS, "source"):  # `source`: the git commit, which may move
        ds.attrs.pop(key, None)
    return ds.drop_vars([v for v in WALL_TIME_VARIABLES if v in ds.variables])


def _assert_same(a, b) -> None:
    if isinstance(b, dict):
        assert a == b
    else:
        xr.testing.assert_identical(a, b)


def _damage(path: Path, fault: str) -> None:
    data, stat = bytearray(path.read_bytes()), path.stat()
    if fault == "truncate":
        path.write_bytes(bytes(data[: len(data) // 2]))  # newer: its readers rerun
        return
    rng = np.random.default_rng(FAULT_SEED)
    for offset in rng.choice(len(data), 16, replace=False):  # bit rot all over the file
        data[offset] ^= int(rng.integers(1, 256))
    path.write_bytes(bytes(data))
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))  # same size and mtime


@pytest.mark.parametrize(
    "fault", list(FAULTS) if os.environ.get("IPMC_FIDELITY_FAULTS") == "all" else SUITE_FAULTS
)
def test_a_damaged_fidelity_file_is_named_then_rebuilt_identical(wf, tiny_study, tmp_path, fault):
    """Damage one file of the stage (bytes flipped with size and mtime kept, or cut in half),
    delete an output that reads it, rerun: the job refuses in one line naming the file; delete
    it as the line says and rerun: the file and its reader are rebuilt as the clean run's."""
    name, how, reader, target = FAULTS[fault]
    run = tmp_path / "run"
    shutil.copytree(tiny_study.workdir, run, symlinks=True)  # a finished run: files and mtimes
    clean = {
        p: _content(tiny_study.workdir / p)
        for p in (name, reader)
        if Path(p).suffix in (".nc", ".json")  # the report's HTML is checked elsewhere
    }
    _damage(run / name, how)
    (run / reader).unlink()

    failed = wf.run(run, target, check=False)
    output = failed.stdout + failed.stderr
    assert failed.returncode != 0, output
    lines = [line for line in output.splitlines() if line.startswith(f"ERROR: {name}: ")]
    assert lines, f"no one-line refusal naming {name}:\n{output}"
    assert "delete this file and rerun snakemake" in lines[0]
    assert "Traceback" not in output, output
    assert not (run / reader).exists()

    (run / name).unlink()  # what the message says
    wf.run(run, target)
    for path, expected in clean.items():
        _assert_same(_content(run / path), expected)
