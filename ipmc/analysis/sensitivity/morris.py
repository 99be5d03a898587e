"""Morris elementary-effects screening (SALib), in the unit cube of the problem."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr
from SALib.analyze import morris as _morris_analyze
from SALib.sample import morris as _morris_sample

from ipmc.analysis.sensitivity.evaluate import evaluate
from ipmc.analysis.sensitivity.problem import (
    INPUT_DIM,
    TARGET_DIM,
    Model,
    Transform,
    check_analysis,
    check_callable,
    check_integer,
    check_problem,
    to_inputs,
    unit_problem,
)

__all__ = ["MORRIS_INDICES", "morris"]

MORRIS_INDICES = ("mu", "mu_star", "mu_star_conf", "sigma")
"""Per (target, input) results of :func:`morris` besides ``mu_star_normalized``."""
_KEYS = MORRIS_INDICES


def morris(
    model: Model,
    problem: Mapping,
    n_trajectories: int = 100,
    *,
    seed: int = 0,
    targets: Sequence[str] | None = None,
    transform: Transform | None = None,
    num_levels: int = 4,
    n_bootstrap: int = 100,
    conf_level: float = 0.95,
    nonfinite: str = "nan",
    chunk_size: int | None = None,
) -> xr.Dataset:
    """Morris elementary-effects screening of every target (SALib), in the unit cube.

    The model is evaluated at ``n_trajectories (D + 1)`` points in one batched call
    (``SALib.sample.morris.sample`` with ``seed``; the analysis' bootstrap uses ``seed + 1``).
    A trajectory with a non-finite output is dropped whole under ``nonfinite="drop_blocks"``
    (trajectories are independent, so this keeps the design valid); under ``"nan"`` the target
    gets NaN. Returns dims ``(target, input)`` with ``mu``, ``mu_star``, ``mu_star_conf``,
    ``sigma`` (output units per full unit-cube step) and ``mu_star_normalized`` (``mu_star``
    divided by its maximum over the inputs, for ranking beside Sobol indices), and per target
    ``n_nonfinite`` and ``n_dropped_trajectories``.
    """
    problem = check_problem(problem)
    check_callable("model", model)
    check_callable("transform", transform, optional=True)
    check_integer("n_trajectories", n_trajectories, 2)
    check_integer("num_levels", num_levels, 2)
    if num_levels % 2:
        raise ValueError(f"num_levels must be even (Morris design), got {num_levels!r}")
    check_analysis(seed, n_bootstrap, conf_level, nonfinite)
    unit = unit_problem(problem)
    u = _morris_sample.sample(unit, n_trajectories, num_levels=num_levels, seed=seed)
    outputs = evaluate(
        model, to_inputs(u, problem, transform), targets=targets, chunk_size=chunk_size
    )
    options = {
        "num_levels": num_levels,
        "n_bootstrap": n_bootstrap,
        "conf_level": conf_level,
        "seed": seed,
        "nonfinite": nonfinite,
    }
    per_target = [_analyze_target(np.asarray(y), u, unit, **options) for y in outputs.values()]
    ds = _morris_dataset(per_target, list(outputs), problem["names"])
    ds.attrs.update(
        {
            "n_trajectories": n_trajectories,
            "num_levels": num_levels,
            "n_evaluations": int(u.shape[0]),
            "seed": seed,
            "n_bootstrap": n_bootstrap,
            "conf_level": conf_level,
            "nonfinite_policy": nonfinite,
            "method": "Morris (SALib.sample.morris + SALib.analyze.morris), unit cube",
        }
    )
    return ds


def _analyze_target(y, u, unit, *, num_levels, n_bootstrap, conf_level, seed, nonfinite) -> dict:
    """SALib Morris analysis of one output with the non-finite policy (trajectories whole)."""
    d = unit["num_vars"]
    y = y.reshape(u.shape[0])
    n_trajectories = u.shape[0] // (d + 1)
    res = {k: np.full(d, np.nan) for k in _KEYS}
    res["n_nonfinite"] = int(np.count_nonzero(~np.isfinite(y)))
    res["n_dropped"] = 0
    traj_y = y.reshape(n_trajectories, d + 1)
    traj_u = u.reshape(n_trajectories, d + 1, d)
    if res["n_nonfinite"]:
        if nonfinite == "nan":
            return res
        keep = np.isfinite(traj_y).all(axis=1)
        res["n_dropped"] = int(n_trajectories - keep.sum())
        if keep.sum() < 2:
            return res
        traj_y, traj_u = traj_y[keep], traj_u[keep]
    si = _morris_analyze.analyze(
        unit,
        traj_u.reshape(-1, d),
        traj_y.ravel(),
        num_resamples=n_bootstrap,
        conf_level=conf_level,
        num_levels=num_levels,
        seed=seed + 1,
    )
    res.update({k: np.asarray(si[k], dtype=float) for k in _KEYS})
    return res


def _morris_dataset(per_target, names, inputs) -> xr.Dataset:
    res = {k: np.stack([r[k] for r in per_target]) for k in _KEYS}
    peak = (
        np.nanmax(res["mu_star"], axis=1, keepdims=True) if np.isfinite(res["mu_star"]).any() else 1
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        normalized = res["mu_star"] / peak
    dims = (TARGET_DIM, INPUT_DIM)
    return xr.Dataset(
        {
            "mu": (dims, res["mu"], {"long_name": "mean elementary effect"}),
            "mu_star": (dims, res["mu_star"], {"long_name": "mean absolute elementary effect"}),
            "mu_star_conf": (
                dims,
                res["mu_star_conf"],
                {"long_name": "half-width of the bootstrap confidence interval of mu_star"},
            ),
            "sigma": (dims, res["sigma"], {"long_name": "standard deviation of the effects"}),
            "mu_star_normalized": (
                dims,
                normalized,
                {"units": "1", "long_name": "mu_star / max over inputs of mu_star"},
            ),
            "n_nonfinite": (
                TARGET_DIM,
                np.array([r["n_nonfinite"] for r in per_target], dtype=np.int64),
                {"units": "1"},
            ),
            "n_dropped_trajectories": (
                TARGET_DIM,
                np.array([r["n_dropped"] for r in per_target], dtype=np.int64),
                {"units": "1"},
            ),
        },
        coords={TARGET_DIM: names, INPUT_DIM: list(inputs)},
    )
