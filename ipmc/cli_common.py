"""What the subcommands of :mod:`ipmc.cli` share: the printing of a result (JSON or text, never
a NaN shown as a number), the option types checked by the config's domains
(:data:`ipmc.study.domains.DOMAINS`) and the common flags."""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from ipmc.study.domains import DOMAINS

__all__ = ["NonFiniteResult", "emit"]


class NonFiniteResult(ArithmeticError):
    """A result of a subcommand is NaN or infinite: the model has no answer at these inputs."""


def _jsonable(value):
    """Convert numpy scalars and arrays (recursively) into plain JSON types."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


def _non_finite(value, path: str = "") -> list[str]:
    """``key = value`` of every NaN or infinite number in a JSON-able ``value``."""
    if isinstance(value, dict):
        return [bad for k, v in value.items() for bad in _non_finite(v, f"{path}.{k}")]
    if isinstance(value, list):
        return [bad for i, v in enumerate(value) for bad in _non_finite(v, f"{path}[{i}]")]
    if isinstance(value, float) and not math.isfinite(value):
        return [f"{path.lstrip('.')} = {value}"]
    return []


def emit(payload: dict, lines: list[str], as_json: bool, stream=None) -> None:
    """Print a subcommand's result: ``payload`` as JSON, or the text ``lines``.

    Raises :class:`NonFiniteResult` (before anything is printed) when ``payload`` holds a NaN
    or an infinity: the JSON is then always valid (``allow_nan=False``) and the text never
    shows ``nan`` as if it were a result.
    """
    stream = sys.stdout if stream is None else stream
    data = _jsonable(payload)
    bad = _non_finite(data)
    if bad:
        raise NonFiniteResult(
            f"non-finite result {', '.join(bad[:4])}{' ...' if len(bad) > 4 else ''}: the model "
            "has no finite answer at these inputs; nothing printed"
        )
    if as_json:
        stream.write(json.dumps(data, indent=2, sort_keys=False, allow_nan=False) + "\n")
    else:
        stream.write("\n".join(lines) + "\n")


def _ranged(name: str):
    """The argparse ``type`` of an option whose values are those of ``DOMAINS[name]``."""
    domain = DOMAINS[name]

    def parse(text: str):
        try:
            return domain.parse(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    parse.__name__ = name  # argparse names the type in some messages
    return parse


def _option_help(name: str, text: str) -> str:
    return f"{text}, {DOMAINS[name].allowed} (default: %(default)s)"


def _add_json_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print a JSON document instead of text")


def _finite_or_none(value):
    """A float, or None for NaN (JSON null: e.g. the efficiency where it is undefined)."""
    value = float(value)
    return None if np.isnan(value) else value
