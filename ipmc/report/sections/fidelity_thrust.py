"""The fidelity section's paragraph on thrust: one story across the report.

The scale ``rho`` of the thrust's multi-fidelity fit alone ("strip theory larger in magnitude
by ...") does not describe the thrust: its offset ``beta`` can be as large as the thrusts. This
paragraph states, per species, ``beta`` beside the median magnitude of the strip thrust and the
median UVLM/strip thrust ratio on the attached design points (from the fidelity cube); that
these are totals, which the cubes cannot split into the flapping thrust increment and the drag
at rest (they hold no 0 V runs); and whether the per-species design box reaches the voltages
of the strip model's self-propelled front (``front.nc``), where the design decisions are made.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ipmc.analysis.surrogate import AUDIT_KEY
from ipmc.report import figures as F
from ipmc.report import reader as R
from ipmc.report.blocks import Paragraph, fmt
from ipmc.report.sections.fidelity_points import attached_points, valid_points
from ipmc.report.units import convert

__all__ = ["blocks", "thrust_text"]


def _voltage_box(cube) -> tuple[float, float] | None:
    if not all(k in cube.variables for k in ("input", "lower", "upper")):
        return None
    names = [v.decode() if isinstance(v, bytes) else str(v) for v in cube["input"].values]
    if "voltage" not in names:
        return None
    j = names.index("voltage")
    return float(cube["lower"].values[j]), float(cube["upper"].values[j])


def _front_voltages(study: R.Study) -> tuple[float, float] | None:
    ds = study.ds(R.DESIGN)
    if ds is None:
        return None
    V = R.DESIGN_VAR
    main = ds[V["design_front"]].values == 0
    if not main.any():
        return None
    v = ds[V["voltage"]].values[main]
    return float(np.min(v)), float(np.max(v))


def _species_part(study, name, cube, audit, attached_min) -> str:
    keep = valid_points(cube) & attached_points(cube, attached_min)
    u, s = cube["uvlm_thrust"].values[keep], cube["strip_thrust"].values[keep]
    ok = np.abs(s) > 0
    ratio = float(np.median(u[ok] / s[ok])) if ok.any() else float("nan")
    size = float(convert(np.median(np.abs(s)), "N", "mN")) if s.size else float("nan")
    beta = (audit.get("bias") or {}).get("beta")
    beta_text = f"beta {fmt(convert(beta, 'N', 'mN'))} mN" if beta is not None else "no beta"
    return (
        f"{F.species_label(name)}: {beta_text} beside a median |strip thrust| of {fmt(size)} mN, "
        f"median UVLM/strip thrust ratio {fmt(ratio)} over {int(keep.sum())} attached points"
    )


def thrust_text(study: R.Study, cubes: Mapping[str, str], audits: Mapping[str, str],
                attached_min: float) -> str:  # fmt: skip
    """The paragraph (module docstring)."""
    parts, boxes = [], []
    for name, key in cubes.items():
        cube = study.datasets[key]
        if not all(k in cube for k in ("uvlm_thrust", "strip_thrust")):
            continue
        audit_key = audits.get(f"{name}/thrust")
        audit = (study.documents[audit_key].get(AUDIT_KEY) or {}) if audit_key else {}
        parts.append(_species_part(study, name, cube, audit, attached_min))
        box = _voltage_box(cube)
        if box:
            boxes.append(box)
    if not parts:
        return "No fidelity cube holds thrust."
    out = (
        "Thrust, read together with the design section: the scale rho of the thrust's fit alone "
        "does not describe it, since its offset beta is of the size of the thrusts themselves ("
        + "; ".join(parts)
        + "). These are totals, the flapping thrust increment less the drag at rest; the "
        "fidelity cubes hold no 0 V runs and do not separate the two (the UVLM benchmark, "
        "benchmarks/bench_uvlm.py, measures the increment apart)."
    )
    front = _front_voltages(study)
    if boxes and front:
        lo, hi = min(b[0] for b in boxes), max(b[1] for b in boxes)
        covered = lo <= front[0] and front[1] <= hi
        out += (
            f" The per-species design box spans {fmt(lo)}-{fmt(hi)} V; the strip model's "
            f"self-propelled front lies at {fmt(front[0])}-{fmt(front[1])} V"
            + (
                ": the box covers it."
                if covered
                else ": outside the box, so the per-species surrogates do not speak for the "
                "front; the design-space surrogate of the section 'Beyond the three species' "
                "(its audit there) does."
            )
        )
    return out


def blocks(study: R.Study, cubes, audits, attached_min) -> list:
    """The paragraph as a block list (empty without a fidelity cube)."""
    return [Paragraph(thrust_text(study, cubes, audits, attached_min))] if cubes else []
