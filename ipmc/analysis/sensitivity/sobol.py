"""Sobol indices: Saltelli sample, SALib estimators, the non-finite policy.

:func:`sobol_indices` is :func:`sobol_sample`, :func:`ipmc.analysis.sensitivity.evaluate` and
:func:`sobol_analyze` in a row; the two halves are public so that outputs obtained otherwise
on the same sample (e.g. draws of a surrogate's posterior) can be analysed the same way.
:func:`analyze_vector` is the analysis of one output vector, shared with the maps.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr
from SALib.analyze import sobol as _sobol_analyze
from SALib.sample import sobol as _sobol_sample

from ipmc.analysis.sensitivity.evaluate import evaluate
from ipmc.analysis.sensitivity.problem import (
    INPUT_DIM,
    TARGET_DIM,
    Model,
    Transform,
    check_analysis,
    check_callable,
    check_integer,
    check_n_base,
    check_problem,
    to_inputs,
    unit_problem,
)

__all__ = ["analyze_vector", "index_attrs", "sobol_analyze", "sobol_indices", "sobol_sample"]

INDEX_LONG_NAMES = {
    "S1": "first-order Sobol index",
    "S1_conf": "half-width of the bootstrap confidence interval of S1",
    "ST": "total Sobol index",
    "ST_conf": "half-width of the bootstrap confidence interval of ST",
}


def index_attrs(long_name: str) -> dict:
    """Attributes of an index variable (dimensionless)."""
    return {"units": "1", "long_name": long_name}


def sobol_sample(
    problem: Mapping,
    n_base: int,
    *,
    seed: int = 0,
    transform: Transform | None = None,
    calc_second_order: bool = False,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The Saltelli sample of ``problem``: unit-cube rows ``u`` and the model inputs.

    ``u`` has shape ``(N (D + 2), D)`` (``N (2 D + 2)`` with second order), drawn by
    ``SALib.sample.sobol.sample`` (scrambled Sobol' sequence, ``seed``) on the unit cube; the
    inputs are ``u`` mapped by ``transform`` or linearly onto the problem's bounds. Rows come in
    blocks of ``D + 2`` per base sample (A, the D rows AB^(j), B), the order the estimator
    (:func:`sobol_analyze`) expects.
    """
    problem = check_problem(problem)
    check_n_base(n_base)
    check_integer("seed", seed, 0)
    check_callable("transform", transform, optional=True)
    unit = unit_problem(problem)
    u = _sobol_sample.sample(unit, n_base, calc_second_order=calc_second_order, seed=seed)
    return u, to_inputs(u, problem, transform)


def analyze_vector(
    y: np.ndarray,
    problem: Mapping,
    n_base: int,
    *,
    calc_second_order: bool,
    n_bootstrap: int,
    conf_level: float,
    seed: int,
    nonfinite: str,
) -> dict:
    """SALib analysis of one output vector (Saltelli row order) with the non-finite policy.

    ``problem`` is the unit problem (:func:`unit_problem`). Returns ``S1``, ``S1_conf``,
    ``ST``, ``ST_conf`` (``(D,)``), ``S2``, ``S2_conf`` (``(D, D)``, NaN without second
    order), ``n_nonfinite``, ``n_dropped_blocks`` and ``status`` (ok | nonfinite |
    dropped_blocks | constant). The bootstrap is seeded with ``seed + 1``.
    """
    d = problem["num_vars"]
    rows = 2 * d + 2 if calc_second_order else d + 2
    nan_d = np.full(d, np.nan)
    result = {
        "S1": nan_d,
        "S1_conf": nan_d,
        "ST": nan_d,
        "ST_conf": nan_d,
        "S2": np.full((d, d), np.nan),
        "S2_conf": np.full((d, d), np.nan),
        "n_nonfinite": int(np.count_nonzero(~np.isfinite(y))),
        "n_dropped_blocks": 0,
        "status": "ok",
    }
    blocks = y.reshape(n_base, rows)
    if result["n_nonfinite"]:
        if nonfinite == "nan":
            result["status"] = "nonfinite"
            return result
        keep = np.isfinite(blocks).all(axis=1)
        result["n_dropped_blocks"] = int(n_base - keep.sum())
        blocks = blocks[keep]
        if blocks.shape[0] < 2:
            result["status"] = "nonfinite"
            return result
        result["status"] = "dropped_blocks"
    if np.ptp(blocks) == 0.0:
        result["status"] = "constant"
        return result
    with warnings.catch_warnings():
        # SALib warns (and returns zeros) when a bootstrap resample happens to be constant.
        warnings.simplefilter("ignore", UserWarning)
        si = _sobol_analyze.analyze(
            problem,
            blocks.ravel(),
            calc_second_order=calc_second_order,
            num_resamples=n_bootstrap,
            conf_level=conf_level,
            seed=seed + 1,  # SALib treats seed=0 as "unseeded"
        )
    for key in ("S1", "S1_conf", "ST", "ST_conf"):
        result[key] = np.asarray(si[key], dtype=float)
    if calc_second_order:
        result["S2"] = np.asarray(si["S2"], dtype=float)
        result["S2_conf"] = np.asarray(si["S2_conf"], dtype=float)
    return result


