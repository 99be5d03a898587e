"""Section "Summary": the answers first, in at most :data:`MAX_SENTENCES` sentences, and the
per-species detail in one table.

The sentences lead with what flies and at which fidelity and the best design
(:func:`ipmc.report.sections.summary_design.design_sentence`, the design section's facts),
then the seed's species on the operating grid at the seed's point, how the seed's claims fare
(the reproduction's rows in vacuo and in air), and how sure each answer is (the Monte-Carlo
study's probabilities with their intervals). Every sentence comes from
:mod:`ipmc.report.facts`: the speed of the largest lift is an optimum only inside the sweep,
ties are said, thrust < 0 is drag beside every sentence on lifting the weight, every
probability has its interval and every number its operating point.

The table has one row per species and study: the operating grid's row at the species' speed of
largest lift, and the Monte-Carlo study's row at its own sampled point (which need not be the
grid's speed); no row mixes the two, and each names its operating point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import xarray as xr

from ipmc.analysis.reproduction import NOTE_THRESHOLD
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
    Note,
    Paragraph,
    Section,
    Table,
    fmt,
    text,
    value_cell,
)
from ipmc.report.figures import species_label
from ipmc.report.sections.design_verified import answer_text
from ipmc.report.sections.summary_design import MOTION, design_facts, design_sentence
from ipmc.report.units import convert
from ipmc.seed import DRAGONFLIES, NET_LIFT_HIGH_VOLTAGE, seed_value
from ipmc.study.formats.reproduction import COMPARISON_ROWS

QUANTILES = (0.5, 0.05, 0.95)
"""The Monte-Carlo quantiles of the table: median, 5 %, 95 %."""

NET_EVENT = "net lift > 0"

MAX_SENTENCES = 10
"""The most sentences the summary says besides its table (a reader's minute)."""


@dataclass
class MonteCarlo:
    """The Monte-Carlo statistics of one row: cells, values and where they were taken."""

    cells: list[Cell]
    point: dict[str, object]
    p: tuple | None = None  # (p, lower, upper, conf_level, method)
    source: str = "uncertainty"
    samples: tuple[int, int] | None = None  # (valid, drawn) of the net lift at the point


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
    return MonteCarlo([*cells, *pcells], at, p, samples=_samples(ds, isel))


def _samples(ds: xr.Dataset, isel: dict) -> tuple[int, int] | None:
    """(valid, drawn) samples of the net lift at ``isel`` of an uncertainty file (None: not
    recorded): a statistic over fewer samples than drawn says so."""
    name = f"{R.NET_LIFT}_n_valid"
    if name not in ds or "n_samples" not in ds.attrs:
        return None
    at = {d: i for d, i in isel.items() if d in ds[name].dims}
    return int(ds[name].isel(at).min()), int(ds.attrs["n_samples"])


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


def _point_text(point: dict, note: str = "") -> str:
    where = facts.point_label(
        method=point.get(R.METHOD),
        voltage=point.get(R.VOLTAGE),
        pitch=point.get(R.PITCH),
        speed=point.get(R.SPEED),
    )
    return where + (f" ({note})" if note else "")


def _grid_cells(study: R.Study, og: xr.Dataset, row: Row) -> list[Cell]:
    key = "operating_grid"
    edge = "" if row.lift.is_optimum else f"largest lift at the {row.lift.position} of the sweep"
    cells = [
        text(row.label),
        text("operating grid"),
        text(_point_text(row.point, edge or "speed of largest lift")),
    ]
    for var, to in (
        (R.FLAPPING_FREQUENCY, None),
        (R.FLAPPING_ANGLE, "deg"),
        (R.LIFT, "gf"),
        (R.THRUST, "mN"),
        (R.NET_LIFT, "gf"),
    ):
        cells.append(value_cell(study, key, var, R.complete(og, var, row.isel), to=to))
    return [*cells, *[text(None)] * 5]


def _mc_cells(row: Row) -> list[Cell]:
    mc = row.mc
    wanted = row.point.get(R.SPEED)
    got = mc.point.get(R.SPEED)
    note = ""
    if got is not None and wanted is not None and not facts.ties(float(got), float(wanted), 1e-9):
        note = f"its sampled speed nearest {fmt(wanted)} m/s"
    med, q05, q95, *prob = mc.cells
    return [
        text(row.label),
        text("Monte Carlo"),
        text(_point_text(mc.point, note)),
        *[text(None)] * 4,
        med,
        q05,
        q95,
        *prob,
    ]


HEADER = [
    "species",
    "study",
    "operating point",
    "frequency [Hz]",
    "flapping angle [deg]",
    "lift per wing [gf]",
    "thrust [mN]",
    "net lift of a pair [gf]",
    "5 % [gf]",
    "95 % [gf]",
    "P(net lift > 0)",
    "lower",
    "upper",
]
"""Columns of the summary table; a Monte-Carlo row's net lift is its median."""

CAPTION = (
    "Each species at the seed's operating point, one row per study, each at its own operating "
    "point. Operating grid: the flapping (first-mode) frequency, the flapping angle, the lift "
    "per wing, the thrust (< 0: drag) and the net lift of a pair 2 (L - m g) at the species' "
    "speed of largest lift over the speed sweep (an optimum only inside the sweep; the "
    "operating point says when it lies at an end). Monte Carlo (uncertain inputs): the "
    "median net lift of a pair, its 5 % and 95 % quantiles, P(net lift > 0) and the ends of "
    f"its interval, at the study's sampled point nearest the grid's. Every number is computed "
    f"{MOTION}."
)


def build(study: R.Study, sec: Section) -> None:
    """The design answer at the highest fidelity run (the UVLM-level search), then the
    summary's sentences and its table (the table needs the operating grid)."""
    if R.DESIGN in study.datasets:
        sec.blocks.append(Paragraph(answer_text(study.ds(R.DESIGN))))
    og = study.ds("operating_grid")
    if og is None and study.ds(R.DESIGN) is None:
        sec.note = R.left_out(study, ["operating_grid"])
        return
    rows = []
    if og is not None:
        rows = [r for i, n in enumerate(R.species_of(og)) if (r := _row(og, i, n)) is not None]
        for row in rows:
            row.mc = _monte_carlo(study, row)
    sec.blocks += [Paragraph(p) for p in conclusions(rows, study)]
    if og is None:
        sec.blocks.append(Note(R.left_out(study, ["operating_grid"]) or ""))
        return
    table = []
    for row in rows:
        table.append(_grid_cells(study, og, row))
        if row.mc is not None:
            table.append(_mc_cells(row))
        else:
            none = [text(row.label), text("Monte Carlo"), text("no Monte-Carlo study")]
            table.append([*none, *[text(None)] * (len(HEADER) - 3)])
    sec.blocks.append(Table("summary-table", CAPTION, HEADER, table))


# --------------------------------------------------------------------------------------------
# the conclusions
# --------------------------------------------------------------------------------------------


def conclusions(rows: list[Row], study: R.Study | None = None) -> list[str]:
    """The summary's paragraphs (at most :data:`MAX_SENTENCES` sentences): the design answer,
    the species on the grid, the seed's claims, and how sure each answer is."""
    out = []
    if study is not None:
        out.append(design_sentence(design_facts(study)))
    if rows:
        out.append(" ".join([_lift_sentence(rows), _speed_ranking(rows), _weight_sentence(rows)]))
    seed = _seed_sentences(rows, study)
    if seed:
        out.append(seed)
    if any(r.mc for r in rows):
        out.append(_uncertainty_sentence(rows))
    return out or ["No species in the operating grid and no design search."]


def _lift_sentence(rows: list[Row]) -> str:
    p = rows[0].point
    lo, hi = rows[0].lift.x_range
    where = facts.point_label(method=p[R.METHOD], voltage=p[R.VOLTAGE], pitch=p[R.PITCH])
    parts = [
        f"{r.label} "
        + facts.extremum_phrase(
            r.lift, value=f"{fmt(_gf(r.lift.value))} gf", at=f"{fmt(r.lift.x)} m/s"
        )
        for r in rows
    ]
    return (
        f"On the operating grid at the seed's point ({where}; {MOTION}), over the speed sweep "
        f"{fmt(lo)}–{fmt(hi)} m/s, the lift per wing of " + "; of ".join(parts) + "."
    )


def _speed_ranking(rows: list[Row]) -> str:
    """Which wing suits faster or slower flight, from the maxima inside the sweep only (one
    sentence)."""
    inside = [r for r in rows if r.lift.is_optimum]
    rising = [r.label for r in rows if r.lift.position == "upper end"]
    hi = rows[0].lift.x_range[1]
    if not inside:
        beyond = ""
        if rising:
            one = len(rising) == 1
            beyond = (
                f": the speed{'' if one else 's'} of largest lift of {facts.join(rising)} "
                f"{'lies' if one else 'lie'} above the sweep's {fmt(hi)} m/s, and a wider speed "
                f"sweep would locate {'it' if one else 'them'}"
            )
        return (
            "No species has a lift maximum inside the speed sweep, so the sweep ranks no wing "
            f"for fast or slow flight{beyond}."
        )
    ranking = facts.rank({r.label: r.lift.x for r in inside})
    if len(inside) == 1:
        r = inside[0]
        return f"Only {r.label} has its lift maximum inside the sweep, at {fmt(r.lift.x)} m/s."
    if ranking.all_tie:
        return (
            f"The lift maxima inside the sweep of {facts.join(ranking.order)} tie at "
            f"{fmt(inside[0].lift.x)} m/s (within {facts.TIE_PERCENT} %)."
        )
    fast, slow = ranking.leaders, ranking.trailers
    return (
        f"Of the lift maxima inside the sweep, {_who(fast)} at the highest speed "
        f"({fmt(ranking.values[fast[0]])} m/s) and {_who(slow, 'that')} at the lowest "
        f"({fmt(ranking.values[slow[0]])} m/s)."
    )


def _who(labels, pronoun: str = "the one") -> str:
    """``"the one of A lies"`` / ``"those of A and B lie, tied,"``."""
    if len(labels) == 1:
        return f"{pronoun} of {labels[0]} lies"
    return f"those of {facts.join(labels)} lie, tied,"


def _verdict(r: Row) -> str:
    if r.net_lift <= 0:
        return "does not lift its weight" + (" and makes drag" if r.thrust < 0 else "")
    if r.thrust > 0:
        return "lifts more than its weight with positive thrust: self-propelled"
    if r.thrust < 0:
        return "lifts more than its weight but makes drag (thrust < 0): towed, not self-propelled"
    return "lifts more than its weight with zero thrust"


def _weight_sentence(rows: list[Row]) -> str:
    """Net lift against the weight with the thrust sign at each species' speed of largest lift,
    grouped by verdict (the numbers are the table's), and the thrust over the speed sweep."""
    groups: dict[str, list[str]] = {}
    for r in rows:
        groups.setdefault(_verdict(r), []).append(r.label)
    said = "; ".join(
        f"the {facts.join(v)} pair {k}" if len(v) == 1 else f"each of the {facts.join(v)} pairs {k}"
        for k, v in groups.items()
    )
    runs: dict[str, list[str]] = {}
    for r in rows:
        runs.setdefault(facts.sign_phrase(r.thrust_runs), []).append(r.label)
    sweep = "; ".join(f"{k} for {facts.join(v)}" for k, v in runs.items())
    voltage = fmt(rows[0].point[R.VOLTAGE])
    return (
        f"At its speed of largest lift (table), {said}. Over the speed sweep at {voltage} V, "
        f"{sweep}."
    )


# --------------------------------------------------------------------------------------------
# the seed's claims
# --------------------------------------------------------------------------------------------


def _within(row: dict, key: str) -> bool | None:
    ratio = row.get(key)
    if not isinstance(ratio, int | float) or not math.isfinite(ratio):
        return None
    return abs(ratio - 1.0) <= NOTE_THRESHOLD


def _seed_sentences(rows: list[Row], study: R.Study | None) -> str:
    """How the seed's claims fare: its numbers in vacuo and in air, and its 5 V for Aeshna."""
    out = []
    doc = study.doc("reproduction") if study is not None else None
    if doc is not None:
        table = [r for r in doc[COMPARISON_ROWS] if r.get("species") in DRAGONFLIES]
        vacuo = [w for r in table if (w := _within(r, "ratio")) is not None]
        air = [w for r in table if (w := _within(r, "in_air_ratio")) is not None]
        pct = fmt(100 * NOTE_THRESHOLD, 2)
        out.append(
            f"Of the seed's {len(vacuo)} numbers on its three species (section 2), "
            f"{sum(vacuo)} lie within {pct} % of the project's by the seed's own procedure with "
            f"the motion in vacuo, and {sum(air)} of {len(air)} with the motion in air, where "
            "the air's damping takes most of the resonant flapping the seed assumed."
        )
    aeshna = next((r for r in rows if r.name == DRAGONFLIES[0]), None)
    seed_v = seed_value(NET_LIFT_HIGH_VOLTAGE, DRAGONFLIES[0])
    if aeshna is not None and seed_v is not None:
        p = aeshna.point
        at = facts.point_label(voltage=p[R.VOLTAGE], speed=p[R.SPEED])
        net = f"{fmt(_gf(aeshna.net_lift))} gf of net lift at {at}"
        thrust = " with drag" if aeshna.thrust < 0 else ""
        does = "lifts itself" if aeshna.net_lift > 0 else "does not lift itself"
        verdict = f"here its pair {does} at {fmt(p[R.VOLTAGE])} V ({net}{thrust})"
        out.append(
            f"The seed needed about {fmt(R.SWEEPS.high_voltage)} V for {aeshna.label} to lift "
            f"itself (its Fig. 15); {verdict}."
        )
    return " ".join(out)


# --------------------------------------------------------------------------------------------
# how sure
# --------------------------------------------------------------------------------------------


def _uncertainty_sentence(rows: list[Row]) -> str:
    """P(net lift > 0) with its interval per species, each at its Monte-Carlo point."""
    parts = []
    for r in rows:
        if r.mc is None:
            parts.append(f"{r.label}: no Monte-Carlo statistics")
            continue
        m = r.mc.point
        where = facts.point_label(
            voltage=m.get(R.VOLTAGE), pitch=m.get(R.PITCH), speed=m.get(R.SPEED)
        )
        if r.mc.p is not None:
            p, lo, hi, level, method = r.mc.p
            prob = facts.probability_phrase(NET_EVENT, p, lo, hi, conf_level=level, method=method)
        else:
            prob = f"P({NET_EVENT}) needs the uncertainty stage (its interval)"
        if r.mc.samples is not None and r.mc.samples[0] < r.mc.samples[1]:
            valid, drawn = r.mc.samples
            prob += f" (over {valid} of {drawn} samples: {drawn - valid} invalid draws left out)"
        parts.append(f"{r.label} at {where}: {prob}")
    return (
        "Under the uncertain inputs (the Monte-Carlo study, each at its sampled point nearest the "
        "grid's), " + "; ".join(parts) + "."
    )
