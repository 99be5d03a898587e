"""Section "Summary": per species, the lift over the speed sweep at the seed's operating point,
the thrust and the net lift there, and the Monte-Carlo statistics; the conclusions in words.

Every sentence comes from :mod:`ipmc.report.facts`: the speed of the largest lift is an
optimum only inside the sweep, ties are said, the thrust sign stands beside every sentence on
lifting the weight, every probability has its interval and every statistic its operating point
(the Monte-Carlo study's, when it was not sampled at the row's speed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import xarray as xr

from ipmc.analysis.uncertainty import (
    CONF_LEVEL_ATTR,
    INTERVAL_METHOD_ATTR,
    p_positive_names,
    quantile_label,
)
from ipmc.report import facts
from ipmc.report import reader as R
from ipmc.report.blocks import (
    Cell,
    Paragraph,
    Section,
    Table,
    fmt,
    number_cell,
    text,
    value_cell,
)
from ipmc.report.figures import species_label
from ipmc.report.sections.design_verified import answer_text
from ipmc.report.units import convert
from ipmc.seed import DRAGONFLIES

QUANTILES = (0.5, 0.05, 0.95)
"""The Monte-Carlo quantiles of the table: median, 5 %, 95 %."""

NET_EVENT = "net lift > 0"


@dataclass
class MonteCarlo:
    """The Monte-Carlo statistics of one row: cells, values and where they were taken."""

    cells: list[Cell]
    point: dict[str, object]
    p: tuple | None = None  # (p, lower, upper, conf_level, method)
    source: str = "uncertainty"


@dataclass
class Row:
    """One species at the row's point (the grid point of its largest lift over speed)."""

    name: str
    isel: dict[str, int]
    speeds: object
    lift: facts.Extremum
    thrust_runs: facts.SignRuns
    thrust: float
    net_lift: float
    point: dict[str, object] = field(default_factory=dict)
    mc: MonteCarlo | None = None

    @property
    def label(self) -> str:
        return species_label(self.name)


def _gf(newton: float) -> float:
    return float(convert(newton, "N", "gf"))


def _row(og: xr.Dataset, i: int, name: str) -> Row | None:
    base = {**R.seed_selection(og, R.LIFT, free=(R.SPEED,)), R.SPECIES: i}
    speeds = R.coord(og, R.SPEED, "m/s")
    lift = facts.extremum(speeds, R.line(og, R.LIFT, base, None, free=R.SPEED))
    if lift is None:
        return None
    thrust_line = R.line(og, R.THRUST, base, None, free=R.SPEED)
    isel = {**base, R.SPEED: lift.index}
    net = R.line(og, R.NET_LIFT, isel, None)
    row = Row(
        name,
        isel,
        speeds,
        lift,
        facts.sign_runs(speeds, thrust_line),
        float(thrust_line[lift.index]),
        float(net),
    )
    row.point = {d: R.coord_value(og, d, isel) for d in (R.METHOD, R.VOLTAGE, R.PITCH, R.SPEED)}
    return row


def _from_uncertainty(study: R.Study, key: str, point: dict) -> MonteCarlo | None:
    """Median, 5 %, 95 % and P(net lift > 0) with its interval from an uncertainty file, at
    the file's point nearest ``point``."""
    ds = study.datasets[key]
    if R.NET_LIFT not in ds or R.STATISTIC not in ds.dims:
        return None
    isel = R.select(ds, R.NET_LIFT, **point)
    labels = [str(v) for v in ds[R.STATISTIC].values.tolist()]
    cells = []
    for q in QUANTILES:
        lab = quantile_label(q)
        if lab not in labels:
            cells.append(text(None))
            continue
        full = R.complete(ds, R.NET_LIFT, {**isel, R.STATISTIC: labels.index(lab)})
        cells.append(value_cell(study, key, R.NET_LIFT, full, to="gf"))
    names = p_positive_names(R.NET_LIFT)
    at = {d: R.coord_value(ds, d, isel) for d in point}
    if not all(n in ds for n in names):
        return MonteCarlo([*cells, text(None), text(None), text(None)], at)
    pcells = [value_cell(study, key, n, R.complete(ds, n, isel), sig=3) for n in names]
    p = (
        *(c.value for c in pcells),
        ds.attrs.get(CONF_LEVEL_ATTR),
        ds.attrs.get(INTERVAL_METHOD_ATTR),
    )
    return MonteCarlo([*cells, *pcells], at, p)


