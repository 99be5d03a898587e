"""Section "Where each model holds": the measured reach of each tier of the model.

- The linear beam against the geometrically exact Cosserat rod (PyElastica), in vacuo where the
  rod is exact: the flapping angle at which the linear model's error reaches its tolerance
  (the design search's default ``max_flapping_angle: measured``) and the reach of the fast
  large-amplitude model, with the error curves behind them. Reads the package's sealed
  ``ipmc/data/validity_limit.json`` (input :data:`ipmc.report.reader.BEAM_VALIDITY`; written by
  ``benchmarks/validity_limit.py``: ``summary`` with the tolerances and limits, ``curves`` per
  wing with the relative errors at each linear flapping angle, ``wings``, ``command``).
- The strip theory's validity domain (:mod:`ipmc.physics.validity`: the tip plunge ratio per
  span integration, the reduced frequency, the aspect ratio), measured against the UVLM tier
  (``benchmarks/validity_strip.py``).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ipmc.physics import validity as strip
from ipmc.report import figures as F
from ipmc.report import reader as R
from ipmc.report.blocks import (
    Figure,
    Note,
    Paragraph,
    Section,
    Table,
    fmt,
    json_cell,
    number_cell,
    text,
)

__all__ = ["build", "handover_text", "limit_text"]

_CURVES = {"linear": "linear_flapping_angle", "fast": "fast_flapping_angle"}
"""The error curves drawn, by model: the key of each in the file's ``curves[wing]``."""


def build(study: R.Study, sec: Section) -> None:
    doc = study.doc(R.BEAM_VALIDITY)
    if doc is None:
        sec.blocks.append(Note(R.left_out(study, [R.BEAM_VALIDITY])))
        sec.blocks.append(Paragraph(strip_text()))
        sec.blocks.append(_bounds_table(study, None))
        return
    sec.blocks.append(Paragraph(limit_text(doc)))
    if not R.left_out(study, [R.DESIGN]):
        handover = handover_text(study.ds(R.DESIGN))
        if handover:
            sec.blocks.append(Paragraph(handover))
    sec.blocks.append(_figure(doc))
    sec.blocks.append(Paragraph(strip_text()))
    sec.blocks.append(_bounds_table(study, doc))


def limit_text(doc: Mapping) -> str:
    """The linear beam's measured limit and the fast model's reach, in words."""
    s = doc["summary"]
    wings = [w["name"] for w in doc["wings"]]
    n_species = sum(1 for w in wings if w in F.SPECIES_COLOURS)
    return (
        "Linear beam: its flapping angle stays within "
        f"{100 * s['linear_tolerance']:g} % of the geometrically exact Cosserat rod's "
        f"(PyElastica) up to {fmt(s['linear_limit_deg'])} deg, measured in vacuo (where the "
        f"rod is exact) at resonance on {len(wings)} wings ({n_species} species and "
        f"{len(wings) - n_species} designs of the box); beyond it the linear model overstates "
        "the flapping angle, and with design.structure: linear the design search keeps below "
        "this limit (max_flapping_angle: measured). The fast large-amplitude model stays within "
        f"{100 * s['fast_tolerance']['flapping_angle']:g} % in flapping angle and "
        f"{100 * s['fast_tolerance']['frequency']:g} % in resonance frequency of the rod "
        f"up to {fmt(s['fast_limit_deg'])} deg (largest error "
        f"{fmt(100 * s['largest_fast_errors']['flapping_angle'])} %). In air the flapping "
        f"amplitudes are smaller than in vacuo (section 2). Command: {doc['command']}."
    )


