"""Cost of a study before it runs (ipmc.study.cost): points, jobs, CPU time, disk, and the caps
``execution.max_points`` / ``execution.max_core_hours``."""

from __future__ import annotations

import copy
import math
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from ipmc.study.config import ConfigError, check_config, load_configs, study_spec
from ipmc.study.cost import (
    JOB_OVERHEAD_S,
    POINT_COST_S,
    UVLM_COST_S,
    UVLM_JOB_START_S,
    check_cost,
    estimate,
    uvlm_estimates,
    uvlm_run_seconds,
)
from ipmc.study.cube import assemble_cube, evaluate_chunk
from ipmc.study.formats.design_search import PICKS
from tests.fixtures.tiny_config import tiny_config

REPO = Path(__file__).resolve().parents[2]
SCHEMA = REPO / "workflow/schemas/config.schema.yaml"
BASE = tiny_config()


def _checked(mutate=None):
    config = copy.deepcopy(BASE)
    if mutate:
        mutate(config)
    return check_config(config, SCHEMA)


def _huge_grid(config):
    # a runaway 1000 x 1000 x 1000 operating grid, one species and method: 1e9 points,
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
    # 13 float64 outputs (10 loads and motion, 3 of the energy budget), invalid_reason and
    # efficiency_status (int8), the point index (shards, int64) and valid (cube, bool)
    assert cost.disk_bytes == 1000**3 * ((13 * 8 + 1 + 1 + 8) + (13 * 8 + 1 + 1 + 1))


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
        " us per point) and 221 GB of shards and cube (uncompressed)",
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
        "design.sample",  # 8192 points
    ]
    check_cost(_checked(lambda c: c["execution"].update(max_points=8192)))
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


# -- the UVLM tier -----------------------------------------------------------------------------


def _runaway_fidelity(config):
    # the schema's largest fidelity study of one species: 2000 runs of 64 x 64 panels per wing
    # and 512 x 20 steps (larger ones, n_train 1e6 or n_spanwise 400, the schema refuses already)
    config["fidelity"]["design"].update(n_train=1000, n_test=1000)
    config["fidelity"]["uvlm"].update(
        n_chordwise=64, n_spanwise=64, steps_per_cycle=512, n_cycles=20
    )


def test_the_uvlm_estimate_counts_the_stages_runs_and_jobs():
    config = _checked()
    costs = uvlm_estimates(config)
    fidelity, design = costs["fidelity"], costs["design"]
    # test.yaml: one species (the monte_carlo study's), n_train 8 + n_test 4, 4 points a job;
    # the operating points (the schema's default: 1 voltage x 2 speeds) in one job
    assert (fidelity.runs, fidelity.jobs) == (12 + 2, 3 + 1)
    assert fidelity.other_jobs == 1 * (2 + 2 + 1)  # design, merge, 2 fits, Sobol
    assert fidelity.settings == {
        "n_chordwise": 2,
        "n_spanwise": 2,
        "steps_per_cycle": 8,
        "n_cycles": 1,
        "time_extrapolation": False,
    }
    assert (design.runs, design.jobs) == (len(PICKS), len(PICKS))  # one job per pick
    assert design.settings["time_extrapolation"]  # ipmc.physics.uvlm's default
    seconds = 14 * fidelity.seconds_per_run + 4 * UVLM_JOB_START_S + 5 * JOB_OVERHEAD_S
    assert fidelity.core_hours == pytest.approx(seconds / 3600)
    no_points = _checked(lambda c: c["fidelity"].update(operating_points={"enabled": False}))
    assert (uvlm_estimates(no_points)["fidelity"].runs, fidelity.jobs - 1) == (12, 3)
    mf = costs["design.mf"]
    spec = config["design"]["mf"]
    # round 0 the initial and held-out runs, then one batch per round, ceil(runs / per job) jobs
    per_job, rounds = spec["points_per_job"], spec["rounds"]
    assert mf.runs == spec["n_initial"] + spec["n_holdout"] + rounds * spec["batch_size"]
    assert mf.jobs == -(-(spec["n_initial"] + spec["n_holdout"]) // per_job) + rounds * -(
        -spec["batch_size"] // per_job
    )
    assert mf.other_jobs == 3 + rounds  # points, one acquisition per round, audit, front
    assert mf.settings == {**{k: spec["uvlm"][k] for k in mf.settings}}
    off = _checked(
        lambda c: (
            c["fidelity"].update(enabled=False),
            c["design"]["uvlm"].update(enabled=False),
            c["design"]["mf"].update(enabled=False),
        )
    )
    assert uvlm_estimates(off) == {}


def test_a_runaway_mf_search_is_refused():
    def edit(c):
        c["design"]["mf"].update(n_initial=4096, n_holdout=4096)
        c["design"]["mf"]["uvlm"].update(n_chordwise=16, n_spanwise=32, steps_per_cycle=128)

    with pytest.raises(ConfigError) as info:
        check_cost(_checked(edit))
    (problem,) = info.value.problems
    assert problem.startswith("design.mf: ")
    assert "n_initial 4096 + n_holdout 4096" in problem
    assert "design.mf.uvlm: " in problem and "shrink design.mf.n_initial" in problem


