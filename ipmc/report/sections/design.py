"""Section "Beyond the three species": the design search's fronts, picks and the species.

Reads ``results/design/front.nc`` of :func:`ipmc.stages.design_search.run_design_front` through the
producer's names (:data:`ipmc.report.reader.DESIGN_VAR`, :data:`~ipmc.report.reader.DESIGN_ATTR`):
the two fronts along ``design`` (``design_front``: 0 self-propelled, 1 towed), the picks along
``(front, pick)`` (``pick_design``: index along ``design``, -1 when none qualifies), the flags
(``at_bound``, ``at_validity_limit``, ``negative_power``), the main front's robustness
(``p_success`` with its interval) and the species at their own operating points
(``species_*``). Every sentence that states an optimum, a sign or a probability goes through
:mod:`ipmc.report.facts`. The UVLM recheck of the main front's picks, ``uvlm.nc`` of
:mod:`ipmc.stages.design_search_uvlm` (input :data:`~ipmc.report.reader.DESIGN_UVLM`, names
:data:`~ipmc.report.reader.DESIGN_UVLM_VAR`), is a second table when present; otherwise the
section says that none was run.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import xarray as xr

from ipmc.report import facts
from ipmc.report import figures as F
from ipmc.report import reader as R
from ipmc.report.blocks import Cell, Figure, Paragraph, Section, Table, fmt, text, value_cell
from ipmc.report.sections.design_verified import verified_blocks
from ipmc.report.units import convert

V, A, U = R.DESIGN_VAR, R.DESIGN_ATTR, R.DESIGN_UVLM_VAR
MAIN, TOWED = R.DESIGN_FRONTS

POINT = (
    ("length", "mm"),
    ("width", "mm"),
    ("thickness", "µm"),
    ("voltage", "V"),
    ("pitch", "deg"),
    ("speed", "m/s"),
)
"""The operating point of a picked design as the table shows it: (variable, display unit)."""

PERFORMANCE = (
    ("net_lift_pair", "gf", "net lift of the pair"),
    ("power_pair", "mW", "input power of the pair"),
    ("thrust", "mN", "thrust"),
    ("flapping_angle", "deg", "flapping angle"),
)
"""Columns of the strip model's performance of a pick: (variable, display unit, header)."""

FRONT_TITLES = {MAIN: "self-propelled front (thrust ≥ 0)", TOWED: "towed front (thrust < 0)"}

UVLM_COLUMNS = (
    ("strip_lift", "mN", "lift per wing, strip"),
    ("uvlm_lift", "mN", "lift per wing, UVLM"),
    ("ratio_lift", None, "UVLM / strip lift"),
    ("strip_power_pair", "mW", "power of the pair, strip"),
    ("uvlm_power_pair", "mW", "power of the pair, UVLM"),
    ("ratio_power_pair", None, "UVLM / strip power"),
    ("strip_thrust", "mN", "thrust, strip"),
    ("uvlm_thrust", "mN", "thrust, UVLM"),
    ("uvlm_net_lift_pair", "gf", "net lift of the pair, UVLM"),
)
"""Columns of the UVLM recheck's table: (variable of uvlm.nc, display unit, header)."""


def build(study: R.Study, sec: Section) -> None:
    note = R.left_out(study, [R.DESIGN])
    if note:
        sec.note = note
        return
    ds = study.ds(R.DESIGN)
    fronts = _front_rows(ds)
    sec.blocks.append(Paragraph(" ".join(filter(None, (search_text(ds), structure_text(ds))))))
    sec.blocks.append(Paragraph(main_front_text(ds, fronts[MAIN])))
    sec.blocks.append(Paragraph(robustness_text(ds, fronts[MAIN])))
    sec.blocks.append(Paragraph(towed_text(ds, fronts[TOWED])))
    sec.blocks.append(Paragraph(species_text(ds)))
    recheck = study.ds(R.DESIGN_UVLM)
    sec.blocks.append(Paragraph(uvlm_text(recheck)))
    sec.blocks.append(_figure(ds, fronts))
    sec.blocks.append(_table(study, ds))
    if recheck is not None and recheck.sizes.get("pick", 0):
        sec.blocks.append(_uvlm_table(study, recheck))
    # the UVLM-level search: its answer, the screening's refutation, the verified front, audit
    sec.blocks += verified_blocks(study, ds)


# --------------------------------------------------------------------------------------------
# reading front.nc
# --------------------------------------------------------------------------------------------


def _labels(ds: xr.Dataset, name: str) -> list[str]:
    return [v.decode() if isinstance(v, bytes) else str(v) for v in ds[V[name]].values.tolist()]


