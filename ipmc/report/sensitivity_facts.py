"""What the report states about a species' sensitivity file: per target whether the surrogate's
indices may be shown as results, and per index the solver-vs-surrogate row with its agreement
and, when they disagree, a one-line explanation.

Everything here reads a ``results/sensitivity/{species}.nc`` Dataset through the variable names
of :mod:`ipmc.study.formats.sensitivity` (written by
:mod:`ipmc.stages.sensitivity_surrogate`) and returns plain facts (dicts and sentences), so
that the report's section only renders them (and adds the operating point, which its captions
and rows name).

The display rule (:data:`DISPLAY_RULE`): a surrogate index is a *result* only when its target's
surrogate passed the ``Q^2`` gate and the index agrees with the solver's
(:data:`ipmc.analysis.sensitivity.AGREE_CODES`: the solver's interval overlaps the posterior
interval); otherwise it is shown greyed with :func:`index_rows`' ``note`` (the gate's verdict,
or the disagreement's explanation), never as a result. Per target, :func:`target_summary`
gives the verdict (:data:`VERDICTS`) and its reason.
"""

from __future__ import annotations

import math

import xarray as xr

from ipmc.analysis.sensitivity import (
    AGREE_CODES,
    AGREEMENT_CODES,
    INDEX_DIM,
    INPUT_DIM,
    TARGET_DIM,
    format_q2,
)
from ipmc.study.formats import sensitivity as names

__all__ = [
    "AGREEMENT_WORDS",
    "DISPLAY_RULE",
    "VERDICTS",
    "disagreement_sentence",
    "display_rule",
    "has_surrogate",
    "index_rows",
    "stall_clause",
    "target_summary",
]

AGREEMENT_WORDS = {
    "inside": "agrees (solver inside)",
    "overlap": "agrees (intervals overlap)",
    "within_resolution": "disagrees (within 1 − Q²)",
    "solver_above": "disagrees (solver above)",
    "solver_below": "disagrees (solver below)",
    "not_comparable": "not comparable",
}
"""The table's words for each code of :data:`ipmc.analysis.sensitivity.AGREEMENT_CODES`."""
if set(AGREEMENT_WORDS) != set(AGREEMENT_CODES):  # pragma: no cover - a new code needs words
    raise ImportError(f"AGREEMENT_WORDS must name every agreement code {sorted(AGREEMENT_CODES)}")

VERDICTS = {
    "results": "the surrogate passed the gate and every index agrees: all shown as results",
    "partial": "the surrogate passed the gate; the indices that disagree are greyed",
    "not_usable": "the surrogate failed the gate: every index greyed",
    "none": "no surrogate could be analysed",
}
"""Verdicts of :func:`target_summary` per target."""

DISPLAY_RULE = (
    "A surrogate's Sobol index is shown as a result only when (1) its surrogate passes the Q² "
    "gate: Q² ≥ {q2_min} on {n_check} fresh solver points drawn from exactly the analysis's "
    "distribution (the operating point fixed, the uncertain inputs from their distributions), "
    "and (2) it agrees with the solver's index: the solver's interval (its estimate ± its "
    "bootstrap half-width) overlaps the surrogate's {level} % posterior interval, which covers "
    "both the GP's error ({n_realizations} posterior realizations) and the Monte-Carlo error "
    "(bootstrap). A surrogate index that fails either is greyed, with the reason, and is not a "
    "result; a target whose surrogate fails the gate has every index greyed."
)
"""The rule in the report's words (:func:`display_rule` fills in the file's settings)."""


def display_rule(ds: xr.Dataset) -> str:
    """:data:`DISPLAY_RULE` with the gate's and the posterior's settings of file ``ds``."""
    attrs = ds.attrs
    return DISPLAY_RULE.format(
        q2_min=f"{float(attrs[names.ATTRS['q2_min']]):g}",
        n_check=int(attrs[names.ATTRS["n_check"]]),
        level=f"{100.0 * float(attrs['conf_level']):g}",
        n_realizations=int(attrs[names.ATTRS["n_realizations"]]),
    )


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
    value = ds[var].sel({TARGET_DIM: target}).values
    return value.item() if hasattr(value, "item") else value


def _stalled_fraction(ds: xr.Dataset) -> float:
    if names.CHECK_STALLED_FRACTION not in ds:
        return math.nan
    return float(ds[names.CHECK_STALLED_FRACTION].values)


def stall_clause(stalled_fraction: float) -> str:
    """``" near the stall kink (21 % of the check points have separated flow in part of the
    cycle)"``, or ``""`` when none or all of them stall (or it is not known)."""
    if not 0.0 < stalled_fraction < 1.0:
        return ""
    return (
        f" near the stall kink ({_num(100.0 * stalled_fraction)} % of the check points have "
        "separated flow in part of the cycle)"
    )


