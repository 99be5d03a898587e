"""Stage `design` of config/test.yaml end to end through Snakemake (the session's tiny study;
its CF-1.8 check is in test_cf_conventions.py): its files, the front's content checked with
direct solver calls, the random-dominance acceptance check on the stage's own file and reruns
limited to what changed."""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from ipmc.physics.geometry import Wing
from ipmc.physics.nonlinear_air import large_amplitude_performance
from ipmc.physics.validity import strip_validity
from ipmc.physics.wing import performance
from ipmc.study.adapters import nominal_model, performance_options
from ipmc.study.config import check_config, sha256_of
from ipmc.study.config.design_search import design_chunks, design_part, design_spec
from ipmc.study.io import load_netcdf, open_netcdf
from ipmc.study.provenance import TIMESTAMP_ATTRS
from tests.fixtures.tiny_config import tiny_config

pytestmark = pytest.mark.slow
REPO = Path(__file__).resolve().parents[2]
CONFIG = check_config(
    tiny_config(),
    REPO / "workflow/schemas/config.schema.yaml",
)
SPEC = design_spec(CONFIG)
# the same box with the wing's motion in vacuo (model.coupling none, the seed's one-way
# procedure): with the two-way coupling in air no design of the tiny box is self-propelled and
# lifts (the tiny study's self-propelled front is empty), in vacuo ~0.1 % of it is, so the
# front's structural checks run on the strip screening of this config
VACUO_RAW = tiny_config()
VACUO_RAW["model"]["coupling"] = "none"
VACUO_SPEC = design_spec(check_config(VACUO_RAW, REPO / "workflow/schemas/config.schema.yaml"))
FILES = ("front.nc", "sample.nc", "lowest_voltage.nc", "candidates.nc")
VARIABLES = ("length", "width", "thickness", "clamp_length", "voltage", "pitch", "speed")


def _load(path: Path) -> xr.Dataset:
    return load_netcdf(path)  # verified: checksums and the content hash


def _without_time_stamps(ds: xr.Dataset) -> xr.Dataset:
    for key in (*TIMESTAMP_ATTRS, "source"):  # `source`: the git commit, which may move
        ds.attrs.pop(key, None)
    return ds


def _solver(values: dict, spec: dict = SPEC) -> dict:
    """ipmc.physics.wing.performance called directly (values SI, pitch in degrees) with the
    model of ``spec`` (its coupling: in air or in vacuo)."""
    material, aero = nominal_model(spec["model"])
    geometry = {k: values[k] for k in VARIABLES[:4]}
    perf = performance(
        Wing(**geometry),
        material,
        pitch=np.radians(values["pitch"]),
        speed=values["speed"],
        voltage=values["voltage"],
        method=spec["method"],
        aero=aero,
        n_phase=spec["model"]["n_phase"],
        n_strips=spec["model"]["n_strips"],
        n_modes=spec["model"]["n_modes"],
        # the config's motion and its balance settings, through the stage's adapter
        coupling=performance_options(spec["model"])["coupling"],
        balance=performance_options(spec["model"])["balance"],
    )
    # the physics' verdict on the strip theory's validity (the search excludes points outside)
    inside = strip_validity(
        Wing(**geometry),
        frequency=perf.frequency,
        speed=values["speed"],
        tip_deflection=perf.tip_deflection,
        method=spec["method"],
    ).valid
    out = {
        "net_lift_pair": np.array(perf.net_lift_pair, dtype=float),
        "power_pair": 2.0 * perf.power,
        "thrust": np.array(perf.thrust, dtype=float),
        "flapping_angle": np.degrees(perf.flapping_angle),
        "inside": inside & perf.coupling_converged,
    }
    if spec.get("structure") == "large_amplitude":
        _large_amplitude(values, spec, perf, out, material, aero)
    return out