def _front_rows(ds: xr.Dataset) -> dict[str, np.ndarray]:
    """The ``design`` indices of each front, by front name."""
    which = ds[V["design_front"]].values
    return {name: np.flatnonzero(which == i) for i, name in enumerate(_labels(ds, "front_name"))}


def _value(ds: xr.Dataset, name: str, row: int, to: str | None = None) -> float:
    da = ds[V[name]]
    return float(convert(da.values[row], da.attrs.get("units", ""), to))


def _picks(ds: xr.Dataset) -> dict[tuple[str, str], int]:
    """``{(front, pick): design index}`` of the picks that exist."""
    fronts, picks = _labels(ds, "front_name"), _labels(ds, "pick_name")
    index = ds[V["pick_design"]].values
    return {
        (f, p): int(index[i, j])
        for i, f in enumerate(fronts)
        for j, p in enumerate(picks)
        if index[i, j] >= 0
    }


def _at_bound(ds: xr.Dataset, row: int) -> dict[str, int]:
    names = _labels(ds, "variable_name")
    return dict(zip(names, ds[V["at_bound"]].values[row].tolist(), strict=True))


def _limit(ds: xr.Dataset) -> float:
    return float(ds.attrs[A["max_flapping_angle_deg"]])


def _where(ds: xr.Dataset, row: int) -> str:
    """The full operating point of design ``row``: geometry and conditions."""
    geometry = ", ".join(
        f"{name} {fmt(_value(ds, name, row, unit))} {unit}" for name, unit in POINT[:3]
    )
    point = facts.point_label(
        voltage=_value(ds, "voltage", row),
        pitch=_value(ds, "pitch", row, "deg"),
        speed=_value(ds, "speed", row),
    )
    return f"{geometry}; {point}"


def _limits_clause(ds: xr.Dataset, row: int) -> str:
    """Why design ``row`` is not an optimum (at a bound, at the validity limit), or ``""``."""
    parts = [
        facts.bound_phrase(_at_bound(ds, row)),
        facts.validity_phrase(bool(ds[V["at_validity_limit"]].values[row]), _limit(ds)),
    ]
    return "; ".join(p for p in parts if p)


# --------------------------------------------------------------------------------------------
# the sentences
# --------------------------------------------------------------------------------------------


def search_text(ds: xr.Dataset) -> str:
    """What was searched and how much of the box is feasible."""
    n = int(ds.attrs[A["n_points"]])
    feasible, towed = int(ds.attrs[A["n_feasible"]]), int(ds.attrs[A["n_feasible_towed"]])
    return (
        f"The search evaluated {n:,} designs (geometry and operating point) of the box with the "
        f"strip model. Constraints of the self-propelled front: "
        f"{ds.attrs[A['constraints_self_propelled']]}; the flapping-angle limit of "
        f"{fmt(_limit(ds))} deg is the model's validity limit (small flapping angles), not a "
        f"design wish. {feasible:,} sampled designs ({fmt(100 * feasible / n)} %) meet them; "
        f"{towed:,} meet the towed front's ({ds.attrs[A['constraints_towed']]}). After "
        f"polishing the self-propelled front has {int(ds.attrs[A['n_designs_self_propelled']])} "
        f"designs and the towed front {int(ds.attrs[A['n_designs_towed']])}. Designs beyond the "
        "validity limit are never on a front and never picked."
    )


def structure_text(ds: xr.Dataset) -> str:
    """Which structural model gave the designs' motion, and how many were re-evaluated
    (``""`` for a file that does not record it)."""
    a = ds.attrs
    if A["structure"] not in a or A["n_large_amplitude"] not in a:
        return ""
    if a[A["structure"]] != "large_amplitude":
        return "Every design's motion is the linear beam's (design.structure: linear)."
    return (
        f"Designs whose linear flapping angle exceeds {fmt(float(a[A['small_slope_deg']]))} "
        f"deg (where the linear beam is {fmt(100 * float(a[A['small_slope_tolerance']]))} % "
        "off the Cosserat rod) were re-evaluated with the fast large-amplitude model in air: "
        f"{int(a[A['n_large_amplitude']]):,} of the {int(a[A['n_points']]):,} sampled designs, "
        f"{int(a[A['n_beyond_fast_model']]):,} of them beyond its reach (a linear flapping "
        f"angle above {fmt(float(a[A['fast_limit_deg']]))} deg, or not converged) and so on no "
        "front."
    )