def _from_cube(study: R.Study, name: str, point: dict) -> MonteCarlo | None:
    """Quantiles over ``sample`` straight from the Monte-Carlo cube (no uncertainty file):
    no probability, since its interval is the uncertainty stage's."""
    mc = study.ds("monte_carlo")
    if mc is None or R.NET_LIFT not in mc or R.SAMPLE not in mc.dims:
        return None
    i = R.index_of(mc, R.SPECIES, name)
    if i is None:
        return None
    isel = {R.SPECIES: i, **R.select(mc, R.NET_LIFT, **point)}
    isel.update({d: 0 for d in mc[R.NET_LIFT].dims if d not in isel and d != R.SAMPLE})
    cells = [
        value_cell(study, "monte_carlo", R.NET_LIFT, isel, to="gf", quantile=(q, R.SAMPLE))
        for q in QUANTILES
    ]
    missing = text("needs the uncertainty stage")
    at = {d: R.coord_value(mc, d, isel) for d in point}
    return MonteCarlo([*cells, missing, text(None), text(None)], at, None, "monte_carlo")


def _monte_carlo(study: R.Study, row: Row) -> MonteCarlo | None:
    key = study.keyed("uncertainty").get(row.name)
    got = _from_uncertainty(study, key, row.point) if key else None
    return got or _from_cube(study, row.name, row.point)


def _mc_speed_cell(row: Row) -> Cell:
    if row.mc is None or row.mc.point.get(R.SPEED) is None:
        return text(None)
    got, wanted = float(row.mc.point[R.SPEED]), float(row.point[R.SPEED])
    note = "" if facts.ties(got, wanted, 1e-9) else f" (nearest {fmt(wanted)})"
    return Cell(fmt(got) + note, None, got, True)


def _table_row(study: R.Study, og: xr.Dataset, row: Row) -> list[Cell]:
    key = "operating_grid"
    cells = [
        text(row.label),
        value_cell(
            study, key, R.FLAPPING_FREQUENCY, R.complete(og, R.FLAPPING_FREQUENCY, row.isel)
        ),
        value_cell(
            study, key, R.FLAPPING_ANGLE, R.complete(og, R.FLAPPING_ANGLE, row.isel), to="deg"
        ),
        value_cell(study, key, R.LIFT, R.complete(og, R.LIFT, row.isel), to="gf"),
        number_cell(row.point[R.SPEED]),
        text("inside" if row.lift.is_optimum else row.lift.position),
        value_cell(study, key, R.THRUST, R.complete(og, R.THRUST, row.isel)),
        value_cell(study, key, R.NET_LIFT, R.complete(og, R.NET_LIFT, row.isel), to="gf"),
    ]
    if row.mc is None:
        return [*cells, text(None), text("no Monte-Carlo study"), *[text(None)] * 5]
    return [*cells, _mc_speed_cell(row), *row.mc.cells]


HEADER = [
    "species",
    "frequency [Hz]",
    "flapping angle [deg]",
    "largest lift per wing [gf]",
    "at speed [m/s]",
    "where",
    "thrust there [N]",
    "net lift of a pair there [gf]",
    "Monte-Carlo at [m/s]",
    "median [gf]",
    "5 % [gf]",
    "95 % [gf]",
    "P(net lift > 0)",
    "lower",
    "upper",
]


def build(study: R.Study, sec: Section) -> None:
    """The design answer at the highest fidelity run, then the summary table and its
    conclusions (needs the operating grid)."""
    if R.DESIGN in study.datasets:
        sec.blocks.append(Paragraph(answer_text(study.ds(R.DESIGN))))
    sec.note = R.left_out(study, ["operating_grid"])
    if sec.note:
        return
    og = study.ds("operating_grid")
    rows = [r for i, n in enumerate(R.species_of(og)) if (r := _row(og, i, n)) is not None]
    for row in rows:
        row.mc = _monte_carlo(study, row)
    point = rows[0].point if rows else {}
    where = facts.point_label(
        method=point.get(R.METHOD), voltage=point.get(R.VOLTAGE), pitch=point.get(R.PITCH)
    )
    sec.blocks += [Paragraph(p) for p in conclusions(rows)]
    sec.blocks.append(
        Table(
            "summary-table",
            f"Each species at the seed's operating point ({where}; the grid's values nearest "
            "the seed's): the flapping (first-mode) frequency, the flapping angle, and the "
            "largest lift per wing over the speed sweep with its speed, an optimum only when it "
            "lies inside the sweep ('where': inside, upper end or lower end); the thrust and "
            "the net lift of a pair 2 (L - m g) at that speed. The net lift of a pair in the "
            "Monte-Carlo study at its sampled point nearest that speed ('Monte-Carlo at'; "
            "'(nearest x)' when it was not sampled at x): median, 5 % and 95 % quantiles, "
            "P(net lift > 0) and the lower and upper bounds of its interval.",
            HEADER,
            [_table_row(study, og, r) for r in rows],
        )
    )


