"""Study configuration: strict validation, defaults, and the per-study specification.

:func:`check_config` runs before Snakemake builds any job (``Snakefile``): it validates the
config against ``workflow/schemas/config.schema.yaml`` (JSON schema, draft 2020-12), fills the
schema's defaults in place, then applies the checks a JSON schema cannot express (``min <=
max``, a whole number of steps, Sobol sample counts, keys that refer to other keys, values
inside the domains of :data:`ipmc.study.domains.DOMAINS`). Every problem is reported at once,
one line each, naming the key path, the value and what is allowed. A ``number`` of the schema is
a *finite* number here (JSON schema lets YAML's ``.nan`` and ``.inf`` through): nowhere in the
config is infinity meaningful (stall switched off is ``null``).

:func:`check_sources` reads the config files and the ``--config`` entries again, with a YAML
reader that refuses a key given twice (Snakemake's, like every YAML loader, silently keeps the
last copy); :func:`load_config` reads one file that way.

:func:`study_spec` resolves one study into a self-contained, canonical, JSON-able specification
(the study's section plus the part of the ``model`` section it uses): the input of
:mod:`ipmc.study.experiments` and :mod:`ipmc.study.cube`; without its chunking
(:func:`result_spec`) it is what ``config_sha256`` hashes and what the jobs' ``params`` hold.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import itertools
import json
import math
import re
from collections.abc import Mapping
from decimal import Decimal, InvalidOperation
from pathlib import Path

from ipmc.study.config_fidelity import check_fidelity
from ipmc.study.design_config import check_design
from ipmc.study.domains import DOMAINS
from ipmc.study.experiments import axis_values, n_chunks

__all__ = [
    "EXECUTION_KEYS",
    "MAX_CHUNKS",
    "ConfigError",
    "canonical_json",
    "check_config",
    "check_sources",
    "duplicate_keys",
    "enabled_studies",
    "load_config",
    "load_schema",
    "result_spec",
    "sha256_of",
    "study_names",
    "study_spec",
    "validate_schema",
]

MAX_CHUNKS = 1000
"""Most chunk jobs one study may create (Snakemake costs ~1-2 s per job: never a job per point)."""

KINDS = ("frequency_response", "operating_grid", "material_sweeps", "monte_carlo")


class ConfigError(ValueError):
    """The configuration is invalid; the message lists every problem, one per line."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        n = len(self.problems)
        head = f"invalid configuration ({n} problem{'s' if n != 1 else ''}):"
        super().__init__("\n".join([head, *(f"  - {p}" for p in self.problems)]))


# --------------------------------------------------------------------------------------------
# JSON schema with readable messages
# --------------------------------------------------------------------------------------------


def load_schema(path: str | Path) -> dict:
    """Read the YAML (or JSON) schema file."""
    import yaml

    with open(path, encoding="utf-8") as f:
        return yaml.safe_load(f)


# --------------------------------------------------------------------------------------------
# Config sources read strictly: a key given twice is an error, not "the last copy wins"
# --------------------------------------------------------------------------------------------


def duplicate_keys(text: str, source: str, *, loader=None, prefix=()) -> list[str]:
    """Problems of the keys given twice in one mapping of the YAML (or JSON) ``text``.

    One line each: ``<source>, line L, column C: duplicate key <key path> (first given at
    line M, column N)``; the key path starts with ``prefix``.
    ``loader`` resolves the keys' types (default ``yaml.SafeLoader``: ``1`` and ``"1"`` are
    different keys); aliases are followed once. Text that is not YAML gives no problem
    here (the loader that reads it reports the syntax error).
    """
    import yaml

    try:
        root = yaml.compose(text, Loader=loader or yaml.SafeLoader)
    except yaml.YAMLError:
        return []
    problems: list[str] = []
    visited: set[int] = set()

    def walk(node, path):
        if node is None or id(node) in visited:
            return
        visited.add(id(node))
        if isinstance(node, yaml.SequenceNode):
            for i, item in enumerate(node.value):
                walk(item, [*path, i])
        if not isinstance(node, yaml.MappingNode):
            return
        first: dict = {}
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":  # `<<: *anchor` is not a key
                walk(value_node, path)
                continue
            key = (key_node.tag, key_node.value) if isinstance(key_node, yaml.ScalarNode) else None
            mark = key_node.start_mark
            if key is not None and key in first:
                problems.append(
                    f"{source}, {_where(mark)}: duplicate key {_key_path([*path, key[1]])} "
                    f"(first given at {first[key]}); YAML would silently keep only the last "
                    "copy - merge the two or rename one"
                )
            elif key is not None:
                first[key] = _where(mark)
            walk(value_node, [*path, key_node.value])

    walk(root, list(prefix))
    return problems