def _q2_pair(q2g: float, q2l: float) -> str:
    pairs = (("global", q2g), ("local", q2l))
    return ", ".join(f"{k} {format_q2(v)}" for k, v in pairs if math.isfinite(v))


def target_summary(ds: xr.Dataset, target: str) -> dict:
    """The surrogate's verdict for one target.

    Returns ``usable`` (passed the gate), ``verdict`` (a key of :data:`VERDICTS`), ``source``
    (global | local | none), ``q2``, ``q2_global``, ``q2_local``, ``variance_ratio``,
    ``resolution`` [1], ``stalled_fraction`` (of the check points; NaN if not recorded),
    ``n_agree``, ``n_inside``, ``n_results`` (indices shown as results), ``n_indices``,
    ``disagreeing`` (``{"ST of length": code}`` of the indices that disagree), and the sentences
    ``gate_reason``, ``source_reason``, ``reason`` (the verdict in one line) and ``sentence``
    (``"<target>: <reason>"``).
    """
    q2g = float(_scalar(ds, names.Q2_BY_SOURCE["global"], target))
    q2l = float(_scalar(ds, names.Q2_BY_SOURCE["local"], target))
    out = {
        "usable": bool(_scalar(ds, names.GATE_PASSED, target)),
        "source": str(_scalar(ds, names.SOURCE, target)),
        "q2": float(_scalar(ds, names.Q2, target)),
        "q2_global": q2g,
        "q2_local": q2l,
        "variance_ratio": float(_scalar(ds, names.VARIANCE_RATIO, target)),
        "resolution": float(_scalar(ds, names.RESOLUTION, target)),
        "stalled_fraction": _stalled_fraction(ds),
        "n_agree": int(_scalar(ds, names.N_AGREE, target)),
        "n_inside": int(_scalar(ds, names.N_INSIDE, target)),
        "n_indices": int(ds.sizes[INPUT_DIM] * ds.sizes[INDEX_DIM]),
        "gate_reason": str(_scalar(ds, names.GATE_REASON, target)),
        "source_reason": str(_scalar(ds, names.SOURCE_REASON, target)),
    }
    codes = ds[names.AGREEMENT].sel({TARGET_DIM: target}).transpose(INPUT_DIM, INDEX_DIM)
    out["disagreeing"] = {
        f"{idx} of {inp}": str(codes.values[i, k])
        for i, inp in enumerate(str(v) for v in ds[INPUT_DIM].values)
        for k, idx in enumerate(str(v) for v in ds[INDEX_DIM].values)
        if str(codes.values[i, k]) not in AGREE_CODES
    }
    out["n_results"] = out["n_agree"] if out["usable"] else 0
    out["verdict"], out["reason"] = _verdict(out, _q2_pair(q2g, q2l))
    out["sentence"] = f"{target}: {out['reason']}"
    return out


def _verdict(f: dict, q2s: str) -> tuple[str, str]:
    """The verdict key and its one-line reason for :func:`target_summary`'s facts ``f``."""
    n, source = f["n_indices"], f["source"]
    if source == "none":
        return "none", f"no surrogate ({f['source_reason']})"
    if not f["usable"]:
        return "not_usable", (
            f"not usable: the {source} surrogate fails the Q² gate: {f['gate_reason']} "
            f"(Q² {q2s}); all {n} of its indices are greyed"
        )
    inside = f"{f['n_inside']} with the solver's estimate inside the posterior interval"
    if f["n_agree"] == n:
        return "results", (
            f"results: the {source} surrogate passes the Q² gate (Q² {q2s}) and all {n} of its "
            f"indices agree with the solver's ({inside})"
        )
    k = n - f["n_agree"]
    greyed = "that index is greyed" if k == 1 else f"those {k} are greyed"
    return "partial", (
        f"results for {f['n_agree']} of {n} indices: the {source} surrogate passes the Q² gate "
        f"(Q² {q2s}), but {_disagreements(f)}; {greyed} ({inside})"
    )


def _disagreements(f: dict) -> str:
    """What the disagreeing indices of :func:`target_summary`'s facts ``f`` have in common."""

    def which(codes):
        return ", ".join(label for label, c in f["disagreeing"].items() if c in codes)

    parts = []
    if narrow := which(("within_resolution",)):
        parts.append(
            f"for {narrow} the solver's interval lies outside the posterior interval, though "
            "within what the measured error 1 − Q² allows: the GP interval is too narrow "
            f"there{stall_clause(f['stalled_fraction'])}"
        )
    if beyond := which(("solver_above", "solver_below")):
        parts.append(
            f"for {beyond} the solver's index lies beyond even what the surrogate's measured "
            "error 1 − Q² allows"
        )
    if nan := which(("not_comparable",)):
        parts.append(f"{nan} cannot be compared (NaN)")
    return "; ".join(parts)