# --------------------------------------------------------------------------------------------
# the conclusions
# --------------------------------------------------------------------------------------------


def conclusions(rows: list[Row]) -> list[str]:
    """The summary's paragraphs: lift over speed, weight and thrust, uncertainty, the seed."""
    if not rows:
        return ["No species in the operating grid."]
    return [
        _lift_paragraph(rows),
        _weight_paragraph(rows),
        *([_uncertainty_paragraph(rows)] if any(r.mc for r in rows) else []),
        _seed_paragraph(),
    ]


def _lift_paragraph(rows: list[Row]) -> str:
    p = rows[0].point
    lo, hi = rows[0].lift.x_range
    where = facts.point_label(method=p[R.METHOD], voltage=p[R.VOLTAGE], pitch=p[R.PITCH])
    head = (
        f"At the seed's operating point ({where}), over the speed sweep {fmt(lo)}–{fmt(hi)} m/s, "
        "the lift per wing of "
    )
    parts = [
        f"{r.label} "
        + facts.extremum_phrase(
            r.lift, value=f"{fmt(_gf(r.lift.value))} gf", at=f"{fmt(r.lift.x)} m/s"
        )
        for r in rows
    ]
    return head + "; of ".join(parts) + ". " + _speed_ranking(rows)


def _speed_ranking(rows: list[Row]) -> str:
    """Which wing suits faster or slower flight, from the maxima inside the sweep only."""
    inside = [r for r in rows if r.lift.is_optimum]
    rising = [r.label for r in rows if r.lift.position == "upper end"]
    hi = rows[0].lift.x_range[1]
    out = []
    if rising:
        one = len(rising) == 1
        out.append(
            f"The speed{'' if one else 's'} of largest lift of {facts.join(rising)} "
            f"{'lies' if one else 'lie'} above the sweep's {fmt(hi)} m/s: a wider speed sweep "
            f"would locate {'it' if one else 'them'}."
        )
    if not inside:
        out.append(
            "No species has a lift maximum inside the speed sweep, so the sweep ranks no wing "
            "for fast or slow flight."
        )
        return " ".join(out)
    ranking = facts.rank({r.label: r.lift.x for r in inside})
    if len(inside) == 1:
        r = inside[0]
        out.append(f"Only {r.label} has its lift maximum inside the sweep, at {fmt(r.lift.x)} m/s.")
    elif ranking.all_tie:
        out.append(
            f"The lift maxima inside the sweep of {facts.join(ranking.order)} tie at "
            f"{fmt(inside[0].lift.x)} m/s (within {facts.TIE_PERCENT} %)."
        )
    else:
        fast, slow = ranking.leaders, ranking.trailers
        out.append(
            f"Of the lift maxima inside the sweep, {_who(fast)} at the highest speed "
            f"({fmt(ranking.values[fast[0]])} m/s) and {_who(slow, 'that')} at the lowest "
            f"({fmt(ranking.values[slow[0]])} m/s)."
        )
    return " ".join(out)


def _who(labels, pronoun: str = "the one") -> str:
    """``"the one of A lies"`` / ``"those of A and B lie, tied,"``."""
    if len(labels) == 1:
        return f"{pronoun} of {labels[0]} lies"
    return f"those of {facts.join(labels)} lie, tied,"


