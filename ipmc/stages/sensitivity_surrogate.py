"""The surrogate half of stage `sensitivity`: which surrogate may stand in for the solver at the
operating point, and its Sobol indices with its own uncertainty (config `sensitivity`).

Per species and target (:func:`surrogate_parts`, called by
:func:`ipmc.stages.sensitivity.sobol_study`):

1. **Check points.** ``surrogate_gate.n_check`` fresh solver points drawn from exactly the
   distribution the Sobol analysis samples: the operating point fixed, the uncertain inputs
   i.i.d. from their marginals (:func:`ipmc.study.experiments.uncertain_inputs`, uniform ``u`` with
   ``surrogate_gate.seed``). Where the solver model also returns :data:`STALL_OUTPUT`, the
   fraction of them whose flow separates in part of the cycle is recorded
   (:data:`CHECK_STALLED_FRACTION`): the stall switch puts a kink into the outputs, which a
   smooth GP resolves worse than the rest.
2. **Candidates.** The *global* surrogate of the surrogate stage (over the uncertain inputs plus
   voltage and speed), its operating conditions fixed; and, unless ``surrogate_source`` is
   ``global``, a *local* one fitted here on the analysis's own input space: the uncertain inputs
   only, at the operating point, ``local_surrogate.n_train`` solver points space-filling in
   probability (``u`` from ``local_surrogate.design`` on ``[q, 1 - q]``, q =
   ``local_surrogate.quantile``, which is also its box), ``local_surrogate.gp`` settings.
3. **Choice and gate.** :func:`ipmc.analysis.sensitivity.predictivity` of each candidate on the
   same check points (``Q^2``, posterior-variance ratio); ``surrogate_source: auto`` takes the
   larger ``Q^2``; the gate passes when it is ``>= surrogate_gate.q2_min``. A surrogate that
   fails is still analysed (its numbers are in the file) but must not be shown as a result.
4. **Indices.** :func:`ipmc.analysis.sensitivity.posterior_sobol` of the chosen one on the
   Saltelli sample of ``sobol.n_base_surrogate`` (``posterior.n_realizations`` realizations,
   ``sobol.n_bootstrap`` resamples, ``sobol.conf_level``), and per index the
   :func:`ipmc.analysis.sensitivity.agreement` with the solver's indices, using the surrogate's
   resolution ``1 - Q^2``.

The names of the variables this adds to ``results/sensitivity/{species}.nc`` are the constants
below (the report reads them through these names).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping

import numpy as np
import xarray as xr

from ipmc.analysis.sensitivity import (
    AGREEMENT_RULE,
    INDICES,
    Model,
    SurrogatePosterior,
    Transform,
    agreement,
    choose_source,
    gate,
    posterior_sobol,
    predictivity,
    sobol_sample,
)
from ipmc.analysis.surrogate import Surrogate, fit
from ipmc.study.adapters import gp_settings
from ipmc.study.experiments import unit_design
from ipmc.study.formats.sensitivity import (
    ATTRS,
    CHECK_STALLED_FRACTION,
    GATE_PASSED,
    GATE_REASON,
    N_CLIPPED,
    POSTERIOR_VARIABLES,
    Q2,
    Q2_BY_SOURCE,
    RESOLUTION,
    SOURCE,
    SOURCE_REASON,
    STATUS,
    VARIANCE_RATIO,
    VARIANCE_RATIO_BY_SOURCE,
)

__all__ = [
    "STALL_OUTPUT",
    "surrogate_parts",
]

STALL_OUTPUT = "attached_fraction"
"""The :class:`ipmc.physics.wing.Performance` field whose value below 1 means separated flow
(dynamic stall) in part of the cycle."""


def _unit_rows(kind: str, n: int, d: int, seed: int, quantile: float = 0.0) -> np.ndarray:
    return quantile + (1.0 - 2.0 * quantile) * unit_design(kind, n, d, seed)


def _check_points(problem, transform, model, settings) -> tuple[dict, dict]:
    """Inputs and solver outputs at the gate's check points (i.i.d. from the distributions)."""
    g = settings["surrogate_gate"]
    u = _unit_rows("random", int(g["n_check"]), problem["num_vars"], int(g["seed"]))
    x = transform(u)
    return x, {t: np.asarray(v, dtype=float) for t, v in model(x).items()}


def _local_surrogates(problem, transform, model, settings) -> tuple[dict, dict]:
    """Local GPs per target on the analysis's own input space, and their description."""
    loc = settings["local_surrogate"]
    q, names, gp = float(loc["quantile"]), problem["names"], gp_settings(loc["gp"])
    d = problem["num_vars"]
    x = transform(_unit_rows(loc["design"], int(loc["n_train"]), d, int(loc["seed"]), q))
    edges = transform(np.array([[q] * d, [1.0 - q] * d]))
    bounds = {n: (float(edges[n][0]), float(edges[n][1])) for n in names}
    y = model(x)
    fitted, described = {}, {}
    for t in settings["targets"]:
        yt = np.asarray(y[t], dtype=float)
        ok = np.isfinite(yt)
        fitted[t] = fit(
            {n: np.asarray(x[n])[ok] for n in names},
            yt[ok],
            name=t,
            bounds=bounds,
            **gp,
        )
        described[t] = {"n_train": int(ok.sum()), **fitted[t].hyperparameters()}
        described[t]["log_target"] = fitted[t].log_target
    return fitted, described