def _large_amplitude(values, spec, perf, out, material, aero) -> None:
    """The stated rule (docs/model.md sec. 9.7) with direct physics calls: a point inside the
    domain whose linear flapping angle exceeds the small-slope threshold takes the fast
    model's outputs (started, as the search starts it, from the coupled solve), beyond the
    reach it is no candidate; the domain is judged on the motion reported."""
    limits = spec["structure_limits"]
    above = out["inside"] & (out["flapping_angle"] > limits["small_slope_deg"])
    redo = np.flatnonzero(above & (out["flapping_angle"] <= limits["fast_limit_deg"]))
    out["inside"] = out["inside"] & ~above
    if not redo.size:
        return
    geometry = {k: np.broadcast_to(values[k], perf.lift.shape)[redo] for k in VARIABLES[:4]}
    fast = large_amplitude_performance(
        Wing(**geometry),
        material,
        pitch=np.radians(values["pitch"][redo]),
        speed=values["speed"][redo],
        voltage=values["voltage"][redo],
        aero=aero,
        n_phase=spec["model"]["n_phase"],
        n_modes=spec["model"]["n_modes"],
        settings=performance_options(spec["model"])["balance"],
        start=perf.tip_deflection[redo],
        start_share=(perf.power_structural / perf.power_actuator)[redo],
        coupling=performance_options(spec["model"])["coupling"],
    )
    out["net_lift_pair"][redo] = fast["net_lift_pair"]
    out["power_pair"][redo] = 2.0 * fast["power"]
    out["thrust"][redo] = fast["thrust"]
    out["flapping_angle"][redo] = np.degrees(fast["flapping_angle"])
    ok = fast["converged"]
    valid = strip_validity(
        Wing(**{k: v[ok] for k, v in geometry.items()}),
        frequency=fast["frequency"][ok],
        speed=values["speed"][redo][ok],
        tip_deflection=fast["tip_deflection"][ok],
        method=spec["method"],
    ).valid
    out["inside"][redo[ok]] = valid


@pytest.fixture(scope="module")
def design(tiny_study) -> Path:
    return tiny_study.workdir / "results" / "design"


@pytest.fixture(scope="module")
def front(design) -> xr.Dataset:
    return _load(design / "front.nc")


@pytest.fixture(scope="module")
def vacuo_front(wf, tmp_path_factory) -> xr.Dataset:
    """The strip screening front of the tiny box in vacuo: only the design rules that make
    strip_front.nc (sample, chunks, merge, polish, front), no UVLM job."""
    workdir = tmp_path_factory.mktemp("design_vacuo")
    configfile = workdir / "vacuo.yaml"
    configfile.write_text(yaml.safe_dump(VACUO_RAW, sort_keys=False))
    wf.run(workdir, "results/design/strip_front.nc", configfile=configfile)
    front = _load(workdir / "results/design/strip_front.nc")
    assert front.attrs["config_sha256"] == sha256_of(design_part(VACUO_SPEC, "front"))
    return front


def test_every_file_and_log_of_the_stage_exists(tiny_study, design):
    for name in FILES:
        assert (design / name).is_file(), name
    assert len(list((design / "shards").glob("*.nc"))) == design_chunks(SPEC) == 2
    assert (design / "uvlm.nc").is_file() and len(list((design / "uvlm").glob("*.nc"))) == 5
    assert sorted(p.name for p in (design / "fronts").glob("*.nc")) == [
        "self_propelled.nc",
        "towed.nc",
    ]
    logs = tiny_study.workdir / "results" / "logs"
    for chunk in range(design_chunks(SPEC)):
        assert "points solved in" in (logs / f"design_chunk/design_{chunk}.log").read_text()
    for front in ("self_propelled", "towed"):
        assert "designs from" in (logs / f"design_polish/design_{front}.log").read_text()
    assert not list(design.rglob(".*.tmp"))  # atomic writes left no temporary behind


def _objectives(ds: xr.Dataset, rows) -> np.ndarray:
    """Minimisation form (-net lift, power) of the designs ``rows``."""
    return np.stack([-ds["net_lift_pair"].values[rows], ds["power_pair"].values[rows]], axis=1)


def test_no_front_design_is_dominated_by_another(vacuo_front):
    front = vacuo_front
    for i in range(2):
        F = _objectives(front, front["design_front"].values == i)
        assert len(F) >= 5
        for k in range(len(F)):  # brute force: weak dominance by any other front design
            others = np.delete(F, k, axis=0)
            assert not np.any(np.all(others <= F[k], axis=1)), (i, k)