def sobol_analyze(
    outputs: Mapping[str, np.ndarray],
    problem: Mapping,
    n_base: int,
    *,
    seed: int = 0,
    calc_second_order: bool = False,
    n_bootstrap: int = 100,
    conf_level: float = 0.95,
    nonfinite: str = "nan",
) -> xr.Dataset:
    """Sobol indices of ``outputs`` evaluated on :func:`sobol_sample`'s rows (same arguments).

    ``outputs`` maps each target to its ``N (D + 2)`` (``N (2 D + 2)``) values in the sample's
    row order; ``seed`` is the sample's (the bootstrap uses ``seed + 1``). Returns the Dataset
    of :func:`sobol_indices`.
    """
    problem = check_problem(problem)
    check_n_base(n_base)
    check_analysis(seed, n_bootstrap, conf_level, nonfinite)
    if not isinstance(outputs, Mapping):
        raise TypeError(f"outputs must map targets to arrays, got {type(outputs).__name__}")
    unit = unit_problem(problem)
    d = unit["num_vars"]
    n_rows = n_base * (2 * d + 2 if calc_second_order else d + 2)
    names = list(outputs)
    vectors = []
    for t in names:
        y = np.asarray(outputs[t], dtype=float)
        if y.size != n_rows:
            raise ValueError(
                f"outputs[{t!r}] has {y.size} values; the Saltelli sample of n_base={n_base} "
                f"and {d} inputs has {n_rows} rows"
            )
        vectors.append(y.reshape(n_rows))
    options = {
        "calc_second_order": calc_second_order,
        "n_bootstrap": n_bootstrap,
        "conf_level": conf_level,
        "seed": seed,
        "nonfinite": nonfinite,
    }
    per_target = [analyze_vector(y, unit, n_base, **options) for y in vectors]
    ds = _sobol_dataset(per_target, names, problem["names"], calc_second_order=calc_second_order)
    ds.attrs.update(
        {
            "n_base": n_base,
            "n_evaluations": n_rows,
            "seed": seed,
            "n_bootstrap": n_bootstrap,
            "conf_level": conf_level,
            "nonfinite_policy": nonfinite,
            "calc_second_order": int(calc_second_order),
            "method": "Sobol/Saltelli (SALib.sample.sobol + SALib.analyze.sobol)",
        }
    )
    return ds