def main_front_text(ds: xr.Dataset, rows: np.ndarray) -> str:
    """The main front's most-net-lift and least-power designs, with their limits."""
    picks = _picks(ds)
    if not len(rows) or (MAIN, "most_net_lift") not in picks:
        return "No design of the box is self-propelled, lifts and stays within validity."
    best = picks[(MAIN, "most_net_lift")]
    lift, power = _value(ds, "net_lift_pair", best, "gf"), _value(ds, "power_pair", best, "mW")
    why = _limits_clause(ds, best)
    head = (
        f"Most net lift on the self-propelled front: {fmt(lift)} gf for {fmt(power)} mW "
        f"({_where(ds, best)})"
    )
    head += (
        f", {why}; it is the best design inside the box, not an optimum."
        if why
        else ", inside the box and the validity limit."
    )
    least = picks.get((MAIN, "least_power"))
    if least is None:
        return head
    lift0 = _value(ds, "net_lift_pair", least, "gf")
    power0 = _value(ds, "power_pair", least, "mW")
    zero = facts.about_zero(lift0, lift)
    tail = (
        f" The least-power design ({fmt(power0)} mW) has about zero net lift "
        f"({fmt(lift0)} gf, under {facts.TIE_PERCENT} % of the front's most): the front's "
        "low-power end lifts the wings' own weight and nothing more."
        if zero
        else f" The least-power design needs {fmt(power0)} mW for {fmt(lift0)} gf of net lift."
    )
    return head + tail


def robustness_text(ds: xr.Dataset, rows: np.ndarray) -> str:
    """The most robust design of the main front, with its interval and verdict."""
    picks = _picks(ds)
    n = int(ds.attrs[A["robustness_n_samples"]])
    study = ds.attrs[A["robustness_study"]]
    robust = picks.get((MAIN, "most_robust"))
    if robust is None:
        return "No design of the self-propelled front has a robustness estimate."
    phrase = facts.robustness_phrase(
        "net lift > 0 and thrust ≥ 0",
        _value(ds, "p_success", robust),
        _value(ds, "p_success_lower", robust),
        _value(ds, "p_success_upper", robust),
        conf_level=float(ds.attrs[A["robustness_conf_level"]]),
        method=str(ds.attrs[A["robustness_interval"]]),
    )
    p_all = ds[V["p_success"]].values[rows]
    best_upper = float(np.nanmax(ds[V["p_success_upper"]].values[rows]))
    out = (
        f"Under the uncertain inputs of study {study} ({n} draws per design), the most robust "
        f"design of the self-propelled front is {phrase}."
    )
    if best_upper < 0.5:
        out += (
            " No design of that front is robust: "
            f"{facts.largest_probability_phrase('success', p_all, 'the front')}."
        )
    return out


def towed_text(ds: xr.Dataset, rows: np.ndarray) -> str:
    """The towed front: its bounds and its negative power (windmilling)."""
    if not len(rows):
        return "The towed front is empty."
    at = ds[V["at_bound"]].values[rows]
    names = _labels(ds, "variable_name")
    counts = {
        f"{name.replace('_', ' ')} {'upper' if side > 0 else 'lower'}": int(
            np.sum(at[:, j] == side)
        )
        for j, name in enumerate(names)
        for side in (1, -1)
        if np.sum(at[:, j] == side) > 0.5 * len(rows)
    }
    negative = int(ds[V["negative_power"]].values[rows].sum())
    main_negative = int(ds[V["negative_power"]].values[ds[V["design_front"]].values == 0].sum())
    bounds = facts.join([f"the {k} bound ({v} designs)" for k, v in counts.items()])
    out = (
        f"The towed front (thrust < 0: a wing that is towed or glides, not one that flies on its "
        f"own) sits on the box: of its {len(rows)} designs, most lie at {bounds}: its optima lie "
        "beyond the box."
        if counts
        else f"The towed front has {len(rows)} designs, most inside the box."
    )
    if negative:
        out += (
            f" {negative} of them have negative input power: the flow does work on the wing "
            "(windmilling), which only a wing with thrust < 0 can do"
            f"{'' if main_negative else '; no self-propelled design does'}."
        )
    return out


