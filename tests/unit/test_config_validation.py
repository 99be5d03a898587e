"""The config is checked strictly before any job: each bad config gets a message that names the
key path, the value and what is allowed (ipmc.study.config +
workflow/schemas/config.schema.yaml)."""

from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path

import pytest

from ipmc.physics.aero import AeroParams
from ipmc.physics.material import IPMC
from ipmc.study.config import (
    ConfigError,
    check_config,
    load_configs,
    load_schema,
    sha256_of,
    study_spec,
)
from tests.fixtures.tiny_config import tiny_config

REPO = Path(__file__).resolve().parents[2]
SCHEMA = REPO / "workflow/schemas/config.schema.yaml"
BASE = tiny_config()


def og(c):
    return c["studies"]["operating_grid"]


def mc(c):
    return c["studies"]["monte_carlo"]


def ms(c):
    return c["studies"]["material_sweeps"]


# (id, mutation of config/test.yaml, substrings the message must contain)
BAD = [
    (
        "unknown top-level key",
        lambda c: c.update(studys=c.pop("studies")),
        [
            "<top level>: unknown key 'studys' (did you mean 'studies'?)",
            "allowed keys: ",
            "execution, fidelity, model",
        ],
    ),
    (
        "unknown study key",
        lambda c: og(c).update(chunksize=og(c).pop("chunk_size")),
        ["studies.operating_grid: unknown key 'chunksize' (did you mean 'chunk_size'?)"],
    ),
    (
        "wrong type",
        lambda c: og(c).update(chunk_size="big"),
        ["studies.operating_grid.chunk_size: 'big' is not of type 'integer'", "1 to 1e7"],
    ),
    (
        "YAML exponent read as a string",
        lambda c: c["model"]["material"].update(youngs_modulus="4.5e8"),
        ["model.material.youngs_modulus: '4.5e8' is a string", "write e.g. 1.0e-5", "[Pa]"],
    ),
    (
        "voltage above the IPMC limit",
        lambda c: og(c).update(voltage={"min": 1.0, "max": 9.0, "step": 0.5}),
        ["studies.operating_grid.voltage.max: 9.0 is greater than the maximum of 7", "(0, 7]"],
    ),
    (
        "min greater than max",
        lambda c: og(c).update(pitch={"min": 12.0, "max": 0.0, "step": 6.0}),
        ["studies.operating_grid.pitch: min = 12.0 > max = 0.0; allowed: min <= max"],
    ),
    (
        "zero step",
        lambda c: og(c).update(speed={"min": 2.0, "max": 6.0, "step": 0.0}),
        ["studies.operating_grid.speed.step: 0.0 is less than or equal to the minimum of 0", "> 0"],
    ),
    (
        "range not a whole number of steps",
        lambda c: og(c).update(speed={"min": 1.0, "max": 2.0, "step": 0.3}),
        ["studies.operating_grid.speed: max - min = 1 is not a whole number of steps of 0.3"],
    ),
    (
        "both step and num",
        lambda c: og(c).update(speed={"min": 2.0, "max": 6.0, "step": 2.0, "num": 3}),
        ["studies.operating_grid.speed:", "give exactly one of `step` (spacing) or `num`"],
    ),
    (
        "values not increasing",
        lambda c: og(c).update(voltage={"values": [5.0, 1.0]}),
        ["studies.operating_grid.voltage.values: [5.0, 1.0] - must be strictly increasing"],
    ),
    (
        "unknown species",
        lambda c: og(c).update(species=["aeshna"]),
        ["studies.operating_grid.species[0]: 'aeshna' is not allowed", "aeshna_multicolor"],
    ),
    (
        "misspelt method",
        lambda c: og(c).update(method=["strp"]),
        ["studies.operating_grid.method[0]: 'strp' is not allowed (did you mean 'strip'?)"],
    ),
    (
        "misspelt study kind",
        lambda c: mc(c).update(kind="montecarlo"),
        ["studies.monte_carlo.kind: 'montecarlo' is not allowed (did you mean 'monte_carlo'?)"],
    ),
    (
        "study name unusable as a file name",
        lambda c: c["studies"].update({"Op-Grid": copy.deepcopy(og(c))}),
        ["studies: 'Op-Grid' does not match", "lower-case letter"],
    ),
    (
        "Sobol sample count not a power of two",
        lambda c: mc(c).update(n_samples=100),
        ["studies.monte_carlo.n_samples: 100", "power of two (e.g. 64 or 128)", "'lhs'"],
    ),
    (
        "distribution missing a parameter",
        lambda c: mc(c)["parameters"].update(
            youngs_modulus={"distribution": "lognormal", "mean": 1.0}
        ),
        ["studies.monte_carlo.parameters.youngs_modulus: a lognormal", "missing cov"],
    ),
    (
        "uniform bounds reversed",
        lambda c: mc(c)["parameters"].update(
            suction_efficiency={"distribution": "uniform", "lower": 1.0, "upper": 0.5}
        ),
        ["parameters.suction_efficiency: lower = 1.0 >= upper = 0.5; allowed: lower < upper"],
    ),
    (
        "absolute bounds outside the physical domain",
        lambda c: mc(c)["parameters"].update(
            suction_efficiency={
                "distribution": "uniform",
                "lower": 0.5,
                "upper": 1.5,
                "relative": False,
            }
        ),
        ["suction_efficiency.upper: 1.5 is outside the domain", "allowed: [0, 1]"],
    ),
    (
        "two-way pair without an axis",
        lambda c: ms(c).update(two_way=[["youngs_modulus", "width"]]),
        ["studies.material_sweeps.two_way[0]: 'width' has no axis"],
    ),
    (
        "sweep speed missing for a species",
        lambda c: ms(c)["speed"].pop("sympetrum_frequens"),
        ["studies.material_sweeps.speed: no speed for species sympetrum_frequens"],
    ),
    (
        "sweep value outside the domain",
        lambda c: ms(c)["parameters"].update(clamp_length={"value": {"values": [-0.001, 0.0]}}),
        ["parameters.clamp_length.value: -0.001 is outside the domain", "allowed: [0, inf) m"],
    ),
    (
        "stall angles inconsistent",
        lambda c: c["model"]["aero"].update(stall_angle_min=20.0),
        ["model.aero: stall_angle_min = 20.0 >= stall_angle_max = 13.0 (deg)"],
    ),
    (
        "one job per point",
        lambda c: og(c).update(chunk_size=1, pitch={"min": 0.0, "max": 15.0, "step": 0.25}),
        ["studies.operating_grid.chunk_size: 1 makes 1464 chunk jobs", "at most 1000"],
    ),
    (
        "too few modes",
        lambda c: c["model"].update(n_modes=2),
        ["model.n_modes: 2 is less than the minimum of 4", "assumed clamped-free modes"],
    ),
    (
        "friction neither laminar nor a number",
        lambda c: c["model"]["aero"].update(friction="turbulent"),
        ["model.aero.friction: 'turbulent' is not valid", "'laminar'"],
    ),
    (
        "enabled not a boolean",
        lambda c: og(c).update(enabled="yes"),
        ["studies.operating_grid.enabled: 'yes' is not of type 'boolean'"],
    ),
    (
        "analysis stage names a study that is not a Monte Carlo",
        lambda c: c["sensitivity"].update(study="operating_grid"),
        [
            "sensitivity.study: 'operating_grid' - must name a monte_carlo study",
            "or set sensitivity.enabled: false",
        ],
    ),
    (
        "sensitivity species without an operating speed",
        lambda c: c["sensitivity"].update(species=["aeshna_multicolor", "sympetrum_frequens"]),
        ["sensitivity.operating_point.speed: no speed for aeshna_multicolor"],
    ),
    # -- non-finite numbers (YAML .nan, .inf, 1e999): JSON schema alone lets them through
    (
        "NaN density",
        lambda c: c["model"]["material"].update(density=math.nan),
        ["model.material.density: nan (YAML .nan/.inf) is not a finite number", "(0, 20000]"],
    ),
    (
        "NaN coefficient of variation",
        lambda c: mc(c)["parameters"]["thickness"].update(cov=math.nan),
        ["studies.monte_carlo.parameters.thickness.cov: nan (YAML .nan/.inf) is not a finite"],
    ),
    (
        "NaN voltage",
        lambda c: c["sensitivity"]["operating_point"].update(voltage=math.nan),
        ["sensitivity.operating_point.voltage: nan (YAML .nan/.inf) is not a finite number"],
    ),
    (
        "NaN axis value",
        lambda c: og(c).update(voltage={"values": [1.0, math.nan]}),
        ["studies.operating_grid.voltage.values[1]: nan (YAML .nan/.inf) is not a finite"],
    ),
    (
        "infinite axis bound",
        lambda c: og(c).update(speed={"min": 2.0, "max": math.inf, "num": 3}),
        ["studies.operating_grid.speed.max: inf (YAML .nan/.inf) is not a finite number"],
    ),
    (
        "infinite stall angle (null switches stall off)",
        lambda c: c["model"]["aero"].update(stall_angle_min=-math.inf),
        ["model.aero.stall_angle_min: -inf", "(write null to switch stall off)"],
    ),
    (
        "NaN uncertainty tolerance",
        lambda c: c["uncertainty"]["atol"].update(thrust=math.nan),
        ["uncertainty.atol.thrust: nan (YAML .nan/.inf) is not a finite number"],
    ),
    # -- ranges of the one table (ipmc.study.domains) and cross-references
    (
        "fewer phases than the physics needs",
        lambda c: c["model"].update(n_phase=8),
        ["model.n_phase: 8 is less than the minimum of 16", "in [16, 3600]"],
    ),
    (
        "uncertainty stage names no study",
        lambda c: c["uncertainty"].update(study="monte_carl"),
        [
            "uncertainty.study: 'monte_carl' - must name a monte_carlo study",
            "(did you mean 'monte_carlo'?)",
            "or set uncertainty.enabled: false",
        ],
    ),
    (
        "calibration bound outside the domain",
        lambda c: c["calibration"]["bounds"].update(strain_scale=[0.0, 1.0e-3]),
        ["calibration.bounds.strain_scale: 0.0 is outside the domain", "allowed: (0, 1]"],
    ),
    (
        "calibration bounds reversed",
        lambda c: c["calibration"]["bounds"].update(youngs_modulus=[5.0e9, 1.0e8]),
        ["calibration.bounds.youngs_modulus: [5000000000.0, 100000000.0] - allowed: [lower"],
    ),
    (
        "axis in both forms (a --configfile merged over config/config.yaml)",
        lambda c: og(c).update(speed={"values": [2.0], "min": 2.0, "max": 6.0, "step": 2.0}),
        ["studies.operating_grid.speed: give either `values`", "give one --configfile"],
    ),
    (
        "local surrogate on a sobol design of a size that is not a power of two",
        lambda c: c["sensitivity"]["local_surrogate"].update(design="sobol", n_train=200),
        ["sensitivity.local_surrogate.n_train: 200 - a sobol design needs a power of two"],
    ),
    (
        "unknown surrogate source",
        lambda c: c["sensitivity"].update(surrogate_source="best"),
        ["sensitivity.surrogate_source: 'best' is not allowed; allowed: auto, global, local"],
    ),
    (
        "gate above 1",
        lambda c: c["sensitivity"]["surrogate_gate"].update(q2_min=1.5),
        ["sensitivity.surrogate_gate.q2_min: 1.5 is greater than the maximum of 1"],
    ),
    (
        "surrogate input range with min >= max",
        lambda c: c["surrogates"]["inputs"].update(voltage={"min": 5.0, "max": 2.0}),
        ["surrogates.inputs.voltage: min = 5.0 >= max = 2.0", "allowed: min < max"],
    ),
    # -- the fidelity stage
    (
        "fidelity stage names a study that is not a Monte Carlo",
        lambda c: c["fidelity"].update(study="material_sweeps"),
        [
            "fidelity.study: 'material_sweeps' - must name a monte_carlo study",
            "or set fidelity.enabled: false",
        ],
    ),
    (
        "fidelity input range with min >= max",
        lambda c: c["fidelity"]["inputs"].update(speed={"min": 6.0, "max": 6.0}),
        ["fidelity.inputs.speed: min = 6.0 >= max = 6.0", "allowed: min < max"],
    ),
    (
        "odd UVLM time steps with the time-step extrapolation",
        lambda c: c["fidelity"]["uvlm"].update(steps_per_cycle=25, time_extrapolation=True),
        ["fidelity.uvlm.steps_per_cycle: 25 - time_extrapolation", "an even number >= 16"],
    ),
    (
        "UVLM panels beyond the table",
        lambda c: c["fidelity"]["uvlm"].update(n_spanwise=65),
        ["fidelity.uvlm.n_spanwise: 65 is greater than the maximum of 64", "in [1, 64]"],
    ),
    (
        "a Sobol fidelity design of a size that is not a power of two",
        lambda c: c["fidelity"]["design"].update(kind="sobol", n_train=48),
        ["fidelity.design.n_train: 48 - design 'sobol' needs a power of two"],
    ),
    (
        "a cambered section for the flat-plate UVLM",
        lambda c: c["model"]["aero"].update(zero_lift_angle=2.0),
        ["model.aero.zero_lift_angle: 2.0 - the fidelity stage's UVLM wing is a flat plate"],
    ),
    (
        "a fidelity target the UVLM does not compute",
        lambda c: c["fidelity"].update(targets=["lift", "frequency"]),
        ["fidelity.targets[1]: 'frequency' is not allowed"],
    ),
]


