"""Global sensitivity analysis: Sobol indices, Morris screening, sensitivity maps (SALib).

Everything here works on a *model callable* and a *problem*, so that the solver, a surrogate
and an analytic test function are interchangeable:

- ``model(inputs) -> outputs``: ``inputs`` maps every input name to a float array of shape
  ``(n, *grid_shape)`` (``grid_shape`` is ``()`` except in :func:`sensitivity_map`), ``outputs``
  maps target names to arrays broadcastable to that shape. The model is called with *all*
  samples at once (or with ``chunk_size`` rows at a time), never point by point.
- ``problem``: a SALib problem dict ``{"names": [...], "bounds": [[low, high], ...]}``
  (``num_vars`` is optional). Samples are drawn in the unit hypercube and mapped to the inputs
  either linearly onto ``bounds`` or, when ``transform`` is given, by ``transform(u)`` with
  ``u`` of shape ``(n, D)`` returning a dict of input arrays; pass the Monte-Carlo design's
  inverse-CDF map (:mod:`ipmc.study.design`) there so that the Sobol indices refer to the same input
  distributions as the uncertainty study (:func:`study_problem` builds both from a
  ``monte_carlo`` study); ``bounds`` are then not used for the mapping.

Sobol indices use SALib's Saltelli/Sobol' sampler (``SALib.sample.sobol.sample``, scrambled,
seeded) and estimator (``SALib.analyze.sobol.analyze``: Saltelli et al. 2010 for first order,
Jansen's for total; bootstrap confidence half-widths ``z * std`` of ``n_bootstrap`` resamples).
Morris uses ``SALib.sample.morris.sample`` / ``SALib.analyze.morris.analyze`` in the unit cube,
so ``mu_star`` is the mean absolute change of the output per full unit-cube step and is
comparable across inputs of different units.

Policy for failed or masked points (non-finite outputs)
-------------------------------------------------------
A Saltelli sample is a block structure: base row ``A_i``, the ``D`` rows ``AB_i^(j)`` and ``B_i``
belong together, and the estimators pair them by position. Dropping single rows silently
shifts every later block and corrupts all indices, so it is never done. Two explicit policies:

- ``nonfinite="nan"`` (default): if any output of the sample is NaN or inf for a target, every
  index of that target is NaN and ``n_nonfinite`` says how many rows failed. This is the honest
  answer: the variance decomposition is undefined where the model is undefined.
- ``nonfinite="drop_blocks"``: whole blocks ``i`` (all ``D + 2`` rows of base sample ``i``) that
  contain a non-finite output are removed and the indices are computed on the remaining
  ``N - n_dropped`` blocks, which are still independent, correctly paired Saltelli blocks.
  The result is the decomposition of the variance *conditional on the model succeeding*; it is
  biased when failures depend on the inputs, so ``n_dropped_blocks`` is stored with the result
  and the caller must report it. Imputation was rejected: any fill value injects variance
  attributed to whichever input caused the failure.

An output that is constant over the whole sample has no variance to decompose: its indices
are NaN with ``status = "constant"``.

Models and study entry points
-----------------------------
:func:`performance_model` wraps the solver (:func:`ipmc.physics.wing.performance`, all samples, aero
parameters included, in one batched call);
:func:`surrogate_model` wraps fitted :mod:`ipmc.analysis.surrogate` GPs. :func:`sobol_study` and
:func:`map_study` are the pipeline's one-call entry points (workflow/rules/sensitivity.smk).
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import xarray as xr
from SALib.analyze import morris as _morris_analyze
from SALib.analyze import sobol as _sobol_analyze
from SALib.sample import morris as _morris_sample
from SALib.sample import sobol as _sobol_sample

from ipmc.physics.aero import AeroParams
from ipmc.physics.checks import check_choice, check_in_range, check_int_at_least
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.study.adapters import CONDITIONS, build_physics

Model = Callable[[Mapping[str, np.ndarray]], Mapping[str, np.ndarray]]
Transform = Callable[[np.ndarray], Mapping[str, np.ndarray]]

NONFINITE_POLICIES = ("nan", "drop_blocks")

__all__ = [
    "NONFINITE_POLICIES",
    "PERFORMANCE_TARGETS",
    "compare",
    "evaluate",
    "make_problem",
    "morris",
    "performance_model",
    "sensitivity_map",
    "sobol_indices",
    "surrogate_model",
    "unit_problem",
]


# --------------------------------------------------------------------------------------------
# problem handling
# --------------------------------------------------------------------------------------------


def make_problem(bounds: Mapping[str, Sequence[float]]) -> dict:
    """Build a SALib problem dict from ``{name: (low, high)}`` (insertion order kept)."""
    names = list(bounds)
    rows = [[float(bounds[n][0]), float(bounds[n][1])] for n in names]
    problem = {"num_vars": len(names), "names": names, "bounds": rows}
    return _check_problem(problem)


def _check_problem(problem: Mapping) -> dict:
    if not isinstance(problem, Mapping) or "names" not in problem or "bounds" not in problem:
        raise ValueError(
            f"problem must be a dict with 'names' and 'bounds' (SALib format), got {problem!r}"
        )
    names = [str(n) for n in problem["names"]]
    if len(names) == 0:
        raise ValueError("problem['names'] must list at least one input, got []")
    if len(set(names)) != len(names):
        raise ValueError(f"problem['names'] must be unique, got {names!r}")
    bounds = np.asarray(problem["bounds"], dtype=float)
    if bounds.shape != (len(names), 2):
        raise ValueError(
            f"problem['bounds'] must have shape ({len(names)}, 2) (one [low, high] per name), "
            f"got shape {bounds.shape}"
        )
    for name, (low, high) in zip(names, bounds, strict=True):
        if not (np.isfinite(low) and np.isfinite(high) and low < high):
            raise ValueError(
                f"bounds of input {name!r} must be finite with low < high, got [{low}, {high}]"
            )
    num_vars = problem.get("num_vars", len(names))
    if num_vars != len(names):
        raise ValueError(f"problem['num_vars'] = {num_vars!r} but {len(names)} names are given")
    return {"num_vars": len(names), "names": names, "bounds": bounds.tolist()}


def unit_problem(problem: Mapping) -> dict:
    """The same problem on the unit hypercube (what the samplers draw from)."""
    p = _check_problem(problem)
    return {"num_vars": p["num_vars"], "names": p["names"], "bounds": [[0.0, 1.0]] * p["num_vars"]}


def _to_inputs(u: np.ndarray, problem: dict, transform: Transform | None) -> dict[str, np.ndarray]:
    """Map unit-cube samples ``u`` (n, D) to the model's input dict."""
    if transform is not None:
        inputs = dict(transform(u))
        missing = [n for n in problem["names"] if n not in inputs]
        if missing:
            raise ValueError(f"transform did not return inputs {missing!r}")
        return {n: np.asarray(inputs[n], dtype=float) for n in problem["names"]}
    bounds = np.asarray(problem["bounds"])
    x = bounds[:, 0] + u * (bounds[:, 1] - bounds[:, 0])
    return {n: x[:, j] for j, n in enumerate(problem["names"])}