def species_text(ds: xr.Dataset) -> str:
    """The species at their own operating points, against both fronts."""
    pre = R.DESIGN_SPECIES_PREFIX
    names = _labels(ds, "species_name")
    out = [f"The species at their own operating points ({ds.attrs[A['species_operating_point']]}):"]
    gap = ds[V[f"{pre}front_net_lift_at_power"]]
    for i, name in enumerate(names):
        thrust = _value(ds, f"{pre}thrust", i, "mN")
        lift = _value(ds, f"{pre}net_lift_pair", i, "gf")
        power = _value(ds, f"{pre}power_pair", i, "mW")
        sentence = (
            f"{F.species_label(name)}: {facts.thrust_phrase(thrust, shown=f'{fmt(thrust)} mN')}; "
            f"net lift {fmt(lift)} gf for {fmt(power)} mW"
        )
        at_power = {
            front: float(convert(gap.values[i, j], gap.attrs.get("units", ""), "gf"))
            for j, front in enumerate(_labels(ds, "front_name"))
        }
        if math.isfinite(at_power[MAIN]):
            sentence += f"; the self-propelled front gives {fmt(at_power[MAIN])} gf at that power"
        else:
            sentence += "; below the self-propelled front's least power"
        if math.isfinite(at_power[TOWED]):
            sentence += f", the towed front {fmt(at_power[TOWED])} gf"
        out.append(sentence + ".")
    return " ".join(out)


def _uvlm_picks(recheck: xr.Dataset) -> list[tuple[int, str]]:
    """``(index along pick, pick name)`` of the rechecked picks that have a design."""
    names = [
        v.decode() if isinstance(v, bytes) else str(v)
        for v in recheck[U["pick_name"]].values.tolist()
    ]
    index = recheck[U["design_index"]].values
    return [(i, n) for i, n in enumerate(names) if index[i] >= 0]


def uvlm_text(recheck: xr.Dataset | None) -> str:
    """What the UVLM recheck of the main front's picks says (or that none was run)."""
    if recheck is None or not _uvlm_picks(recheck):
        return (
            "No UVLM recheck was run: every number of this section is the strip model's "
            "(DeLaurier strip theory, attached flow); the UVLM tier (ipmc.physics.uvlm) has not "
            "been applied to these designs."
        )
    picks = _uvlm_picks(recheck)
    rows = [i for i, _ in picks]

    def span(name, to=None):
        da = recheck[U[name]]
        v = convert(da.values[rows], da.attrs.get("units", ""), to)
        lo, hi = float(np.nanmin(v)), float(np.nanmax(v))
        return fmt(lo) if lo == hi else f"{fmt(lo)} to {fmt(hi)}"

    a = recheck.attrs
    out = (
        f"The UVLM (ipmc.physics.uvlm, {a.get('uvlm_kinematics')} kinematics, "
        f"{a.get('uvlm_n_chordwise')} x {a.get('uvlm_n_spanwise')} panels per wing, "
        f"{a.get('uvlm_steps_per_cycle')} steps per cycle, "
        f"{facts.plural(a.get('uvlm_n_cycles'), 'cycle')}) "
        f"rechecked the {len(picks)} picks of the self-propelled front: the lift per wing is "
        f"{span('ratio_lift')} of the strip model's and the input power {span('ratio_power_pair')}"
        " of it."
    )
    thrust = recheck[U["uvlm_thrust"]].values[rows]
    names = [n.replace("_", " ") for _, n in picks]
    if np.all(thrust < 0):
        out += (
            f" Its thrust is negative (drag, {span('uvlm_thrust', 'mN')} mN) at every pick: by the "
            "UVLM none of them is self-propelled; the front lies on the strip model's thrust = 0 "
            "edge, and the UVLM's thrust there is lower."
        )
    else:
        towed = [n for n, t in zip(names, thrust, strict=True) if t < 0]
        out += f" Its thrust is negative (drag) at {facts.join(towed) or 'no pick'}."
    lift = recheck[U["uvlm_net_lift_pair"]].values[rows]
    sinking = [n for n, v in zip(names, lift, strict=True) if v <= 0]
    if sinking:
        what = "pick does" if len(sinking) == 1 else "picks do"
        out += f" By the UVLM the {facts.join(sinking)} {what} not lift the wings' own weight."
    separated = recheck[U["strip_separated"]].values[rows]
    if np.any(separated == 1):
        which = facts.join([n for n, f in zip(names, separated, strict=True) if f])
        out += f" {which}: {a.get('separated_note')}."
    return out


def _uvlm_table(study: R.Study, recheck: xr.Dataset) -> Table:
    rows = []
    separated = recheck[U["strip_separated"]].values
    for i, name in _uvlm_picks(recheck):
        cells = [text(name.replace("_", " "))]
        cells += [
            value_cell(study, R.DESIGN_UVLM, U[v], {"pick": i}, to=u) for v, u, _ in UVLM_COLUMNS
        ]
        note = recheck.attrs.get("separated_note") if separated[i] else "attached (strip model)"
        rows.append([*cells, text(note)])
    return Table(
        "design-uvlm",
        "The self-propelled front's picks rechecked by direct UVLM runs (inviscid UVLM plus the "
        "strip model's skin friction) beside the strip model's values. Ratios are of the lift "
        "per wing and of the power: net lift and thrust sit near zero on the front, where a ratio "
        "means nothing.",
        ["pick", *(f"{h} [{u}]" if u else h for _, u, h in UVLM_COLUMNS), "strip flow"],
        rows,
    )


