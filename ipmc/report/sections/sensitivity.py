"""Section "Sensitivity": Sobol first-order and total indices of the solver with their bootstrap
intervals and, where the stage ran it, of a surrogate with its posterior interval (the GP's
and the Monte-Carlo error), gated and compared index by index; Morris screening; the
total-index maps.

What it says, per species at the file's operating point: the rule by which a surrogate index
is a result (:func:`ipmc.report.sensitivity_facts.display_rule`), the verdict per output
(:func:`~ipmc.report.sensitivity_facts.target_summary`: Q^2 of the global and local surrogates,
the one used, the gate, how many indices agree), a bar figure of the primary output and a table
per (output, input, index) with the solver's estimate, the surrogate's posterior mean, interval
and GP / Monte-Carlo variance parts, and the agreement with a one-line explanation when they
disagree (:func:`~ipmc.report.sensitivity_facts.index_rows`). A surrogate index that is not a
result is greyed (:attr:`ipmc.report.blocks.Cell.muted`; hatched grey in the figure), with
its reason.

Extending the section: the Sobol table's columns are :data:`COLUMNS` (one :class:`Column`
each: a header and the function that makes its cell from a :class:`Row`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr

from ipmc.report import facts
from ipmc.report import figures as F
from ipmc.report import reader as R
from ipmc.report.blocks import Cell, Figure, Paragraph, Section, Table, text, value_cell
from ipmc.report.sensitivity_facts import display_rule, has_surrogate, index_rows, target_summary
from ipmc.report.units import convert, display_unit
from ipmc.study.formats.sensitivity import operating_point

INDEX_KINDS = ("S1", "ST")
"""Labels of the ``index`` dimension (first-order, total)."""

SOLVER_VARIABLES = {"S1": (R.S1, R.S1_CONF), "ST": (R.ST, R.ST_CONF)}
"""The solver's own index and half-width variables (dims target, input) per index kind."""


@dataclass(frozen=True)
class Row:
    """One row of the Sobol table: the file, the position of (target, input, index) in it and
    the facts of :func:`ipmc.report.sensitivity_facts.index_rows` (None without a surrogate)."""

    key: str
    ds: xr.Dataset
    target: int
    input: int
    kind: str
    facts: dict | None

    @property
    def isel(self) -> dict[str, int]:
        """Position along (target, input, index)."""
        labels = [str(v) for v in self.ds[R.INDEX_DIM].values.tolist()]
        return {
            R.TARGET_DIM: self.target,
            R.INPUT_DIM: self.input,
            R.INDEX_DIM: labels.index(self.kind),
        }

    @property
    def result(self) -> bool:
        return bool(self.facts and self.facts["result"])


@dataclass(frozen=True)
class Column:
    """One column of the Sobol table: ``cell(study, row)``."""

    header: str
    cell: Callable[[R.Study, Row], Cell]


def _solver(which: int) -> Callable[[R.Study, Row], Cell]:
    """The solver's estimate (``which`` 0) or bootstrap half-width (1) of the row's index."""

    def cell(study: R.Study, row: Row) -> Cell:
        var = SOLVER_VARIABLES[row.kind][which]
        if var not in row.ds:
            return text(None)
        return value_cell(
            study, row.key, var, {R.TARGET_DIM: row.target, R.INPUT_DIM: row.input}, sig=2
        )

    return cell


def _surrogate(var: str) -> Callable[[R.Study, Row], Cell]:
    """A posterior variable of the row's index, greyed when the index is not a result."""

    def cell(study: R.Study, row: Row) -> Cell:
        if row.facts is None or var not in row.ds:
            return text(None)
        out = value_cell(study, row.key, var, row.isel, sig=2)
        out.muted = not row.result
        return out

    return cell


def _fact(key: str) -> Callable[[R.Study, Row], Cell]:
    def cell(study: R.Study, row: Row) -> Cell:
        return text(None if row.facts is None else row.facts[key])

    return cell


