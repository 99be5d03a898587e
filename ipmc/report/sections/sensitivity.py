"""Section "Sensitivity": Sobol first-order and total indices with their intervals (solver,
and surrogate where the stage ran it), Morris screening, and the total-index maps.

Extending the section: the table's columns are :data:`COLUMNS` (one :class:`Column` each: a
header and the function that makes its cell) and the bar figure's sources are :data:`SIDES`
(label, index variable, half-width variable on the comparison's ``index`` dimension); a new
estimate (e.g. surrogate indices with posterior intervals) is one entry in each.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr

from ipmc.report import facts
from ipmc.report import figures as F
from ipmc.report import reader as R
from ipmc.report.blocks import Cell, Figure, Section, Table, text, value_cell
from ipmc.stages.sensitivity import operating_point

INDEX_KINDS = ("S1", "ST")
"""Labels of the comparison's ``index`` dimension (first-order, total)."""


@dataclass(frozen=True)
class Column:
    """One column of the Sobol table: ``cell(study, key, ds, isel)`` at (target, input)."""

    header: str
    cell: Callable[[R.Study, str, xr.Dataset, dict], Cell]


def _variable(var: str, index: str | None = None) -> Callable:
    """A cell of ``var`` (at label ``index`` of the comparison's index dim, if given)."""

    def cell(study: R.Study, key: str, ds: xr.Dataset, isel: dict) -> Cell:
        if var not in ds:
            return text(None)
        if index is not None:
            labels = [str(v) for v in ds[R.INDEX_DIM].values.tolist()]
            if index not in labels:
                return text(None)
            isel = {**isel, R.INDEX_DIM: labels.index(index)}
        return value_cell(study, key, var, isel, sig=2)

    return cell


COLUMNS: list[Column] = [
    Column("S1", _variable(R.S1)),
    Column("± S1", _variable(R.S1_CONF)),
    Column("ST", _variable(R.ST)),
    Column("± ST", _variable(R.ST_CONF)),
    Column("S1 (surrogate)", _variable(R.SURROGATE, "S1")),
    Column("ST (surrogate)", _variable(R.SURROGATE, "ST")),
]
"""The Sobol table's columns after species, output and input."""

SIDES: list[tuple[str, str, str]] = [
    ("solver", R.DIRECT, R.DIRECT_CONF),
    ("surrogate", R.SURROGATE, R.SURROGATE_CONF),
]
"""Sources of the bar figure: (label, index variable, half-width variable) on ``index``."""


def build(study: R.Study, sec: Section) -> None:
    sec.note = R.left_out(study, ["sensitivity"])
    if sec.note:
        return
    rows, morris = [], {}
    for name, key in study.keyed("sensitivity").items():
        ds = study.datasets[key]
        targets = [str(v) for v in ds[R.TARGET_DIM].values.tolist()]
        primary = primary_target(targets)
        fig = _bars(ds, name, targets.index(primary), primary, _where(ds))
        if fig is not None:
            sec.blocks.append(fig)
        rows += _rows(study, key, ds, name, targets)
        if R.MORRIS_MU_STAR in ds and R.MORRIS_SIGMA in ds:
            morris[name] = ds.isel({R.TARGET_DIM: targets.index(primary)}), primary
    sec.blocks.append(
        Table(
            "sobol-table",
            "Sobol indices with their bootstrap confidence half-widths, from the solver and "
            "(where the stage ran them) from the surrogates, at each file's operating point.",
            ["species", "output", "input", *(c.header for c in COLUMNS)],
            rows,
        )
    )
    if morris:
        sec.blocks.append(_morris_figure(morris))
    for name, key in study.keyed("sensitivity_maps").items():
        fig = _map_figure(study.datasets[key], name)
        if fig is not None:
            sec.blocks.append(fig)


def primary_target(targets: Sequence[str]) -> str:
    """The output the figures show: the net lift of a pair, else the lift, else the first."""
    return next((t for t in (R.NET_LIFT, R.LIFT) if t in targets), targets[0])


def _where(ds: xr.Dataset) -> str:
    p = operating_point(ds.attrs)
    return facts.point_label(
        method=p.get(R.METHOD), voltage=p.get(R.VOLTAGE), pitch=p.get(R.PITCH), speed=p.get(R.SPEED)
    )


def _rows(study: R.Study, key: str, ds: xr.Dataset, name: str, targets: list[str]) -> list:
    inputs = [str(v) for v in ds[R.INPUT_DIM].values.tolist()]
    out = []
    for t, target in enumerate(targets):
        for j, inp in enumerate(inputs):
            isel = {R.TARGET_DIM: t, R.INPUT_DIM: j}
            lead = [text(F.species_label(name)), text(target), text(inp)]
            out.append(lead + [c.cell(study, key, ds, isel) for c in COLUMNS])
    return out


def _sides(ds: xr.Dataset, ti: int) -> dict:
    """``{label: {kind: (values, half-widths)}}`` of the sources in the file."""
    sel = {R.TARGET_DIM: ti}
    out = {}
    if R.INDEX_DIM in ds.dims:
        labels = [str(v) for v in ds[R.INDEX_DIM].values.tolist()]
        for label, var, conf in SIDES:
            if var in ds and all(k in labels for k in INDEX_KINDS):
                out[label] = {
                    k: (
                        ds[var].isel({**sel, R.INDEX_DIM: labels.index(k)}).values,
                        ds[conf].isel({**sel, R.INDEX_DIM: labels.index(k)}).values
                        if conf in ds
                        else 0.0,
                    )
                    for k in INDEX_KINDS
                }
    if not out and R.S1 in ds and R.ST in ds:
        out["solver"] = {
            k: (ds[v].isel(sel).values, ds[c].isel(sel).values if c in ds else 0.0)
            for k, v, c in (("S1", R.S1, R.S1_CONF), ("ST", R.ST, R.ST_CONF))
        }
    return out


def _bars(ds: xr.Dataset, name: str, ti: int, target: str, where: str) -> Figure | None:
    sides = _sides(ds, ti)
    if not sides:
        return None
    inputs = [str(v) for v in ds[R.INPUT_DIM].values.tolist()]
    fig = F.sobol_bars(inputs, sides, title=f"{F.species_label(name)}: {target}")
    return Figure(
        f"fig-sobol-{name}",
        f"Sobol first-order (S1) and total (ST) indices of {target} for "
        f"{F.species_label(name)} at {where}, with their bootstrap confidence intervals; "
        + " and ".join(sides)
        + " side by side.",
        F.encode(fig),
    )


def _morris_figure(morris: dict) -> Figure:
    mu = {n: ds[R.MORRIS_MU_STAR].values for n, (ds, _) in morris.items()}
    sigma = {n: ds[R.MORRIS_SIGMA].values for n, (ds, _) in morris.items()}
    first = next(iter(morris.values()))[0]
    inputs = [str(v) for v in first[R.INPUT_DIM].values.tolist()]
    unit = first[R.MORRIS_MU_STAR].attrs.get("units") or "output units"
    targets = sorted({t for _, t in morris.values()})
    title = f"Morris screening of {', '.join(targets)}"
    fig = F.morris(mu, sigma, inputs, unit=unit, title=title)
    return Figure(
        "fig-morris",
        f"{title}: mean absolute elementary effect mu* vs its spread sigma (unit-cube steps), "
        "at each species' operating point of the Sobol table.",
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
