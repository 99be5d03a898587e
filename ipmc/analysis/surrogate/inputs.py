"""Surrogate inputs: stacking a Dataset or a mapping of arrays into a matrix, bounds, checks."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr

__all__ = [
    "BOUNDS_RTOL",
    "check_bound_pair",
    "check_inside",
    "columns",
    "inside",
    "matrix",
    "resolve_bounds",
    "units",
]

BOUNDS_RTOL = 1e-9
"""Inputs within this fraction of an input's range outside the bounds count as inside (rounding)."""


def columns(inputs, names: Sequence[str] | None, what: str) -> tuple[tuple[str, ...], list]:
    """Return (names, list of arrays) from a Dataset or a mapping of arrays."""
    if isinstance(inputs, xr.Dataset):
        available = list(inputs.data_vars) if names is None else list(names)
        keys = set(inputs.variables)
    elif isinstance(inputs, Mapping):
        available = list(inputs) if names is None else list(names)
        keys = set(inputs)
    else:
        raise ValueError(
            f"{what} must be an xarray.Dataset or a mapping of input name to array, "
            f"got {type(inputs).__name__}"
        )
    missing = [n for n in available if n not in keys]
    if missing:
        raise ValueError(f"{what} lacks input(s) {missing!r}; it has {sorted(keys)!r}")
    if not available:
        raise ValueError(f"{what} has no inputs")
    return tuple(available), [inputs[n] for n in available]


def matrix(inputs, names: Sequence[str], what: str) -> tuple[np.ndarray, tuple[int, ...]]:
    """Stack the named inputs (broadcast together) into an (n_points, n_inputs) float matrix;
    also return their broadcast shape."""
    _, cols = columns(inputs, names, what)
    if isinstance(inputs, xr.Dataset):
        cols = list(xr.broadcast(*cols))
        dims = cols[0].dims
        cols = [c.transpose(*dims).values for c in cols]
    try:
        arrays = np.broadcast_arrays(*[np.asarray(c, dtype=float) for c in cols])
    except ValueError as exc:
        shapes = {n: np.shape(c) for n, c in zip(names, cols, strict=True)}
        raise ValueError(f"{what}: inputs do not broadcast together, shapes {shapes}") from exc
    shape = arrays[0].shape
    X = np.stack([a.ravel() for a in arrays], axis=1)
    bad = ~np.isfinite(X)
    if bad.any():
        j = int(np.nonzero(bad.any(axis=0))[0][0])
        raise ValueError(
            f"{what}: input {names[j]!r} must be finite, got {float(X[bad[:, j], j][0])!r} "
            f"({int(bad[:, j].sum())} bad entries); allowed: any finite real number"
        )
    return X, shape


def units(inputs, names) -> tuple[str, ...]:
    """UDUNITS strings of the named inputs (a Dataset's ``units`` attrs, else empty)."""
    if isinstance(inputs, xr.Dataset):
        return tuple(str(inputs[n].attrs.get("units", "")) for n in names)
    return ("",) * len(names)


def check_bound_pair(name: str, pair, *, positive: bool = True) -> tuple[float, float]:
    """A validated ``(low, high)`` pair: finite, ``low < high`` (and ``low > 0`` if positive)."""
    try:
        lo, hi = (float(v) for v in pair)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a pair (low, high), got {pair!r}") from exc
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi and (lo > 0 or not positive)):
        allowed = "0 < low < high < inf" if positive else "finite low < high"
        raise ValueError(f"{name} must satisfy {allowed}, got {pair!r}")
    return lo, hi


def resolve_bounds(names, X, bounds) -> tuple[np.ndarray, np.ndarray, str]:
    """``(lower, upper, source)``: the given bounds (``"given"``, checked to hold ``X``) or the
    training min/max (``"training"``)."""
    if bounds is None:
        lower, upper = X.min(axis=0), X.max(axis=0)
        flat = np.nonzero(upper <= lower)[0]
        if flat.size:
            n = names[flat[0]]
            raise ValueError(
                f"input {n!r} is constant in the training set ({float(lower[flat[0]])!r}); "
                "drop it or pass its design bounds explicitly"
            )
        return lower, upper, "training"
    if not isinstance(bounds, Mapping):
        raise ValueError(f"bounds must be a mapping of input name to (low, high), got {bounds!r}")
    unknown = sorted(set(bounds) - set(names))
    missing = [n for n in names if n not in bounds]
    if unknown or missing:
        raise ValueError(
            f"bounds must name exactly the inputs {list(names)!r}; "
            f"missing {missing!r}, unknown {unknown!r}"
        )
    pairs = [check_bound_pair(f"bounds[{n!r}]", bounds[n], positive=False) for n in names]
    lower = np.array([p[0] for p in pairs])
    upper = np.array([p[1] for p in pairs])
    check_inside(names, X, lower, upper, "training inputs")
    return lower, upper, "given"


def inside(X, lower, upper) -> np.ndarray:
    """Per entry of ``X``: inside ``[lower, upper]`` up to ``BOUNDS_RTOL`` of the range."""
    tol = BOUNDS_RTOL * (upper - lower)
    return (X >= lower - tol) & (X <= upper + tol)


_OUT_OF_BOUNDS_HINT = {
    "flag": 'Pass out_of_bounds="flag" to predict anyway and get in_bounds=False there.'
}


def check_inside(names, X, lower, upper, what, *, allow: str = "flag") -> None:
    """Raise a ValueError naming the first input of ``X`` outside the bounds; ``allow`` is the
    caller's ``out_of_bounds`` value that would predict there anyway (named in the message)."""
    ok = inside(X, lower, upper)
    if not ok.all():
        j = int(np.nonzero(~ok.all(axis=0))[0][0])
        bad = X[~ok[:, j], j]
        raise ValueError(
            f"{what}: input {names[j]!r} = {float(bad[0])!r} ({bad.size} point(s)) is outside "
            f"the surrogate's bounds [{float(lower[j])!r}, {float(upper[j])!r}]; a GP does not "
            "extrapolate. "
            + _OUT_OF_BOUNDS_HINT.get(allow, f'Pass out_of_bounds="{allow}" to predict anyway.')
        )