COLUMNS: list[Column] = [
    Column("solver", _solver(0)),
    Column("± solver", _solver(1)),
    Column("surrogate mean", _surrogate(R.SURROGATE_MEAN)),
    Column("interval low", _surrogate(R.SURROGATE_LOWER)),
    Column("interval high", _surrogate(R.SURROGATE_UPPER)),
    Column("variance GP", _surrogate(R.SURROGATE_VAR_GP)),
    Column("variance MC", _surrogate(R.SURROGATE_VAR_MC)),
    Column("agreement", _fact("words")),
    Column("why not a result", _fact("note")),
]
"""The Sobol table's columns after output, input and index."""

LEAD_HEADER = ["output", "input", "index"]

VERDICT_HEADER = [
    "species",
    "output",
    "operating point",
    "surrogate used",
    "Q² global",
    "Q² local",
    "posterior variance / output variance",
    "gate",
    "indices agreeing",
    "shown as results",
    "verdict",
]


def build(study: R.Study, sec: Section) -> None:
    sec.note = R.left_out(study, ["sensitivity"])
    if sec.note:
        return
    files = study.keyed("sensitivity")
    gated = {n: k for n, k in files.items() if has_surrogate(study.datasets[k])}
    if gated:
        first = study.datasets[next(iter(gated.values()))]
        sec.blocks.append(Paragraph(display_rule(first)))
        sec.blocks.append(_verdict_table(study, gated))
    morris = {}
    for name, key in files.items():
        ds = study.datasets[key]
        targets = [str(v) for v in ds[R.TARGET_DIM].values.tolist()]
        primary = primary_target(targets)
        rows = _rows(key, ds)
        fig = _bars(ds, name, targets.index(primary), primary, rows)
        if fig is not None:
            sec.blocks.append(fig)
        sec.blocks.append(_sobol_table(study, name, ds, rows))
        masked = _masked_points(name, ds)
        if masked is not None:
            sec.blocks.append(masked)
        if R.MORRIS_MU_STAR in ds and R.MORRIS_SIGMA in ds:
            morris[name] = ds.isel({R.TARGET_DIM: targets.index(primary)}), primary
    if morris:
        sec.blocks.append(_morris_figure(morris))
    for name, key in study.keyed("sensitivity_maps").items():
        fig = _map_figure(study.datasets[key], name)
        if fig is not None:
            sec.blocks.append(fig)


_POLICIES = {
    "nan": "a target with any of them has no indices (NaN: refused, not estimated)",
    "drop_blocks": "the Saltelli blocks holding them are dropped, so the indices are those "
    "of the variance conditional on the valid domain",
}


def _masked_points(name: str, ds: xr.Dataset) -> Paragraph | None:
    """How many of the solver's Sobol points have no numbers (outside the strip theory's
    validity domain or a coupled solve that did not converge) and the rule applied."""
    if "n_nonfinite" not in ds:
        return None
    n = [int(v) for v in np.atleast_1d(ds["n_nonfinite"].values)]
    targets = [str(v) for v in ds[R.TARGET_DIM].values.tolist()]
    policy = str(ds.attrs.get("nonfinite_policy", "nan"))
    counts = ", ".join(f"{t} {k}" for t, k in zip(targets, n, strict=True))
    text_ = (
        f"{name}: points of the solver's Sobol sample without numbers (outside the strip "
        f"theory's validity domain, docs/validity.md, or not converged), per output: {counts}."
    )
    if any(n):
        text_ += f" Rule ({policy}): {_POLICIES.get(policy, policy)}."
    return Paragraph(text_)


def primary_target(targets: Sequence[str]) -> str:
    """The output the figures show: the net lift of a pair, else the lift, else the first."""
    return next((t for t in (R.NET_LIFT, R.LIFT) if t in targets), targets[0])


def _where(ds: xr.Dataset) -> str:
    p = operating_point(ds.attrs)
    return facts.point_label(
        method=p.get(R.METHOD), voltage=p.get(R.VOLTAGE), pitch=p.get(R.PITCH), speed=p.get(R.SPEED)
    )