def _where(mark) -> str:
    return f"line {mark.line + 1}, column {mark.column + 1}"


def _override_problems(entries) -> list[str]:
    """Duplicate keys of Snakemake's ``--config key=value`` entries (within and across)."""
    import yaml

    problems, seen = [], {}
    for i, entry in enumerate(entries or (), 1):
        key, sep, value = str(entry).partition("=")
        if not sep:
            continue  # Snakemake refuses it itself
        if key in seen:
            problems.append(
                f"--config entry {i} ({key}=...): key {key!r} was already given by entry "
                f"{seen[key]}; Snakemake merges the two, the later values silently replacing "
                "the earlier ones - give each key once"
            )
        seen.setdefault(key, i)
        # Snakemake strips quotes and reads the value with yaml's BaseLoader (all strings)
        value = value.strip("'\"")
        source = f"--config {key}=..."
        problems += duplicate_keys(value, source, loader=yaml.BaseLoader, prefix=[key])
    return problems


def check_sources(configfiles, overrides=()) -> None:
    """Refuse a key given twice in any config file or ``--config`` entry (ConfigError).

    ``configfiles`` are the files Snakemake read (``workflow.configfiles``: the ``--configfile``
    files and the Snakefile's ``configfile:``), ``overrides`` the raw ``--config`` entries
    (``workflow.config_settings.config_args``); each problem names the file (or entry), the
    line and the key path.
    """
    problems = []
    for path in dict.fromkeys(Path(p).resolve() for p in configfiles):
        if path.is_file():
            problems += duplicate_keys(path.read_text(encoding="utf-8"), str(path))
    problems += _override_problems(overrides)
    if problems:
        raise ConfigError(problems)


def load_config(path: str | Path) -> dict:
    """Read a config file (YAML or JSON), refusing duplicate keys (ConfigError)."""
    import yaml

    text = Path(path).read_text(encoding="utf-8")
    problems = duplicate_keys(text, str(path))
    if problems:
        raise ConfigError(problems)
    return yaml.safe_load(text)


def _key_path(path) -> str:
    text = ""
    for part in path:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "<top level>"


def _short(value) -> str:
    text = json.dumps(value, default=str) if not isinstance(value, str) else repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _looks_numeric(value) -> bool:
    if not isinstance(value, str):
        return False
    try:
        float(value)
    except ValueError:
        return False
    return True


