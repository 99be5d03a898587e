"""Input validation shared by the physics modules.

Every public entry point checks its inputs *before* any computation and raises a
``ValueError`` that names the parameter, shows the offending value and states what is allowed.
"""

from __future__ import annotations

import numpy as np


def _describe(values: np.ndarray, bad: np.ndarray) -> str:
    """Show the first offending value (and how many there are) of an array."""
    flat = np.asarray(values)[bad]
    first = flat.ravel()[0]
    if np.asarray(values).ndim == 0:
        return repr(float(first)) if np.isreal(first) else repr(first)
    return f"{float(first)!r} (one of {int(np.count_nonzero(bad))} bad entries)"


def as_float_array(name: str, value) -> np.ndarray:
    """Convert ``value`` to a float array or raise a ValueError naming ``name``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"{name} must be a real number or array of numbers, got {value!r}"
        ) from exc
    return arr


def check_finite(name: str, value, unit: str = "") -> np.ndarray:
    """Require every entry of ``value`` to be finite (not NaN, not inf)."""
    arr = as_float_array(name, value)
    bad = ~np.isfinite(arr)
    if bad.any():
        raise ValueError(
            f"{name} must be finite, got {_describe(arr, bad)}{' ' + unit if unit else ''}; "
            "allowed: any finite real number"
        )
    return arr


def check_positive(name: str, value, unit: str = "") -> np.ndarray:
    """Require every entry of ``value`` to be finite and > 0."""
    arr = as_float_array(name, value)
    bad = ~(np.isfinite(arr) & (arr > 0))
    if bad.any():
        raise ValueError(
            f"{name} must be finite and > 0, got {_describe(arr, bad)}"
            f"{' ' + unit if unit else ''}; allowed range: (0, inf)"
        )
    return arr


def check_nonnegative(name: str, value, unit: str = "") -> np.ndarray:
    """Require every entry of ``value`` to be finite and >= 0."""
    arr = as_float_array(name, value)
    bad = ~(np.isfinite(arr) & (arr >= 0))
    if bad.any():
        raise ValueError(
            f"{name} must be finite and >= 0, got {_describe(arr, bad)}"
            f"{' ' + unit if unit else ''}; allowed range: [0, inf)"
        )
    return arr


def check_in_range(name: str, value, low: float, high: float, unit: str = "") -> np.ndarray:
    """Require every entry of ``value`` to lie in the closed interval [low, high]."""
    arr = as_float_array(name, value)
    bad = ~((arr >= low) & (arr <= high))
    if bad.any():
        raise ValueError(
            f"{name} must lie in [{low}, {high}]{' ' + unit if unit else ''}, "
            f"got {_describe(arr, bad)}"
        )
    return arr


def check_int_at_least(name: str, value, minimum: int) -> int:
    """Require an integer >= ``minimum`` (TypeError for a non-integer, ValueError below it)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def check_choice(name: str, value, allowed) -> str:
    """Require ``value`` to be one of ``allowed``."""
    if value not in allowed:
        raise ValueError(f"{name} must be one of {sorted(allowed)!r}, got {value!r}")
    return value


def frozen_value(value):
    """Store a validated field: a 0-d value as ``float``, an array as a read-only float copy.

    Used by the frozen dataclasses of :mod:`ipmc` so that a caller's later change to an
    array it passed in cannot change the object.
    """
    arr = np.array(value, dtype=float)
    if arr.ndim == 0:
        return float(arr)
    arr.setflags(write=False)
    return arr


def check_broadcastable(shapes: dict) -> tuple:
    """Require the shapes ``{parameter name: shape}`` to broadcast together.

    Returns the broadcast shape; the ValueError lists every parameter with its shape.
    """
    try:
        return np.broadcast_shapes(*shapes.values())
    except ValueError as exc:
        listed = ", ".join(f"{name} {tuple(shape)}" for name, shape in shapes.items())
        raise ValueError(
            f"array inputs must broadcast together (numpy rules), got shapes {listed}"
        ) from exc


def check_lower_bound(name, value, *, strict, unit=""):
    """Require ``value > 0`` (``strict``) or ``>= 0``; ``+inf`` is allowed, NaN is not."""
    arr = as_float_array(name, value)
    bad = ~(arr > 0) if strict else ~(arr >= 0)
    if bad.any():
        interval = "(0, inf]" if strict else "[0, inf]"
        raise ValueError(
            f"{name} must be {'>' if strict else '>='} 0, got {_describe(arr, bad)}"
            f"{' ' + unit if unit else ''}; allowed range: {interval}"
        )
    return arr
