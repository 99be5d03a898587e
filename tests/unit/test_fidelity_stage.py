"""Unit tests of the fidelity stage (ipmc.stages.fidelity): the design and its strip values, one
UVLM point and its failure reasons, the merged CF cube, the fit on attached-flow points.

The UVLM runs use a coarse lattice (2 x 2 panels, 8 steps, 1 cycle): the wiring checked here
does not depend on the discretisation, and a run then takes well under a second.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from ipmc.physics import uvlm
from ipmc.physics.aero import AeroParams
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.wing import performance
from ipmc.seed import SPECIES
from ipmc.stages import fidelity as stage
from ipmc.stages import fidelity_fit
from ipmc.study.config import check_config, study_spec
from ipmc.study.formats import fidelity as fidelity_format
from ipmc.study.io import CorruptFileError, load_netcdf, read_json, write_json, write_netcdf

REPO = Path(__file__).resolve().parents[2]
SPECIES_NAME = "anax_parthenope_julius"
COARSE = {
    "n_chordwise": 2,
    "n_spanwise": 2,
    "steps_per_cycle": 8,
    "n_cycles": 1,
    "time_extrapolation": False,
}


def _config():
    config = yaml.safe_load((REPO / "config/config.yaml").read_text())
    config["fidelity"] = {
        "design": {"n_train": 8, "n_test": 4},
        "uvlm": COARSE,
        "gp": {"n_starts": 2},
    }
    return check_config(config, REPO / "workflow/schemas/config.schema.yaml")


CONFIG = _config()
SETTINGS = CONFIG["fidelity"]
SPEC = study_spec(CONFIG, "monte_carlo")


@pytest.fixture(scope="module")
def design():
    return stage.fidelity_design(SPEC, SPECIES_NAME, SETTINGS)


@pytest.fixture(scope="module")
def cube(design, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fidelity")
    design_path = tmp / "design.nc"
    write_netcdf(design, design_path)
    paths = []  # blocks of 5, 5 and 2 points
    for block in range(3):
        paths.append(tmp / f"{block}.json")
        stage.run_uvlm_block(design_path, block, 5, CONFIG["model"], SETTINGS, paths[-1])
    return stage.run_fidelity_merge(design_path, paths, SETTINGS, tmp / "cube.nc")


def test_the_blocks_partition_the_design_in_point_order():
    assert [list(stage.block_points(b, 12, 5)) for b in range(3)] == [
        [0, 1, 2, 3, 4],
        [5, 6, 7, 8, 9],
        [10, 11],
    ]
    assert list(stage.block_points(0, 3, 8)) == [0, 1, 2]
    with pytest.raises(ValueError, match="block 3 is not in the design"):
        stage.block_points(3, 12, 5)
    with pytest.raises(ValueError, match="points_per_job must be >= 1"):
        stage.block_points(0, 12, 0)


def test_a_block_holds_the_records_of_its_points_run_alone(design, cube, tmp_path):
    design_path = tmp_path / "design.nc"
    write_netcdf(design, design_path)
    block = stage.run_uvlm_block(design_path, 2, 5, CONFIG["model"], SETTINGS, tmp_path / "b.json")
    assert (
        read_json(tmp_path / "b.json") == block and block["format"] == fidelity_format.BLOCK_FORMAT
    )
    alone = stage.run_uvlm_point(design_path, 11, CONFIG["model"], SETTINGS, tmp_path / "11.json")
    got = block["points"][1]
    assert [r["point"] for r in block["points"]] == [10, 11]
    # the UVLM is deterministic: the same outputs in a block as alone (but for the run time)
    for name, value in alone["outputs"].items():
        if name != "run_time":
            assert got["outputs"][name] == value, name
    assert cube["uvlm_lift"].values[11] == alone["outputs"]["lift"]


def _row(design, point):
    return stage._point_inputs(design, point)


# --------------------------------------------------------------------------------------------
# the design


def test_the_design_has_train_then_test_points_inside_the_box(design):
    assert design.sizes["point"] == 12
    np.testing.assert_array_equal(design["split"].values, [0] * 8 + [1] * 4)
    names = [str(n) for n in design["input"].values]
    assert names[-2:] == ["voltage", "speed"] and "suction_efficiency" in names
    for j, n in enumerate(names):
        v = design[n].values
        assert np.all(v >= design["lower"].values[j]) and np.all(v <= design["upper"].values[j])
        assert design[n].attrs["units"] and design[n].attrs["long_name"]
    assert json.loads(design.attrs["fixed_inputs"]) == {"pitch": 6.5}
    assert design.attrs["strip_method"] == "section75"


def _objects(row):
    """Wing, IPMC and AeroParams of a design row, built here field by field."""
    nominal = SPECIES[SPECIES_NAME]
    wing = Wing(
        length=row["length"],
        width=row["width"],
        thickness=row["thickness"],
        clamp_length=nominal.clamp_length,
    )
    material = IPMC(
        density=row["density"],
        youngs_modulus=row["youngs_modulus"],
        loss_factor=row["loss_factor"],
        strain_scale=row["strain_scale"],
    )
    return wing, material, AeroParams(suction_efficiency=row["suction_efficiency"])


def test_strip_values_at_a_point_are_the_solver_total_and_inviscid(design):
    point = 5
    row = _row(design, point)
    wing, material, aero = _objects(row)
    kwargs = {"pitch": math.radians(row["pitch"]), "speed": row["speed"], "voltage": row["voltage"]}
    total = performance(wing, material, method="section75", aero=aero, **kwargs)
    bare = uvlm.strip_inviscid(wing, material, kinematics="rigid", aero=aero, **kwargs)
    # the same solver reached through the design's batch: equal to rounding
    assert design["strip_lift"].values[point] == pytest.approx(float(total.lift), rel=1e-12)
    assert design["strip_thrust"].values[point] == pytest.approx(float(total.thrust), rel=1e-12)
    assert design["strip_attached_fraction"].values[point] == float(total.attached_fraction)
    assert design["strip_inviscid_lift"].values[point] == pytest.approx(float(bare.lift), 1e-12)
    assert design["strip_inviscid_thrust"].values[point] == pytest.approx(
        float(bare.thrust), rel=1e-12
    )
    # the inviscid strip model has no suction loss and no friction: more thrust
    assert design["strip_inviscid_thrust"].values[point] > design["strip_thrust"].values[point]


def test_the_design_is_reproducible_and_its_sha_tracks_the_inputs(design):
    again = stage.fidelity_design(SPEC, SPECIES_NAME, SETTINGS)
    xr.testing.assert_identical(again, design)
    other = copy.deepcopy(SETTINGS)
    other["design"]["seed"] += 10
    assert (
        stage.fidelity_design(SPEC, SPECIES_NAME, other).attrs["design_sha256"]
        != (design.attrs["design_sha256"])
    )


# --------------------------------------------------------------------------------------------
# one UVLM point


def test_a_uvlm_point_is_the_physics_at_that_point(design):
    row = _row(design, 2)
    result = stage.uvlm_point(row, SPECIES_NAME, CONFIG["model"], SETTINGS)
    wing, material, aero = _objects(row)
    direct = uvlm.uvlm_performance(
        wing,
        material,
        pitch=math.radians(row["pitch"]),
        speed=row["speed"],
        voltage=row["voltage"],
        kinematics="rigid",
        aero=aero,
        n_modes=6,
        **COARSE,
    )
    assert result["reason"] == 0 and result["message"] == ""
    out = result["outputs"]
    # deterministic solver, same inputs: the same numbers
    for name in ("lift", "thrust", "power", "lift_inviscid", "thrust_friction", "net_lift_pair"):
        assert out[name] == pytest.approx(getattr(direct, name), rel=1e-12), name
    assert out["flapping_angle"] == pytest.approx(math.degrees(direct.flapping_angle), rel=1e-12)


def test_an_input_outside_the_domain_is_not_run(design):
    row = {**_row(design, 0), "speed": 200.0}
    result = stage.uvlm_point(row, SPECIES_NAME, CONFIG["model"], SETTINGS)
    assert result["reason"] == 1 and result["outputs"] is None
    assert "speed = 200.0 outside (0, 100] m s-1" in result["message"]


def test_solver_errors_and_non_finite_outputs_are_masked_with_a_reason(design, monkeypatch):
    row = _row(design, 0)
    real = uvlm.uvlm_performance

    def raises(*args, **kwargs):
        raise ArithmeticError("the wake blew up")

    monkeypatch.setattr(stage.uvlm, "uvlm_performance", raises)
    result = stage.uvlm_point(row, SPECIES_NAME, CONFIG["model"], SETTINGS)
    assert result["reason"] == 3 and result["message"] == "ArithmeticError: the wake blew up"

    def nan_lift(*args, **kwargs):
        import dataclasses

        return dataclasses.replace(real(*args, **kwargs), lift=math.nan)

    monkeypatch.setattr(stage.uvlm, "uvlm_performance", nan_lift)
    result = stage.uvlm_point(row, SPECIES_NAME, CONFIG["model"], SETTINGS)
    assert result["reason"] == 2 and result["message"] == "non-finite lift"

    def bug(*args, **kwargs):
        raise TypeError("a bug, not a bad point")

    monkeypatch.setattr(stage.uvlm, "uvlm_performance", bug)
    with pytest.raises(TypeError, match="a bug"):
        stage.uvlm_point(row, SPECIES_NAME, CONFIG["model"], SETTINGS)


# --------------------------------------------------------------------------------------------
# the cube


def _cf_problems(ds: xr.Dataset) -> list[str]:
    """What CF-1.8 asks of this cube: units and long_name on every numeric variable and
    coordinate, flag_values/flag_meanings pairs of matching length, no 64-bit integers (CF
    lists none), the Conventions attribute."""
    problems = [] if ds.attrs.get("Conventions") == "CF-1.8" else ["Conventions"]
    for name, var in ds.variables.items():
        if var.dtype.kind in "fiu" and name not in ("lower", "upper"):
            problems += [f"{name}: units"] * ("units" not in var.attrs)
        problems += [f"{name}: long_name"] * ("long_name" not in var.attrs)
        problems += [f"{name}: int64"] * (var.dtype == np.int64)
        if "flag_values" in var.attrs:
            n = len(np.atleast_1d(var.attrs["flag_values"]))
            problems += [f"{name}: flags"] * (n != len(var.attrs["flag_meanings"].split()))
    return problems


def test_the_cube_holds_both_fidelities_side_by_side_with_cf_metadata(cube, tmp_path):
    for name in ("lift", "thrust", "power", "net_lift_pair"):
        assert f"uvlm_{name}" in cube and f"strip_{name}" in cube
    for name in ("lift_inviscid", "thrust_inviscid", "power_inviscid"):
        assert f"uvlm_{name}" in cube
    for name in ("lift", "thrust", "attached_fraction"):
        assert f"strip_inviscid_{name}" in cube
    assert np.all(cube["uvlm_invalid_reason"].values == 0)
    assert cube.attrs["n_points"] == 12 and cube.attrs["uvlm_run_time_total"] > 0
    assert set(fidelity_format.CUBE_ATTRS) <= set(cube.attrs)  # what the report reads
    assert json.loads(cube.attrs["uvlm_settings"]) == {"kinematics": "rigid", **COARSE}
    write_netcdf(cube, tmp_path / "c.nc")
    assert _cf_problems(load_netcdf(tmp_path / "c.nc")) == []
    # the like-for-like check: the UVLM and the strip model share the structure exactly
    np.testing.assert_allclose(cube["uvlm_frequency"], cube["strip_frequency"], rtol=1e-12)
    np.testing.assert_allclose(cube["uvlm_wing_mass"], cube["strip_wing_mass"], rtol=1e-12)


def test_the_merge_refuses_missing_points_and_points_of_another_design(design, tmp_path):
    design_path = tmp_path / "design.nc"
    write_netcdf(design, design_path)
    paths = [tmp_path / f"{p}.json" for p in range(12)]
    for p, path in enumerate(paths):
        stage.run_uvlm_point(design_path, p, CONFIG["model"], SETTINGS, path)
    with pytest.raises(ValueError, match=r"missing \[11\]"):
        stage.run_fidelity_merge(design_path, paths[:-1], SETTINGS, tmp_path / "cube.nc")
    record = read_json(paths[3])
    paths[3].write_text(json.dumps(record))  # whole, but not sealed: refused, naming the file
    with pytest.raises(CorruptFileError, match=r"3\.json"):
        stage.run_fidelity_merge(design_path, paths, SETTINGS, tmp_path / "cube.nc")
    record["design_sha256"] = "0" * 64
    write_json(record, paths[3])
    with pytest.raises(ValueError, match=r"3\.json: UVLM point 3 was computed for another design"):
        stage.run_fidelity_merge(design_path, paths, SETTINGS, tmp_path / "cube.nc")
    # a sealed file that repeats another's point: both files named
    write_json(read_json(paths[4]), paths[3])
    with pytest.raises(ValueError, match=r"4\.json: UVLM point 4 is also in .*3\.json"):
        stage.run_fidelity_merge(design_path, paths, SETTINGS, tmp_path / "cube.nc")
    assert not (tmp_path / "cube.nc").exists()


# --------------------------------------------------------------------------------------------
# the fit


def test_the_fit_uses_attached_training_points_and_scores_the_separated_apart(cube):
    c = cube.copy(deep=True)
    frac = c["strip_attached_fraction"].values
    frac[[0, 9]] = 0.9  # one separated training and one separated test point
    s, report = fidelity_fit.fit_target(c, "lift", SETTINGS)
    assert report["counts"]["train"] == 7 and report["counts"]["test"] == 3
    assert report["separated"]["train"]["n"] == 1 and report["separated"]["test"]["point"] == [9]
    assert s.n_train == 7 and report["test"]["point"] == [8, 10, 11]
    assert report["bias"]["rho"] == s.rho
    json.dumps(report, allow_nan=False)


def test_too_few_attached_points_stop_the_fit_with_a_clear_message(cube):
    c = cube.copy(deep=True)
    c["strip_attached_fraction"].values[:6] = 0.5
    with pytest.raises(ValueError, match=r"2 valid attached-flow training points .* 6 separated"):
        fidelity_fit.fit_target(c, "thrust", SETTINGS)


def test_the_stored_surrogate_reloads_with_its_strip_regressor(cube, tmp_path):
    from ipmc.analysis import fidelity

    write_netcdf(cube, tmp_path / "cube.nc")
    fidelity_fit.run_fidelity_fit(tmp_path / "cube.nc", "power", SETTINGS, tmp_path / "power.nc")
    loaded = fidelity.load(tmp_path / "power.nc")  # verifies, calling the strip solver
    assert isinstance(loaded.regressor, fidelity.StripRegressor)
    meta = read_json(tmp_path / "power.json")
    assert meta["meta"]["species"] == SPECIES_NAME and meta["audit"]["target"] == "power"
    assert meta["regressor"]["method"] == "section75"