def test_every_constraint_holds_at_every_front_design(front):
    direct = _solver({k: front[k].values for k in VARIABLES})  # re-evaluated, not read back
    limit = SPEC["constraints"]["max_flapping_angle"]
    main = front["design_front"].values == 0
    assert np.all(direct["thrust"][main] >= 0.0)
    assert np.all(direct["net_lift_pair"] > 0.0)
    assert np.all(direct["flapping_angle"] <= limit)
    assert np.all(direct["inside"])  # no front design lies outside the strip theory's domain
    for name in ("net_lift_pair", "power_pair", "thrust"):
        # the file holds the solver's float64 outputs of its float64 operating points
        np.testing.assert_allclose(front[name].values, direct[name], rtol=1e-12, err_msg=name)
    assert np.all(front["valid"].values == 1) and np.all(front["lifts"].values == 1)
    assert np.all(front["self_propelled"].values[main] == 1)
    box = {k: (SPEC["bounds"][k]["min"], SPEC["bounds"][k]["max"]) for k in VARIABLES}
    for k, (lo, hi) in box.items():
        assert np.all((front[k].values >= lo) & (front[k].values <= hi)), k


def test_flags_of_the_front_and_its_picks(front):
    names = front["variable_name"].values.astype(str).tolist()
    u = front["u"].values
    for j, name in enumerate(names):
        lo, hi = SPEC["bounds"][name]["min"], SPEC["bounds"][name]["max"]
        np.testing.assert_allclose(lo + u[:, j] * (hi - lo), front[name].values, rtol=1e-12)
    at = front["at_bound"].values
    tol = front.attrs["bound_tol"]
    np.testing.assert_array_equal(at == -1, u <= tol)
    np.testing.assert_array_equal(at == 1, u >= 1 - tol)
    np.testing.assert_array_equal(front["negative_power"].values, front["power_pair"].values < 0)
    picks = front["pick_design"].values
    bounds = front["pick_bounds"].values.astype(str)
    for f in range(2):
        for p in range(picks.shape[1]):
            d = picks[f, p]
            if d < 0:
                assert bounds[f, p].startswith("none"), bounds[f, p]
                continue
            assert front["design_front"].values[d] == f
            flagged = [n for j, n in enumerate(names) if at[d, j]]
            assert all(n in bounds[f, p] for n in flagged) and (flagged or bounds[f, p] == "none")


def _random_feasible(spec: dict) -> tuple[dict, np.ndarray]:
    """Designs drawn uniformly in the config's box with numpy (not the search's sample, seed or
    design kind), evaluated with the solver directly, and which of them are feasible."""
    rng = np.random.default_rng(2024)
    n = 1 << 16
    values = {
        k: rng.uniform(spec["bounds"][k]["min"], spec["bounds"][k]["max"], n) for k in VARIABLES
    }
    out = _solver(values, spec)
    limit = spec["constraints"]["max_flapping_angle"]
    feasible = (out["thrust"] >= 0) & (out["net_lift_pair"] > 0) & (out["flapping_angle"] <= limit)
    feasible &= out["inside"]  # a design outside the strip theory's domain is no candidate
    return out, feasible


def test_the_tiny_studys_empty_front_matches_a_random_sample_with_no_feasible_design(front):
    """In air (the tiny study's coupling) the self-propelled front is empty: no design of the
    box is self-propelled and lifts. Not vacuous: the front is empty and the solver, called
    directly on 2^16 uniform draws of the box, finds no feasible design either (one would
    fail this test and say the search missed it)."""
    assert not np.any(front["design_front"].values == 0)
    _, feasible = _random_feasible(SPEC)
    assert feasible.sum() == 0, f"{feasible.sum()} random feasible designs, the front has none"


def test_no_random_feasible_design_dominates_the_front_by_more_than_one_percent(vacuo_front):
    """The search's acceptance check on the stage's file (the box in vacuo): no feasible design
    drawn uniformly in the config's box with numpy, evaluated with the solver directly,
    dominates a front design by more than 1 % in both objectives."""
    front = vacuo_front
    out, feasible = _random_feasible(VACUO_SPEC)
    assert feasible.sum() >= 30  # not vacuous (~0.1 % of this box is feasible in vacuo)
    P = np.stack([-out["net_lift_pair"], out["power_pair"]], axis=1)[feasible]
    F = _objectives(front, front["design_front"].values == 0)
    limit_F = F - 0.01 * np.abs(F)  # beaten by more than 1 % in both objectives
    beaten = np.all(P[:, None, :] < limit_F[None, :, :], axis=-1)
    assert not beaten.any(), f"{beaten.any(axis=1).sum()} random designs dominate by > 1 %"


def test_files_record_the_spec_they_were_computed_from(design):
    for name, part in (
        ("front.nc", "front"),
        ("sample.nc", "sample"),
        ("candidates.nc", "sample"),
        ("lowest_voltage.nc", "lowest_voltage"),
    ):
        with open_netcdf(design / name) as ds:
            assert ds.attrs["config_sha256"] == sha256_of(design_part(SPEC, part)), name
            assert "snakemake" in ds.attrs["history"] and ds.attrs["Conventions"] == "CF-1.8"


