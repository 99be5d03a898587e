"""What the report states about a species' sensitivity file: per target whether the surrogate's
indices may be shown as results, and per index the solver-vs-surrogate row with its agreement
and, when they disagree, a one-line explanation.

Everything here reads a ``results/sensitivity/{species}.nc`` Dataset through the variable names
of :mod:`ipmc.stages.sensitivity_surrogate` and returns plain facts (dicts and sentences), so
that the report's section only renders them.

The display rule: a surrogate index is a *result* only when its target passed the ``Q^2`` gate
and the index agrees with the solver's (:data:`ipmc.analysis.sensitivity.AGREE_CODES`);
otherwise it is shown greyed with :func:`index_rows`' ``note`` (the gate's reason, or the
disagreement's explanation), never as a result.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ipmc.analysis.sensitivity import AGREE_CODES, format_q2
from ipmc.stages import sensitivity_surrogate as names

__all__ = ["disagreement_sentence", "has_surrogate", "index_rows", "target_summary"]


def has_surrogate(ds: xr.Dataset) -> bool:
    """Whether the file holds the surrogate part (posterior indices and agreement)."""
    return names.AGREEMENT in ds and names.POSTERIOR_VARIABLES["mean"] in ds


def _num(value: float, digits: int = 2) -> str:
    """A number with ``digits`` significant digits (``nan`` for NaN)."""
    value = float(value)
    if not math.isfinite(value):
        return "nan"
    return f"{value:.{digits}g}"


def _scalar(ds: xr.Dataset, var: str, target: str):
    value = ds[var].sel(target=target).values
    return value.item() if hasattr(value, "item") else value


def target_summary(ds: xr.Dataset, target: str) -> dict:
    """The surrogate's verdict for one target.

    Returns ``usable`` (passed the gate), ``source`` (global | local | none), ``q2``,
    ``q2_global``, ``q2_local``, ``variance_ratio``, ``resolution`` [1], ``n_agree``,
    ``n_inside``, ``n_indices`` and the sentences ``gate_reason``, ``source_reason`` and
    ``sentence`` (one line for the table caption or a list).
    """
    q2g = _scalar(ds, names.Q2_BY_SOURCE["global"], target)
    q2l = _scalar(ds, names.Q2_BY_SOURCE["local"], target)
    out = {
        "usable": bool(_scalar(ds, names.GATE_PASSED, target)),
        "source": str(_scalar(ds, names.SOURCE, target)),
        "q2": float(_scalar(ds, names.Q2, target)),
        "q2_global": float(q2g),
        "q2_local": float(q2l),
        "variance_ratio": float(_scalar(ds, names.VARIANCE_RATIO, target)),
        "resolution": float(_scalar(ds, names.RESOLUTION, target)),
        "n_agree": int(_scalar(ds, names.N_AGREE, target)),
        "n_inside": int(_scalar(ds, names.N_INSIDE, target)),
        "n_indices": int(ds.sizes["input"] * ds.sizes["index"]),
        "gate_reason": str(_scalar(ds, names.GATE_REASON, target)),
        "source_reason": str(_scalar(ds, names.SOURCE_REASON, target)),
    }
    q2s = ", ".join(
        f"{k} {format_q2(v)}" for k, v in (("global", q2g), ("local", q2l)) if math.isfinite(v)
    )
    if out["source"] == "none":
        out["sentence"] = f"{target}: no surrogate ({out['source_reason']})."
    elif not out["usable"]:
        out["sentence"] = (
            f"{target}: the {out['source']} surrogate's indices are not usable: "
            f"{out['gate_reason']} (Q² {q2s})."
        )
    else:
        out["sentence"] = (
            f"{target}: {out['source']} surrogate (Q² {q2s}); {out['n_agree']} of "
            f"{out['n_indices']} indices agree with the solver's, {out['n_inside']} with the "
            "solver's estimate inside the posterior interval."
        )
    return out


def disagreement_sentence(code: str, facts: dict) -> str:
    """One line explaining an agreement code for one index (``""`` for agreement).

    ``facts`` holds ``index`` (S1 | ST), ``input``, ``direct``, ``direct_conf``, ``lower``,
    ``upper`` [1], ``resolution`` (``1 - Q^2``) and ``n_clipped``, ``n_points`` (Sobol points
    clipped onto the surrogate's box, of all).
    """
    if code in AGREE_CODES:
        return ""
    solver = (
        f"the solver's {facts['index']} of {facts['input']} "
        f"({_num(facts['direct'], 3)} ± {_num(facts['direct_conf'])})"
    )
    interval = f"[{_num(facts['lower'])}, {_num(facts['upper'])}]"
    if code == "within_resolution":
        return (
            f"disagrees: {solver} lies outside the surrogate's interval {interval}, within what "
            f"its measured error 1 − Q² = {_num(facts['resolution'])} allows: the GP's "
            "interval (fixed length scales) is too narrow for this input"
        )
    if code in ("solver_above", "solver_below"):
        side = "above" if code == "solver_above" else "below"
        clipped = ""
        if facts.get("n_clipped"):
            clipped = (
                f"; {facts['n_clipped']} of {facts['n_points']} Sobol points lie outside the "
                "surrogate's box and were predicted at its edge"
            )
        return (
            f"disagrees: {solver} lies {side} the surrogate's interval {interval} and beyond "
            f"what its measured error 1 − Q² = {_num(facts['resolution'])} allows{clipped}"
        )
    return "not comparable: an index is NaN (non-finite or constant output, or no surrogate)"


def index_rows(ds: xr.Dataset) -> list[dict]:
    """One row per (target, input, index) of the solver-vs-surrogate table.

    Each row: ``target``, ``input``, ``index``, ``direct``, ``direct_conf`` (the solver's
    estimate and bootstrap half-width), ``mean``, ``lower``, ``upper``, ``sd_gp``, ``sd_mc``
    (the surrogate's posterior mean, interval and the standard deviations of its GP and
    Monte-Carlo parts) [1], ``agreement`` (code), ``agree`` (bool), ``result`` (shown as a
    result: gate passed and agree) and ``note`` (why not, one line; ``""`` for a result).
    """
    pv = names.POSTERIOR_VARIABLES
    rows = []
    n_points = int(ds.attrs.get("n_base_surrogate", 0)) * (ds.sizes["input"] + 2)
    for target in (str(t) for t in ds["target"].values):
        summary = target_summary(ds, target)
        sub = ds.sel(target=target)
        for inp in (str(i) for i in ds["input"].values):
            for idx in (str(k) for k in ds["index"].values):
                at = sub.sel(input=inp, index=idx)
                code = str(at[names.AGREEMENT].values)
                facts = {
                    "index": idx,
                    "input": inp,
                    "direct": float(at[names.DIRECT]),
                    "direct_conf": float(at[names.DIRECT_CONF]),
                    "lower": float(at[pv["lower"]]),
                    "upper": float(at[pv["upper"]]),
                    "resolution": summary["resolution"],
                    "n_clipped": int(sub[names.N_CLIPPED]),
                    "n_points": n_points,
                }
                agree = bool(at[names.AGREE])
                if not summary["usable"]:
                    note = f"not usable: {summary['gate_reason']}"
                else:
                    note = disagreement_sentence(code, facts)
                rows.append(
                    {
                        "target": target,
                        **facts,
                        "mean": float(at[pv["mean"]]),
                        "sd_gp": float(np.sqrt(at[pv["var_gp"]])),
                        "sd_mc": float(np.sqrt(at[pv["var_mc"]])),
                        "agreement": code,
                        "agree": agree,
                        "result": summary["usable"] and agree,
                        "note": note,
                    }
                )
    return rows