def _verdict_table(study: R.Study, gated: dict[str, str]) -> Table:
    """Per species and output: the surrogates' Q^2, the one used, the gate and the verdict."""
    rows = []
    for name, key in gated.items():
        ds = study.datasets[key]
        for t, target in enumerate(str(v) for v in ds[R.TARGET_DIM].values.tolist()):
            s = target_summary(ds, target)
            at = {R.TARGET_DIM: t}
            n = s["n_indices"]
            rows.append(
                [
                    text(F.species_label(name)),
                    text(target),
                    text(_where(ds)),
                    text(s["source"]),
                    value_cell(study, key, R.SURROGATE_Q2_GLOBAL, at),
                    value_cell(study, key, R.SURROGATE_Q2_LOCAL, at),
                    value_cell(study, key, R.SURROGATE_VARIANCE_RATIO, at, sig=2),
                    text("passes" if s["usable"] else "fails"),
                    text(f"{s['n_agree']} of {n}"),
                    text(f"{s['n_results']} of {n}"),
                    text(s["reason"]),
                ]
            )
    return Table(
        "surrogate-verdict",
        "Which surrogate indices are results, per species and output at each species' "
        "operating point: Q² of the global surrogate (the surrogate stage's, over voltage and "
        "speed too) and of the local one (fitted on the analysis's own inputs at the operating "
        "point) on the same fresh solver points, the one used, its mean posterior variance over "
        "the output's variance there, the gate, and how many of the indices agree with the "
        "solver's.",
        VERDICT_HEADER,
        rows,
    )


def _rows(key: str, ds: xr.Dataset) -> list[Row]:
    """The table's rows in the file's (target, input, index) order, with their facts."""
    targets = [str(v) for v in ds[R.TARGET_DIM].values.tolist()]
    inputs = [str(v) for v in ds[R.INPUT_DIM].values.tolist()]
    if has_surrogate(ds):
        return [
            Row(key, ds, targets.index(f["target"]), inputs.index(f["input"]), f["index"], f)
            for f in index_rows(ds)
        ]
    return [
        Row(key, ds, t, j, kind, None)
        for t in range(len(targets))
        for j in range(len(inputs))
        for kind in INDEX_KINDS
    ]


def _sobol_table(study: R.Study, name: str, ds: xr.Dataset, rows: list[Row]) -> Table:
    targets = [str(v) for v in ds[R.TARGET_DIM].values.tolist()]
    inputs = [str(v) for v in ds[R.INPUT_DIM].values.tolist()]
    cells = [
        [text(targets[r.target]), text(inputs[r.input]), text(r.kind)]
        + [c.cell(study, r) for c in COLUMNS]
        for r in rows
    ]
    surrogate = ""
    if has_surrogate(ds):
        level = f"{100.0 * float(ds.attrs['conf_level']):g}"
        surrogate = (
            f"; the surrogate's posterior mean index with its {level} % posterior interval "
            "(GP and Monte-Carlo error) and the two parts of its variance (GP: over the "
            "posterior realizations; MC: over the bootstrap resamples); greyed surrogate "
            "numbers are not results, the last column says why"
        )
    return Table(
        f"sobol-table-{name}",
        f"Sobol indices of {F.species_label(name)} at {_where(ds)}: the solver's estimate "
        f"with its bootstrap confidence half-width{surrogate}.",
        [*LEAD_HEADER, *(c.header for c in COLUMNS)],
        cells,
    )


def _sides(ds: xr.Dataset, ti: int, rows: list[Row]) -> tuple[dict, dict]:
    """``({label: {kind: (values, errors)}}, {label: {kind: greyed}})`` of the bar figure."""
    sel = {R.TARGET_DIM: ti}
    sides, greyed = {}, {}
    if R.S1 in ds and R.ST in ds:
        sides["solver"] = {
            k: (ds[v].isel(sel).values, ds[c].isel(sel).values if c in ds else 0.0)
            for k, (v, c) in SOLVER_VARIABLES.items()
        }
    if has_surrogate(ds):
        labels = [str(v) for v in ds[R.INDEX_DIM].values.tolist()]
        sides["surrogate"], greyed["surrogate"] = {}, {}
        for k in INDEX_KINDS:
            at = {**sel, R.INDEX_DIM: labels.index(k)}
            mean, low, high = (
                ds[v].isel(at).values
                for v in (R.SURROGATE_MEAN, R.SURROGATE_LOWER, R.SURROGATE_UPPER)
            )
            err = np.maximum(np.stack([mean - low, high - mean]), 0.0)
            sides["surrogate"][k] = (mean, err)
            mine = {r.input: r.result for r in rows if r.target == ti and r.kind == k}
            greyed["surrogate"][k] = np.array([not mine[j] for j in range(mean.size)])
    return sides, greyed