def _check_common(seed, conf_level, nonfinite):
    check_int_at_least("seed", seed, 0)
    check_in_range("conf_level", conf_level, 0.5, 0.999)
    check_choice("nonfinite", nonfinite, NONFINITE_POLICIES)


# --------------------------------------------------------------------------------------------
# batched evaluation
# --------------------------------------------------------------------------------------------


def evaluate(
    model: Model,
    inputs: Mapping[str, np.ndarray],
    *,
    targets: Sequence[str] | None = None,
    chunk_size: int | None = None,
    extra: Mapping[str, np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """Evaluate ``model`` on all rows of ``inputs``, ``chunk_size`` rows per call.

    ``extra`` holds arrays that are passed unchanged to every call (the grid coordinates of
    :func:`sensitivity_map`, already shaped to broadcast against the inputs). Returns float
    arrays of shape ``(n, *broadcast_shape)`` for ``targets`` (default: every output).
    """
    names = list(inputs)
    n = int(np.shape(inputs[names[0]])[0])
    step = n if chunk_size is None else check_int_at_least("chunk_size", chunk_size, 1)
    pieces: dict[str, list[np.ndarray]] = {}
    for start in range(0, n, step):
        sl = slice(start, min(start + step, n))
        call = {k: np.asarray(v)[sl] for k, v in inputs.items()}
        if extra:
            call.update(extra)
        shape = np.broadcast_shapes(*(np.shape(v) for v in call.values()))
        out = model(call)
        keys = list(out) if targets is None else list(targets)
        for key in keys:
            if key not in out:
                raise ValueError(f"model output has no target {key!r}; it has {sorted(out)!r}")
            pieces.setdefault(key, []).append(
                np.broadcast_to(np.asarray(out[key], dtype=float), shape)
            )
    return {k: np.concatenate(v, axis=0) for k, v in pieces.items()}


# --------------------------------------------------------------------------------------------
# Sobol
# --------------------------------------------------------------------------------------------


def _analyze_sobol_1d(
    y: np.ndarray,
    problem: dict,
    n_base: int,
    *,
    calc_second_order: bool,
    n_bootstrap: int,
    conf_level: float,
    seed: int,
    nonfinite: str,
) -> dict:
    """SALib analysis of one output vector with the non-finite policy applied."""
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
        Vectorized model, see the module docstring.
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
        Policy for failed points, see the module docstring.
    chunk_size : int, optional
        Evaluate the model on this many rows per call (memory bound).

    Returns
    -------
    xarray.Dataset
        Dims ``(target, input)``; variables ``S1``, ``S1_conf``, ``ST``, ``ST_conf`` and per
        target ``n_nonfinite``, ``n_dropped_blocks``, ``status``.
    """
    problem = _check_problem(problem)
    check_int_at_least("n_base", n_base, 2)
    if n_base & (n_base - 1):
        raise ValueError(
            f"n_base must be a power of 2 (Sobol' sequence balance), got {n_base!r}; "
            f"allowed: 2, 4, 8, ..., e.g. {2 ** int(np.ceil(np.log2(n_base)))}"
        )
    check_int_at_least("n_bootstrap", n_bootstrap, 10)
    _check_common(seed, conf_level, nonfinite)
    unit = unit_problem(problem)
    u = _sobol_sample.sample(unit, n_base, calc_second_order=calc_second_order, seed=seed)
    inputs = _to_inputs(u, problem, transform)
    outputs = evaluate(model, inputs, targets=targets, chunk_size=chunk_size)
    names = list(outputs)
    per_target = [
        _analyze_sobol_1d(
            np.asarray(outputs[t]).reshape(u.shape[0]),
            unit,
            n_base,
            calc_second_order=calc_second_order,
            n_bootstrap=n_bootstrap,
            conf_level=conf_level,
            seed=seed,
            nonfinite=nonfinite,
        )
        for t in names
    ]
    return _sobol_dataset(
        per_target,
        names,
        problem,
        calc_second_order=calc_second_order,
        attrs={
            "n_base": n_base,
            "n_evaluations": int(u.shape[0]),
            "seed": seed,
            "n_bootstrap": n_bootstrap,
            "conf_level": conf_level,
            "nonfinite_policy": nonfinite,
            "calc_second_order": int(calc_second_order),
            "method": "Sobol/Saltelli (SALib.sample.sobol + SALib.analyze.sobol)",
        },
    )


def _index_attrs(long_name: str) -> dict:
    return {"units": "1", "long_name": long_name}


def _sobol_dataset(per_target, names, problem, *, calc_second_order, attrs) -> xr.Dataset:
    dims = ("target", "input")
    stack = {k: np.stack([r[k] for r in per_target]) for k in ("S1", "S1_conf", "ST", "ST_conf")}
    ds = xr.Dataset(
        {
            "S1": (dims, stack["S1"], _index_attrs("first-order Sobol index")),
            "S1_conf": (
                dims,
                stack["S1_conf"],
                _index_attrs("half-width of the bootstrap confidence interval of S1"),
            ),
            "ST": (dims, stack["ST"], _index_attrs("total Sobol index")),
            "ST_conf": (
                dims,
                stack["ST_conf"],
                _index_attrs("half-width of the bootstrap confidence interval of ST"),
            ),
            "n_nonfinite": (
                "target",
                np.array([r["n_nonfinite"] for r in per_target], dtype=np.int64),
                {"units": "1", "long_name": "model evaluations with a non-finite output"},
            ),
            "n_dropped_blocks": (
                "target",
                np.array([r["n_dropped_blocks"] for r in per_target], dtype=np.int64),
                {"units": "1", "long_name": "Saltelli blocks dropped (policy drop_blocks)"},
            ),
            "status": (
                "target",
                np.array([r["status"] for r in per_target], dtype=str),
                {"long_name": "ok | nonfinite | dropped_blocks | constant"},
            ),
        },
        coords={"target": list(names), "input": problem["names"]},
    )
    if calc_second_order:
        d3 = ("target", "input", "input_2")
        ds["S2"] = (
            d3,
            np.stack([r["S2"] for r in per_target]),
            _index_attrs("second-order Sobol index"),
        )
        ds["S2_conf"] = (
            d3,
            np.stack([r["S2_conf"] for r in per_target]),
            _index_attrs("half-width of the bootstrap confidence interval of S2"),
        )
        ds = ds.assign_coords(input_2=problem["names"])
    ds.attrs.update(attrs)
    return ds


# --------------------------------------------------------------------------------------------
# Morris
# --------------------------------------------------------------------------------------------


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

    The model is evaluated at ``n_trajectories (D + 1)`` points in one batched call. A
    trajectory with a non-finite output is dropped whole under ``nonfinite="drop_blocks"``
    (trajectories are independent, so this keeps the design valid); under ``"nan"`` the target
    gets NaN. Returns dims ``(target, input)`` with ``mu``, ``mu_star``, ``mu_star_conf``,
    ``sigma`` (output units per full unit-cube step) and ``mu_star_normalized`` (``mu_star``
    divided by its maximum over the inputs, for ranking beside Sobol indices).
    """
    problem = _check_problem(problem)
    check_int_at_least("n_trajectories", n_trajectories, 2)
    check_int_at_least("num_levels", num_levels, 2)
    if num_levels % 2:
        raise ValueError(f"num_levels must be even (Morris design), got {num_levels!r}")
    check_int_at_least("n_bootstrap", n_bootstrap, 10)
    _check_common(seed, conf_level, nonfinite)
    unit = unit_problem(problem)
    d = unit["num_vars"]
    u = _morris_sample.sample(unit, n_trajectories, num_levels=num_levels, seed=seed)
    outputs = evaluate(
        model, _to_inputs(u, problem, transform), targets=targets, chunk_size=chunk_size
    )
    names = list(outputs)
    keys = ("mu", "mu_star", "mu_star_conf", "sigma")
    res = {k: np.full((len(names), d), np.nan) for k in keys}
    n_nonfinite = np.zeros(len(names), dtype=np.int64)
    n_dropped = np.zeros(len(names), dtype=np.int64)
    for i, t in enumerate(names):
        y = np.asarray(outputs[t]).reshape(u.shape[0])
        n_nonfinite[i] = np.count_nonzero(~np.isfinite(y))
        traj_y = y.reshape(n_trajectories, d + 1)
        traj_u = u.reshape(n_trajectories, d + 1, d)
        if n_nonfinite[i]:
            if nonfinite == "nan":
                continue
            keep = np.isfinite(traj_y).all(axis=1)
            n_dropped[i] = n_trajectories - keep.sum()
            if keep.sum() < 2:
                continue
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
        for k in keys:
            res[k][i] = np.asarray(si[k], dtype=float)
    peak = (
        np.nanmax(res["mu_star"], axis=1, keepdims=True) if np.isfinite(res["mu_star"]).any() else 1
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        normalized = res["mu_star"] / peak
    dims = ("target", "input")
    ds = xr.Dataset(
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
            "n_nonfinite": ("target", n_nonfinite, {"units": "1"}),
            "n_dropped_trajectories": ("target", n_dropped, {"units": "1"}),
        },
        coords={"target": names, "input": problem["names"]},
    )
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


# --------------------------------------------------------------------------------------------
# comparison of two Sobol results
# --------------------------------------------------------------------------------------------


def compare(direct: xr.Dataset, surrogate: xr.Dataset) -> xr.Dataset:
    """Side-by-side Sobol indices of the solver and a surrogate, with a disagreement flag.

    Rule: an index disagrees when ``|S_direct - S_surrogate| > conf_direct + conf_surrogate``,
    i.e. when the two confidence intervals do not overlap. This is deliberately conservative
    (for independent estimates the combined half-width would be ``sqrt(c_d^2 + c_s^2)``, which
    flags more); a flag therefore means a real discrepancy, not noise. NaN indices never flag.

    Returns dims ``(target, input, index)`` with ``index`` in ``("S1", "ST")`` and variables
    ``direct``, ``direct_conf``, ``surrogate``, ``surrogate_conf``, ``difference``,
    ``disagree``; ``n_disagree`` counts the flags per target.
    """
    for name, ds in (("direct", direct), ("surrogate", surrogate)):
        missing = [v for v in ("S1", "S1_conf", "ST", "ST_conf") if v not in ds]
        if missing:
            raise ValueError(f"{name} is not a sobol_indices result: missing {missing!r}")
    targets = [t for t in direct["target"].values if t in set(surrogate["target"].values)]
    inputs = list(direct["input"].values)
    if sorted(inputs) != sorted(surrogate["input"].values):
        raise ValueError(
            f"direct and surrogate have different inputs: {inputs!r} vs "
            f"{list(surrogate['input'].values)!r}"
        )
    if not targets:
        raise ValueError("direct and surrogate have no target in common")
    sel = {"target": targets, "input": inputs}
    index = xr.DataArray(["S1", "ST"], dims="index", name="index")

    def pick(ds, suffix):
        return xr.concat([ds[f"S1{suffix}"].sel(sel), ds[f"ST{suffix}"].sel(sel)], dim=index)

    d, dc = pick(direct, ""), pick(direct, "_conf")
    s, sc = pick(surrogate, ""), pick(surrogate, "_conf")
    diff = d - s
    disagree = (np.abs(diff) > dc + sc).fillna(False)
    out = xr.Dataset(
        {
            "direct": d.transpose("target", "input", "index"),
            "direct_conf": dc.transpose("target", "input", "index"),
            "surrogate": s.transpose("target", "input", "index"),
            "surrogate_conf": sc.transpose("target", "input", "index"),
            "difference": diff.transpose("target", "input", "index"),
            "disagree": disagree.transpose("target", "input", "index"),
        }
    )
    out["n_disagree"] = out["disagree"].sum(("input", "index"))
    for v in ("direct", "direct_conf", "surrogate", "surrogate_conf", "difference"):
        out[v].attrs = {"units": "1"}
    out["disagree"].attrs = {
        "long_name": "|direct - surrogate| > direct_conf + surrogate_conf (intervals disjoint)"
    }
    out.attrs.update(
        {
            "rule": "disagree where |S_direct - S_surrogate| > conf_direct + conf_surrogate",
            "n_base_direct": direct.attrs.get("n_base", -1),
            "n_base_surrogate": surrogate.attrs.get("n_base", -1),
        }
    )
    return out


# --------------------------------------------------------------------------------------------
# sensitivity maps over an operating grid
# --------------------------------------------------------------------------------------------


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
    problem = _check_problem(problem)
    check_int_at_least("n_base", n_base, 2)
    if n_base & (n_base - 1):
        raise ValueError(f"n_base must be a power of 2, got {n_base!r}")
    check_int_at_least("n_bootstrap", n_bootstrap, 10)
    _check_common(seed, conf_level, nonfinite)
    if not grid:
        raise ValueError("grid must name at least one operating variable, got {}")
    clash = [k for k in grid if k in problem["names"]]
    if clash:
        raise ValueError(f"grid variables {clash!r} are also uncertain inputs of the problem")
    unit = unit_problem(problem)
    gnames = list(grid)
    gvals = [np.asarray(grid[k], dtype=float).ravel() for k in gnames]
    for k, v in zip(gnames, gvals, strict=True):
        if v.size == 0:
            raise ValueError(f"grid[{k!r}] must not be empty")
    ng = len(gnames)
    u = _sobol_sample.sample(unit, n_base, calc_second_order=False, seed=seed)
    n = u.shape[0]
    inputs = {k: v.reshape((n,) + (1,) * ng) for k, v in _to_inputs(u, problem, transform).items()}
    extra = {}
    for i, (k, v) in enumerate(zip(gnames, gvals, strict=True)):
        shape = [1] * (ng + 1)
        shape[i + 1] = v.size
        extra[k] = v.reshape(shape)
    outputs = evaluate(model, inputs, targets=targets, chunk_size=chunk_size, extra=extra)
    names = list(outputs)
    gshape = tuple(v.size for v in gvals)
    npts = int(np.prod(gshape))
    d = unit["num_vars"]
    keys = ("ST", "ST_conf", "S1", "S1_conf")
    out = {k: np.full((len(names), d, npts), np.nan) for k in keys}
    n_nonfinite = np.zeros((len(names), npts), dtype=np.int64)
    status = np.empty((len(names), npts), dtype=object)
    for i, target in enumerate(names):
        y = np.broadcast_to(outputs[target], (n, *gshape)).reshape(n, npts)
        for p in range(npts):
            r = _analyze_sobol_1d(
                y[:, p],
                unit,
                n_base,
                calc_second_order=False,
                n_bootstrap=n_bootstrap,
                conf_level=conf_level,
                seed=seed,
                nonfinite=nonfinite,
            )
            for k in keys:
                out[k][i, :, p] = r[k]
            n_nonfinite[i, p] = r["n_nonfinite"]
            status[i, p] = r["status"]
    long = {
        "ST": "total Sobol index",
        "ST_conf": "half-width of the bootstrap confidence interval of ST",
        "S1": "first-order Sobol index",
        "S1_conf": "half-width of the bootstrap confidence interval of S1",
    }
    dims = ("target", "input", *gnames)
    ds = xr.Dataset(
        {k: (dims, out[k].reshape(len(names), d, *gshape), _index_attrs(long[k])) for k in keys},
        coords={
            "target": names,
            "input": problem["names"],
            **dict(zip(gnames, gvals, strict=True)),
        },
    )
    ds["n_nonfinite"] = (
        ("target", *gnames),
        n_nonfinite.reshape(len(names), *gshape),
        {"units": "1", "long_name": "samples with a non-finite output"},
    )
    ds["status"] = (
        ("target", *gnames),
        status.astype(str).reshape(len(names), *gshape),
        {"long_name": "ok | nonfinite | dropped_blocks | constant"},
    )
    ds.attrs.update(
        {
            "target": names[0],
            "n_base": n_base,
            "n_evaluations": int(n * npts),
            "seed": seed,
            "n_bootstrap": n_bootstrap,
            "conf_level": conf_level,
            "nonfinite_policy": nonfinite,
            "method": "Sobol/Saltelli (SALib), one sample broadcast over the grid",
        }
    )
    return ds


# --------------------------------------------------------------------------------------------
# the solver as a model callable
# --------------------------------------------------------------------------------------------

PERFORMANCE_TARGETS = ("lift", "thrust", "net_lift_pair")
"""Default Sobol targets of the solver: mean lift and thrust of one wing, net lift of a pair."""


def performance_model(
    wing: Wing,
    material: IPMC | None = None,
    aero: AeroParams | None = None,
    *,
    pitch=None,
    speed=None,
    voltage=1.0,
    targets: Sequence[str] = PERFORMANCE_TARGETS,
    **options,
) -> Model:
    """The solver :func:`ipmc.physics.wing.performance` as a vectorized model callable.

    The returned ``model(inputs)`` accepts any fields of Wing/IPMC (over the given ``wing`` and
    ``material``), the aero parameters and the conditions ``pitch`` [rad], ``speed`` [m/s],
    ``voltage`` [V] (over the defaults given here), all broadcasting, and returns the
    ``targets`` (fields of :class:`ipmc.physics.wing.Performance`). Every sample is evaluated in one
    ``performance`` call, aero parameters included (array fields of
    :class:`ipmc.physics.aero.AeroParams` broadcast with the design).
    """
    from ipmc.physics.wing import Performance, performance  # physics import kept local (cheap CLI)

    material = IPMC() if material is None else material
    aero = AeroParams() if aero is None else aero
    allowed = {f.name for f in dataclasses.fields(Performance)}
    bad = [t for t in targets if t not in allowed]
    if bad:
        raise ValueError(f"targets {bad!r} are not Performance fields {sorted(allowed)!r}")
    defaults = {"pitch": pitch, "speed": speed, "voltage": voltage}

    def model(inputs):
        w, m, aero_over, cond = build_physics(inputs, wing, material, aero)
        cond = {k: cond.get(k, defaults[k]) for k in CONDITIONS}
        missing = [k for k, v in cond.items() if v is None]
        if missing:
            raise ValueError(f"operating conditions {missing!r} are neither fixed nor inputs")
        a = dataclasses.replace(aero, **aero_over) if aero_over else aero
        res = performance(w, m, aero=a, **cond, **options)
        return {t: getattr(res, t) for t in targets}

    return model


def surrogate_model(
    surrogates: Mapping[str, object],
    *,
    fixed: Mapping[str, float] | None = None,
    statistic: str = "mean",
    out_of_bounds: str = "raise",
) -> Model:
    """Fitted surrogates (:mod:`ipmc.analysis.surrogate`, one per target) as a vectorized model
    callable.

    ``model(inputs)`` returns, per target, :func:`ipmc.analysis.surrogate.predict`'s ``mean``
    (default;
    the log-normal mean ``exp(mu + s^2/2)`` for a log target) or ``median`` (``exp(mu)``).
    ``fixed`` supplies surrogate inputs that are not Sobol inputs (e.g. a fixed pitch).

    A GP does not extrapolate: ``out_of_bounds="raise"`` refuses points outside a surrogate's
    bounds; ``"clip"`` moves them onto the bounds (the tails of unbounded marginals, beyond
    the training range, are then evaluated at its edge) and counts them in the callable's
    ``n_clipped`` dict (points with at least one clipped input, per target).

    Cost: ``predict`` also forms the predictive variance (``n_train^2`` per point), which
    dominates a large Sobol sample; a mean-only prediction in :mod:`ipmc.analysis.surrogate` would
    cut
    it several-fold.
    """
    from ipmc.analysis import surrogate as _sur

    check_choice("statistic", statistic, ("mean", "median"))
    check_choice("out_of_bounds", out_of_bounds, ("raise", "clip"))
    if not surrogates:
        raise ValueError("surrogates must map at least one target to a fitted Surrogate")
    fixed = dict(fixed or {})

    def model(inputs):
        shape = np.broadcast_shapes(*(np.shape(v) for v in inputs.values()))
        full = {k: np.broadcast_to(np.asarray(v, dtype=float), shape) for k, v in inputs.items()}
        full.update({k: np.full(shape, float(v)) for k, v in fixed.items() if k not in full})
        out = {}
        for t, s in surrogates.items():
            x = full
            if out_of_bounds == "clip":
                x = dict(full)
                outside = np.zeros(shape, dtype=bool)
                for j, name in enumerate(s.input_names):
                    lo, hi = float(s.lower[j]), float(s.upper[j])
                    outside |= (full[name] < lo) | (full[name] > hi)
                    x[name] = np.clip(full[name], lo, hi)
                model.n_clipped[t] = model.n_clipped.get(t, 0) + int(outside.sum())
            out[t] = getattr(_sur.predict(s, x), statistic)
        return out

    model.n_clipped = {}
    return model