def disagreement_sentence(code: str, facts: dict) -> str:
    """One line explaining an agreement code for one index (``""`` for agreement).

    ``facts`` holds ``index`` (S1 | ST), ``input``, ``direct``, ``direct_conf``, ``lower``,
    ``upper`` [1], ``resolution`` (``1 - Q^2``), ``q2``, ``stalled_fraction`` (NaN when not
    known) and ``n_clipped``, ``n_points`` (Sobol points clipped onto the surrogate's box, of
    all).
    """
    if code in AGREE_CODES:
        return ""
    solver = (
        f"the solver's {facts['index']} of {facts['input']} "
        f"({_num(facts['direct'], 3)} ± {_num(facts['direct_conf'])})"
    )
    interval = f"[{_num(facts['lower'])}, {_num(facts['upper'])}]"
    q2 = f"Q² {format_q2(facts['q2'])}" if "q2" in facts else "its Q²"
    if code == "within_resolution":
        return (
            f"disagrees: GP interval too narrow{stall_clause(facts.get('stalled_fraction', 0))}: "
            f"{q2}; {solver} lies outside the surrogate's interval {interval}, though within "
            f"what its measured error 1 − Q² = {_num(facts['resolution'])} allows (the "
            "posterior holds the GP's length scales fixed at their fit)"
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
            f"what its measured error 1 − Q² = {_num(facts['resolution'])} allows ({q2}){clipped}"
        )
    return "not comparable: an index is NaN (non-finite or constant output, or no surrogate)"


def _gate_note(summary: dict, q2_min) -> str:
    """The note of every index of a target whose surrogate is not usable."""
    if summary["source"] == "none":
        return f"no surrogate: {summary['source_reason']}; not a result"
    return (
        f"not usable: the {summary['source']} surrogate fails the Q² gate "
        f"(Q² {format_q2(summary['q2'])} < {q2_min:g}); not a result"
    )


def index_rows(ds: xr.Dataset) -> list[dict]:
    """One row per (target, input, index) of the solver-vs-surrogate table.

    Each row: ``target``, ``input``, ``index``, ``direct``, ``direct_conf`` (the solver's
    estimate and bootstrap half-width), ``mean``, ``lower``, ``upper``, ``var_gp``, ``var_mc``
    (the surrogate's posterior mean, interval and the variances of its GP and Monte-Carlo
    parts) [1], ``agreement`` (code), ``agree`` (bool), ``words`` (:data:`AGREEMENT_WORDS`),
    ``result`` (shown as a result: gate passed and agree) and ``note`` (why not, one line;
    ``""`` for a result).
    """
    pv = names.POSTERIOR_VARIABLES
    rows = []
    n_points = int(ds.attrs.get(names.ATTRS["n_base_surrogate"], 0)) * (ds.sizes[INPUT_DIM] + 2)
    q2_min = float(ds.attrs.get(names.ATTRS["q2_min"], math.nan))
    for target in (str(t) for t in ds[TARGET_DIM].values):
        summary = target_summary(ds, target)
        sub = ds.sel({TARGET_DIM: target})
        for inp in (str(i) for i in ds[INPUT_DIM].values):
            for idx in (str(k) for k in ds[INDEX_DIM].values):
                at = sub.sel({INPUT_DIM: inp, INDEX_DIM: idx})
                code = str(at[names.AGREEMENT].values)
                facts = {
                    "index": idx,
                    "input": inp,
                    "direct": float(at[names.DIRECT]),
                    "direct_conf": float(at[names.DIRECT_CONF]),
                    "lower": float(at[pv["lower"]]),
                    "upper": float(at[pv["upper"]]),
                    "resolution": summary["resolution"],
                    "q2": summary["q2"],
                    "stalled_fraction": summary["stalled_fraction"],
                    "n_clipped": int(sub[names.N_CLIPPED]),
                    "n_points": n_points,
                }
                agree = bool(at[names.AGREE])
                if not summary["usable"]:
                    note = _gate_note(summary, q2_min)
                else:
                    note = disagreement_sentence(code, facts)
                rows.append(
                    {
                        "target": target,
                        **facts,
                        "mean": float(at[pv["mean"]]),
                        "var_gp": float(at[pv["var_gp"]]),
                        "var_mc": float(at[pv["var_mc"]]),
                        "agreement": code,
                        "agree": agree,
                        "words": AGREEMENT_WORDS[code],
                        "result": summary["usable"] and agree,
                        "note": note,
                    }
                )
    return rows
