"""The config's JSON schema (``workflow/schemas/config.schema.yaml``, draft 2020-12) with
readable messages: :func:`validate_schema` names the key path, the value and what is allowed
(the schema's ``description``), suggests a close key or choice, fills the schema's defaults in
place, and reads a ``number`` as a *finite* number (JSON schema lets YAML's ``.nan`` and
``.inf`` through; nowhere in the config is infinity meaningful: stall switched off is
``null``)."""

from __future__ import annotations

import copy
import difflib
import math
from collections.abc import Mapping
from pathlib import Path

from ipmc.study.config.errors import key_path, short

__all__ = ["load_schema", "validate_schema"]


def load_schema(path: str | Path) -> dict:
    """Read the YAML (or JSON) schema file (libyaml's parser when PyYAML has it: the schema is
    read by every Snakemake start, and the pure-Python parser takes about 0.5 s of it)."""
    import yaml

    with open(path, encoding="utf-8") as f:
        return yaml.load(f, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))


def _looks_numeric(value) -> bool:
    if not isinstance(value, str):
        return False
    try:
        float(value)
    except ValueError:
        return False
    return True


def _format_schema_error(error) -> str:
    where = key_path(error.absolute_path)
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
        return f"{where}: {short(error.instance)} is not allowed{hint}; allowed: {choices_text}"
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
    shown = short(error.instance)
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
