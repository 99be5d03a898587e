"""The one table of input ranges (ipmc.study.domains.DOMAINS) against its three copies' users:
the config schema (bounds and descriptions, with a diff on disagreement), the physics'
own checks (which it must lie inside, agreeing where the bounds coincide), and the cubes'
domain mask."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from ipmc.physics import uvlm, uvlm_lattice
from ipmc.physics.aero import AeroParams
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.structure import frequency_response, natural_frequencies
from ipmc.physics.wing import performance
from ipmc.seed import SPECIES
from ipmc.study.config import check_config, load_schema, study_spec
from ipmc.study.cube import evaluate_points
from ipmc.study.domains import DOMAINS, Domain
from ipmc.study.experiments import PARAMETERS

REPO = Path(__file__).resolve().parents[2]
SCHEMA = load_schema(REPO / "workflow/schemas/config.schema.yaml")
BEAM = SPECIES["validation_beam"]
DEGREES = {"zero_lift_angle", "stall_angle_max", "stall_angle_min", "pitch"}
UVLM_COUNTS = ("n_chordwise", "n_spanwise", "steps_per_cycle", "n_cycles")

# -- the table against the schema ------------------------------------------------------------


def _walk(node, path=()):
    if isinstance(node, dict):
        yield path, node
        for key, value in node.items():
            yield from _walk(value, (*path, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from _walk(value, (*path, i))


def _schema_bounds(node: dict) -> dict:
    keys = ("minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum")
    return {k: node[k] for k in keys if k in node}


def _table_bounds(domain: Domain) -> dict:
    bounds = {}
    if math.isfinite(domain.lower):
        bounds["minimum" if domain.lower_inclusive else "exclusiveMinimum"] = domain.lower
    if math.isfinite(domain.upper):
        bounds["maximum" if domain.upper_inclusive else "exclusiveMaximum"] = domain.upper
    return bounds


_INTERVAL = re.compile(
    r"([\[(])\s*(-?[\d.]+(?:e[+-]?\d+)?|-?inf),\s*(-?[\d.]+(?:e[+-]?\d+)?|inf)\s*([\])])"
)


def _interval_of(text: str):
    """The first interval written in a description, as (lower, upper, lower_in, upper_in)."""
    m = _INTERVAL.search(text)
    if not m:
        return None
    return float(m[2]), float(m[3]), m[1] == "[", m[4] == "]"


def _table_interval(domain: Domain):
    upper_in = domain.upper_inclusive and math.isfinite(domain.upper)
    return float(domain.lower), float(domain.upper), domain.lower_inclusive, upper_in


ANNOTATED = [(path, node) for path, node in _walk(SCHEMA) if "x-domain" in node]


def test_the_schema_marks_the_domains_it_uses():
    named = {node["x-domain"] for _, node in ANNOTATED}
    assert set(named) <= set(DOMAINS), set(named) - set(DOMAINS)
    # every input the config can set is marked (the geometry by the design search's bounds)
    expected = set(DOMAINS)
    assert named == expected, expected - named
    assert len(ANNOTATED) >= 40  # model, axes, per-species speeds, stages: many copies


def test_schema_bounds_and_descriptions_agree_with_the_table():
    diff = []
    for path, node in ANNOTATED:
        domain = DOMAINS[node["x-domain"]]
        where = "/".join(map(str, path))
        schema, table = _schema_bounds(node), _table_bounds(domain)
        if schema != table:
            diff.append(f"{where}: schema {schema}  table {table}")
        if domain.integer and node.get("type") != "integer":
            diff.append(f"{where}: type {node.get('type')!r}  table: integer")
        text = node.get("description", "")
        written = _interval_of(text)
        if written != _table_interval(domain):
            diff.append(f"{where}: description {text!r}  table {domain.interval}")
    assert not diff, "schema and ipmc.study.domains.DOMAINS disagree:\n" + "\n".join(diff)


def _domains_below(node, seen=None) -> set[str]:
    """Every x-domain reachable from ``node`` ($ref, allOf/anyOf/oneOf, nested schemas)."""
    seen = set() if seen is None else seen
    if not isinstance(node, dict) or id(node) in seen:
        return set()
    seen.add(id(node))
    found = {node["x-domain"]} if "x-domain" in node else set()
    if "$ref" in node:
        target = SCHEMA
        for part in node["$ref"].removeprefix("#/").split("/"):
            target = target[part]
        found |= _domains_below(target, seen)
    for key in ("allOf", "anyOf", "oneOf"):
        for sub in node.get(key, []):
            found |= _domains_below(sub, seen)
    for key in ("properties",):
        for sub in node.get(key, {}).values():
            found |= _domains_below(sub, seen)
    for key in ("items", "additionalProperties"):
        found |= _domains_below(node.get(key), seen)
    return found


def test_every_schema_property_named_after_an_input_uses_its_domain():
    missing = []
    for path, node in _walk(SCHEMA):
        if path[-1:] != ("properties",) or path[-2:-1] == ("targets",):  # targets: output names
            continue
        for name, sub in node.items():
            if name in DOMAINS and name not in _domains_below(sub):
                missing.append("/".join(map(str, (*path, name))))
    assert not missing, "numbers without the x-domain of their name:\n" + "\n".join(missing)


def test_the_checker_sees_a_disagreement():
    # the comparison above would pass vacuously if it compared nothing or the wrong way round
    assert _schema_bounds({"exclusiveMinimum": 0, "maximum": 8}) != _table_bounds(
        DOMAINS["voltage"]
    )
    assert _interval_of("drive amplitude [V], in (0, 7]") == _table_interval(DOMAINS["voltage"])
    assert _interval_of("in [16, 3600] (x)") == _table_interval(DOMAINS["n_phase"])
    assert _interval_of("in (0, 1e12]") == _table_interval(DOMAINS["youngs_modulus"])


def test_parameters_are_the_table_entries_and_the_schema_names():
    assert all(PARAMETERS[n] is DOMAINS[n] for n in PARAMETERS)
    assert set(SCHEMA["$defs"]["parameter_name"]["enum"]) == set(PARAMETERS)


# -- the table against the physics' own checks ------------------------------------------------


def _physics(name: str, value) -> None:
    """Give ``value`` (config units) of input ``name`` to the physics; raises if refused."""
    group = DOMAINS[name].group
    si = math.radians(value) if name in DEGREES and math.isfinite(value) else value
    if group == "material":
        IPMC(**{name: value})
    elif group == "geometry":
        fields = {k: getattr(BEAM, k) for k in ("length", "width", "thickness", "clamp_length")}
        Wing(**{**fields, name: value})
    elif name == "stall_angle_min":  # < stall_angle_max is a separate rule: lift it out
        AeroParams(stall_angle_min=si, stall_angle_max=math.inf)
    elif name == "stall_angle_max":
        AeroParams(stall_angle_max=si, stall_angle_min=-math.inf)
    elif group == "aero":
        AeroParams(**{name: si})
    elif name == "frequency":
        frequency_response(BEAM, IPMC(), frequency=value, voltage=1.0)
    elif name == "n_modes":
        natural_frequencies(BEAM, IPMC(), n_modes=value)
    elif name in UVLM_COUNTS:  # the UVLM's own check of its discretisation (runs nothing)
        settings = {**uvlm.DEFAULTS, "time_extrapolation": False, name: value}
        uvlm_lattice._check_discretisation(**settings)
    else:  # voltage, pitch, speed, n_phase, n_strips
        kwargs = {"pitch": 0.1, "speed": 3.0, "voltage": 1.0, "n_phase": 16, "n_strips": 2}
        kwargs[name] = si
        performance(BEAM, IPMC(), method="strip", **kwargs)


def _accepts(name: str, value) -> bool:
    try:
        with np.errstate(all="ignore"):  # extreme but valid inputs (5e-324 m/s) overflow
            _physics(name, value)
    except (ValueError, TypeError):
        return False
    return True


def _step(domain: Domain, x, direction: float):
    """The next value after ``x`` towards ``direction`` (the next integer for counts)."""
    if domain.integer:
        return int(x + math.copysign(1, direction))
    return float(np.nextafter(x, direction))


def _inside(domain: Domain) -> list:
    lo = domain.lower if domain.lower_inclusive else _step(domain, domain.lower, math.inf)
    if not math.isfinite(domain.upper):
        hi = 1e300
    else:
        hi = domain.upper if domain.upper_inclusive else _step(domain, domain.upper, -math.inf)
    mid = (lo + hi) / 2 if math.isfinite(domain.upper) else 2 * lo + 1.0
    return [lo, int(mid) if domain.integer else mid, hi]


@pytest.mark.parametrize("name", sorted(DOMAINS))
def test_the_table_lies_inside_the_physics_domain(name):
    domain = DOMAINS[name]
    for value in _inside(domain):
        assert domain.contains(value), (name, value)
        assert _accepts(name, value), f"{name} = {value}: in the table, refused by the physics"


@pytest.mark.parametrize("name", sorted(DOMAINS))
def test_where_a_bound_is_the_physics_own_both_draw_it_at_the_same_value(name):
    """Beyond each finite bound: if the physics refuses the second value out but takes the
    first, its bound is the table's with a different inclusivity - a disagreement. (If it
    takes both, the table's bound is the project's plausibility limit, stricter on purpose.)"""
    domain = DOMAINS[name]
    bounds = [(domain.lower, domain.lower_inclusive, -math.inf)]
    if math.isfinite(domain.upper):
        bounds.append((domain.upper, domain.upper_inclusive, math.inf))
    for bound, inclusive, outward in bounds:
        first = _step(domain, bound, outward) if inclusive else bound
        second = _step(domain, first, outward)
        assert not domain.contains(first) and not domain.contains(second)
        assert _accepts(name, first) is False or _accepts(name, second) is True, (
            f"{name}: the physics refuses {second} but takes {first}, which the table refuses"
        )


@pytest.mark.parametrize("name", sorted(DOMAINS))
def test_both_refuse_non_finite_values(name):
    domain = DOMAINS[name]
    for value in (math.nan, math.inf, -math.inf):
        assert not domain.contains(value)
        if name.startswith("stall_angle") and math.isinf(value):
            continue  # +-inf is the physics' "no stall" (null in the config), not a number
        assert not _accepts(name, value), (name, value)


def test_the_seed_physics_defaults_lie_in_the_table():
    for name in ("density", "youngs_modulus", "loss_factor", "strain_scale", "permittivity"):
        assert DOMAINS[name].contains(getattr(IPMC(), name)), name
    for species in SPECIES.values():
        for name in ("length", "width", "thickness", "clamp_length"):
            assert DOMAINS[name].contains(getattr(species, name)), name


# -- the domain object and the cubes' mask ---------------------------------------------------


def test_domain_contains_parse_and_check_at_the_bounds():
    voltage, n_phase = DOMAINS["voltage"], DOMAINS["n_phase"]
    np.testing.assert_array_equal(
        voltage.contains([0.0, 5e-324, 7.0, np.nextafter(7.0, 8.0), np.nan]),
        [False, True, True, False, False],
    )
    np.testing.assert_array_equal(n_phase.contains([15, 16, 16.5, 3600, 3601]), [0, 1, 0, 1, 0])
    assert voltage.parse("7") == 7.0 and n_phase.parse("16") == 16
    with pytest.raises(ValueError, match=r"1e308 is out of range; allowed: \(0, 7\] V"):
        voltage.parse("1e308")
    with pytest.raises(ValueError, match="nan is not a finite number"):
        voltage.parse("nan")
    with pytest.raises(ValueError, match=r"'16.5' is not an integer; allowed: an integer in"):
        n_phase.parse("16.5")
    assert n_phase.check("n_phase", 180) == 180
    with pytest.raises(TypeError, match=r"n_phase must be an integer, got 180\.0"):
        n_phase.check("n_phase", 180.0)
    with pytest.raises(ValueError, match=r"n_phase = 8 is out of range; allowed: an integer in"):
        n_phase.check("n_phase", 8)
    with pytest.raises(TypeError, match="voltage must be a number"):
        voltage.check("voltage", "1")


def test_a_point_outside_the_table_is_masked_not_evaluated():
    config = {
        "studies": {"probe": {"kind": "operating_grid"}},
        "model": {"n_phase": 16},
        **{
            stage: {"enabled": False}
            for stage in ("uncertainty", "sensitivity", "surrogates", "design", "fidelity")
        },
    }
    check_config(config, REPO / "workflow/schemas/config.schema.yaml")
    # voltage 8 V, pitch 50 deg and speed 0 are outside the table's (0, 7], [-45, 45], (0, 100]
    points = {
        "species": "validation_beam",
        "aero_method": "section75",
        "voltage": np.array([1.0, 8.0, 1.0, 1.0]),
        "pitch": np.array([6.5, 6.5, 50.0, 6.5]),
        "speed": np.array([3.0, 3.0, 3.0, 0.0]),
    }
    out, reason = evaluate_points(points, study_spec(config, "probe"))
    np.testing.assert_array_equal(reason, [0, 1, 1, 1])  # 1: input_out_of_domain
    assert np.isfinite(out["lift"][0]) and np.isnan(out["lift"][1:]).all()


@pytest.mark.parametrize("text", ["1_0", " 5", "5 ", "\u0665", "0x5", "5V", ""])
def test_a_command_line_number_is_plain_ascii_digits(text):
    # the fault: Python's float() read "--voltage 1_0" as 10 V (PEP 515 digit separators)
    with pytest.raises(ValueError, match=r"is not a number; allowed: \(0, 7\] V .*no '_'"):
        DOMAINS["voltage"].parse(text)
    with pytest.raises(ValueError, match=r"is not an integer; allowed: an integer in"):
        DOMAINS["n_phase"].parse(text.replace("5", "50"))


PLAIN_FORMS = [("5", 5.0), ("+5", 5.0), (".5", 0.5), ("5.", 5.0), ("5e-1", 0.5), ("5E-1", 0.5)]


@pytest.mark.parametrize("text, value", PLAIN_FORMS)
def test_every_plain_form_of_a_number_is_still_read(text, value):
    assert DOMAINS["voltage"].parse(text) == value


def test_a_long_bad_value_is_not_echoed_in_full():
    text = "9" * 100_000
    for parse in (DOMAINS["voltage"].parse, DOMAINS["n_phase"].parse):
        with pytest.raises(ValueError) as info:
            parse(text + "x")
        message = str(info.value)
        assert len(message) < 300 and "(100001 characters)" in message
    with pytest.raises(ValueError, match=r"^.9{40}.\.\.\. \(100000 characters\) is not a finite"):
        DOMAINS["voltage"].parse(text)