def _global_candidate(s: Surrogate, fixed: Mapping[str, float], names) -> str:
    """Why the global surrogate ``s`` cannot serve the analysis ("" when it can)."""
    missing = [n for n in s.input_names if n not in names and n not in fixed]
    if missing:
        return f"its inputs {missing!r} are neither analysis inputs nor operating conditions"
    for j, n in enumerate(s.input_names):
        if n in fixed and not s.lower[j] <= fixed[n] <= s.upper[j]:
            return (
                f"the operating point's {n} = {fixed[n]:g} lies outside its box "
                f"[{s.lower[j]:g}, {s.upper[j]:g}]"
            )
    return ""


def _candidates(target, surrogates, local, fixed, names) -> tuple[dict, list[str]]:
    """Posterior adapters of the available surrogates of ``target`` and notes on the others."""
    found, notes = {}, []
    glob = (surrogates or {}).get(target)
    if glob is not None:
        why = _global_candidate(glob, fixed, names)
        if why:
            notes.append(f"global surrogate not usable: {why}")
        else:
            used = {k: v for k, v in fixed.items() if k in glob.input_names}
            found["global"] = SurrogatePosterior(glob, fixed=used)
    if target in local:
        found["local"] = SurrogatePosterior(local[target])
    return found, notes


def _target_part(target: str, found: Mapping, check, sample, settings) -> tuple[dict, xr.Dataset]:
    """Predictivity, choice, gate and posterior indices of one target.

    ``check`` is ``(inputs, outputs)`` of the check points, ``sample`` ``(problem, transform,
    inputs)`` of the Saltelli sample. Without a usable surrogate the indices are NaN.
    """
    x, y = check
    problem, transform, sobol_inputs = sample
    ok = np.isfinite(y[target])
    xc = {n: np.asarray(v)[ok] for n, v in x.items()}
    post, sob = settings["posterior"], settings["sobol"]
    n_real, seed = int(post["n_realizations"]), int(post["seed"])
    stats = {
        k: predictivity(p, xc, y[target][ok], n_samples=n_real, seed=seed) for k, p in found.items()
    }
    source, why = choose_source(
        {k: v["q2"] for k, v in stats.items()}, settings["surrogate_source"]
    )
    chosen = stats.get(source, {"q2": math.nan, "variance_ratio": math.nan})
    passed, reason = gate(chosen["q2"], float(settings["surrogate_gate"]["q2_min"]), int(ok.sum()))
    facts = {
        "source": source or "none",
        "source_reason": why,
        "stats": stats,
        "q2": chosen["q2"],
        "variance_ratio": chosen["variance_ratio"],
        "gate_passed": passed,
        "gate_reason": reason,
        "n_clipped": 0,
    }
    if source is None:
        return facts, _nan_indices(problem["names"])
    facts["n_clipped"] = found[source].n_outside(sobol_inputs)
    indices = posterior_sobol(
        found[source],
        problem,
        int(sob["n_base_surrogate"]),
        n_realizations=n_real,
        n_bootstrap=int(sob["n_bootstrap"]),
        conf_level=float(sob["conf_level"]),
        seed=int(sob["seed"]),
        sample_seed=seed,
        transform=transform,
    )
    return facts, indices


def _nan_indices(names) -> xr.Dataset:
    nan = np.full((len(names), len(INDICES)), np.nan)
    ds = xr.Dataset(
        {k: (("input", "index"), nan) for k in POSTERIOR_VARIABLES},
        coords={"input": list(names), "index": list(INDICES)},
    )
    ds["status"] = ((), "no_surrogate")
    return ds