# --------------------------------------------------------------------------------------------
# the figure and the table
# --------------------------------------------------------------------------------------------


def _figure(ds: xr.Dataset, fronts: Mapping[str, np.ndarray]) -> Figure:
    def arr(name, rows, to):
        return convert(ds[V[name]].values[rows], ds[V[name]].attrs.get("units", ""), to)

    panels = {
        FRONT_TITLES[name]: (
            arr("power_pair", rows, "mW"),
            arr("net_lift_pair", rows, "gf"),
            ds[V["voltage"]].values[rows],
        )
        for name, rows in fronts.items()
    }
    pre = R.DESIGN_SPECIES_PREFIX
    species = {
        name: (
            _value(ds, f"{pre}power_pair", i, "mW"),
            _value(ds, f"{pre}net_lift_pair", i, "gf"),
        )
        for i, name in enumerate(_labels(ds, "species_name"))
    }
    thrust = ds[V[f"{pre}thrust"]].values
    towed = (
        "; towed there, thrust < 0, so on the left panel they are no self-propelled alternative"
        if np.all(thrust < 0)
        else ""
    )
    image = F.design_fronts(
        panels,
        species,
        xlabel=("input power of the pair", "mW"),
        ylabel=("net lift of the pair", "gf"),
        colour=("voltage", "V"),
    )
    return Figure(
        "fig-design-front",
        "Net lift against input power of the pair on the two fronts (points coloured by "
        f"voltage), with the species at their own operating points (stars{towed}). Left: the "
        "self-propelled front (thrust ≥ 0); right: the towed front (thrust < 0), whose negative "
        "powers are windmilling.",
        F.encode(image),
    )


def _flags(ds: xr.Dataset, row: int) -> str:
    parts = [_limits_clause(ds, row)]
    if ds[V["negative_power"]].values[row]:
        parts.append("negative power: the flow does work on the wing (windmilling)")
    attached = float(ds[V["attached_fraction"]].values[row])
    if attached < 1:
        parts.append(f"separated in the strip model for {fmt(100 * (1 - attached))} % of the cycle")
    return "; ".join(p for p in parts if p) or "inside the box and the validity limit"


def _robust_cells(study: R.Study, ds: xr.Dataset, row: int) -> list[Cell]:
    """P(success) and the ends of its interval (three cells), or one text cell thrice."""
    if not math.isfinite(_value(ds, "p_success", row)):
        return [text("not computed (towed front)"), text(None), text(None)]
    names = ("p_success", "p_success_lower", "p_success_upper")
    return [value_cell(study, R.DESIGN, V[n], {"design": row}) for n in names]


def _interval_name(ds: xr.Dataset) -> str:
    return str(ds.attrs[A["robustness_interval"]]).replace("_", "-").title()


def _table(study: R.Study, ds: xr.Dataset) -> Table:
    rows = []
    for (front, pick), row in _picks(ds).items():
        isel = {"design": row}
        cells = [text(front.replace("_", "-")), text(pick.replace("_", " "))]
        cells += [value_cell(study, R.DESIGN, V[n], isel, to=u) for n, u in POINT]
        cells += [value_cell(study, R.DESIGN, V[n], isel, to=u) for n, u, _ in PERFORMANCE]
        cells += [text(_flags(ds, row)), *_robust_cells(study, ds, row)]
        rows.append(cells)
    level = fmt(100 * float(ds.attrs[A["robustness_conf_level"]]), 2)
    header = [
        "front",
        "pick",
        *(f"{n} [{u}]" for n, u in POINT),
        *(f"{h} [{u}]" for _, u, h in PERFORMANCE),
        "flags",
        "P(success)",
        f"{level} % {_interval_name(ds)} interval: lower",
        "upper",
    ]
    return Table(
        "design-picks",
        "The picked designs of each front (strip model) with their full operating point and "
        "flags: a variable at a bound means the optimum lies beyond the box; the flapping-angle "
        f"limit ({fmt(_limit(ds))} deg) is the model's validity limit; negative power is the "
        "flow doing work on the wing. The most robust pick exists on the self-propelled front "
        "only (robustness is computed there).",
        header,
        rows,
    )
