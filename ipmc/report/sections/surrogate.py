"""Section "Surrogate audit": held-out scores and coverage of every stored surrogate, parity
plots with predictive intervals, PIT histograms and the refinement history.

Reads the JSON that :func:`ipmc.analysis.surrogate.save` writes beside each surrogate: the
audit (:func:`ipmc.analysis.surrogate.audit`, plus the held-out predictions that
:func:`ipmc.stages.surrogate.fit_target` adds) under ``AUDIT_KEY``, the rounds under
``HISTORY_KEY``, the species under ``META_KEY``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ipmc.analysis.surrogate import AUDIT_KEY, COVERAGE_LEVELS, HISTORY_KEY
from ipmc.report import facts
from ipmc.report import figures as F
from ipmc.report import reader as R
from ipmc.report.blocks import Figure, Paragraph, Section, Table, fmt, json_cell, text
from ipmc.report.units import convert, display_unit
from ipmc.study.formats.surrogate import TEST_PREDICTIONS_KEY

HEADER = [
    "species",
    "target",
    "test points",
    "invalid points (train / test)",
    "R²",
    "unit",
    "RMSE",
    *(f"coverage {fmt(100 * level, 2)} %" for level in COVERAGE_LEVELS),
    "flags",
]


def build(study: R.Study, sec: Section) -> None:
    sec.note = R.left_out(study, ["surrogates"])
    if sec.note:
        return
    rows, pit, hist, parity, dropped = [], {}, {}, {}, []
    for label, key in study.keyed("surrogates").items():
        name, target = label.split("/", 1)
        audit = study.documents[key].get(AUDIT_KEY) or {}
        unit = audit.get("target_units", "")
        n_bad = [int(audit.get(f"n_{part}_invalid") or 0) for part in ("train", "test")]
        if any(n_bad):
            dropped.append(f"{F.species_label(name)} {target}: {n_bad[0]} training and "
                           f"{n_bad[1]} test points")  # fmt: skip
        rows.append(_row(study, key, name, target, audit, unit))
        if audit.get("pit") is not None:
            pit[f"{name}:{target}"] = np.asarray(audit["pit"], dtype=float)
        rounds = study.documents[key].get(HISTORY_KEY) or []
        pts = [(r.get("n_train"), r.get("rmse")) for r in rounds if isinstance(r, Mapping)]
        pts = [(n, e) for n, e in pts if n is not None and e is not None]
        if pts:
            n, err = (np.asarray(v, float) for v in zip(*pts, strict=True))
            hist[f"{name}:{target} [{display_unit(unit)}]"] = (
                n,
                convert(err, unit, display_unit(unit)),
            )
        test = audit.get(TEST_PREDICTIONS_KEY) or {}
        if test.get("y") is not None and test.get("mean") is not None:
            std, shown = test.get("std"), display_unit(unit)
            parity[(name, target)] = (
                convert(np.asarray(test["y"], float), unit, shown),
                convert(np.asarray(test["mean"], float), unit, shown),
                None if std is None else convert(np.asarray(std, float), unit, shown),
                shown,
            )
    sec.blocks.append(
        Table(
            "coverage-table",
            "Held-out validation of each surrogate: R², RMSE (in the row's unit), empirical "
            "coverage of the central predictive intervals, flags; the solver's training and test "
            "points without numbers (outside the strip theory's validity domain, docs/validity.md, "
            "or not solved) are in neither fit nor score.",
            HEADER,
            rows,
        )
    )
    if dropped:  # a fit or an audit over fewer points than drawn says so (issue 20)
        sec.blocks.append(
            Paragraph(
                "Invalid solver points left out of the fits and the audits: "
                + "; ".join(dropped)
                + "."
            )
        )
    sec.blocks += _figures(parity, pit, hist)


def _row(study: R.Study, key: str, name: str, target: str, audit: Mapping, unit: str) -> list:
    base = [AUDIT_KEY]
    row = [text(F.species_label(name)), text(target), text(audit.get("n_test"))]
    # solver points without numbers (outside the strip theory's domain among them): not fitted
    invalid = [audit.get(k) for k in ("n_train_invalid", "n_test_invalid")]
    row.append(text(None if None in invalid else f"{invalid[0]} / {invalid[1]}"))
    ok = isinstance(audit.get("r2"), int | float)
    row.append(json_cell(study, key, [*base, "r2"]) if ok else text(None))
    row.append(text(display_unit(unit) or "–"))
    ok = isinstance(audit.get("rmse"), int | float)
    row.append(json_cell(study, key, [*base, "rmse"], unit=unit) if ok else text(None))
    coverage = audit.get("coverage") or {}
    for level in COVERAGE_LEVELS:
        ck = str(level)  # the audit's key of each level
        ok = ck in coverage
        row.append(json_cell(study, key, [*base, "coverage", ck], sig=2) if ok else text(None))
    cov90 = coverage.get("0.9")
    row.append(text(flag_text(audit.get("flags"), audit.get("trusted"), coverage=cov90)))
    return row


def _figures(parity: dict, pit: dict, hist: dict) -> list:
    out = []
    if parity:
        out.append(
            Figure(
                "fig-parity",
                "Parity of each surrogate on held-out solver points (one row per species, one "
                "column per target); bars: 90 % predictive intervals.",
                F.encode(F.parity_grid(parity)),
            )
        )
    if pit:
        out.append(
            Figure(
                "fig-pit",
                "Calibration (PIT) of the predictive distributions: a flat histogram at "
                "density 1 means calibrated intervals.",
                F.encode(F.pit_histograms(pit)),
            )
        )
    if hist:
        out.append(
            Figure(
                "fig-refinement",
                "Active-refinement history: held-out RMSE vs training-set size, each surrogate "
                "in its output's unit (the legend's).",
                F.encode(F.refinement(hist, ylabel=("held-out RMSE", "the legend's unit"))),
            )
        )
    return out


COVERAGE_FLAG = "coverage_90_out_of_range"
"""The audits' flag of the held-out 90 % coverage; shown as :func:`ipmc.report.facts.
coverage_verdict`'s words, the report's one criterion for "coverage met"."""


def flag_text(flags, trusted, *, coverage=None) -> str:
    """The raised flags of an audit (dict of bool / count / list), and whether it is trusted;
    the coverage flag in the words of :func:`ipmc.report.facts.coverage_verdict` on
    ``coverage`` (the held-out 90 % coverage) when it is given."""
    raised = []
    flags = dict(flags or {})
    if coverage is not None:
        flags.pop(COVERAGE_FLAG, None)
        verdict = facts.coverage_verdict(coverage)
        if verdict != facts.COVERAGE_MET:
            raised.append(f"90 % coverage {fmt(coverage, 2)}: {verdict}")
    for k, v in flags.items():
        if isinstance(v, bool):
            if v:
                raised.append(k)
        elif isinstance(v, int | float):
            if v:
                raised.append(f"{k} = {fmt(v)}")
        elif v:
            raised.append(f"{k}: {', '.join(map(str, v))}")
    out = ", ".join(raised) if raised else "none"
    if trusted is not None:
        out += " (trusted)" if trusted else " (NOT trusted)"
    return out
