"""The config section `design` (ipmc.study.config.design_search,
workflow/schemas/config.schema.yaml): every bad section refused before any job with a message
naming the key, the value and what is allowed; the defaults are the specified search box and
objectives; the spec and its parts."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from ipmc.analysis.design_search.front import DEFAULT_OBJECTIVES
from ipmc.analysis.design_search.space import DEFAULT_BOUNDS
from ipmc.study.config import ConfigError, check_config, sha256_of
from ipmc.study.config.design_search import PARTS, design_chunks, design_part, design_spec
from ipmc.study.cost import check_cost
from tests.fixtures.tiny_config import tiny_config

REPO = Path(__file__).resolve().parents[2]
SCHEMA = REPO / "workflow/schemas/config.schema.yaml"
BASE = tiny_config()
DEFAULT = yaml.safe_load((REPO / "config/config.yaml").read_text())


def d(c):
    return c["design"]


BAD = [
    (
        "robustness study that does not exist",
        lambda c: d(c)["robustness"].update(study="monte_carl"),
        ["design.robustness.study: 'monte_carl' - must name a monte_carlo study", "monte_carlo"],
    ),
    (
        "robustness study of another kind",
        lambda c: d(c)["robustness"].update(study="operating_grid"),
        ["design.robustness.study: 'operating_grid'", "or set design.enabled: false"],
    ),
    (
        "bounds min > max",
        lambda c: d(c)["bounds"].update(speed={"min": 7.0, "max": 3.5}),
        ["design.bounds.speed: min = 7.0 > max = 3.5", "min == max to fix the variable"],
    ),
    (
        "every variable fixed",
        lambda c: d(c).update(
            bounds={n: {"min": b["min"], "max": b["min"]} for n, b in d(c)["bounds"].items()}
        ),
        ["design.bounds: every variable is fixed"],
    ),
    (
        "geometry fixed but several geometries",
        lambda c: d(c)["bounds"].update(
            length={"min": 0.04, "max": 0.04},
            width={"min": 0.01, "max": 0.01},
            thickness={"min": 3e-4, "max": 3e-4},
            clamp_length={"min": 0.0, "max": 0.0},
        ),
        ["design.sample.n_geometries: 256 - every variable of length", "allowed: 1"],
    ),
    (
        "voltage above the IPMC limit",
        lambda c: d(c)["bounds"].update(voltage={"min": 3.0, "max": 9.0}),
        ["design.bounds.voltage.max: 9.0 is greater than the maximum of 7", "(0, 7]"],
    ),
    (
        "negative length",
        lambda c: d(c)["bounds"].update(length={"min": -0.01, "max": 0.06}),
        ["design.bounds.length.min: -0.01 is less than or equal to the minimum of 0"],
    ),
    (
        "unknown variable",
        lambda c: d(c)["bounds"].update(span={"min": 0.0, "max": 1.0}),
        ["design.bounds: unknown key 'span'", "allowed keys: clamp_length, length"],
    ),
    (
        "the same objective twice",
        lambda c: d(c).update(
            objectives=[
                {"output": "power_pair", "sense": "min"},
                {"output": "power_pair", "sense": "max"},
            ]
        ),
        ["design.objectives: ['power_pair', 'power_pair'] - allowed: two distinct outputs"],
    ),
    (
        "an angle as objective",
        lambda c: d(c)["objectives"][0].update(output="flapping_angle"),
        ["design.objectives[0].output: 'flapping_angle' is not allowed"],
    ),
    (
        "sobol sample not a power of two",
        lambda c: d(c)["sample"].update(n_geometries=300),
        ["design.sample.n_geometries: 300 - design 'sobol' needs a power of two", "256 or 512"],
    ),
    (
        "chunk of partial geometries",
        lambda c: d(c)["sample"].update(chunk_size=4100),
        ["design.sample.chunk_size: 4100 is not a multiple of n_conditions = 32", "e.g. 4096"],
    ),
    (
        "too many chunk jobs",
        lambda c: d(c)["sample"].update(n_geometries=65536, n_conditions=1, chunk_size=32),
        ["design.sample.chunk_size: 32 makes 2048 chunk jobs; allowed: at most 1000"],
    ),
    (
        "robustness draws not a power of two",
        lambda c: d(c)["robustness"].update(n_samples=100),
        ["design.robustness.n_samples: 100 - design 'sobol' needs a power of two"],
    ),
    (
        "validity limit of 90 deg",
        lambda c: d(c)["constraints"].update(max_flapping_angle=90.0),
        ["design.constraints.max_flapping_angle: 90.0 is greater than or equal to the maximum"],
    ),
    (
        "species without a speed",
        lambda c: d(c).update(species=["aeshna_multicolor", "sympetrum_frequens"]),
        ["design.operating_point.speed: no speed for aeshna_multicolor"],
    ),
    (
        "unknown polishing key",
        lambda c: d(c)["polish"].update(round=3),
        ["design.polish: unknown key 'round' (did you mean 'rounds'?)"],
    ),
]


@pytest.mark.parametrize(("mutate", "expected"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_design_section_is_refused_with_a_precise_message(mutate, expected):
    config = copy.deepcopy(BASE)
    mutate(config)
    with pytest.raises(ConfigError) as info:
        check_config(config, SCHEMA)
    message = str(info.value)
    for text in expected:
        assert text in message


def test_the_sample_is_held_to_the_cost_caps():
    config = copy.deepcopy(BASE)
    config["execution"]["max_points"] = 4000
    with pytest.raises(ConfigError) as info:
        check_cost(check_config(config, SCHEMA))
    (problem,) = info.value.problems
    assert problem.startswith("design.sample: 8192 design points (n_geometries x n_conditions)")
    assert "allowed: at most execution.max_points = 4000 points" in problem
    config["execution"]["max_points"] = 8192
    check_cost(check_config(config, SCHEMA))


def test_a_disabled_design_section_is_not_cross_checked():
    config = copy.deepcopy(BASE)
    d(config)["robustness"]["study"] = "none_such"
    d(config)["enabled"] = False
    check_config(config, SCHEMA)


def test_a_fixed_variable_is_allowed():
    config = copy.deepcopy(BASE)
    d(config)["bounds"]["clamp_length"] = {"min": 0.0, "max": 0.0}
    check_config(config, SCHEMA)


def test_the_defaults_are_the_specified_search():
    """Schema defaults = config/config.yaml = the library's defaults = the numbers specified
    for the design search (length 20-80 mm, width 3-15 mm, thickness 0.1-0.5 mm, 0.5-7 V, pitch
    0-15 deg, 1-10 m/s; most net lift of a pair for the least power), except the clamp length,
    for which no range is specified: fixed at 0 here; the flapping angle's limit is the linear
    beam's measured one (ipmc/data/validity_limit.json, read here with json, not the reader)."""
    filled = check_config({"studies": copy.deepcopy(DEFAULT["studies"])}, SCHEMA)["design"]
    shipped = check_config(copy.deepcopy(DEFAULT), SCHEMA)["design"]
    for section in (filled, shipped):
        bounds = {n: (b["min"], b["max"]) for n, b in section["bounds"].items()}
        assert bounds.keys() == DEFAULT_BOUNDS.keys()
        for name, pair in DEFAULT_BOUNDS.items():  # 20e-3 (library) vs 0.020 (YAML): one rounding
            if name != "clamp_length":
                assert bounds[name] == pytest.approx(pair, rel=1e-15), name
        # no clamp range is specified; the clamp adds mass only, so it is fixed at 0
        assert bounds["clamp_length"] == (0.0, 0.0)
        assert bounds["length"] == (0.02, 0.08) and bounds["voltage"] == (0.5, 7.0)
        objectives = [(o["output"], o["sense"]) for o in section["objectives"]]
        assert objectives == [(o.name, o.sense) for o in DEFAULT_OBJECTIVES]
        assert objectives == [("net_lift_pair", "max"), ("power_pair", "min")]
        assert section["constraints"]["max_flapping_angle"] == "measured"
        sample = section["sample"]
        assert sample["n_geometries"] * sample["n_conditions"] == 2**21  # the author's size
        assert section["polish"]["rounds"] == 2
    assert filled == shipped  # the config file spells out the schema's defaults
    measured = json.loads((REPO / "ipmc/data/validity_limit.json").read_text())
    # the default structure is large_amplitude: the constraint is the fast model's reach
    spec = design_spec(check_config(copy.deepcopy(DEFAULT), SCHEMA))
    assert spec["structure"] == "large_amplitude"
    limit = spec["constraints"]["max_flapping_angle"]
    assert limit == measured["summary"]["fast_limit_deg"] == 45.0
    assert measured["content_sha256"] in spec["constraints"]["max_flapping_angle_source"]
    # the small-slope threshold: the linear beam's measured limit (5 % off the rod), above the
    # level where the worst wing's linear error first exceeds 1 % and below the fast model's reach
    limits = spec["structure_limits"]
    assert limits["small_slope_deg"] == measured["summary"]["linear_limit_deg"]
    assert limits["small_slope_tolerance"] == measured["summary"]["linear_tolerance"] == 0.05
    levels = measured["curves"]["anax_parthenope_julius"]["linear_angle_deg"]
    worst = np.max(
        [np.abs(c["linear_flapping_angle"]) for c in measured["curves"].values()], axis=0
    )
    assert np.interp(limits["small_slope_deg"], levels, worst) <= 0.05 + 1e-12
    assert 20.0 < limits["small_slope_deg"] < limits["fast_limit_deg"]
    # structure linear: the linear beam's measured limit
    config = copy.deepcopy(DEFAULT)
    config["design"]["structure"] = "linear"
    spec = design_spec(check_config(config, SCHEMA))
    limit = spec["constraints"]["max_flapping_angle"]
    assert limit == measured["summary"]["linear_limit_deg"] and 20.0 < limit < 30.0
    assert spec["structure_limits"] == {}


