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
from ipmc.report import figures as F
from ipmc.report import reader as R
from ipmc.report.blocks import Figure, Paragraph, Section, Table, fmt, json_cell, text
from ipmc.study.formats.surrogate import TEST_PREDICTIONS_KEY

HEADER = [
    "species",
    "target",
    "test points",
    "R²",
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
            hist[f"{name}:{target}"] = tuple(np.asarray(v, float) for v in zip(*pts, strict=True))
        test = audit.get(TEST_PREDICTIONS_KEY) or {}
        if test.get("y") is not None and test.get("mean") is not None:
            std = test.get("std")
            parity[(name, target)] = (
                np.asarray(test["y"], float),
                np.asarray(test["mean"], float),
                None if std is None else np.asarray(std, float),
                unit,
            )
    sec.blocks.append(
        Table(
            "coverage-table",
            "Held-out validation of each surrogate: R², RMSE, empirical coverage of the central "
            "predictive intervals, flags.",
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
    for k in ("r2", "rmse"):
        ok = isinstance(audit.get(k), int | float)
        row.append(json_cell(study, key, [*base, k], unit=unit) if ok else text(None))
    coverage = audit.get("coverage") or {}
    for level in COVERAGE_LEVELS:
        ck = str(level)  # the audit's key of each level
        ok = ck in coverage
        row.append(json_cell(study, key, [*base, "coverage", ck], sig=2) if ok else text(None))
    row.append(text(flag_text(audit.get("flags"), audit.get("trusted"))))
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
                "Active-refinement history: held-out RMSE vs training-set size.",
                F.encode(F.refinement(hist, ylabel=("RMSE", "output units"))),
            )
        )
    return out


def flag_text(flags, trusted) -> str:
    """The raised flags of an audit (dict of bool / count / list), and whether it is trusted."""
    raised = []
    for k, v in (flags or {}).items():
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
