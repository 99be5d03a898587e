"""Stage `design` (ipmc.stages.design_search) run in process on a small spec: the fan-out
composes to the library's one-process search, the files hold what the solver gives (checked with
direct calls of ipmc.physics.wing.performance, not the search's evaluation), stale or missing
shards are refused, and the picks, flags and lowest voltages hold on the files' own numbers."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from threadpoolctl import threadpool_limits

from ipmc.analysis.design_search.search import FRONTS, run_search
from ipmc.analysis.design_search.space import sample_unit
from ipmc.physics.geometry import Wing
from ipmc.physics.validity import strip_validity
from ipmc.physics.wing import performance
from ipmc.seed import SPECIES
from ipmc.stages import design_search as stage
from ipmc.study.adapters import nominal_model
from ipmc.study.config import check_config, sha256_of
from ipmc.study.config.design_search import design_chunks, design_part, design_spec
from ipmc.study.formats import design_search as design_format
from ipmc.study.io import load_netcdf
from tests.fixtures.tiny_config import tiny_config

REPO = Path(__file__).resolve().parents[2]
CONFIG = tiny_config()
CONFIG["design"]["sample"].update(n_geometries=128, n_conditions=16, chunk_size=512)  # 4 jobs
CONFIG["design"]["polish"].update(rounds=1, refine_rounds=4, converge_rounds=6, max_centers=8)
CONFIG["design"]["robustness"]["n_samples"] = 16
CONFIG["design"]["bounds"]["clamp_length"] = {"min": 0.0, "max": 0.0}  # fixed, as by default
# the stage's machinery on a front that is not empty: the motion in vacuo (in air, docs/model.md
# sec. 3.8, no design of the test box is self-propelled)
CONFIG["model"]["coupling"] = "none"
# the machinery against direct calls of the linear solver; the large-amplitude re-evaluation
# is checked against its own model in tests/unit/test_design_search_space.py
CONFIG["design"]["structure"] = "linear"
SPEC = design_spec(check_config(CONFIG, REPO / "workflow/schemas/config.schema.yaml"))


def _load(path) -> xr.Dataset:
    return load_netcdf(path)  # verified: checksums and the content hash


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """Every job of the stage on SPEC, in dependency order, in one folder."""
    out = tmp_path_factory.mktemp("design")
    sample = design_part(SPEC, "sample")
    shards = [out / f"shards/{k}.nc" for k in range(design_chunks(SPEC))]
    for k, path in enumerate(shards):
        stage.run_design_chunk(sample, k, path)
    stage.run_design_merge(shards, sample, out / "candidates.nc")
    stage.run_design_sample(shards, sample, out / "sample.nc")
    for name in FRONTS:
        stage.run_design_polish(
            out / "candidates.nc", design_part(SPEC, "polish"), name, out / f"{name}.nc"
        )
    paths = {name: out / f"{name}.nc" for name in FRONTS}
    stage.run_design_front(paths, design_part(SPEC, "front"), out / "front.nc")
    stage.run_design_lowest_voltage(design_part(SPEC, "lowest_voltage"), out / "lv.nc")
    return out, shards


def _physics(values: dict) -> dict:
    """The solver called directly (ipmc.physics), values [SI, pitch in degrees]."""
    material, aero = nominal_model(SPEC["model"])
    wing = Wing(
        length=values["length"],
        width=values["width"],
        thickness=values["thickness"],
        clamp_length=values["clamp_length"],
    )
    perf = performance(
        wing,
        material,
        pitch=np.radians(values["pitch"]),
        speed=values["speed"],
        voltage=values["voltage"],
        method=SPEC["method"],
        aero=aero,
        n_phase=SPEC["model"]["n_phase"],
        n_strips=SPEC["model"]["n_strips"],
        n_modes=SPEC["model"]["n_modes"],
        coupling=SPEC["model"]["coupling"],
    )
    # the search has no numbers outside the strip theory's validity domain (the physics'
    # verdict, tested against its closed forms in test_validity.py)
    inside = strip_validity(
        wing,
        frequency=perf.frequency,
        speed=values["speed"],
        tip_deflection=perf.tip_deflection,
        method=SPEC["method"],
    ).valid
    keep = np.where(inside, 1.0, np.nan)
    return {
        "net_lift_pair": perf.net_lift_pair * keep,
        "power_pair": 2 * perf.power * keep,
        "thrust": perf.thrust * keep,
        "flapping_angle": np.degrees(perf.flapping_angle) * keep,
    }


def _reference(space, n_chunks):
    return run_search(
        space,
        n_geometries=SPEC["sample"]["n_geometries"],
        n_conditions=SPEC["sample"]["n_conditions"],
        seed=SPEC["seed"],
        kind=SPEC["sample"]["design"],
        constraints=stage.constraints_of(SPEC),
        objectives=stage.objectives_of(SPEC),
        n_chunks=n_chunks,
        **stage.polish_options(SPEC),
    )


def test_the_fan_out_gives_the_fronts_of_the_one_process_search(run):
    out, shards = run
    space = stage.space_of(SPEC)
    with threadpool_limits(limits=1):  # as the jobs run: BLAS sums in one fixed order
        reference = _reference(space, len(shards))
    front = _load(out / "front.nc")
    for i, name in enumerate(FRONTS):
        mine = front["u"].values[front["design_front"].values == i]
        assert len(mine) >= 2, name
        np.testing.assert_array_equal(mine, reference.u[name])  # bit for bit
    assert front.attrs["n_points"] == 128 * 16
    assert {k: int(front.attrs[k]) for k in reference.counts} == reference.counts


def test_the_sample_cube_holds_the_solvers_outputs(run):
    out, _ = run
    sample = _load(out / "sample.nc")
    assert sample["net_lift_pair"].dtype == np.float32 and sample.sizes == {
        "geometry": 128,
        "condition": 16,
    }
    space = stage.space_of(SPEC)
    u_g, u_c = sample_unit(space, 128, 16, kind="sobol", seed=SPEC["seed"])
    rng = np.random.default_rng(0)
    g, c = rng.integers(0, 128, 40), rng.integers(0, 16, 40)
    u = np.concatenate([u_g[g], u_c[g, c]], axis=1)
    values = space.from_unit(u)
    values["pitch"] = np.degrees(values["pitch"])
    direct = _physics(values)
    for name, value in direct.items():
        stored = sample[name].values[g, c]
        # float32 storage: 2^-24 relative rounding; an absolute floor for values near 0
        np.testing.assert_allclose(stored, value, rtol=2e-7, atol=1e-12, err_msg=name)
    np.testing.assert_array_equal(sample["voltage"].values[g, c], values["voltage"].astype("f4"))
    np.testing.assert_array_equal(sample["length"].values[g], values["length"])
    bits = sample["feasibility"].values
    limit = SPEC["constraints"]["max_flapping_angle"]
    expected = (
        1 * (sample["thrust"].values >= 0)
        + 2 * (sample["net_lift_pair"].values > 0)
        + 4 * (sample["flapping_angle"].values <= limit)
    )
    np.testing.assert_array_equal(bits, expected)
    assert int((bits == 7).sum()) == sample.attrs["n_feasible"]
    assert int((bits & 6 == 6).sum()) == sample.attrs["n_feasible_towed"]


def test_front_designs_satisfy_their_constraints_and_picks_are_the_best(run):
    out, _ = run
    front = _load(out / "front.nc")
    values = {n: front[n].values for n in SPEC["bounds"]}
    direct = _physics(values)
    limit = SPEC["constraints"]["max_flapping_angle"]
    main = front["design_front"].values == 0
    assert np.all(direct["thrust"][main] >= 0) and np.all(direct["net_lift_pair"] > 0)
    assert np.all(direct["flapping_angle"] <= limit)
    np.testing.assert_allclose(front["net_lift_pair"], direct["net_lift_pair"], rtol=1e-12)
    lift, power = front["net_lift_pair"].values, front["power_pair"].values
    picks = dict(
        zip(front["pick_name"].values.astype(str), front["pick_design"].values[0], strict=True)
    )
    assert picks["most_net_lift"] == np.flatnonzero(main)[np.argmax(lift[main])]
    assert picks["least_power"] == np.flatnonzero(main)[np.argmin(power[main])]
    per = np.where(main & (power > 0), lift / np.where(power > 0, power, 1), -np.inf)
    assert picks["best_lift_per_power"] == np.argmax(per)
    v = np.where(main, front["voltage"].values, np.inf)
    assert v[picks["lowest_voltage"]] == v.min()
    towed = dict(
        zip(front["pick_name"].values.astype(str), front["pick_design"].values[1], strict=True)
    )
    assert towed["most_robust"] == -1  # no robustness on the towed front
    assert all(front["design_front"].values[d] == 1 for d in towed.values() if d >= 0)


def test_flags_and_robustness_on_the_front(run):
    out, _ = run
    front = _load(out / "front.nc")
    u = front["u"].values
    tol = front.attrs["bound_tol"]
    expected = np.where(u <= tol, -1, np.where(u >= 1 - tol, 1, 0))
    np.testing.assert_array_equal(front["at_bound"].values, expected)
    np.testing.assert_array_equal(front["negative_power"], front["power_pair"].values < 0)
    assert not front["outside_validity"].values.any()
    limit = SPEC["constraints"]["max_flapping_angle"]
    near = front["flapping_angle"].values >= limit * (1 - 1e-3)
    np.testing.assert_array_equal(front["at_validity_limit"].values, near)
    main = front["design_front"].values == 0
    p, lo, hi = (front[k].values for k in ("p_success", "p_success_lower", "p_success_upper"))
    assert np.all((lo[main] <= p[main]) & (p[main] <= hi[main]) & (0 <= lo[main]) & (hi[main] <= 1))
    assert np.isnan(p[~main]).all() and np.isnan(front["net_lift_pair_stats"].values[~main]).all()
    assert front["n_draws_valid"].values[main].max() <= SPEC["robustness"]["n_samples"]
    names = front["front_name"].values.astype(str).tolist()
    assert names == list(FRONTS)
    assert front.attrs["n_designs_self_propelled"] == main.sum()


def test_the_species_sit_at_their_own_operating_points(run):
    out, _ = run
    front = _load(out / "front.nc")
    names = front["species_name"].values.astype(str).tolist()
    assert names == SPEC["species"]
    op = SPEC["operating_point"]
    for i, name in enumerate(names):
        wing = SPECIES[name]
        values = {
            "length": wing.length,
            "width": wing.width,
            "thickness": wing.thickness,
            "clamp_length": wing.clamp_length,
            "voltage": op["voltage"],
            "pitch": op["pitch"],
            "speed": op["speed"][name],
        }
        direct = _physics(values)
        for key, value in direct.items():
            assert float(front[f"species_{key}"][i]) == pytest.approx(float(value), rel=1e-12)
        assert int(front["species_self_propelled"][i]) == int(direct["thrust"] >= 0)


def test_lowest_voltage_is_feasible_and_just_below_it_nothing_is(run):
    out, _ = run
    lv = _load(out / "lv.nc")
    labels = lv["geometry_label"].values.astype(str)
    assert list(labels[-len(SPEC["species"]) :]) == SPEC["species"]
    bounds = SPEC["bounds"]
    n = SPEC["lowest_voltage"]
    pitch = np.linspace(bounds["pitch"]["min"], bounds["pitch"]["max"], n["n_pitch"])
    speed = np.linspace(bounds["speed"]["min"], bounds["speed"]["max"], n["n_speed"])
    checked = 0
    for i in np.flatnonzero(lv["found"].values == 1):
        geometry = {k: float(lv[k][i]) for k in ("length", "width", "thickness", "clamp_length")}
        at = _physics(
            {**geometry, "voltage": float(lv["lowest_voltage"][i]), "pitch": float(lv["pitch"][i])}
            | {"speed": float(lv["speed"][i])}
        )
        assert at["net_lift_pair"] >= 0 and at["thrust"] >= 0
        if lv["at_lower_bound"].values[i]:
            continue
        below = float(lv["lowest_voltage"][i]) - lv.attrs["voltage_resolution"]
        grid = _physics(
            {**geometry, "voltage": below, "pitch": pitch[:, None], "speed": speed[None, :]}
        )
        assert not np.any((grid["net_lift_pair"] >= 0) & (grid["thrust"] >= 0)), i
        checked += 1
    assert checked >= 1


def test_shards_of_another_config_or_missing_ones_are_refused(run, tmp_path):
    _, shards = run
    other = copy.deepcopy(design_part(SPEC, "sample"))
    other["seed"] += 1
    with pytest.raises(ValueError, match="another configuration"):
        stage.run_design_merge(shards, other, tmp_path / "c.nc")
    with pytest.raises(ValueError, match="shards are missing"):
        stage.run_design_merge(shards[:-1], design_part(SPEC, "sample"), tmp_path / "c.nc")
    with pytest.raises(ValueError, match="shards are missing or overlap"):
        stage.run_design_sample(shards[1:], design_part(SPEC, "sample"), tmp_path / "s.nc")
    with pytest.raises(ValueError, match=r"chunk must be in \[0, 3\]"):
        stage.run_design_chunk(design_part(SPEC, "sample"), 4, tmp_path / "x.nc")
    assert not list(tmp_path.iterdir())  # nothing written


def test_files_carry_their_spec_and_provenance(run):
    out, _ = run
    front = _load(out / "front.nc")
    assert front.attrs["config_sha256"] == sha256_of(design_part(SPEC, "front"))
    assert front.attrs["Conventions"] == "CF-1.8" and front.attrs["seed"] == SPEC["seed"]
    assert front.attrs["robustness_seed"] == SPEC["seed"] + 4
    limit = SPEC["constraints"]["max_flapping_angle"]
    assert math.isclose(front.attrs["max_flapping_angle_deg"], limit)
    assert "thrust >= 0" in front.attrs["constraints_self_propelled"]
    assert "thrust" not in front.attrs["constraints_towed"]
    # the names the report reads (ipmc.report.reader.DESIGN_VAR / DESIGN_ATTR) are all written
    assert {*design_format.FRONT_NAMES, "design"} == set(front.variables)
    assert set(design_format.FRONT_ATTRS) <= set(front.attrs)
    with pytest.raises(ValueError, match="another configuration"):
        other = copy.deepcopy(design_part(SPEC, "polish"))
        other["polish"]["rounds"] = 2
        stage.run_design_front(
            {name: out / f"{name}.nc" for name in FRONTS},
            {**design_part(SPEC, "front"), "polish": other["polish"]},
            out / "never.nc",
        )
    assert not (out / "never.nc").exists()


def test_a_box_without_a_self_propelled_design_gives_an_empty_main_front(tmp_path):
    """At 0.5-0.6 V no design of this sample both lifts and propels itself (n_feasible == 0,
    asserted): the main front is empty, its picks are -1, and front.nc keeps every variable
    (the robustness all NaN, not missing)."""
    config = copy.deepcopy(CONFIG)
    config["design"]["bounds"]["voltage"] = {"min": 0.5, "max": 0.6}
    config["design"]["sample"].update(n_geometries=16, n_conditions=8, chunk_size=64)
    spec = design_spec(check_config(config, REPO / "workflow/schemas/config.schema.yaml"))
    shards = [tmp_path / f"{k}.nc" for k in range(design_chunks(spec))]
    for k, path in enumerate(shards):
        stage.run_design_chunk(design_part(spec, "sample"), k, path)
    stage.run_design_merge(shards, design_part(spec, "sample"), tmp_path / "c.nc")
    for name in FRONTS:
        part = design_part(spec, "polish")
        stage.run_design_polish(tmp_path / "c.nc", part, name, tmp_path / f"{name}.nc")
    paths = {name: tmp_path / f"{name}.nc" for name in FRONTS}
    ds = stage.run_design_front(paths, design_part(spec, "front"), tmp_path / "front.nc")
    assert ds.attrs["n_feasible"] == 0 and ds.attrs["n_designs_self_propelled"] == 0
    assert ds.attrs["n_designs_towed"] > 0
    assert (ds["pick_design"].values[0] == -1).all()
    assert np.isnan(ds["p_success"].values).all() and ds.sizes["statistic"] == 6


COARSE_UVLM = {"enabled": True, "n_chordwise": 1, "n_spanwise": 2, "steps_per_cycle": 16}


def _direct_uvlm(values: dict, **extra):
    """ipmc.physics.uvlm called directly at a design's geometry and operating point (``values``:
    the front's variables, pitch in deg), with COARSE_UVLM's discretisation and one cycle."""
    from ipmc.physics.uvlm import uvlm_performance

    material, aero = nominal_model(SPEC["model"])
    return uvlm_performance(
        Wing(**{k: values[k] for k in ("length", "width", "thickness", "clamp_length")}),
        material,
        pitch=np.radians(values["pitch"]),
        speed=values["speed"],
        voltage=values["voltage"],
        kinematics="rigid",  # the section75 method of the default config
        aero=aero,
        n_chordwise=1,
        n_spanwise=2,
        steps_per_cycle=16,
        n_cycles=1,
        n_modes=SPEC["model"]["n_modes"],
        coupling=SPEC["model"]["coupling"],
        **extra,
    )


def test_the_uvlm_recheck_runs_the_picked_design_at_its_operating_point(run, tmp_path):
    """The stored UVLM values are those of ipmc.physics.uvlm called directly at the pick's
    operating point read from front.nc (netCDF4, not the stage's reader); the strip values are
    front.nc's own; the merge keeps the order of PICKS and refuses another config's file."""
    import netCDF4

    from ipmc.stages import design_search_uvlm

    out, _ = run
    spec = {**design_part(SPEC, "uvlm"), "uvlm": {**COARSE_UVLM, "n_cycles": 1}}
    paths = []
    for pick in ("least_power", "most_net_lift"):
        paths.append(tmp_path / f"{pick}.nc")
        design_search_uvlm.run_design_uvlm(out / "front.nc", pick, spec, paths[-1])
    merged = design_search_uvlm.run_design_uvlm_merge(paths, spec, tmp_path / "uvlm.nc")
    ds = _load(merged)
    assert ds["pick_name"].values.astype(str).tolist() == ["most_net_lift", "least_power"]
    with netCDF4.Dataset(out / "front.nc") as nc:
        picks = [str(p) for p in netCDF4.chartostring(nc["pick_name"][:])]
        row = int(nc["pick_design"][0, picks.index("most_net_lift")])
        names = ("length", "width", "thickness", "clamp_length", "voltage", "pitch", "speed")
        v = {k: float(nc[k][row]) for k in (*names, "lift", "power_pair", "attached_fraction")}
    assert int(ds["design_index"].values[0]) == row
    direct = _direct_uvlm(v)
    # same inputs, same single-threaded solver: equal to round-off
    np.testing.assert_allclose(ds["uvlm_lift"].values[0], direct.lift, rtol=1e-10)
    np.testing.assert_allclose(ds["uvlm_power_pair"].values[0], 2 * direct.power, rtol=1e-10)
    np.testing.assert_allclose(ds["uvlm_thrust"].values[0], direct.thrust, rtol=1e-10)
    assert ds["strip_lift"].values[0] == v["lift"]
    assert ds["ratio_power_pair"].values[0] == ds["uvlm_power_pair"].values[0] / v["power_pair"]
    assert ds["strip_separated"].values[0] == int(v["attached_fraction"] < 1)
    other = {**spec, "uvlm": {**spec["uvlm"], "n_cycles": 2}}
    with pytest.raises(ValueError, match="another configuration"):
        design_search_uvlm.run_design_uvlm_merge(paths, other, tmp_path / "never.nc")


def test_a_large_amplitude_pick_flies_at_the_fast_models_motion(run, tmp_path):
    """A pick the design stage re-evaluated with the fast large-amplitude model (front.nc's
    ``structure`` 1) is rechecked by the UVLM at that model's frequency and tip deflection
    (``uvlm_performance(..., motion=...)``), not at the linear beam's own motion: the stage's
    file equals the direct call with that motion, and differs from the linear pick's run."""
    from ipmc.stages import design_search_uvlm
    from ipmc.study.io import write_netcdf

    out, _ = run
    front = _load(out / "front.nc")
    assert "structure" in front  # the default config searches with structure large_amplitude
    fronts = front["front_name"].values.astype(str).tolist()
    picks = front["pick_name"].values.astype(str).tolist()
    row = int(
        front["pick_design"].values[fronts.index("self_propelled"), picks.index("most_net_lift")]
    )
    assert row >= 0
    # the pick as the fast model would leave it: flagged 1, a larger and slower flap
    frequency = 0.97 * float(front["frequency"].values[row])
    tip = 1.25 * float(front["tip_deflection"].values[row])
    changed = front.copy(deep=True)
    changed["structure"].values[row] = 1
    changed["frequency"].values[row] = frequency
    changed["tip_deflection"].values[row] = tip
    write_netcdf(changed, tmp_path / "front.nc")
    spec = {**design_part(SPEC, "uvlm"), "uvlm": {**COARSE_UVLM, "n_cycles": 1}}
    large = _load(
        design_search_uvlm.run_design_uvlm(
            tmp_path / "front.nc", "most_net_lift", spec, tmp_path / "large.nc"
        )
    )
    linear = _load(
        design_search_uvlm.run_design_uvlm(
            out / "front.nc", "most_net_lift", spec, tmp_path / "linear.nc"
        )
    )
    names = ("length", "width", "thickness", "clamp_length", "voltage", "pitch", "speed")
    direct = _direct_uvlm({k: float(front[k].values[row]) for k in names}, motion=(frequency, tip))
    # same inputs, same single-threaded solver: equal to round-off
    np.testing.assert_allclose(large["uvlm_lift"].values[0], direct.lift, rtol=1e-10)
    np.testing.assert_allclose(large["uvlm_thrust"].values[0], direct.thrust, rtol=1e-10)
    np.testing.assert_allclose(large["uvlm_power_pair"].values[0], 2 * direct.power, rtol=1e-10)
    # a 25 % larger tip deflection moves the UVLM's power by far more than round-off
    assert abs(large["uvlm_power_pair"].values[0] / linear["uvlm_power_pair"].values[0] - 1) > 0.1