def _weight_sentence(r: Row) -> str:
    """The net lift against the weight at the row's point, always with the thrust sign."""
    at = f"{fmt(r.point[R.SPEED])} m/s"
    net, thrust = f"{fmt(_gf(r.net_lift))} gf", f"{fmt(r.thrust)} N"
    if r.net_lift <= 0:
        drag = " < 0, drag" if r.thrust < 0 else ""
        return (
            f"At {at} the {r.label} pair does not lift its weight (net lift of a pair {net}; "
            f"thrust {thrust}{drag})."
        )
    lifts = f"At {at} the {r.label} pair lifts more than its weight (net lift of a pair {net})"
    if r.thrust > 0:
        return f"{lifts} with positive thrust ({thrust})."
    if r.thrust < 0:
        return f"{lifts} but makes drag there (thrust {thrust} < 0)."
    return f"{lifts} with zero thrust."


def _weight_paragraph(rows: list[Row]) -> str:
    """Net lift against the weight with the thrust sign, the thrust over the speed sweep, and
    the payload ranking."""
    out = [_weight_sentence(r) for r in rows]
    if any(r.net_lift > 0 and r.thrust <= 0 for r in rows):
        out.append(
            "A pair without positive thrust does not fly on its own thrust at that point: "
            "something else must overcome its drag."
        )
    voltage = fmt(rows[0].point[R.VOLTAGE])
    groups: dict[str, list[str]] = {}
    for r in rows:
        groups.setdefault(facts.sign_phrase(r.thrust_runs), []).append(r.label)
    out.append(
        f"At {voltage} V, " + "; ".join(f"{k} for {facts.join(v)}" for k, v in groups.items()) + "."
    )
    ranking = facts.rank({r.label: r.net_lift for r in rows})
    if ranking is None or len(rows) < 2:
        return " ".join(out)
    if ranking.all_tie:
        tol = facts.TIE_PERCENT
        out.append(f"At {voltage} V the pairs' net lifts at these speeds tie (within {tol} %).")
        return " ".join(out)
    lead = ranking.leaders
    best = next(r for r in rows if r.label == lead[0])
    edge = "" if best.lift.is_optimum else ", the end of its speed sweep"
    out.append(
        f"At {voltage} V, {facts.join(lead)} {'has' if len(lead) == 1 else 'tie for'} the "
        f"largest net lift of a pair at these speeds ({fmt(_gf(ranking.values[lead[0]]))} gf at "
        f"{fmt(best.point[R.SPEED])} m/s{edge})."
    )
    return " ".join(out)


def _uncertainty_paragraph(rows: list[Row]) -> str:
    out = []
    for r in rows:
        if r.mc is None:
            out.append(f"{r.label}: no Monte-Carlo statistics.")
            continue
        m = r.mc.point
        where = facts.point_label(
            method=m.get(R.METHOD),
            voltage=m.get(R.VOLTAGE),
            pitch=m.get(R.PITCH),
            speed=m.get(R.SPEED),
        )
        for dim, name, unit in (
            (R.VOLTAGE, "voltage", "V"),
            (R.PITCH, "pitch", "deg"),
            (R.SPEED, "speed", "m/s"),
        ):
            if m.get(dim) is not None and r.point.get(dim) is not None:
                where += facts.taken_at(name, r.point[dim], m[dim], unit)
        med, q05, q95 = (c.value for c in r.mc.cells[:3])
        stats = (
            f"net lift of a pair, median {fmt(_gf(med))} gf (5 to 95 %: {fmt(_gf(q05))} to "
            f"{fmt(_gf(q95))} gf)"
            if all(v is not None and math.isfinite(v) for v in (med, q05, q95))
            else "no net-lift statistics"
        )
        if r.mc.p is not None:
            p, lo, hi, level, method = r.mc.p
            prob = facts.probability_phrase(NET_EVENT, p, lo, hi, conf_level=level, method=method)
        else:
            prob = f"P({NET_EVENT}) needs the uncertainty stage (its interval)"
        out.append(f"{r.label}, Monte-Carlo study at {where}: {stats}, {prob}.")
    return " ".join(out)


def _seed_paragraph() -> str:
    a, b, c = (species_label(s) for s in DRAGONFLIES)
    return (
        f"The seed concluded that the {b} and {c} wings are the attractive designs and that "
        f"{a} needs about {fmt(R.SWEEPS.high_voltage)} V to lift itself (its Fig. 15); "
        "section 2 sets the project's numbers beside each of the seed's."
    )