@pytest.mark.parametrize(("mutate", "expected"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_config_is_refused_with_a_precise_message(mutate, expected):
    config = copy.deepcopy(BASE)
    mutate(config)
    with pytest.raises(ConfigError) as info:
        check_config(config, SCHEMA)
    message = str(info.value)
    for text in expected:
        assert text in message


def test_every_problem_is_reported_at_once():
    config = copy.deepcopy(BASE)
    og(config)["chunk_size"] = 0
    mc(config)["design"] = "halton"
    with pytest.raises(ConfigError) as info:
        check_config(config, SCHEMA)
    assert len(info.value.problems) == 2
    assert "invalid configuration (2 problems)" in str(info.value)


@pytest.mark.parametrize(
    "paths", [("config/config.yaml",), ("config/config.yaml", "config/test.yaml")], ids=str
)
def test_shipped_configs_are_valid(paths):
    config = load_configs(*(REPO / path for path in paths))  # the tiny study: the overlay merged
    check_config(config, SCHEMA)
    assert set(config["studies"]) == {
        "frequency_response",
        "operating_grid",
        "material_sweeps",
        "monte_carlo",
    }


def test_defaults_are_filled_in():
    config = {
        "studies": {"grid": {"kind": "operating_grid"}},
        # the stages built on a Monte-Carlo study must be switched off without one
        "uncertainty": {"enabled": False},
        "sensitivity": {"enabled": False},
        "surrogates": {"enabled": False},
        "design": {"enabled": False},
        "fidelity": {"enabled": False},
    }
    check_config(config, SCHEMA)
    grid = config["studies"]["grid"]
    assert grid["voltage"] == {"min": 0.5, "max": 7.0, "step": 0.5}
    assert grid["method"] == ["section75", "strip"] and grid["enabled"] is True
    assert config["model"]["material"]["youngs_modulus"] == 4.546e8
    assert config["execution"]["debug_delay_s"] == 0.0


def test_schema_defaults_are_the_physics_defaults():
    """The config's nominal model is the package's: no second source of truth drifts."""
    schema = load_schema(SCHEMA)["$defs"]
    material = {k: v["default"] for k, v in schema["material"]["properties"].items()}
    assert material == dataclasses.asdict(IPMC())
    aero = {k: v["default"] for k, v in schema["aero"]["properties"].items()}
    physics = dataclasses.asdict(AeroParams())
    for angle in ("zero_lift_angle", "stall_angle_max"):  # config in degrees
        physics[angle] = pytest.approx(math.degrees(physics[angle]))
    physics["stall_angle_min"] = None  # -inf: no lower stall
    assert aero == physics


def test_spec_hash_ignores_execution_knobs_and_the_enabled_flag():
    a = check_config(copy.deepcopy(BASE), SCHEMA)
    b = copy.deepcopy(BASE)
    b["execution"]["debug_delay_s"] = 3.0
    og(b)["enabled"] = True
    b = check_config(b, SCHEMA)
    assert sha256_of(study_spec(a, "operating_grid")) == sha256_of(study_spec(b, "operating_grid"))
    og(b)["chunk_size"] = 31
    assert sha256_of(study_spec(a, "operating_grid")) != sha256_of(study_spec(b, "operating_grid"))


def _walk(node, path=()):
    if isinstance(node, dict):
        yield path, node
        for key, value in node.items():
            yield from _walk(value, (*path, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from _walk(value, (*path, i))


def test_schema_is_strict_and_states_units_and_bounds():
    for path, node in _walk(load_schema(SCHEMA)):
        if "properties" in node and "allOf" not in path and "if" not in path:
            dispatcher = path == ("$defs", "study")  # each kind's own schema is strict
            assert node.get("additionalProperties") is False or dispatcher, path
        if node.get("type") in ("number", "integer") and "properties" in path[-2:-1]:
            assert "[" in node.get("description", ""), f"no unit in {path}"
            bounded = {"minimum", "exclusiveMinimum"} & set(node) or "maximum" in node
            assert bounded or path[-1] in ("min", "max", "mean", "lower", "upper"), path


# -- probability mass outside the input's domain (issue 20) -------------------------------------


def _with_thickness(dist: dict) -> dict:
    config = copy.deepcopy(BASE)
    mc(config)["parameters"]["thickness"] = dist
    return config


@pytest.mark.parametrize(
    ("dist", "mass"),
    [
        # closed forms: Phi(-(1 - 0) / (cov * 1)) below a multiplier of zero
        ({"distribution": "normal", "mean": 1.0, "cov": 0.25}, 0.5 * math.erfc(4 / math.sqrt(2))),
        ({"distribution": "normal", "mean": 1.0, "cov": 2.0}, 0.5 * math.erfc(0.5 / math.sqrt(2))),
        ({"distribution": "normal", "mean": -1.0, "cov": 0.05}, 1.0),
        # absolute draw of the thickness in (0, inf): P(x < 0) of a normal of mean 1 mm, std 0.5
        ({"distribution": "normal", "mean": 1e-3, "cov": 0.5, "relative": False}, 0.0228),
    ],
)
def test_a_marginal_with_mass_outside_the_domain_is_refused(dist, mass):
    with pytest.raises(ConfigError) as info:
        check_config(_with_thickness(dist), SCHEMA)
    (problem,) = info.value.problems
    assert problem.startswith("studies.monte_carlo.parameters.thickness: this normal marginal")
    assert f"puts {mass:.3g} of its probability" in problem
    assert "use a lognormal (always > 0) or a truncnorm" in problem


@pytest.mark.parametrize(
    "dist",
    [
        # Phi(-5) = 2.9e-7 below zero: under the 1e-6 bound
        {"distribution": "normal", "mean": 1.0, "cov": 0.2},
        {"distribution": "lognormal", "mean": 1.0, "cov": 3.0},  # never <= 0
        {"distribution": "truncnorm", "mean": 1.0, "cov": 2.0, "lower": 0.1, "upper": 3.0},
    ],
)
def test_a_marginal_inside_the_domain_is_accepted(dist):
    check_config(_with_thickness(dist), SCHEMA)


def test_an_absolute_marginal_is_checked_against_both_bounds():
    # suction efficiency in [0, 1]: a normal of mean 0.9, std 0.09 puts Phi(-1.11) above 1
    dist = {"distribution": "normal", "mean": 0.9, "cov": 0.1, "relative": False}
    config = copy.deepcopy(BASE)
    mc(config)["parameters"]["suction_efficiency"] = dist
    with pytest.raises(ConfigError, match=r"puts 0\.133 of its probability outside \[0, 1\]"):
        check_config(config, SCHEMA)
