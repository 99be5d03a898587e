"""Unit tests of ipmc.study.cube: chunk evaluation, failure masking, cube assembly, sweeps."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from ipmc.physics.aero import AeroParams
from ipmc.physics.material import IPMC
from ipmc.physics.validity import strip_validity
from ipmc.physics.wing import performance
from ipmc.seed import SPECIES
from ipmc.study import cube, experiments
from ipmc.study.config import check_config, result_spec, sha256_of, study_spec
from tests.fixtures.tiny_config import tiny_config

REPO = Path(__file__).resolve().parents[2]
SCHEMA = REPO / "workflow/schemas/config.schema.yaml"
TEST_CONFIG = tiny_config()
KINDS = ["frequency_response", "operating_grid", "material_sweeps", "monte_carlo"]


def _spec(name: str, *, coupling: str | None = None, **changes) -> dict:
    config = copy.deepcopy(TEST_CONFIG)
    config["studies"][name].update(changes)
    if coupling is not None:
        config["model"]["coupling"] = coupling
    return study_spec(check_config(config, SCHEMA), name)


def _all_shards(spec) -> xr.Dataset:
    shards = [cube.evaluate_chunk(spec, c) for c in range(experiments.n_chunks(spec))]
    return xr.concat(shards, dim="point", combine_attrs="drop_conflicts")


def _counts(shards: xr.Dataset) -> dict:
    reason = shards["invalid_reason"].values
    return {f"n_invalid_{name}": int(np.sum(reason == k)) for k, name in cube.REASONS.items() if k}


# -- evaluation ---------------------------------------------------------------------------------


@pytest.mark.parametrize("name", KINDS)
def test_chunk_results_do_not_depend_on_the_chunking(name):
    whole = cube.evaluate_chunk(_spec(name, chunk_size=10_000), 0)
    pieces = _all_shards(_spec(name, chunk_size=7))
    assert pieces.sizes["point"] == whole.sizes["point"]
    np.testing.assert_array_equal(pieces["invalid_reason"], whole["invalid_reason"])
    for var in whole.data_vars:
        # The chunking only regroups the same points, but numpy's SIMD kernels (sin, exp, hypot,
        # ...) take other code paths for an array's tail, so a point that sits elsewhere in a
        # batch may differ in the last bits (seen: 1.5 ulp). Cycle means such as the thrust are
        # small differences of terms up to ~100x larger, so the bound is relative to the
        # variable's scale: 1e-13 of max|x| (~500 ulp of it); any modelling difference would be
        # orders larger. Reruns with one chunking are bit-identical (test_determinism.py).
        x = np.abs(whole[var].values)
        scale = float(np.max(x, initial=0.0, where=np.isfinite(x)))
        np.testing.assert_allclose(
            pieces[var], whole[var], rtol=1e-13, atol=1e-13 * scale, err_msg=var
        )


@pytest.mark.parametrize("name", KINDS)
def test_shard_variables_carry_units_and_long_names(name):
    spec = _spec(name)
    shard = cube.evaluate_chunk(spec, 0)
    assert shard.sizes["point"] == experiments.chunk_bounds(spec, 0)[1]
    for var in shard.data_vars.values():
        assert var.attrs["units"] and var.attrs["long_name"], var.name
    assert shard.attrs["config_sha256"] == sha256_of(result_spec(spec))
    assert shard["invalid_reason"].dtype == np.int8
    assert shard["invalid_reason"].attrs["flag_meanings"].split()[1] == "input_out_of_domain"
    assert np.all(shard["invalid_reason"].values == 0)  # the tiny study is well posed


def test_values_match_a_direct_physics_call():
    spec = _spec("operating_grid")
    shard = cube.evaluate_chunk(spec, 1)
    points = experiments.chunk_points(
        experiments.build_experiment(spec), *experiments.chunk_bounds(spec, 1)
    )
    i = 7
    wing = SPECIES[str(points["species"][i])]
    direct = performance(
        wing,
        IPMC(),
        pitch=math.radians(points["pitch"][i]),
        speed=points["speed"][i],
        voltage=points["voltage"][i],
        method=str(points["aero_method"][i]),
        aero=AeroParams(),
        n_phase=32,
        n_strips=4,
        n_modes=6,
    )
    assert shard["lift"].values[i] == pytest.approx(float(direct.lift), rel=1e-12)
    assert shard["flapping_angle"].values[i] == pytest.approx(
        math.degrees(float(direct.flapping_angle)), rel=1e-12
    )


def test_efficiency_nan_is_not_a_failure():
    spec = _spec("operating_grid", chunk_size=1000)
    shard = cube.evaluate_chunk(spec, 0)
    no_thrust = shard["thrust"].values <= 0
    assert no_thrust.any()
    assert np.all(np.isnan(shard["efficiency"].values[no_thrust]))
    assert np.all(shard["invalid_reason"].values[no_thrust] == 0)


# -- failures -----------------------------------------------------------------------------------


def test_inputs_outside_the_domain_are_masked_not_evaluated():
    # The config refuses a marginal with mass outside the domain (tests/unit/test_domains.py);
    # the cube's own mask is the second line of defence: the spec is changed after the check.
    params = copy.deepcopy(TEST_CONFIG["studies"]["monte_carlo"]["parameters"])
    params["thickness"] = {"distribution": "normal", "mean": 1.0, "cov": 0.01}
    spec = _spec("monte_carlo", parameters=params, chunk_size=1000)
    spec["parameters"]["thickness"]["cov"] = 1.5
    shard = cube.evaluate_chunk(spec, 0)
    h = experiments.chunk_points(experiments.build_experiment(spec), 0, 64)["thickness"]
    bad = h <= 0
    assert bad.any() and not bad.all()
    reason = shard["invalid_reason"].values
    np.testing.assert_array_equal(reason == 1, bad)
    # the thinnest wings flap too far for the slowest flight: outside the strip theory's
    # validity domain (5, test_study_validity.py), their numbers NaN like the others
    solved = reason == 0
    assert set(reason[~bad].tolist()) <= {0, 5} and solved.sum() > len(reason) // 2
    assert np.all(np.isnan(shard["lift"].values[~solved]))
    assert np.all(np.isfinite(shard["lift"].values[solved]))
    assert shard.attrs["n_invalid_input_out_of_domain"] == np.count_nonzero(bad)


def test_points_the_physics_raises_on_are_isolated_and_masked(monkeypatch, caplog):
    def fragile(wing, material, *, speed, **kwargs):
        if np.any(speed > 5.5):
            raise ValueError("speed out of the model's range")
        return performance(wing, material, speed=speed, **kwargs)

    monkeypatch.setattr(cube, "performance", fragile)
    spec = _spec("operating_grid", chunk_size=1000)
    with caplog.at_level("WARNING", logger="ipmc.study.cube"):
        shard = cube.evaluate_chunk(spec, 0)
    speed = experiments.chunk_points(experiments.build_experiment(spec), 0, 72)["speed"]
    np.testing.assert_array_equal(shard["invalid_reason"].values, np.where(speed > 5.5, 3, 0))
    assert np.all(np.isnan(shard["thrust"].values[speed > 5.5]))
    assert shard.attrs["n_invalid_solver_error"] == 24
    assert "24 point(s) raised ValueError: speed out of the model's range" in caplog.text


def test_non_finite_outputs_are_masked(monkeypatch):
    def leaky(wing, material, *, voltage, **kwargs):
        result = performance(wing, material, voltage=voltage, **kwargs)
        lift = np.where(voltage > 3, np.nan, result.lift)
        return type(result)(**{**result.__dict__, "lift": lift})

    monkeypatch.setattr(cube, "performance", leaky)
    shard = cube.evaluate_chunk(_spec("operating_grid", chunk_size=1000), 0)
    high = np.isnan(shard["wing_mass"].values)  # every output is NaN where masked
    assert shard.attrs["n_invalid_non_finite_output"] == 36
    assert np.all(shard["invalid_reason"].values[high] == 2)
    assert np.all(np.isnan(shard["thrust"].values[high]))


def test_a_systematic_failure_still_fails_loudly(monkeypatch):
    def broken(*args, **kwargs):
        raise ValueError("operands could not be broadcast together")

    monkeypatch.setattr(cube, "performance", broken)
    with pytest.raises(RuntimeError, match="every evaluated point of chunk 0"):
        cube.evaluate_chunk(_spec("operating_grid"), 0)


def test_programming_errors_are_not_caught(monkeypatch):
    def buggy(*args, **kwargs):
        raise TypeError("performance() got an unexpected keyword argument")

    monkeypatch.setattr(cube, "performance", buggy)
    with pytest.raises(TypeError):
        cube.evaluate_chunk(_spec("operating_grid"), 0)


# -- assembly -----------------------------------------------------------------------------------


def _assemble(spec) -> xr.Dataset:
    shards = _all_shards(spec)
    return cube.assemble_cube(shards, spec, {"source": "test"}, _counts(shards))


def test_cube_puts_each_point_at_its_coordinates():
    spec = _spec("operating_grid")
    c = _assemble(spec)
    assert tuple(c["lift"].dims) == ("species", "aero_method", "voltage", "pitch", "speed")
    assert c["valid"].dtype == bool and bool(c["valid"].all())
    point = {
        "species": "sympetrum_frequens",
        "aero_method": "strip",
        "voltage": 5.0,
        "pitch": 6.0,
        "speed": 4.0,
    }
    direct = performance(
        SPECIES["sympetrum_frequens"],
        IPMC(),
        pitch=math.radians(6.0),
        speed=4.0,
        voltage=5.0,
        method="strip",
        n_phase=32,
        n_strips=4,
    )
    assert float(c["lift"].sel(point)) == pytest.approx(float(direct.lift), rel=1e-12)
    assert c.attrs["config_sha256"] == sha256_of(result_spec(spec))
    assert c.attrs["n_points"] == 72 and c.attrs["n_invalid"] == 0
    assert c.attrs["design_dims"] == "species aero_method voltage pitch speed"


def test_monte_carlo_cube_stores_the_sampled_inputs():
    spec = _spec("monte_carlo")
    c = _assemble(spec)
    assert c["youngs_modulus"].dims == ("sample",)
    assert c["youngs_modulus"].attrs["units"] == "Pa"
    assert c.attrs["seed"] == 12345
    # each sample's inputs reach the physics: lift varies over samples at fixed condition
    lift = c["lift"].isel(species=0, aero_method=0, voltage=0, pitch=0, speed=0).values
    assert np.unique(lift).size == 16


def test_cube_refuses_shards_that_do_not_fit_the_design():
    spec = _spec("operating_grid")
    shards = cube.evaluate_chunk(spec, 0)
    with pytest.raises(ValueError, match="the shards hold 30 points, the design has 72"):
        cube.assemble_cube(shards, spec, {}, {})


def test_sweep_views_have_dimensions_named_after_the_parameters():
    c = _assemble(_spec("material_sweeps"))
    one = cube.sweep(c, "youngs_modulus")
    assert set(one["lift"].dims) == {"species", "aero_method", "youngs_modulus_factor"}
    assert one["youngs_modulus_factor"].values.tolist() == pytest.approx([0.5, 1.0, 2.0])
    two = cube.sweep(c, "youngs_modulus:thickness")
    assert two["lift"].sizes["youngs_modulus_factor"] == 3
    assert two["lift"].sizes["thickness_factor"] == 3
    absolute = cube.sweep(c, "clamp_length")
    assert absolute["clamp_length_value"].values.tolist() == [0.0, 0.002]
    # the one-at-a-time nominal case and the two-way grid's centre are the same point
    np.testing.assert_allclose(
        one["lift"].sel(youngs_modulus_factor=1.0),
        two["lift"].sel(youngs_modulus_factor=1.0, thickness_factor=1.0),
        rtol=1e-12,
    )
    with pytest.raises(ValueError, match="no sweep 'width'"):
        cube.sweep(c, "width")


def test_evaluate_points_matches_the_chunk_evaluation_and_masks_bad_points():
    spec = _spec("monte_carlo")
    shard = cube.evaluate_chunk(spec, 0)
    pts = experiments.chunk_points(experiments.build_experiment(spec), 0, 5)
    pts.pop("point")
    pts["thickness"] = pts["thickness"].copy()
    pts["thickness"][2] = -1.0  # outside the model's domain
    out, reason = cube.evaluate_points(pts, spec)
    assert reason.dtype == np.int8 and list(reason) == [0, 0, 1, 0, 0]
    assert set(out) == set(cube.PERFORMANCE_OUTPUTS)
    ok = [0, 1, 3, 4]
    for name in ("lift", "flapping_angle", "frequency"):  # flapping_angle in degrees, as the cube
        assert np.isnan(out[name][2])
        np.testing.assert_allclose(out[name][ok], shard[name].values[ok], rtol=1e-12)


# -- what `valid` promises; why an output is undefined --------------------------------------------


def test_efficiency_status_says_why_efficiency_is_undefined():
    # In air no point of the tiny grid has a positive thrust (the flapping amplitude is several
    # times smaller than in vacuo, docs/model.md sec. 3.8.6), so the bookkeeping of the status
    # is checked on the motion in vacuo, where the grid has both statuses.
    spec = _spec("operating_grid", coupling="none", chunk_size=1000)
    shard = cube.evaluate_chunk(spec, 0)
    pts = experiments.chunk_points(experiments.build_experiment(spec), 0, 72)
    # reference: the physics called directly, one batched call per species and method
    status = np.full(72, -1)
    for species in spec["species"]:
        for method in spec["method"]:
            at = (pts["species"] == species) & (pts["aero_method"] == method)
            r = performance(
                SPECIES[species],
                IPMC(),
                pitch=np.radians(pts["pitch"][at]),
                speed=pts["speed"][at],
                voltage=pts["voltage"][at],
                method=method,
                n_phase=32,
                n_strips=4,
                coupling="none",
            )
            thrust, power = np.asarray(r.thrust), np.asarray(r.power)
            # a point outside the strip theory's validity domain is invalid (status 3)
            outside = strip_validity(
                SPECIES[species],
                frequency=r.frequency,
                speed=pts["speed"][at],
                tip_deflection=r.tip_deflection,
                method=method,
            ).reason
            status[at] = np.where(
                np.asarray(outside) > 0, 3, np.where(thrust <= 0, 1, np.where(power <= 0, 2, 0))
            )
    assert set(np.unique(status)) >= {0, 1}  # the tiny grid has both
    np.testing.assert_array_equal(shard["efficiency_status"].values, status)
    assert shard["efficiency_status"].attrs["flag_meanings"].split() == list(
        cube.EFFICIENCY_STATUS.values()
    )
    np.testing.assert_array_equal(np.isfinite(shard["efficiency"].values), status == 0)


def test_valid_points_have_finite_outputs_except_flagged_efficiency(monkeypatch):
    def leaky(wing, material, *, voltage, **kwargs):  # NaN lift at 5 V: invalid points
        result = performance(wing, material, voltage=voltage, **kwargs)
        return type(result)(
            **{**result.__dict__, "lift": np.where(voltage > 3, np.nan, result.lift)}
        )

    monkeypatch.setattr(cube, "performance", leaky)
    c = _assemble(_spec("operating_grid"))
    valid, status = c["valid"].values, c["efficiency_status"].values
    assert valid.any() and not valid.all()
    for name in cube.PERFORMANCE_OUTPUTS:
        x = c[name].values
        assert np.all(np.isnan(x[~valid])), name
        must = valid & (status == 0) if name == "efficiency" else valid
        assert np.all(np.isfinite(x[must])), name
    assert np.all(np.isnan(c["efficiency"].values[status != 0]))
    np.testing.assert_array_equal(status == 3, ~valid)
    assert (
        c.attrs["n_invalid"]
        == int(np.count_nonzero(~valid))
        == c.attrs["n_invalid_non_finite_output"]
    )
    assert "except efficiency" in c["valid"].attrs["comment"]


def test_an_undefined_efficiency_where_thrust_and_power_are_positive_is_a_failure(monkeypatch):
    # in vacuo, where the tiny grid has points of positive thrust (none in air)
    spec = _spec("operating_grid", coupling="none", chunk_size=1000)
    clean = cube.evaluate_chunk(spec, 0)
    defined = (clean["thrust"].values > 0) & (clean["power"].values > 0)
    assert defined.any() and not defined.all()

    def bad_efficiency(wing, material, **kwargs):
        result = performance(wing, material, **kwargs)
        return type(result)(**{**result.__dict__, "efficiency": np.full_like(result.lift, np.nan)})

    monkeypatch.setattr(cube, "performance", bad_efficiency)
    shard = cube.evaluate_chunk(spec, 0)
    # the other points keep their reason (0, or 5 outside the strip theory's domain)
    expected = np.where(defined, 2, clean["invalid_reason"].values)
    np.testing.assert_array_equal(shard["invalid_reason"].values, expected)


def test_cube_counts_come_from_the_data_and_must_agree_with_the_shards():
    spec = _spec("operating_grid")
    shards = _all_shards(spec)
    wrong = {**_counts(shards), "n_invalid_solver_error": 3}
    with pytest.raises(ValueError, match="attrs count"):
        cube.assemble_cube(shards, spec, {}, wrong)
    reason = shards["invalid_reason"].values.copy()
    reason[:30] = -127  # what a missing chunk reads as (netCDF's default int8 fill)
    broken = shards.assign(invalid_reason=("point", reason))
    with pytest.raises(ValueError, match=r"invalid_reason holds \[-127\]"):
        cube.assemble_cube(broken, spec, {}, {})
