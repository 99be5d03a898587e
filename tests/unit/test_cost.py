"""Cost of a study before it runs (ipmc.study.cost): points, jobs, CPU time, disk, and the caps
``execution.max_points`` / ``execution.max_core_hours``."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from ipmc.study.config import ConfigError, check_config, study_spec
from ipmc.study.cost import JOB_OVERHEAD_S, POINT_COST_S, check_cost, estimate
from ipmc.study.cube import assemble_cube, evaluate_chunk

REPO = Path(__file__).resolve().parents[2]
SCHEMA = REPO / "workflow/schemas/config.schema.yaml"
BASE = yaml.safe_load((REPO / "config/test.yaml").read_text())


def _checked(mutate=None):
    config = copy.deepcopy(BASE)
    if mutate:
        mutate(config)
    return check_config(config, SCHEMA)


def _huge_grid(config):
    # the 1000 x 1000 x 1000 operating grid, one species and method: 1e9 points,
    # 100 jobs of the largest chunk_size the schema allows
    config["studies"]["operating_grid"].update(
        species=["sympetrum_frequens"],
        method=["section75"],
        voltage={"min": 0.007, "max": 7.0, "num": 1000},
        pitch={"min": 0.0, "max": 15.0, "num": 1000},
        speed={"min": 1.0, "max": 10.0, "num": 1000},
        chunk_size=10_000_000,
    )


def test_the_estimate_counts_points_jobs_time_and_disk():
    config = _checked(_huge_grid)
    cost = estimate(study_spec(config, "operating_grid"))
    assert cost.points == 1000**3
    assert dict(cost.shape) == {
        "species": 1,
        "aero_method": 1,
        "voltage": 1000,
        "pitch": 1000,
        "speed": 1000,
    }
    assert cost.jobs == 100  # 1e9 / 1e7
    a, b = POINT_COST_S["operating_grid", "section75"]
    assert cost.seconds_per_point == pytest.approx(a + b * 32)  # test.yaml: n_phase 32
    hours = (1e9 * (a + b * 32) + 101 * JOB_OVERHEAD_S) / 3600
    assert cost.core_hours == pytest.approx(hours)
    # 10 float64 outputs, int8 reason and efficiency status; shard: int64 point; cube: bool valid
    assert cost.disk_bytes == 1000**3 * ((10 * 8 + 1 + 1 + 8) + (10 * 8 + 1 + 1 + 1))


def test_a_strip_study_costs_per_phase_and_strip():
    config = _checked(lambda c: c["studies"]["operating_grid"].update(method=["strip"]))
    a, b = POINT_COST_S["operating_grid", "strip"]
    spec = study_spec(config, "operating_grid")
    assert estimate(spec).seconds_per_point == pytest.approx(a + b * 32 * 4)  # n_strips 4


@pytest.mark.parametrize("study", ["frequency_response", "operating_grid", "monte_carlo"])
def test_the_disk_estimate_is_the_bytes_the_shard_and_cube_hold(study):
    # independent reference: xarray's nbytes of the real shard and cube of the tiny study
    config = _checked()
    spec = study_spec(config, study)
    spec["chunk_size"] = estimate(spec).points  # one shard holds every point
    shard = evaluate_chunk(spec, 0)
    cube = assemble_cube(shard, spec, {}, {})
    shard_bytes = sum(v.nbytes for v in shard.variables.values())
    outputs = [*shard.data_vars, "valid"]
    cube_bytes = sum(cube[name].nbytes for name in outputs)
    assert estimate(spec).disk_bytes == shard_bytes + cube_bytes


def test_the_default_studies_are_well_inside_the_caps():
    config = check_config(yaml.safe_load((REPO / "config/config.yaml").read_text()), SCHEMA)
    estimates = check_cost(config)
    assert set(estimates) == set(config["studies"])
    for cost in estimates.values():
        assert cost.points < config["execution"]["max_points"] / 10
        assert cost.core_hours < config["execution"]["max_core_hours"] / 100


def test_a_runaway_grid_is_refused_with_its_estimate_and_how_to_raise_the_cap():
    config = _checked(_huge_grid)
    with pytest.raises(ConfigError) as info:
        check_cost(config)
    (problem,) = info.value.problems
    for text in (
        "studies.operating_grid: 1e+09 design points (species 1 x aero_method 1 x voltage 1000 "
        "x pitch 1000 x speed 1000) in 100 chunk jobs: about ",
        " core-hours (",
        " us per point) and 173 GB of shards and cube (uncompressed)",
        "allowed: at most execution.max_points = 10000000 points",
        "`execution: {max_points: 1000000000",
    ):
        assert text in problem


def test_the_caps_are_the_config_keys():
    small = _checked(lambda c: c["execution"].update(max_points=50))
    with pytest.raises(ConfigError) as info:
        check_cost(small)  # operating_grid 72 points, monte_carlo 64 points
    assert [p.split(":")[0] for p in info.value.problems] == [
        "studies.operating_grid",
        "studies.monte_carlo",
    ]
    check_cost(_checked(lambda c: c["execution"].update(max_points=72)))
    hours = _checked(lambda c: c["execution"].update(max_core_hours=1e-4))
    with pytest.raises(ConfigError, match=r"execution.max_core_hours = 0.0001 per study"):
        check_cost(hours)


def test_the_caps_are_not_part_of_the_cubes_hash():
    a = _checked()
    b = _checked(lambda c: c["execution"].update(max_points=123, max_core_hours=1.0))
    for name in a["studies"]:
        assert study_spec(a, name) == study_spec(b, name)


def test_the_estimate_is_cheap():
    # it runs at every parse of the Snakefile (and in every job): no design is built
    config = _checked(_huge_grid)
    spec = study_spec(config, "operating_grid")
    spec["speed"] = {"min": 1.0, "max": 10.0, "num": 100000}  # 1e11 points
    assert math.isfinite(estimate(spec).core_hours)
    assert np.isfinite(estimate(spec).disk_bytes)