def test_a_run_costs_as_the_model_says():
    r, s, p, q, w = UVLM_COST_S
    assert all(c > 0 for c in UVLM_COST_S)
    # 3 x 8 panels per wing (48 bound panels of the pair), 32 x 2 steps: the wake sheds a row
    # of 8 panels per wing and step, 2 x 8 x (0 + 1 + ... + 63) wake panels in all
    steps, panels, wake = 64, 48, 2 * 8 * (63 * 64 // 2)
    one = r + steps * (s + p * panels + q * panels**2) + w * panels * wake
    assert uvlm_run_seconds(3, 8, 32, 2, False) == pytest.approx(one)
    # the extrapolation's second run at half the steps (16 x 2)
    half = r + 32 * (s + p * panels + q * panels**2) + w * panels * 2 * 8 * (31 * 32 // 2)
    assert uvlm_run_seconds(3, 8, 32, 2, True) == pytest.approx(one + half)
    # the wake's part grows as the square of the steps, the rest linearly
    assert uvlm_run_seconds(3, 8, 64, 2, False) > 2 * one


@pytest.mark.slow
def test_the_models_ratio_of_two_real_runs_is_within_a_factor_of_two():
    # independent reference: the CPU time of two real runs (PteraSoftware) of another species
    # than the calibration's, with 24 and 96 bound panels; the ratio cancels most of the
    # machine's speed and load (measured 2.8 at load 8, the model's ratio is 3.3)
    from ipmc.physics import uvlm  # lazy: PteraSoftware's import costs ~2 s
    from ipmc.physics.material import IPMC
    from ipmc.seed import SPECIES

    def cpu(n_chordwise, n_spanwise):
        t0 = time.process_time()
        uvlm.uvlm_performance(
            SPECIES["sympetrum_frequens"],
            IPMC(),
            pitch=0.113,
            speed=4.0,
            n_chordwise=n_chordwise,
            n_spanwise=n_spanwise,
            steps_per_cycle=32,
            n_cycles=1,
            time_extrapolation=False,
        )
        return time.process_time() - t0

    # best of 3 each, the two meshes alternated: the first call of a process imports
    # PteraSoftware, and this machine's CPU speed drifts by up to 50 % over minutes (one best
    # of 2 of each, run one after the other, once measured a ratio of 1.6 where it is ~3)
    big, small = math.inf, math.inf
    for _ in range(3):
        big, small = min(big, cpu(6, 8)), min(small, cpu(3, 4))
    measured = big / small
    model = uvlm_run_seconds(6, 8, 32, 1, False) / uvlm_run_seconds(3, 4, 32, 1, False)
    assert measured > 1.5  # the panels' cost shows at all
    # a factor of 2: the constants were fitted on another species (its operating point's
    # search costs differ) on another day at another load; a cap needs no better
    assert 0.5 < model / measured < 2.0, (model, measured)


def test_a_runaway_fidelity_study_is_refused_naming_its_parameters_and_the_cap():
    config = _checked(_runaway_fidelity)
    with pytest.raises(ConfigError) as info:
        check_cost(config)
    (problem,) = info.value.problems
    seconds = uvlm_run_seconds(64, 64, 512, 20, False)
    assert problem.startswith(f"fidelity: 2002 UVLM runs of about {seconds:.3g} s each (")
    for text in (
        "species 1 x (n_train 1000 + n_test 1000 + operating_points 2); fidelity.uvlm: "
        "64 x 64 panels per wing, 512 steps per cycle x 20 cycles) in 501 jobs: about ",
        "allowed: at most execution.max_core_hours = 24 per stage",
        "shrink fidelity.design.n_train / n_test",
        "`execution: {max_core_hours: ",
    ):
        assert text in problem
    assert uvlm_estimates(config)["fidelity"].core_hours > 1000  # way above a day


def test_a_runaway_design_recheck_is_refused():
    config = _checked(
        lambda c: c["design"]["uvlm"].update(
            n_chordwise=64, n_spanwise=64, steps_per_cycle=512, n_cycles=20
        )
    )
    with pytest.raises(ConfigError) as info:
        check_cost(config)
    (problem,) = info.value.problems
    assert problem.startswith("design: 5 UVLM runs of about ")
    assert "design.uvlm: 64 x 64 panels per wing, 512 steps per cycle x 20 cycles, time " in (
        problem
    )
    assert "execution.max_core_hours = 24 per stage - coarsen design.uvlm" in problem


@pytest.mark.parametrize("names", [("config.yaml",), ("config.yaml", "test.yaml")], ids=str)
def test_the_default_and_test_uvlm_runs_are_well_inside_the_cap(names):
    config = check_config(load_configs(*(REPO / "config" / name for name in names)), SCHEMA)
    check_cost(config)
    costs = uvlm_estimates(config)
    assert set(costs) == {"fidelity", "design", "design.mf"}
    for cost in costs.values():
        assert cost.core_hours < config["execution"]["max_core_hours"] / 20