def _planned(wf, workdir: Path, configfile: Path | tuple[Path, ...]) -> dict[str, int]:
    proc = wf.run(workdir, "-n", *(f"results/design/{n}" for n in FILES[:3]), configfile=configfile)
    return {k: int(v) for k, v in re.findall(r"^(design_\w+)\s+(\d+)$", proc.stdout, re.M)}


def test_a_rerun_does_only_what_a_change_needs(wf, tiny_study, tmp_path):
    assert _planned(wf, tiny_study.workdir, wf.TEST_CONFIGS) == {}  # nothing to do
    config = wf.tiny_config()
    config["design"]["robustness"]["n_samples"] = 64
    changed = tmp_path / "robust.yaml"
    changed.write_text(yaml.safe_dump(config, sort_keys=False))
    # front.nc adds the verified UVLM-level front to strip_front.nc, and the picks' UVLM
    # recheck reads strip_front.nc: both follow a change of the strip front; the search's own
    # UVLM jobs (design_mf_*) do not
    after_front = {"design_front": 1, "design_uvlm": 5, "design_uvlm_merge": 1,
                   "design_front_verified": 1}  # fmt: skip
    assert _planned(wf, tiny_study.workdir, changed) == after_front
    config["design"]["polish"]["rounds"] = 1
    changed.write_text(yaml.safe_dump(config, sort_keys=False))
    assert _planned(wf, tiny_study.workdir, changed) == {"design_polish": 2, **after_front}


def test_the_tiny_studys_report_shows_the_section(tiny_study):
    html = (tiny_study.workdir / "results" / "report" / "index.html").read_text()
    start = html.index('id="design"')
    body = html[start : html.index("<section", start + 1)]
    # not left out by a failure ("left out" alone also ends the UVLM search's domain sentence)
    assert "Beyond the three species" in body and "left out: this section failed" not in body
    # the tiny study's self-propelled front is empty in air (the coupled motion): the section
    # says nothing flies; tests/unit/test_report_design.py covers a non-empty front's wording
    assert not np.any(_load(tiny_study.workdir / "results/design/front.nc")["design_front"] == 0)
    assert "No design of the box is self-propelled, lifts and stays within validity." in body
    assert "Most net lift on the self-propelled front" not in body
    assert "picks rechecked by direct UVLM runs" in body and 'id="design-uvlm"' in body
    # the verified (UVLM-level) front is empty too: the closest design is named
    assert "No design verified by direct UVLM runs flies on its own thrust" in body
    assert 'id="design-picks"' in body and 'id="fig-design-front"' in body
    # the verified front's figure: with nothing verified, the closest design's direct run
    assert 'id="fig-design-verified"' in body and "the cross is the closest design" in body


def test_a_damaged_uvlm_pick_file_is_named_then_rebuilt_identical(wf, tiny_study, tmp_path):
    """Bytes flipped in one pick's UVLM file (size and mtime kept), the merged file deleted,
    rerun: the merge refuses in one line naming the file; delete it as the line says and rerun:
    that pick's UVLM job reruns and both files equal the clean run's."""
    name, merged = "results/design/uvlm/least_power.nc", "results/design/uvlm.nc"
    run = tmp_path / "run"
    shutil.copytree(tiny_study.workdir, run, symlinks=True)  # a finished run: files and mtimes
    clean = {p: _without_time_stamps(_load(tiny_study.workdir / p)) for p in (name, merged)}
    path = run / name
    data, stat = bytearray(path.read_bytes()), path.stat()
    rng = np.random.default_rng(4244)
    for offset in rng.choice(len(data), 16, replace=False):  # bit rot all over the file
        data[offset] ^= int(rng.integers(1, 256))
    path.write_bytes(bytes(data))
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))
    (run / merged).unlink()

    failed = wf.run(run, merged, check=False)
    output = failed.stdout + failed.stderr
    assert failed.returncode != 0, output
    lines = [line for line in output.splitlines() if line.startswith(f"ERROR: {name}: ")]
    assert lines and "delete this file and rerun snakemake" in lines[0], output
    assert "Traceback" not in output and not (run / merged).exists(), output

    path.unlink()  # what the message says
    wf.run(run, merged)
    for rel, expected in clean.items():
        xr.testing.assert_identical(_without_time_stamps(_load(run / rel)), expected)
