"""Section "The three-species comparison extended": Monte-Carlo 5-95 % bands against speed and
voltage, and the seed's section75 span integration against the strip method."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import xarray as xr

from ipmc.analysis.uncertainty import quantile_label
from ipmc.report import facts
from ipmc.report import figures as F
from ipmc.report import reader as R
from ipmc.report.blocks import (
    Figure,
    Note,
    Paragraph,
    Section,
    Table,
    fmt,
    number_cell,
    text,
    value_cell,
)
from ipmc.report.units import convert

BANDS = (0.05, 0.5, 0.95)
"""Quantiles of the band figures: 5 %, median, 95 %."""

VARIABLES = (
    (R.LIFT, "lift", "gf", "mean lift per wing"),
    (R.THRUST, "thrust", "mN", "mean thrust per wing"),
    (R.NET_LIFT, "net_lift", "gf", "net lift of a pair"),
)
"""(variable, figure-id slug, display unit, label) of the band figures ``fig-mc-{slug}-{axis}``."""
AXES = ((R.SPEED, "m/s", "flight speed"), (R.VOLTAGE, "V", "voltage"))


def build(study: R.Study, sec: Section) -> None:
    """The band figures (uncertainty files, else the Monte-Carlo cube) and the methods."""
    mc = study.ds("monte_carlo")
    names = list(study.keyed("uncertainty")) or R.species_of(mc)
    if not names:
        sec.blocks.append(Note(R.left_out(study, ["monte_carlo"]) or ""))
    speeds = {n: _largest_lift_speed(study, n) for n in names}
    for var, slug, unit, label in VARIABLES:
        for axis, xunit, xlabel in AXES:
            fig = _band_figure(
                study, names, (var, slug, unit, label), (axis, xunit, xlabel), speeds
            )
            if fig is not None:
                sec.blocks.append(fig)
    sec.blocks += _methods(study)


def _largest_lift_speed(study: R.Study, name: str) -> float:
    """The grid speed of a species' largest lift at the seed's point (the seed's speed without
    an operating grid) [m/s]."""
    og = study.ds("operating_grid")
    i = R.index_of(og, R.SPECIES, name) if og is not None else None
    if i is None or R.SPEED not in og.dims:
        return float(R.SEED_POINT[R.SPEED])
    base = {**R.seed_selection(og, R.LIFT, free=(R.SPEED,)), R.SPECIES: i}
    e = facts.extremum(R.coord(og, R.SPEED), R.line(og, R.LIFT, base, None, free=R.SPEED))
    return float(R.SEED_POINT[R.SPEED]) if e is None else e.x


def _band_figure(study, names, variable, axis_spec, speeds) -> Figure | None:
    var, slug, unit, label = variable
    axis, xunit, xlabel = axis_spec
    bands, x, where, sampled = {}, None, "", {}
    for name in names:
        at = {R.SPEED: speeds[name]} if axis == R.VOLTAGE else {}
        got = _band_lines(study, name, var, axis, at, unit)
        if got is None:
            continue
        bands[name], (xv, xu), where, point = got
        x = convert(xv, xu, xunit)
        sampled[name] = point.get(R.SPEED)
    if not bands:
        return None
    fig = F.bands(x, bands, xlabel=(xlabel, xunit), ylabel=(label, unit), zero_line=var != R.LIFT)
    extra = ""
    if axis == R.VOLTAGE:
        extra = (
            "; speed "
            + ", ".join(f"{F.species_label(n)} {fmt(v)} m/s" for n, v in sampled.items())
            + " (the sampled speed nearest each species' speed of largest grid lift)"
        )
    return Figure(
        f"fig-mc-{slug}-{axis}",
        f"{label.capitalize()} vs {xlabel} ({where}{extra}): median and 5-95 % band of the "
        "Monte-Carlo study.",
        F.encode(fig),
    )


def _band_lines(study: R.Study, name: str, var: str, axis: str, at: Mapping, unit: str):
    """(q05, q50, q95) of ``var`` along ``axis`` for species ``name``, the axis values and unit,
    the fixed conditions as text and as values; from the species' uncertainty file, else from
    the Monte-Carlo cube (quantiles over ``sample``); None without 2+ values along ``axis``."""
    key = study.keyed("uncertainty").get(name)
    ds = study.datasets[key] if key else study.ds("monte_carlo")
    if ds is None or var not in ds or axis not in ds[var].dims or ds.sizes[axis] < 2:
        return None
    fix = R.seed_selection(ds, var, free=(axis,), at=at)
    if key:
        labels = [str(v) for v in ds[R.STATISTIC].values.tolist()]
        wanted = [quantile_label(q) for q in BANDS]
        if not set(wanted) <= set(labels):
            return None
        lines = tuple(
            R.line(ds, var, {**fix, R.STATISTIC: labels.index(lab)}, unit, free=axis)
            for lab in wanted
        )
    else:
        i = R.index_of(ds, R.SPECIES, name)
        if i is None:
            return None
        fix[R.SPECIES] = i
        da = ds[var].isel({k: v for k, v in fix.items() if k in ds[var].dims})
        da = da.isel({d: 0 for d in da.dims if d not in (axis, R.SAMPLE)})
        vals = convert(da.transpose(R.SAMPLE, axis).values, ds[var].attrs.get("units", ""), unit)
        with np.errstate(all="ignore"):
            lines = tuple(np.nanquantile(vals, q, axis=0) for q in BANDS)
    rest = {k: v for k, v in fix.items() if k != axis}
    point = {d: R.coord_value(ds, d, rest) for d in (R.METHOD, R.VOLTAGE, R.PITCH, R.SPEED)}
    where = facts.point_label(
        method=point[R.METHOD],
        voltage=point[R.VOLTAGE],
        pitch=point[R.PITCH],
        speed=None if axis == R.VOLTAGE else point[R.SPEED],
    )
    return lines, (ds[axis].values, ds[axis].attrs.get("units", "")), where, point


def _methods(study: R.Study) -> list:
    og = study.ds("operating_grid")
    if og is None or R.METHOD not in og.dims:
        return []
    if og.sizes[R.METHOD] < 2:
        return [
            Paragraph(
                "The operating grid has a single aerodynamic method; the section75 vs strip "
                "comparison is left out."
            )
        ]
    sel = R.seed_selection(og, R.LIFT, free=(R.SPEED, R.METHOD))
    speed = R.coord(og, R.SPEED, "m/s")
    methods = [str(m) for m in og[R.METHOD].values.tolist()]
    curves = {
        s: {
            m: R.line(og, R.LIFT, {**sel, R.SPECIES: i, R.METHOD: j}, "gf", free=R.SPEED)
            for j, m in enumerate(methods)
        }
        for i, s in enumerate(R.species_of(og))
    }
    fig = F.grouped_lines(
        speed,
        curves,
        xlabel=("flight speed", "m/s"),
        ylabel=("mean lift per wing", "gf"),
        group_label="",
    )
    where = facts.point_label(
        voltage=R.coord_value(og, R.VOLTAGE, sel), pitch=R.coord_value(og, R.PITCH, sel)
    )
    return [
        Figure(
            "fig-methods",
            f"Section75 (rigid flapping, strip at 75 % span, the seed's) vs strip (elastic "
            f"shape, N strips) method: lift vs flight speed at {where}.",
            F.encode(fig),
        ),
        _method_table(study, og, methods, where),
    ]


def _method_table(study: R.Study, og: xr.Dataset, methods: list[str], where: str) -> Table:
    rows = []
    seed_j = methods.index(R.SEED_METHOD) if R.SEED_METHOD in methods else 0
    for i, name in enumerate(R.species_of(og)):
        base = {**R.seed_selection(og, R.LIFT, free=(R.SPEED,)), R.SPECIES: i, R.METHOD: seed_j}
        e = facts.extremum(R.coord(og, R.SPEED), R.line(og, R.LIFT, base, None, free=R.SPEED))
        if e is None:
            continue
        isel = R.complete(og, R.LIFT, {**base, R.SPEED: e.index})
        row = [
            text(F.species_label(name)),
            number_cell(e.x),
            text("inside" if e.is_optimum else e.position),
        ]
        for var, unit in ((R.LIFT, "gf"), (R.THRUST, "mN")):
            for j in range(len(methods)):
                row.append(value_cell(study, "operating_grid", var, {**isel, R.METHOD: j}, to=unit))
        rows.append(row)
    header = (
        ["species", "speed [m/s]", "where"]
        + [f"lift {m} [gf]" for m in methods]
        + [f"thrust {m} [mN]" for m in methods]
    )
    return Table(
        "methods-table",
        f"Both methods at {where} and each species' speed of largest {R.SEED_METHOD} lift over "
        "the speed sweep (an optimum only inside the sweep: 'where'); thrust < 0 is drag.",
        header,
        rows,
    )
