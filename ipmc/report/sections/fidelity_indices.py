"""The UVLM-level Sobol indices of section "Fidelity": the indices of the multi-fidelity
surrogates at the sensitivity stage's operating point (``results/fidelity/{species}_sobol.nc``,
:mod:`ipmc.stages.fidelity_sobol`) beside the strip-theory solver's indices at the same point
(``results/sensitivity/{species}.nc``), with the operating point printed and the caveat of the
surrogates' held-out coverage.

Every number is a cell read from its file; the operating point is said through
:func:`ipmc.report.facts.point_label`, and a sensitivity file computed elsewhere than the
UVLM-level indices is not shown beside them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ipmc.analysis.surrogate.auditing import COVERAGE_90_RANGE
from ipmc.report import facts
from ipmc.report import figures as F
from ipmc.report import reader as R
from ipmc.report.blocks import Cell, Paragraph, Table, fmt, text, value_cell
from ipmc.study.formats.sensitivity import operating_point

__all__ = ["CAVEAT", "HEADER", "blocks"]

CAVEAT = (
    "The intervals carry the multi-fidelity surrogate's posterior and the Monte-Carlo error, "
    "and are only as good as the surrogate's own predictive intervals"
)
"""The first words of the coverage caveat (said whenever the table is shown)."""

HEADER = ["species", "target", "input",
          "UVLM S1", "S1 lower", "S1 upper", "UVLM ST", "ST lower", "ST upper",
          "strip S1", "± conf", "strip ST", "± conf",
          "held-out 90 % coverage", "intervals"]  # fmt: skip

_POINT_ATOL = 1e-9
"""Operating conditions of the two files agree to this (both are config values)."""


def _point(ds) -> dict:
    return {k: ds.attrs.get(k) for k in ("voltage", "pitch_deg", "speed")}


def _same_point(sobol, sens) -> bool:
    if sens is None:
        return False
    op = operating_point(sens.attrs)
    pairs = [(sobol.attrs.get("voltage"), op.get("voltage")),
             (sobol.attrs.get("pitch_deg"), op.get("pitch")),
             (sobol.attrs.get("speed"), op.get("speed"))]  # fmt: skip
    return all(
        a is not None and b is not None and abs(float(a) - float(b)) <= _POINT_ATOL
        for a, b in pairs
    )


def _strip_cells(study, key, sens, target, name, var) -> list[Cell]:
    if sens is None or target not in sens["target"].values or name not in sens["input"].values:
        return [text(None), text(None)]
    at = {
        "target": int(np.flatnonzero(sens["target"].values == target)[0]),
        "input": int(np.flatnonzero(sens["input"].values == name)[0]),
    }
    return [value_cell(study, key, R.S1 if var == "S1" else R.ST, at, sig=2),
            value_cell(study, key, R.S1_CONF if var == "S1" else R.ST_CONF, at, sig=2)]  # fmt: skip


def _rows(study, name: str, key: str) -> list[list[Cell]]:
    ds = study.datasets[key]
    sens_key = f"sensitivity/{name}"
    sens = study.datasets.get(sens_key)
    if not _same_point(ds, sens):
        sens = None
    rows = []
    for i, target in enumerate(ds["target"].values.tolist()):
        status = _verdict(ds, i)
        for j, inp in enumerate(ds["input"].values.tolist()):
            row = [text(F.species_label(name)), text(target), text(inp)]
            for k in range(ds.sizes["index"]):
                at = {"target": i, "input": j, "index": k}
                row += [value_cell(study, key, v, at, sig=2) for v in ("mean", "lower", "upper")]
            for var in ("S1", "ST"):
                row += _strip_cells(study, sens_key, sens, target, inp, var)
            row.append(value_cell(study, key, "audit_coverage_90", {"target": i}, sig=2))
            row.append(text(status))
            rows.append(row)
    return rows


def _verdict(ds, i: int) -> str:
    """The report's one coverage criterion (:func:`ipmc.report.facts.coverage_verdict`) on
    target ``i``'s held-out 90 % coverage: the audit tables' criterion, not the stage's own
    ``interval_status`` (which compares with ``fidelity.sobol.coverage_min``)."""
    c = float(ds["audit_coverage_90"].values[i])
    return facts.coverage_verdict(c, int(ds["audit_n_test"].values[i]))


def _point_sentence(study, name: str, key: str) -> str:
    ds = study.datasets[key]
    p = _point(ds)
    label = facts.point_label(voltage=p["voltage"], pitch=p["pitch_deg"], speed=p["speed"])
    sens = study.datasets.get(f"sensitivity/{name}")
    if sens is None:
        beside = "no strip-theory indices of the sensitivity stage to compare"
    elif not _same_point(ds, sens):
        op = operating_point(sens.attrs)
        other = facts.point_label(
            voltage=op.get("voltage"), pitch=op.get("pitch"), speed=op.get("speed")
        )
        beside = f"the sensitivity file is at {other}, so its indices are not shown beside"
    else:
        method = operating_point(sens.attrs).get("aero_method", "?")
        beside = f"strip-theory indices: the sensitivity stage's solver ({method}) at that point"
    sep = ds["separated_fraction"].values
    clipped = ds["n_clipped"].values
    rows = int(ds.attrs.get("n_base", 0)) * (ds.sizes["input"] + 2)
    extra = []
    if np.any(np.nan_to_num(sep) > 0):
        extra.append(
            f"the strip model separates at {fmt(100 * float(np.nanmax(sep)), 2)} % of the Sobol "
            "points (the surrogate, fitted on attached flow, extrapolates there)"
        )
    if rows and np.any(clipped > 0):
        extra.append(
            f"{fmt(100 * float(clipped.max()) / rows, 2)} % of them lie outside the fidelity "
            "box and are predicted at its edge"
        )
    tail = ("; " + "; ".join(extra)) if extra else ""
    return f"{F.species_label(name)}: {label}; {beside}{tail}"


def _caveat(study, keyed: Mapping[str, str]) -> str:
    cov, verdicts = [], []
    for name, key in keyed.items():
        ds = study.datasets[key]
        for i, target in enumerate(ds["target"].values.tolist()):
            c = float(ds["audit_coverage_90"].values[i])
            if math.isfinite(c):
                cov.append(c)
            n = int(ds["audit_n_test"].values[i])
            verdicts.append(
                f"{F.species_label(name)} {target}: {fmt(c, 2)} of {facts.plural(n, 'point')}, "
                f"{_verdict(ds, i)}"
            )
    span = f"from {fmt(min(cov), 2)} to {fmt(max(cov), 2)}" if cov else "(no held-out point scored)"
    lo, hi = (fmt(v, 2) for v in COVERAGE_90_RANGE)
    return (
        f"{CAVEAT}: on the held-out UVLM points their central 90 % intervals covered {span} of "
        f"the points ({'; '.join(verdicts)}). The criterion is the audit tables' one: "
        f'"{facts.COVERAGE_MET}" when the coverage lies in {lo}-{hi}; below {lo} the intervals '
        "are too narrow and the indices are shown, because they are the best UVLM-level "
        "estimate there is, but not validated (their intervals too narrow by an unknown "
        'amount); "not scored": no held-out point.'
    )


def blocks(study: R.Study) -> list:
    """The table and its paragraphs, or [] when the run has no UVLM-level Sobol file."""
    keyed = study.keyed("fidelity_sobol")
    if not keyed:
        return []
    rows = [row for name, key in keyed.items() for row in _rows(study, name, key)]
    first = study.datasets[next(iter(keyed.values()))]
    level = fmt(100 * float(first.attrs.get("conf_level", math.nan)), 2)
    points = "; ".join(_point_sentence(study, name, key) for name, key in keyed.items())
    return [
        Paragraph(
            "UVLM-level Sobol indices: the multi-fidelity surrogates' posterior indices over the "
            "uncertain inputs at the sensitivity stage's operating point of each species ("
            f"{points})."
        ),
        Table(
            "fidelity-sobol",
            "First-order (S1) and total (ST) Sobol indices at UVLM fidelity through the "
            f"multi-fidelity surrogates: posterior mean and central {level} % interval "
            "(surrogate and Monte-Carlo error), beside the strip-theory solver's indices with "
            "their bootstrap half-widths at the same operating point; the surrogate's held-out "
            "90 % coverage and the verdict on the intervals.",
            list(HEADER),
            rows,
        ),
        Paragraph(_caveat(study, keyed)),
    ]