def test_a_bad_structure_is_refused_with_one_line():
    config = copy.deepcopy(DEFAULT)
    config["design"]["structure"] = "nonlinear"
    with pytest.raises(ConfigError) as err:
        check_config(config, SCHEMA)
    lines = [line for line in str(err.value).splitlines() if "structure" in line]
    assert len(lines) == 1 and "'nonlinear'" in lines[0] and "large_amplitude" in lines[0]
    config["design"]["structure"] = "large_amplitude"
    config["design"]["method"] = "strip"
    with pytest.raises(ConfigError, match=r"design\.method: 'strip' with design\.structure"):
        check_config(config, SCHEMA)


def test_spec_parts_hash_only_what_a_job_computes_from():
    checked = check_config(copy.deepcopy(BASE), SCHEMA)
    a = design_spec(checked)
    config = copy.deepcopy(BASE)
    d(config)["robustness"]["n_samples"] = 64
    d(config)["enabled"] = True
    b = design_spec(check_config(config, SCHEMA))
    for part in ("sample", "polish", "lowest_voltage"):
        assert sha256_of(design_part(a, part)) == sha256_of(design_part(b, part)), part
    assert sha256_of(design_part(a, "front")) != sha256_of(design_part(b, "front"))
    assert set(PARTS["sample"]) < set(PARTS["polish"]) < set(PARTS["front"])
    # the robustness draws are the Monte-Carlo study's inputs, carried in the spec
    assert a["uncertain_inputs"] == checked["studies"]["monte_carlo"]["parameters"]
    assert set(a["uncertain_inputs"]) == set(BASE["studies"]["monte_carlo"]["parameters"])
    with pytest.raises(ValueError, match="part must be one of"):
        design_part(a, "chunk")


def test_chunks_hold_whole_geometries():
    spec = {"sample": {"n_geometries": 100, "n_conditions": 8, "chunk_size": 24}}
    assert design_chunks(spec) == math.ceil(100 / 3)
    spec["sample"]["chunk_size"] = 800
    assert design_chunks(spec) == 1