def _format_schema_error(error) -> str:
    where = _key_path(error.absolute_path)
    schema = error.schema if isinstance(error.schema, Mapping) else {}
    allowed = " ".join(str(schema.get("description", "")).split())
    v = error.validator
    if v == "additionalProperties" and schema.get("additionalProperties") is False:
        keys = sorted(schema.get("properties", {}))
        extra = sorted(set(error.instance) - set(keys))
        hints = []
        for key in extra:
            close = difflib.get_close_matches(str(key), keys, n=1)
            hints.append(f"{key!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
        return f"{where}: unknown key {', '.join(hints)}; allowed keys: {', '.join(keys)}"
    if v == "enum":
        choices = [str(c) for c in error.validator_value]
        close = difflib.get_close_matches(str(error.instance), choices, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        choices_text = ", ".join(choices)
        return f"{where}: {_short(error.instance)} is not allowed{hint}; allowed: {choices_text}"
    if v == "type" and _looks_numeric(error.instance):
        return (
            f"{where}: {error.instance!r} is a string, not a number - YAML reads exponents "
            f"only with a dot and a sign (write e.g. 1.0e-5, 4.5e+8), and Snakemake reads "
            f"every value inside a --config mapping as a string (use a --configfile); "
            f"allowed: {allowed}"
        )
    if v == "type" and isinstance(error.instance, float) and not math.isfinite(error.instance):
        hint = " (write null to switch stall off)" if "stall_angle" in where else ""
        return (
            f"{where}: {error.instance} (YAML .nan/.inf) is not a finite number{hint}; "
            f"every number of the config must be finite; allowed: {allowed}"
        )
    if v == "required":
        return f"{where}: missing key ({error.message})"
    shown = _short(error.instance)
    message = error.message
    # jsonschema's messages mostly start with the value itself: show it once
    for prefix in (repr(error.instance), shown):
        if message.startswith(prefix):
            message = message[len(prefix) :].lstrip()
            break
    text = f"{where}: {shown} {message}"
    if v == "propertyNames" or v == "pattern":
        text = f"{where}: {error.message}"
    return f"{text}; allowed: {allowed}" if allowed else text


def _finite_number(checker, instance) -> bool:
    """JSON schema's ``number``, without NaN and +-inf (YAML's ``.nan``, ``.inf``, ``1e999``)."""
    from jsonschema import Draft202012Validator

    number = Draft202012Validator.TYPE_CHECKER.is_type(instance, "number")
    return number and (not isinstance(instance, float) or math.isfinite(instance))


def _validator(schema: Mapping, fill_defaults: bool):
    from jsonschema import Draft202012Validator, validators

    checker = Draft202012Validator.TYPE_CHECKER.redefine("number", _finite_number)
    finite = validators.extend(Draft202012Validator, type_checker=checker)
    if not fill_defaults:
        return finite(schema)
    validate_properties = finite.VALIDATORS["properties"]

    def set_defaults(validator, properties, instance, subschema):
        # Same rule as snakemake.utils.validate: a property absent from the config takes the
        # schema's `default` (deep-copied: defaults are never shared between studies).
        if isinstance(instance, dict):
            for name, prop in properties.items():
                if isinstance(prop, Mapping) and "default" in prop:
                    instance.setdefault(name, copy.deepcopy(prop["default"]))
        yield from validate_properties(validator, properties, instance, subschema)

    cls = validators.extend(finite, {"properties": set_defaults})
    return cls(schema)


def validate_schema(config: dict, schema: Mapping, *, fill_defaults: bool = True) -> list[str]:
    """Problems of ``config`` against ``schema`` (empty when valid); fills defaults in place."""
    errors = list(_validator(schema, False).iter_errors(config))
    if errors:
        errors.sort(key=lambda e: (list(map(str, e.absolute_path)), e.validator))
        return list(dict.fromkeys(_format_schema_error(e) for e in errors))
    if fill_defaults:
        _validator(schema, True).validate(config)
    return []


# --------------------------------------------------------------------------------------------
# Checks beyond JSON schema
# --------------------------------------------------------------------------------------------


def _check_axis(path: str, axis: Mapping, problems: list[str]) -> None:
    keys = set(axis)
    if "values" in keys:
        other = sorted(keys - {"values"})
        if other:
            problems.append(
                f"{path}: give either `values` or `min`/`max` with `step` or `num`, not both "
                f"(found values and {', '.join(other)}). Several --configfile options are "
                "merged key by key, so an axis written in one form in one file and in the "
                "other form in the next gets both: write this axis in the same form in every "
                "file, or give one --configfile"
            )
            return
        values = list(axis["values"])
        if any(b <= a for a, b in itertools.pairwise(values)):
            problems.append(f"{path}.values: {_short(values)} - must be strictly increasing")
        return
    missing = [k for k in ("min", "max") if k not in keys]
    if missing:
        problems.append(
            f"{path}: {_short(dict(axis))} - missing {', '.join(missing)}; an axis is "
            "{values: [...]}, {min, max, step} or {min, max, num[, scale]}"
        )
        return
    lo, hi = axis["min"], axis["max"]
    if lo > hi:
        problems.append(f"{path}: min = {lo} > max = {hi}; allowed: min <= max")
        return
    if ("step" in keys) == ("num" in keys):
        problems.append(
            f"{path}: {_short(dict(axis))} - give exactly one of `step` (spacing) or `num` "
            "(number of values)"
        )
        return
    scale = axis.get("scale", "linear")
    if "step" in keys:
        if scale == "log":
            problems.append(f"{path}.scale: 'log' needs `num`, not `step`")
        try:
            ratio = (Decimal(repr(float(hi))) - Decimal(repr(float(lo)))) / Decimal(
                repr(float(axis["step"]))
            )
        except (InvalidOperation, ZeroDivisionError):
            problems.append(f"{path}.step: {axis['step']} - must be > 0")
            return
        if ratio != ratio.to_integral_value():
            problems.append(
                f"{path}: max - min = {hi - lo:g} is not a whole number of steps of "
                f"{axis['step']} ({float(ratio):g} steps); allowed: max = min + k step"
            )
        elif ratio + 1 > 100000:
            problems.append(f"{path}: {int(ratio) + 1} values - allowed: at most 100000")
        return
    num = axis["num"]
    if num == 1 and lo != hi:
        problems.append(f"{path}: num = 1 needs min == max (got min = {lo}, max = {hi})")
    if num > 1 and lo == hi:
        problems.append(f"{path}: min == max = {lo} with num = {num}; allowed: min < max")
    if scale == "log" and lo <= 0:
        problems.append(f"{path}.min: {lo} - a log axis needs min > 0")


def _check_domain(path: str, name: str, values, problems: list[str]) -> None:
    """One problem for the first of ``values`` outside ``DOMAINS[name]`` (config units)."""
    domain = DOMAINS[name]
    for v in values:
        if not domain.contains(v):
            problems.append(
                f"{path}: {v} is outside the domain of {name}; allowed: {domain.allowed}"
            )
            return


def _check_distribution(path: str, name: str, dist: Mapping, problems: list[str]) -> None:
    kind = dist["distribution"]
    needs = {
        "normal": {"mean", "cov"},
        "lognormal": {"mean", "cov"},
        "uniform": {"lower", "upper"},
        "truncnorm": {"mean", "cov", "lower", "upper"},
    }[kind]
    given = set(dist) - {"distribution", "relative"}
    missing, extra = sorted(needs - given), sorted(given - needs)
    if missing or extra:
        parts = [f"missing {', '.join(missing)}"] * bool(missing)
        parts += [f"unexpected {', '.join(extra)}"] * bool(extra)
        problems.append(
            f"{path}: a {kind} distribution takes {', '.join(sorted(needs))}; {'; '.join(parts)}"
        )
        return
    if kind == "lognormal" and dist["mean"] <= 0:
        problems.append(f"{path}.mean: {dist['mean']} - a lognormal needs mean > 0")
    if "lower" in needs:
        if dist["lower"] >= dist["upper"]:
            problems.append(
                f"{path}: lower = {dist['lower']} >= upper = {dist['upper']}; "
                "allowed: lower < upper"
            )
        elif not dist.get("relative", True):
            _check_domain(f"{path}.lower", name, [dist["lower"]], problems)
            _check_domain(f"{path}.upper", name, [dist["upper"]], problems)
        elif dist["lower"] < 0:
            problems.append(
                f"{path}.lower: {dist['lower']} - a relative draw multiplies the nominal; "
                "allowed: lower >= 0"
            )


def _check_study(name: str, study: dict, problems: list[str]) -> None:
    path = f"studies.{name}"
    kind = study["kind"]
    for key in ("frequency", "voltage", "pitch", "speed"):
        if isinstance(study.get(key), Mapping) and kind != "material_sweeps":
            _check_axis(f"{path}.{key}", study[key], problems)
    if kind == "material_sweeps":
        missing = [s for s in study["species"] if s not in study["speed"]]
        if missing:
            problems.append(
                f"{path}.speed: no speed for species {', '.join(missing)}; every species of "
                f"{path}.species needs one (m/s)"
            )
        params = study["parameters"]
        for pname, setting in params.items():
            mode, axis = next(iter(setting.items()))
            before = len(problems)
            _check_axis(f"{path}.parameters.{pname}.{mode}", axis, problems)
            if mode == "value" and len(problems) == before:
                _check_domain(
                    f"{path}.parameters.{pname}.value", pname, axis_values(axis), problems
                )
        for i, pname in enumerate(study.get("one_at_a_time", [])):
            if pname not in params:
                problems.append(
                    f"{path}.one_at_a_time[{i}]: {pname!r} has no axis in {path}.parameters "
                    f"(defined: {', '.join(params)})"
                )
        seen = set()
        for i, pair in enumerate(study["two_way"]):
            for pname in pair:
                if pname not in params:
                    problems.append(
                        f"{path}.two_way[{i}]: {pname!r} has no axis in {path}.parameters "
                        f"(defined: {', '.join(params)})"
                    )
            if len(set(pair)) != 2:
                problems.append(f"{path}.two_way[{i}]: {pair} - a pair needs two distinct names")
            if frozenset(pair) in seen:
                problems.append(f"{path}.two_way[{i}]: {pair} - repeats an earlier pair")
            seen.add(frozenset(pair))
    if kind == "monte_carlo":
        n = study["n_samples"]
        if study["design"] == "sobol" and n & (n - 1):
            m = n.bit_length() - 1
            problems.append(
                f"{path}.n_samples: {n} - design 'sobol' needs a power of two "
                f"(e.g. {2**m} or {2 ** (m + 1)}); use design 'lhs' or 'random' otherwise"
            )
        for pname, dist in study["parameters"].items():
            _check_distribution(f"{path}.parameters.{pname}", pname, dist, problems)


def _check_model(model: Mapping, problems: list[str]) -> None:
    aero = model["aero"]
    lo, hi = aero["stall_angle_min"], aero["stall_angle_max"]
    if lo is not None and hi is not None and lo >= hi:
        problems.append(
            f"model.aero: stall_angle_min = {lo} >= stall_angle_max = {hi} (deg); "
            "allowed: stall_angle_min < stall_angle_max"
        )


def _check_stages(config: Mapping, problems: list[str]) -> None:
    """Cross-references of the analysis stages that JSON schema cannot express."""
    studies = config["studies"]
    mc = sorted(k for k, v in studies.items() if v.get("kind") == "monte_carlo")
    for section in ("uncertainty", "sensitivity", "surrogates", "fidelity"):
        block = config.get(section)
        if not isinstance(block, Mapping) or not block.get("enabled", True):
            continue
        name = block.get("study")
        if name not in mc:
            close = difflib.get_close_matches(str(name), mc, n=1)
            problems.append(
                f"{section}.study: {_short(name)} - must name a monte_carlo study of "
                f"`studies`{f' (did you mean {close[0]!r}?)' if close else ''}; allowed: "
                f"{', '.join(mc) or '(none defined)'}, or set {section}.enabled: false"
            )
    sens = config.get("sensitivity")
    if isinstance(sens, Mapping) and sens.get("enabled", True):
        speeds = (sens.get("operating_point") or {}).get("speed") or {}
        missing = [sp for sp in sens.get("species", []) if sp not in speeds]
        if missing:
            problems.append(
                f"sensitivity.operating_point.speed: no speed for {', '.join(missing)}; "
                "allowed: a speed [m/s] for every species in sensitivity.species"
            )
        local = sens.get("local_surrogate") or {}
        n_train = local.get("n_train", 0)
        if local.get("design") == "sobol" and n_train & (n_train - 1):
            problems.append(
                f"sensitivity.local_surrogate.n_train: {n_train} - a sobol design needs a power "
                "of two; allowed: 8, 16, ..., 256, ... or design lhs | random"
            )
    _check_calibration_bounds(config.get("calibration"), problems)
    for section in ("surrogates", "fidelity"):
        block = config.get(section)
        if isinstance(block, Mapping) and block.get("enabled", True):
            for name, rng in (block.get("inputs") or {}).items():
                if isinstance(rng, Mapping) and {"min", "max"} <= set(rng):
                    if not rng["min"] < rng["max"]:
                        problems.append(
                            f"{section}.inputs.{name}: min = {rng['min']} >= max = "
                            f"{rng['max']}; allowed: min < max"
                        )
    check_fidelity(config, problems)


def _check_calibration_bounds(block, problems: list[str]) -> None:
    """Bound overrides of the calibration: lower < upper, both inside the parameter's domain."""
    if not isinstance(block, Mapping) or not block.get("enabled", True):
        return
    for name, pair in (block.get("bounds") or {}).items():
        path = f"calibration.bounds.{name}"
        if not pair[0] < pair[1]:
            problems.append(f"{path}: {_short(pair)} - allowed: [lower, upper] with lower < upper")
        else:
            _check_domain(path, name, pair, problems)


def check_config(config: dict, schema_path: str | Path) -> dict:
    """Validate ``config`` in place (schema, then semantics); fill defaults; raise on problems.

    Raises
    ------
    ConfigError
        With one line per problem: ``key.path: value - what is wrong; allowed: ...``.
    """
    problems = validate_schema(config, load_schema(schema_path))
    if problems:
        raise ConfigError(problems)
    _check_model(config["model"], problems)
    for name, study in config["studies"].items():
        _check_study(name, study, problems)
    _check_stages(config, problems)
    check_design(config, problems, max_chunks=MAX_CHUNKS)
    if not problems:
        for name in config["studies"]:
            spec = study_spec(config, name)
            count = n_chunks(spec)
            if count > MAX_CHUNKS:
                problems.append(
                    f"studies.{name}.chunk_size: {spec['chunk_size']} makes {count} chunk jobs; "
                    f"allowed: at most {MAX_CHUNKS} jobs per study (raise chunk_size to at "
                    f"least {math.ceil(count * spec['chunk_size'] / MAX_CHUNKS)})"
                )
    if problems:
        raise ConfigError(problems)
    return config


# --------------------------------------------------------------------------------------------
# Study specifications
# --------------------------------------------------------------------------------------------


def canonical_json(obj) -> str:
    """Canonical JSON: sorted keys, no whitespace, ASCII (the input of ``config_sha256``)."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True)


def sha256_of(obj) -> str:
    """SHA-256 hex digest of :func:`canonical_json` of ``obj``."""
    return hashlib.sha256(canonical_json(obj).encode("ascii")).hexdigest()


def _json_roundtrip(obj):
    """Plain JSON types (Snakemake may hand OrderedDicts)."""
    return json.loads(json.dumps(obj))


EXECUTION_KEYS = ("chunk_size",)
"""Keys of a study specification that say how its jobs run, never what they compute: left out
of :func:`result_spec` (the cubes' ``config_sha256`` and the jobs' rerun triggers)."""

# The axes of each kind ({values} | {min, max, step} | {min, max, num[, scale]}) and the part of
# the `model` section each kind's physics reads (None: all of it; performance() takes n_strips
# for every method, and the surrogate and sensitivity stages run the monte_carlo spec with
# their own method).
_AXES = {
    "frequency_response": ("frequency",),
    "operating_grid": ("voltage", "pitch", "speed"),
    "material_sweeps": (),
    "monte_carlo": ("voltage", "pitch", "speed"),
}
_MODEL_KEYS = {"frequency_response": ("n_modes", "material")}

# mappings whose key order is meaningful (the columns of a Monte-Carlo or Sobol design, the
# cases of a sweep; the distributions' wording follows their keys): kept as written, with all
# they hold; every other mapping of a spec is sorted by key
_ORDERED = ("parameters",)


def _axis_as_values(axis: Mapping) -> dict:
    return {"values": axis_values(axis).tolist()}


def _sorted_keys(obj, keep_order: bool = False):
    if isinstance(obj, Mapping):
        keys = list(obj) if keep_order else sorted(obj)
        return {k: _sorted_keys(obj[k], keep_order or k in _ORDERED) for k in keys}
    if isinstance(obj, list):
        return [_sorted_keys(v, keep_order) for v in obj]
    return obj


def study_spec(config: Mapping, name: str) -> dict:
    """Self-contained, canonical specification of study ``name`` of a checked config.

    The study's section (defaults filled) with its ``name``, the resolved default of
    ``one_at_a_time`` (material sweeps) and the part of the ``model`` section its kind uses
    (a ``frequency_response`` study: ``n_modes`` and ``material``). Canonical, so that equal
    studies give equal specifications (and Snakemake's ``params`` rerun trigger fires only when
    a result changes): every axis as ``{"values": [...]}`` (the values
    :func:`ipmc.study.experiments.axis_values` gives for any of its forms), keys sorted except in
    ``parameters`` (whose order sets the design's columns), ``enabled`` and the ``execution``
    knobs left out. ``chunk_size`` stays (the design's chunking); :func:`result_spec` drops it.
    """
    study = _json_roundtrip(config["studies"][name])
    kind = study["kind"]
    if kind == "material_sweeps":
        study.setdefault("one_at_a_time", list(study["parameters"]))
        for setting in study["parameters"].values():
            mode, axis = next(iter(setting.items()))
            setting[mode] = _axis_as_values(axis)
    for key in _AXES[kind]:
        if isinstance(study.get(key), Mapping):
            study[key] = _axis_as_values(study[key])
    study.pop("enabled", None)
    model = _json_roundtrip(config["model"])
    if kind in _MODEL_KEYS:
        model = {k: model[k] for k in _MODEL_KEYS[kind]}
    return _sorted_keys({**study, "name": name, "model": model})


def result_spec(spec: Mapping) -> dict:
    """``spec`` without its :data:`EXECUTION_KEYS`: what determines a study's results (the
    cubes' ``config_sha256`` hashes it; the jobs take it as their ``params``)."""
    return {k: v for k, v in spec.items() if k not in EXECUTION_KEYS}


def enabled_studies(config: Mapping, kind: str | None = None) -> list[str]:
    """Names of the enabled studies (of one ``kind``), in config order."""
    return [n for n in study_names(config, kind) if config["studies"][n].get("enabled", True)]


def study_names(config: Mapping, kind: str | None = None) -> list[str]:
    """Names of every study (of one ``kind``), enabled or not, in config order."""
    return [n for n, s in config["studies"].items() if kind is None or s["kind"] == kind]


def name_regex(names) -> str:
    """A wildcard constraint matching exactly ``names`` (and nothing when empty)."""
    return "|".join(re.escape(n) for n in names) if names else "(?!x)x"