def _bars(ds: xr.Dataset, name: str, ti: int, target: str, rows: list[Row]) -> Figure | None:
    sides, greyed = _sides(ds, ti, rows)
    if not sides:
        return None
    inputs = [str(v) for v in ds[R.INPUT_DIM].values.tolist()]
    fig = F.sobol_bars(inputs, sides, title=f"{F.species_label(name)}: {target}", greyed=greyed)
    caption = (
        f"Sobol first-order (S1) and total (ST) indices of {target} for "
        f"{F.species_label(name)} at {_where(ds)}: the solver's with their bootstrap "
        "confidence intervals"
    )
    if "surrogate" in sides:
        s = target_summary(ds, target)
        caption += (
            f", and the {s['source']} surrogate's posterior means with their posterior "
            f"intervals; {s['n_results']} of {s['n_indices']} surrogate indices are results"
        )
        if s["n_results"] < s["n_indices"]:
            caption += ", the hatched grey bars are not (the table below says why)"
    return Figure(f"fig-sobol-{name}", caption + ".", F.encode(fig))


def _morris_figure(morris: dict) -> Figure:
    first = next(iter(morris.values()))[0]
    inputs = [str(v) for v in first[R.INPUT_DIM].values.tolist()]
    read = first[R.MORRIS_MU_STAR].attrs.get("units")
    unit = display_unit(read) if read else "output units"
    mu = {
        n: convert(ds[R.MORRIS_MU_STAR].values, read, unit if read else None)
        for n, (ds, _) in morris.items()
    }
    sigma = {
        n: convert(ds[R.MORRIS_SIGMA].values, read, unit if read else None)
        for n, (ds, _) in morris.items()
    }
    targets = sorted({t for _, t in morris.values()})
    title = f"Morris screening of {', '.join(targets)}"
    fig = F.morris(mu, sigma, inputs, unit=unit, title=title)
    return Figure(
        "fig-morris",
        f"{title}: mean absolute elementary effect mu* vs its spread sigma (unit-cube steps), "
        "at each species' operating point of the Sobol tables.",
        F.encode(fig),
    )


def _map_figure(ds: xr.Dataset, name: str) -> Figure | None:
    dims = (R.INPUT_DIM, R.VOLTAGE, R.SPEED)
    if R.ST not in ds or not all(d in ds[R.ST].dims for d in dims):
        return None
    da = ds[R.ST]
    target = str(ds.attrs.get(R.MAP_TARGET_ATTR, ""))
    if R.TARGET_DIM in da.dims:
        targets = [str(v) for v in ds[R.TARGET_DIM].values.tolist()]
        target = primary_target(targets)
        da = da.isel({R.TARGET_DIM: targets.index(target)})
    da = da.transpose(*dims, ...)
    da = da.isel({d: 0 for d in da.dims if d not in dims})
    grids = {
        str(inp): np.asarray(da.isel({R.INPUT_DIM: j}).values)
        for j, inp in enumerate(ds[R.INPUT_DIM].values)
    }
    p = operating_point(ds.attrs)
    where = facts.point_label(method=p.get(R.METHOD), pitch=p.get(R.PITCH))
    fig = F.heatmaps(
        grids,
        R.coord(ds, R.SPEED, "m/s"),
        R.coord(ds, R.VOLTAGE, "V"),
        xlabel=("flight speed", "m/s"),
        ylabel=("voltage", "V"),
        title=f"{F.species_label(name)}: total Sobol index of {target}",
        cbar_label="ST [-]",
    )
    return Figure(
        f"fig-map-{name}",
        f"Sensitivity map of {F.species_label(name)}: total Sobol index of {target} per input "
        f"over voltage and flight speed ({where}).",
        F.encode(fig),
    )