def handover_text(ds) -> str:
    """Where the design search handed its designs from the linear beam to the fast model in
    air (front.nc's attrs; ``""`` when the file does not record it or used the linear beam)."""
    a = ds.attrs
    if a.get(R.DESIGN_ATTR["structure"]) != "large_amplitude":
        return ""
    return (
        "In the design search the fast large-amplitude model in air took over from the linear "
        f"beam above a linear flapping angle of {fmt(float(a[R.DESIGN_ATTR['small_slope_deg']]))} "
        f"deg, where the linear beam's error against the rod reaches "
        f"{fmt(100 * float(a[R.DESIGN_ATTR['small_slope_tolerance']]))} %, for "
        f"{int(a[R.DESIGN_ATTR['n_large_amplitude']]):,} of its "
        f"{int(a[R.DESIGN_ATTR['n_points']]):,} sampled designs; "
        f"{int(a[R.DESIGN_ATTR['n_beyond_fast_model']]):,} lay beyond the fast model's reach "
        f"({fmt(float(a[R.DESIGN_ATTR['fast_limit_deg']]))} deg) and on no front."
    )


def strip_text() -> str:
    """The strip theory's validity domain, in words."""
    return (
        "Strip theory: a forward-flight model whose plunge velocity is a perturbation of the "
        "flight speed. Its loads stay within "
        f"{fmt(100 * strip.TOLERANCE)} % of their small-amplitude ratio to the UVLM's up to the "
        "tip plunge ratios below (benchmarks/validity_strip.py); the reduced frequency bound is "
        "the reach of that check, the aspect ratio bound where Jones' lifting-line factor "
        "departs from the lattice's."
    )


def _figure(doc: Mapping) -> Figure:
    curves = doc["curves"]
    angle = {w: np.asarray(c["linear_angle_deg"], float) for w, c in curves.items()}
    errors = {
        m: {w: 100 * np.asarray(c[key], float) for w, c in curves.items()}
        for m, key in _CURVES.items()
    }
    s = doc["summary"]
    tol = {
        "linear": 100 * s["linear_tolerance"],
        "fast": 100 * s["fast_tolerance"]["flapping_angle"],
    }
    image = F.encode(
        F.beam_error_curves(angle, errors, tolerance=tol, limit_deg=s["linear_limit_deg"])
    )
    return Figure(
        "fig-beam-validity",
        "Relative error of the flapping angle against the Cosserat rod (in vacuo, at "
        "resonance) of the linear beam and of the fast large-amplitude model, per wing, "
        "against the linear model's flapping angle; dashed: the tolerances, dotted: the "
        "measured linear limit. The wings' curves coincide: at a given flapping angle the "
        "error is the same for every wing of the box.",
        image,
    )


def _bounds_table(study: R.Study, doc: Mapping | None) -> Table:
    rows = []
    if doc is not None:
        key = R.BEAM_VALIDITY
        rows.append(
            [
                text("linear beam"),
                text("flapping angle at most"),
                json_cell(study, key, ["summary", "linear_limit_deg"]),
                text("deg"),
                text("Cosserat rod (PyElastica), in vacuo"),
            ]
        )
        rows.append(
            [
                text("fast large-amplitude beam"),
                text("flapping angle at most"),
                json_cell(study, key, ["summary", "fast_limit_deg"]),
                text("deg"),
                text("Cosserat rod (PyElastica), in vacuo"),
            ]
        )
    for method, bound in strip.MAX_PLUNGE_RATIO.items():
        rows.append(
            [
                text(f"strip theory ({method})"),
                text("tip plunge ratio hd/U at most"),
                number_cell(bound),
                text("-"),
                text("UVLM"),
            ]
        )
    rows.append(
        [
            text("strip theory"),
            text("reduced frequency k at most"),
            number_cell(strip.MAX_REDUCED_FREQUENCY),
            text("-"),
            text("UVLM (reach of the check)"),
        ]
    )
    rows.append(
        [
            text("strip theory"),
            text("aspect ratio of the pair at least"),
            number_cell(strip.MIN_ASPECT_RATIO),
            text("-"),
            text("UVLM (lifting-line factor)"),
        ]
    )
    return Table(
        "validity-bounds",
        "Where each model holds: the measured bounds and the reference that measured them.",
        ["model", "quantity", "bound", "unit", "reference"],
        rows,
    )
