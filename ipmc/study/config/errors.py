"""The config's error and the wording of its messages: :class:`ConfigError` lists every problem
at once, one line each, naming the key path (:func:`key_path`), the value (:func:`short`) and
what is allowed."""

from __future__ import annotations

import json

__all__ = ["ConfigError", "key_path", "short"]


class ConfigError(ValueError):
    """The configuration is invalid; the message lists every problem, one per line."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        n = len(self.problems)
        head = f"invalid configuration ({n} problem{'s' if n != 1 else ''}):"
        super().__init__("\n".join([head, *(f"  - {p}" for p in self.problems)]))


def key_path(path) -> str:
    """``studies.grid.voltage[2]``: the dotted key path of a sequence of keys and indices."""
    text = ""
    for part in path:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "<top level>"


def short(value) -> str:
    """``value`` as shown in a message: JSON (a string as its repr), at most 80 characters."""
    text = json.dumps(value, default=str) if not isinstance(value, str) else repr(value)
    return text if len(text) <= 80 else text[:77] + "..."