def surrogate_parts(
    direct: xr.Dataset,
    problem: Mapping,
    transform: Transform,
    model: Model,
    operating_point: Mapping[str, float],
    settings: Mapping,
    surrogates: Mapping[str, Surrogate] | None,
) -> tuple[xr.Dataset, dict]:
    """The surrogate variables of the sensitivity file (module docstring) and its attributes.

    ``direct`` is the solver's :func:`~ipmc.analysis.sensitivity.sobol_indices` result,
    ``model`` the solver at the operating point (the one ``direct`` analysed),
    ``operating_point`` the fixed conditions {voltage [V], pitch [deg], speed [m/s]},
    ``settings`` the ``sensitivity`` config section and ``surrogates`` the global surrogates
    by target (or None).
    """
    names = problem["names"]
    targets = [str(t) for t in direct["target"].values]
    fixed = {k: float(v) for k, v in operating_point.items() if k not in names}
    check = _check_points(problem, transform, model, settings)
    stalled = _stalled_fraction(check[1])
    local, described = {}, {}
    if settings["surrogate_source"] != "global":
        local, described = _local_surrogates(problem, transform, model, settings)
    sob = settings["sobol"]
    _, sobol_inputs = sobol_sample(
        problem, int(sob["n_base_surrogate"]), seed=int(sob["seed"]), transform=transform
    )
    facts, parts = {}, []
    for t in targets:
        found, notes = _candidates(t, surrogates, local, fixed, names)
        facts[t], indices = _target_part(
            t, found, check, (problem, transform, sobol_inputs), settings
        )
        if notes:
            facts[t]["source_reason"] += "; " + "; ".join(notes)
        parts.append(indices.expand_dims(target=[t]))
    post = xr.concat(parts, dim="target")
    table = _target_table(targets, facts)
    agree = agreement(direct, post, table[RESOLUTION])
    parts = [
        post[list(POSTERIOR_VARIABLES)].rename(POSTERIOR_VARIABLES),
        post["status"].rename(STATUS).to_dataset(),
        table,
        agree,
        xr.Dataset({CHECK_STALLED_FRACTION: stalled}),
    ]
    for ds in parts:  # the variables keep their attributes; the file's own are set by the stage
        ds.attrs = {}
    out = xr.merge(parts, combine_attrs="drop_conflicts")
    for key, name in POSTERIOR_VARIABLES.items():
        out[name].attrs = {**post[key].attrs, "units": "1"}
    out[STATUS].attrs = {"long_name": "ok | nonfinite | constant | no_surrogate"}
    attrs = _surrogate_attrs(settings, described, AGREEMENT_RULE)
    return out, attrs


def _stalled_fraction(outputs: Mapping[str, np.ndarray]) -> xr.DataArray:
    """:data:`CHECK_STALLED_FRACTION` of the check points' solver outputs."""
    attached = np.asarray(outputs.get(STALL_OUTPUT, []), dtype=float)
    attached = attached[np.isfinite(attached)]
    value = float(np.mean(attached < 1.0)) if attached.size else math.nan
    return xr.DataArray(
        value,
        attrs={
            "units": "1",
            "long_name": "fraction of the check points with separated flow in part of the cycle",
        },
    )


def _target_table(targets, facts) -> xr.Dataset:
    """The per-target variables (Q^2, ratio, resolution, gate, source, clipped)."""

    def col(key):
        return [facts[t][key] for t in targets]

    def by_source(source, key):
        return [facts[t]["stats"].get(source, {}).get(key, math.nan) for t in targets]

    q2 = np.array(col("q2"), dtype=float)
    data = {
        Q2: (q2, "1", "Q^2 of the surrogate used, on the check points"),
        VARIANCE_RATIO: (col("variance_ratio"), "1", "mean posterior variance / output variance"),
        RESOLUTION: (np.maximum(0.0, 1.0 - q2), "1", "max(0, 1 - Q^2): the surrogate's resolution"),
        GATE_PASSED: (np.array(col("gate_passed"), dtype=bool), None, "Q^2 >= q2_min"),
        GATE_REASON: (np.array(col("gate_reason"), dtype=str), None, "the gate's verdict"),
        SOURCE: (np.array(col("source"), dtype=str), None, "surrogate used: global | local | none"),
        SOURCE_REASON: (np.array(col("source_reason"), dtype=str), None, "why that one"),
        N_CLIPPED: (
            np.array(col("n_clipped"), dtype=np.int64),
            "1",
            "Sobol points outside the surrogate's box (predicted at the nearest bound)",
        ),
    }
    for source in Q2_BY_SOURCE:
        data[Q2_BY_SOURCE[source]] = (
            by_source(source, "q2"),
            "1",
            f"Q^2 of the {source} surrogate",
        )
        data[VARIANCE_RATIO_BY_SOURCE[source]] = (
            by_source(source, "variance_ratio"),
            "1",
            f"mean posterior variance / output variance, {source} surrogate",
        )
    ds = xr.Dataset(coords={"target": targets})
    for name, (values, units, long_name) in data.items():
        attrs = {"long_name": long_name, **({"units": units} if units else {})}
        ds[name] = xr.DataArray(np.asarray(values), dims="target", attrs=attrs)
    return ds


def _surrogate_attrs(settings, described, rule) -> dict:
    gate_cfg, post, sob = settings["surrogate_gate"], settings["posterior"], settings["sobol"]
    values = {
        "source_setting": settings["surrogate_source"],
        "q2_min": float(gate_cfg["q2_min"]),
        "n_check": int(gate_cfg["n_check"]),
        "check_seed": int(gate_cfg["seed"]),
        "n_realizations": int(post["n_realizations"]),
        "posterior_seed": int(post["seed"]),
        "n_base_surrogate": int(sob["n_base_surrogate"]),
        "agreement_rule": rule,
        "local_surrogates": json.dumps(described, sort_keys=True),
    }
    return {ATTRS[k]: v for k, v in values.items()}
