"""Section "Reproduction of the seed": the seed-vs-project table of the reproduction stage and
the seed's Figs 4, 7, 8, 10-15 redrawn from the cubes and the mode-shape file.

The seed's own numbers, marked on the figures, come from :data:`ipmc.seed.SEED_VALUES`; its
sweep conditions from :class:`ipmc.seed.SweepSettings` (:data:`ipmc.report.reader.SEED_POINT`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import xarray as xr

from ipmc.analysis.reproduction import IN_AIR_CONDITION, ROW_KEYS
from ipmc.report import figures as F
from ipmc.report import reader as R
from ipmc.report.blocks import Figure, Note, Paragraph, Section, Table, fmt, json_cell, text
from ipmc.report.facts import point_label
from ipmc.report.units import convert, display_unit
from ipmc.seed import DRAGONFLIES, SEED_VALUES, SPECIES, VALIDATION_BEAM, seed_value
from ipmc.study.formats.reproduction import (
    COMPARISON_ROWS,
    MODE,
    MODE_SHAPE,
    NATURAL_FREQUENCY,
    SPAN_FRACTION,
)

FIG15_VOLTAGES = (1.0, 3.0, 5.0, 7.0)
"""Voltages of the net-lift figure (the seed's Fig. 15 shows 1 and 5 V) [V]."""

_PEAK_F = "frequency of the peak"
_PEAK_W = "peak tip deflection at 1 V"


def _seed(quantity: str, species: str, to: str | None = None) -> float:
    """The seed's number (NaN when it gives none), in ``to`` when given (its own unit else)."""
    value = seed_value(quantity, species)
    if value is None:
        return np.nan
    unit = next(v.unit for v in SEED_VALUES if v.quantity == quantity and v.species == species)
    return float(convert(value, unit, to)) if to else value


def build(study: R.Study, sec: Section) -> None:
    """The comparison table and the redrawn figures (each part left out without its input)."""
    sec.blocks.append(_table(study) or Note(R.left_out(study, ["reproduction"]) or ""))
    sentence = _coupling_sentence(study)
    if sentence:
        sec.blocks.append(Paragraph(sentence))
    fr, og = study.ds("frequency_response"), study.ds("operating_grid")
    if fr is None:
        sec.blocks.append(Note(R.left_out(study, ["frequency_response"]) or ""))
    else:
        sec.blocks += _validation_figure(fr)
    sec.blocks.append(_mode_figure(study))
    if fr is not None:
        sec.blocks += _frequency_figures(fr)
    if og is None:
        sec.blocks.append(Note(R.left_out(study, ["operating_grid"]) or ""))
    else:
        sec.blocks += _pitch_figures(og) + _speed_figures(og) + _budget_figures(og)


def _table(study: R.Study) -> Table | None:
    doc = study.doc("reproduction")
    if doc is None:
        return None
    quantity, species, unit, seed, project, ratio, note, _source, in_air, air_ratio = ROW_KEYS
    rows = []
    for i, r in enumerate(doc[COMPARISON_ROWS]):
        u = r[unit]
        rows.append(
            [
                text(r[quantity]),
                text(F.species_label(r[species])),
                text(display_unit(u)),
                *(
                    json_cell(study, "reproduction", [COMPARISON_ROWS, i, k], unit=kind)
                    for k, kind in ((seed, u), (project, u), (ratio, None), (in_air, u))
                ),
                json_cell(study, "reproduction", [COMPARISON_ROWS, i, air_ratio]),
                text(r[note]),
            ]
        )
    return Table(
        "reproduction-table",
        "Every number of the seed (model.md section 5) beside the project's, by the seed's "
        "procedure with the wing's motion in vacuo (the seed's one-way coupling) and in air "
        f"(the two-way coupling, model.md sec. 3.8; amplitudes and frequencies {IN_AIR_CONDITION},"
        " where the motion in air depends on the flight); ratio = project / seed; the note "
        "explains the in-vacuo ratio.",
        [
            "quantity",
            "species",
            "unit",
            "seed",
            "in vacuo",
            "ratio",
            "in air",
            "ratio in air",
            "note",
        ],
        rows,
    )


def _coupling_sentence(study: R.Study) -> str | None:
    """What the air's load on the beam changes at the species' operating points, read from
    the comparison's rows (in vacuo: the seed's procedure; in air: the two-way coupling)."""
    doc = study.doc("reproduction")
    if doc is None:
        return None
    rows = {(r["quantity"], r["species"]): r for r in doc[COMPARISON_ROWS]}
    parts, ratios = [], []
    for name in DRAGONFLIES:
        angle = rows.get(("flapping angle at 1 V", name))
        if angle is None or angle.get("in_air") is None or not angle["project"]:
            continue
        ratios.append(angle["in_air"] / angle["project"])
        parts.append(
            f"{F.species_label(name)} {fmt(angle['project'], 3)} to {fmt(angle['in_air'], 3)} deg"
        )
    if not ratios:
        return None
    return (
        "With the air's load on the beam (the two-way coupling, model.md sec. 3.8) the flapping "
        f"angle at 1 V falls from its in-vacuo value to {fmt(min(ratios), 2)}-"
        f"{fmt(max(ratios), 2)} of it {IN_AIR_CONDITION} (" + "; ".join(parts) + "): the "
        "air's damping is several times the material's, so the resonant amplification the "
        "seed's one-way procedure assumes is lost, and with it most of the flapping thrust and "
        "power (the rows of the maximum lift, its speed, the thrust there and the net lift)."
    )


def _budget_figures(og: xr.Dataset) -> list:
    """Where the actuator's power goes, per species against speed (model.md sec. 3.8.5)."""
    budget = [v for v in R.BUDGET if v in og.data_vars]
    if len(budget) < 3 or R.SPEED not in og.dims:
        return []
    sel = R.seed_selection(og, R.BUDGET[0], free=(R.SPEED,), at={R.METHOD: R.STRIP_METHOD})
    where = _where(og, sel, R.PITCH, R.VOLTAGE, R.METHOD)
    speed = R.coord(og, R.SPEED, "m/s")
    budgets = {}
    for i, name in enumerate(R.species_of(og)):
        at = {**sel, R.SPECIES: i}
        actuator, material, air = (R.line(og, v, at, "mW", free=R.SPEED) for v in R.BUDGET)
        budgets[name] = {"actuator": actuator, "material": material, "air": air}
    fig = F.energy_budget(speed, budgets, "mW")
    caption = (
        f"Energy budget of one wing in air at {where}, elastic strip integration: the "
        "actuator's power (line) is the material's dissipation (grey) plus the air's input power "
        "(coloured), which the coupled solve balances (model.md sec. 3.8.5)."
    )
    return [Figure("fig-energy-budget", caption, F.encode(fig))]


def _validation_figure(fr: xr.Dataset) -> list:
    i = R.index_of(fr, R.SPECIES, VALIDATION_BEAM)
    if i is None or R.TIP_AMPLITUDE not in fr:
        return []
    f = R.coord(fr, R.FREQUENCY, "Hz")
    beam = R.line(fr, R.TIP_AMPLITUDE, {R.SPECIES: i}, "mm", free=R.FREQUENCY)
    fig = F.species_lines(
        f,
        {VALIDATION_BEAM: beam},
        xlabel=("frequency", "Hz"),
        ylabel=("tip deflection at 1 V", "mm"),
        logy=True,
    )
    seed_f = _seed(_PEAK_F, VALIDATION_BEAM)
    ax = fig.axes[0]
    ax.axvline(seed_f, color="0.4", ls=":", lw=1)
    ax.text(seed_f, ax.get_ylim()[1], f" seed: {fmt(seed_f)} Hz", va="top", fontsize=8)
    w = SPECIES[VALIDATION_BEAM]
    size = " x ".join(f"{round(v * 1e3, 6):g}" for v in (w.length, w.width, w.thickness))
    return [
        Figure(
            "fig-04",
            f"Seed Fig. 4: free tip deflection of the {size} mm validation beam at 1 V; "
            f"dotted: the seed's {fmt(seed_f)} Hz resonance.",
            F.encode(fig),
        )
    ]


def _mode_figure(study: R.Study):
    ds = study.ds("mode_shapes")
    if ds is None:
        return Note(R.left_out(study, ["mode_shapes"]) or "left out: no mode-shape file")
    names = [s for s in R.species_of(ds) if s != VALIDATION_BEAM]
    shapes = {s: ds[MODE_SHAPE].sel({R.SPECIES: s}).transpose(MODE, ...).values for s in names}
    freqs = {s: ds[NATURAL_FREQUENCY].sel({R.SPECIES: s}).values for s in names}
    fig = F.mode_shapes(ds[SPAN_FRACTION].values, shapes, freqs)
    return Figure(
        "fig-07",
        "Seed Fig. 7: first mode shapes (unit tip deflection) and natural frequencies of the "
        f"uncoupled cantilever, from {study.shown_path('mode_shapes')}.",
        F.encode(fig),
    )


def _frequency_figures(fr: xr.Dataset) -> list:
    """Figs 8 (tip deflection) and 10 (flapping angle) against frequency, at 1 V."""
    species = [s for s in R.species_of(fr) if s in DRAGONFLIES]
    if not species or R.TIP_AMPLITUDE not in fr:
        return []
    f = R.coord(fr, R.FREQUENCY, "Hz")
    curves = {
        s: R.line(fr, R.TIP_AMPLITUDE, {R.SPECIES: R.index_of(fr, R.SPECIES, s)}, "mm", R.FREQUENCY)
        for s in species
    }
    marks = {s: (_seed(_PEAK_F, s), _seed(_PEAK_W, s)) for s in species}
    fig8 = F.species_lines(
        f,
        curves,
        xlabel=("frequency", "Hz"),
        ylabel=("tip deflection at 1 V", "mm"),
        marks=marks,
        separate=True,
    )
    # the flapping angle atan(|W| / L_f) of the cubes' definition (ipmc.study.cube)
    angles = {s: np.rad2deg(np.arctan(curves[s] * 1e-3 / SPECIES[s].length)) for s in species}
    marks = {s: (_seed(_PEAK_F, s), _seed("flapping angle at 1 V", s)) for s in species}
    fig10 = F.species_lines(
        f, angles, xlabel=("frequency", "Hz"), ylabel=("flapping angle at 1 V", "deg"), marks=marks
    )
    return [
        Figure(
            "fig-08",
            "Seed Fig. 8: tip deflection amplitude at 1 V; diamonds: the seed's peaks.",
            F.encode(fig8),
        ),
        Figure(
            "fig-10",
            "Seed Fig. 10: flapping angle at 1 V, atan(|W| / L_f) of the tip deflection above "
            "(L_f of ipmc.seed.SPECIES); diamonds: the seed's values.",
            F.encode(fig10),
        ),
    ]


def _where(og: xr.Dataset, sel: Mapping[str, int], *dims: str) -> str:
    values = {d: R.coord_value(og, d, sel) for d in dims}
    return point_label(
        voltage=values.get(R.VOLTAGE), pitch=values.get(R.PITCH), speed=values.get(R.SPEED)
    )


def _curves(og, var, sel, unit, free) -> dict[str, np.ndarray]:
    return {
        s: R.line(og, var, {**sel, R.SPECIES: i}, unit, free=free)
        for i, s in enumerate(R.species_of(og))
    }


def _pitch_figures(og: xr.Dataset) -> list:
    """Figs 11-12: lift and thrust against pitch at the seed's pitch-sweep speed."""
    if R.PITCH not in og.dims:
        return []
    sel = R.seed_selection(og, R.LIFT, free=(R.PITCH,))
    where = _where(og, sel, R.SPEED, R.VOLTAGE)
    pitch = R.coord(og, R.PITCH, "deg")
    out = []
    lift = _curves(og, R.LIFT, sel, "gf", R.PITCH)
    marks = {
        s: (
            _seed("pitch of max lift at 3 m/s", s),
            np.nanmax(y) if np.isfinite(y).any() else np.nan,
        )
        for s, y in lift.items()
    }
    lift_note = "; diamonds: the seed's pitch of maximum lift (at the project's largest lift)."
    thrust_note = "; below the zero line the wing makes drag."
    for fid, curves, unit, label, extra in (
        ("fig-11", lift, "gf", "mean lift per wing", lift_note),
        (
            "fig-12",
            _curves(og, R.THRUST, sel, "mN", R.PITCH),
            "mN",
            "mean thrust per wing",
            thrust_note,
        ),
    ):
        fig = F.species_lines(
            pitch,
            curves,
            xlabel=("pitch angle", "deg"),
            ylabel=(label, unit),
            marks=marks if fid == "fig-11" else None,
        )
        fig.axes[0].axhline(0, color="0.3", lw=0.7)
        out.append(
            Figure(fid, f"Seed Fig. {fid[-2:]}: {label} vs pitch at {where}{extra}", F.encode(fig))
        )
    return out


def _speed_figures(og: xr.Dataset) -> list:
    """Figs 13-15: lift, thrust and net lift of a pair against speed at the seed's pitch."""
    if R.SPEED not in og.dims:
        return []
    sel = R.seed_selection(og, R.LIFT, free=(R.SPEED,))
    where = _where(og, sel, R.PITCH, R.VOLTAGE)
    speed = R.coord(og, R.SPEED, "m/s")
    names = R.species_of(og)
    at = {s: _seed("speed of max lift", s) for s in names}
    out = []
    for fid, var, unit, label, seed_q in (
        ("fig-13", R.LIFT, "gf", "mean lift per wing", "max lift vs speed at 6.5 deg"),
        ("fig-14", R.THRUST, "mN", "mean thrust per wing", "thrust at the max-lift speed"),
    ):
        marks = {s: (at[s], _seed(seed_q, s, unit)) for s in names}
        fig = F.species_lines(
            speed,
            _curves(og, var, sel, unit, R.SPEED),
            xlabel=("flight speed", "m/s"),
            ylabel=(label, unit),
            marks=marks,
        )
        fig.axes[0].axhline(0, color="0.3", lw=0.7)
        out.append(
            Figure(
                fid,
                f"Seed Fig. {fid[-2:]}: {label} vs flight speed at {where}; diamonds: the "
                "seed's values (the seed's speed of maximum lift).",
                F.encode(fig),
            )
        )
    if R.NET_LIFT in og and R.VOLTAGE in og[R.NET_LIFT].dims:
        out.append(_net_lift_figure(og, sel, speed))
    return out


def _net_lift_figure(og: xr.Dataset, sel: Mapping[str, int], speed: np.ndarray) -> Figure:
    base = {k: v for k, v in sel.items() if k != R.VOLTAGE}
    volts = og[R.VOLTAGE].values
    chosen = sorted({R.index_of(og, R.VOLTAGE, v) for v in FIG15_VOLTAGES} - {None})
    curves = {
        s: {
            f"{fmt(volts[j])} V": R.line(
                og, R.NET_LIFT, {**base, R.SPECIES: i, R.VOLTAGE: j}, "gf", free=R.SPEED
            )
            for j in chosen
        }
        for i, s in enumerate(R.species_of(og))
    }
    fig = F.grouped_lines(
        speed,
        curves,
        xlabel=("flight speed", "m/s"),
        ylabel=("net lift of a pair", "gf"),
        group_label="",
        zero_line=True,
    )
    return Figure(
        "fig-15",
        "Seed Fig. 15: net lift of a pair 2 (L - m g) vs flight speed at "
        f"{_where(og, sel, R.PITCH)}, one line per voltage (thrust sign: Fig. 14).",
        F.encode(fig),
    )