def sobol_indices(
    model: Model,
    problem: Mapping,
    n_base: int = 2**12,
    *,
    seed: int = 0,
    targets: Sequence[str] | None = None,
    transform: Transform | None = None,
    calc_second_order: bool = False,
    n_bootstrap: int = 100,
    conf_level: float = 0.95,
    nonfinite: str = "nan",
    chunk_size: int | None = None,
) -> xr.Dataset:
    """First-order and total Sobol indices of every target, with bootstrap intervals.

    Parameters
    ----------
    model : callable
        Vectorized model, see :mod:`ipmc.analysis.sensitivity`.
    problem : dict
        SALib problem (names, bounds).
    n_base : int
        Number of base samples ``N`` (a power of 2); the model is evaluated at
        ``N (D + 2)`` points (``N (2D + 2)`` with second order).
    seed : int
        Seed of the scrambled Sobol' sequence; the bootstrap uses ``seed + 1``.
    targets : sequence of str, optional
        Outputs to analyse (default: all outputs of the model).
    transform : callable, optional
        Unit-cube to input map (e.g. the Monte-Carlo design's inverse CDFs).
    calc_second_order : bool
        Also compute second-order indices ``S2`` (dims target, input, input_2).
    n_bootstrap : int
        Bootstrap resamples for the confidence intervals (SALib's default 100). SALib
        materialises ``(N, n_bootstrap)`` index arrays per input, so at ``N = 2^15`` the
        bootstrap, not the estimate, is the cost of the analysis (~5 s per target at 100).
    conf_level : float
        Confidence level of the intervals; ``*_conf`` are half-widths.
    nonfinite : {"nan", "drop_blocks"}
        Policy for failed points, see :mod:`ipmc.analysis.sensitivity`.
    chunk_size : int, optional
        Evaluate the model on this many rows per call (memory bound).

    Returns
    -------
    xarray.Dataset
        Dims ``(target, input)``; variables ``S1``, ``S1_conf``, ``ST``, ``ST_conf`` and per
        target ``n_nonfinite``, ``n_dropped_blocks``, ``status``; attrs ``n_base``,
        ``n_evaluations``, ``seed``, ``n_bootstrap``, ``conf_level``, ``nonfinite_policy``,
        ``calc_second_order``, ``method``.
    """
    problem = check_problem(problem)
    check_n_base(n_base)
    check_callable("model", model)
    check_analysis(seed, n_bootstrap, conf_level, nonfinite)
    sample = {"seed": seed, "calc_second_order": calc_second_order}
    _, inputs = sobol_sample(problem, n_base, transform=transform, **sample)
    outputs = evaluate(model, inputs, targets=targets, chunk_size=chunk_size)
    return sobol_analyze(
        outputs,
        problem,
        n_base,
        n_bootstrap=n_bootstrap,
        conf_level=conf_level,
        nonfinite=nonfinite,
        **sample,
    )


def _sobol_dataset(per_target, names, inputs, *, calc_second_order) -> xr.Dataset:
    dims = (TARGET_DIM, INPUT_DIM)
    data = {
        k: (dims, np.stack([r[k] for r in per_target]), index_attrs(INDEX_LONG_NAMES[k]))
        for k in ("S1", "S1_conf", "ST", "ST_conf")
    }
    ds = xr.Dataset(
        {
            **data,
            "n_nonfinite": (
                TARGET_DIM,
                np.array([r["n_nonfinite"] for r in per_target], dtype=np.int64),
                {"units": "1", "long_name": "model evaluations with a non-finite output"},
            ),
            "n_dropped_blocks": (
                TARGET_DIM,
                np.array([r["n_dropped_blocks"] for r in per_target], dtype=np.int64),
                {"units": "1", "long_name": "Saltelli blocks dropped (policy drop_blocks)"},
            ),
            "status": (
                TARGET_DIM,
                np.array([r["status"] for r in per_target], dtype=str),
                {"long_name": "ok | nonfinite | dropped_blocks | constant"},
            ),
        },
        coords={TARGET_DIM: list(names), INPUT_DIM: list(inputs)},
    )
    if calc_second_order:
        d3 = (TARGET_DIM, INPUT_DIM, "input_2")
        ds["S2"] = (
            d3,
            np.stack([r["S2"] for r in per_target]),
            index_attrs("second-order Sobol index"),
        )
        ds["S2_conf"] = (
            d3,
            np.stack([r["S2_conf"] for r in per_target]),
            index_attrs("half-width of the bootstrap confidence interval of S2"),
        )
        ds = ds.assign_coords(input_2=list(inputs))
    return ds
