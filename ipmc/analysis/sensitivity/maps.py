"""Sensitivity maps: Sobol indices at every point of an operating grid, one broadcast sample."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr

from ipmc.analysis.sensitivity.evaluate import evaluate
from ipmc.analysis.sensitivity.problem import (
    INPUT_DIM,
    TARGET_DIM,
    Model,
    Transform,
    check_analysis,
    check_callable,
    check_n_base,
    check_problem,
    unit_problem,
)
from ipmc.analysis.sensitivity.sobol import (
    INDEX_LONG_NAMES,
    analyze_vector,
    index_attrs,
    sobol_sample,
)

__all__ = ["MAP_TARGET_ATTR", "sensitivity_map"]

_KEYS = ("ST", "ST_conf", "S1", "S1_conf")

MAP_TARGET_ATTR = "target"
"""Global attribute of :func:`sensitivity_map`'s result naming its first target."""


def sensitivity_map(
    model: Model,
    problem: Mapping,
    grid: Mapping[str, Sequence[float]],
    n_base: int = 2**10,
    *,
    targets: Sequence[str] | None = None,
    seed: int = 0,
    transform: Transform | None = None,
    n_bootstrap: int = 100,
    conf_level: float = 0.95,
    nonfinite: str = "nan",
    chunk_size: int | None = None,
) -> xr.Dataset:
    """Total (and first-order) Sobol indices of each target at every point of an operating grid.

    ``grid`` maps operating variables to coordinates, e.g. ``{"voltage": [...], "speed": [...]}``.
    One Saltelli sample (the same for every grid point, so the maps are comparable across the
    grid) is evaluated for all grid points in one broadcast call: the inputs have shape
    ``(n, 1, 1)``, the grid coordinate ``k`` has shape ``(1, ..., n_k, ..., 1)``, and the
    model returns ``(n, n_1, n_2, ...)``. ``chunk_size`` bounds the rows per call. The SALib
    analysis then runs once per grid point (a cheap loop over the analysis only; the model is
    never called point by point).

    Returns ``ST``, ``ST_conf``, ``S1``, ``S1_conf`` with dims ``(target, input, *grid)`` (one
    ``(input, *grid)`` cube per target; targets default to every model output, in model
    order, and ``attrs["target"]`` names the first) and ``n_nonfinite``, ``status`` with dims
    ``(target, *grid)``.
    """
    problem = check_problem(problem)
    check_n_base(n_base)
    check_callable("model", model)
    check_analysis(seed, n_bootstrap, conf_level, nonfinite)
    axes = _check_grid(grid, problem["names"])
    u, inputs = sobol_sample(problem, n_base, seed=seed, transform=transform)
    n, ng = u.shape[0], len(axes)
    inputs = {k: v.reshape((n,) + (1,) * ng) for k, v in inputs.items()}
    extra = {}
    for i, (k, v) in enumerate(axes.items()):
        shape = [1] * (ng + 1)
        shape[i + 1] = v.size
        extra[k] = v.reshape(shape)
    outputs = evaluate(model, inputs, targets=targets, chunk_size=chunk_size, extra=extra)
    options = {
        "n_bootstrap": n_bootstrap,
        "conf_level": conf_level,
        "seed": seed,
        "nonfinite": nonfinite,
    }
    gshape = tuple(v.size for v in axes.values())
    unit = unit_problem(problem)
    per_target = [
        _analyze_grid(np.broadcast_to(y, (n, *gshape)), unit, n_base, **options)
        for y in outputs.values()
    ]
    ds = _map_dataset(per_target, list(outputs), problem["names"], axes)
    ds.attrs.update(
        {
            MAP_TARGET_ATTR: next(iter(outputs)),
            "n_base": n_base,
            "n_evaluations": int(n * np.prod(gshape)),
            "seed": seed,
            "n_bootstrap": n_bootstrap,
            "conf_level": conf_level,
            "nonfinite_policy": nonfinite,
            "method": "Sobol/Saltelli (SALib), one sample broadcast over the grid",
        }
    )
    return ds


def _check_grid(grid: Mapping, names: Sequence[str]) -> dict[str, np.ndarray]:
    """The grid's axes as 1-d float arrays, refusing an empty grid, empty axes and clashes."""
    if not isinstance(grid, Mapping):
        raise TypeError(f"grid must map operating variables to values, got {type(grid).__name__}")
    if not grid:
        raise ValueError("grid must name at least one operating variable, got {}")
    clash = [k for k in grid if k in names]
    if clash:
        raise ValueError(f"grid variables {clash!r} are also uncertain inputs of the problem")
    axes = {k: np.asarray(v, dtype=float).ravel() for k, v in grid.items()}
    for k, v in axes.items():
        if v.size == 0:
            raise ValueError(f"grid[{k!r}] must not be empty")
    return axes


def _analyze_grid(y: np.ndarray, unit: dict, n_base: int, **options) -> dict:
    """:func:`analyze_vector` at every grid point of ``y`` ``(n, *grid_shape)``."""
    n, gshape = y.shape[0], y.shape[1:]
    npts = int(np.prod(gshape))
    flat = y.reshape(n, npts)
    d = unit["num_vars"]
    out = {k: np.full((d, npts), np.nan) for k in _KEYS}
    out["n_nonfinite"] = np.zeros(npts, dtype=np.int64)
    out["status"] = np.empty(npts, dtype=object)
    for p in range(npts):
        r = analyze_vector(flat[:, p], unit, n_base, calc_second_order=False, **options)
        for k in _KEYS:
            out[k][:, p] = r[k]
        out["n_nonfinite"][p] = r["n_nonfinite"]
        out["status"][p] = r["status"]
    out = {k: v.reshape(*v.shape[:-1], *gshape) for k, v in out.items()}
    out["status"] = out["status"].astype(str)
    return out


def _map_dataset(per_target, names, inputs, axes) -> xr.Dataset:
    gnames = list(axes)
    dims = (TARGET_DIM, INPUT_DIM, *gnames)
    ds = xr.Dataset(
        {
            k: (dims, np.stack([r[k] for r in per_target]), index_attrs(INDEX_LONG_NAMES[k]))
            for k in _KEYS
        },
        coords={TARGET_DIM: names, INPUT_DIM: list(inputs), **axes},
    )
    ds["n_nonfinite"] = (
        (TARGET_DIM, *gnames),
        np.stack([r["n_nonfinite"] for r in per_target]),
        {"units": "1", "long_name": "samples with a non-finite output"},
    )
    ds["status"] = (
        (TARGET_DIM, *gnames),
        np.stack([r["status"] for r in per_target]),
        {"long_name": "ok | nonfinite | dropped_blocks | constant"},
    )
    return ds
