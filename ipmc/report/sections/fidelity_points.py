"""The species' own operating points at UVLM fidelity, in section "Fidelity": the nominal wing
of each species through the UVLM beside the strip theory at ``fidelity.operating_points``
(``results/fidelity/{species}/operating_points.nc``, :mod:`ipmc.stages.fidelity_points`).

Every number is a cell read from its file (the ratio and the differences are variables of the
file); each row names its operating point, and a row where the strip model separates says that
the UVLM number there is an attached-flow bound, not a correction.
"""

from __future__ import annotations

import numpy as np

from ipmc.report import figures as F
from ipmc.report import reader as R
from ipmc.report.blocks import Paragraph, Table, fmt, text, value_cell
from ipmc.report.facts import point_label
from ipmc.study.formats.fidelity import ATTACHED_ROUNDING, STRIP_METHOD

__all__ = ["COLUMNS", "HEADER", "attached_points", "blocks", "valid_points"]

BOUND = "separated: the UVLM value is an attached-flow bound"
"""The flow column of a row where the strip model separates."""

COLUMNS = (
    ("uvlm_flapping_angle", "deg", "flapping angle [deg]"),
    ("strip_attached_fraction", "1", "strip attached fraction"),
    ("strip_lift", "gf", "lift, strip [gf]"),
    ("uvlm_lift", "gf", "lift, UVLM [gf]"),
    ("lift_ratio", "1", "lift UVLM / strip"),
    ("strip_thrust", "mN", "thrust, strip [mN]"),
    ("uvlm_thrust", "mN", "thrust, UVLM [mN]"),
    ("discrepancy_thrust", "mN", "thrust UVLM − strip [mN]"),
    ("strip_net_lift_pair", "gf", "net lift of a pair, strip [gf]"),
    ("uvlm_net_lift_pair", "gf", "net lift of a pair, UVLM [gf]"),
    ("strip_power", "mW", "power, strip [mW]"),
    ("uvlm_power", "mW", "power, UVLM [mW]"),
)
"""The variables of a row (file variable, display unit, header)."""

HEADER = ["species", "speed [m/s]", "voltage [V]", "pitch [deg]",
          *(h for _, _, h in COLUMNS), "flow"]  # fmt: skip


def attached_points(ds, attached_min: float) -> np.ndarray:
    """Where the strip model is attached flow in a file with the fidelity cube's layout (the
    cube or the operating points): attached fraction at least ``attached_min``."""
    return ds["strip_attached_fraction"].values >= attached_min - ATTACHED_ROUNDING


def valid_points(ds) -> np.ndarray:
    """Where both fidelities have valid outputs in a file with the fidelity cube's layout."""
    return (ds["uvlm_invalid_reason"].values == 0) & (ds["strip_invalid_reason"].values == 0)


def blocks(study: R.Study, attached_min: float) -> list:
    """The table of the operating points and a paragraph of what it shows (empty without
    files)."""
    keyed = study.keyed("fidelity_points")
    if not keyed:
        return []
    rows, facts = [], []
    for name, key in keyed.items():
        ds = study.datasets[key]
        attached, valid = attached_points(ds, attached_min), valid_points(ds)
        for i in range(ds.sizes["point"]):
            rows.append(_row(study, key, name, i, bool(valid[i]), bool(attached[i])))
        facts.append((name, ds, valid & attached, valid & ~attached))
    first = study.datasets[next(iter(keyed.values()))]
    kinematics = str(first.attrs.get("kinematics", "?"))
    method = STRIP_METHOD.get(kinematics, "?")
    return [
        Table(
            "fidelity-operating-points",
            f"The species' own operating points at UVLM fidelity: the nominal wing of each "
            f"species (its geometry, the nominal material and aerodynamics) through the UVLM "
            f"({kinematics} kinematics, the stage's discretisation) beside the strip theory it "
            f"stands beside ({method}), both with the strip model's friction; thrust < 0 is "
            f"drag. Attached flow: strip attached fraction at least {fmt(attached_min)}; "
            f"elsewhere the UVLM value is an attached-flow bound, not a correction.",
            HEADER,
            rows,
        ),
        Paragraph(_summary(facts)),
    ]


def _row(study: R.Study, key: str, name: str, i: int, valid: bool, attached: bool) -> list:
    ds = study.datasets[key]
    row = [text(F.species_label(name))]
    for var in ("speed", "voltage", "pitch"):
        row.append(value_cell(study, key, var, {"point": i}))
    for var, unit, _ in COLUMNS:
        row.append(value_cell(study, key, var, {"point": i}, to=None if unit == "1" else unit))
    if not valid:
        message = str(ds["uvlm_message"].values[i]) or "strip theory invalid"
        row.append(text(f"invalid: {message}"))
    else:
        row.append(text("attached" if attached else BOUND))
    return row


def _summary(facts: list[tuple[str, object, np.ndarray, np.ndarray]]) -> str:
    """The lift ratio's range in attached flow per species, and where the strip separates."""
    parts, bounds = [], []
    for name, ds, attached, separated in facts:
        label = F.species_label(name)
        ratio = ds["lift_ratio"].values
        if attached.any():
            lo, hi = float(np.min(ratio[attached])), float(np.max(ratio[attached]))
            span = fmt(lo) if fmt(lo) == fmt(hi) else f"{fmt(lo)}-{fmt(hi)}"
            parts.append(f"{label} {span} ({_where(ds, attached)})")
        if separated.any():
            bounds.append(f"{label} at {_where(ds, separated)}")
    out = []
    if parts:
        out.append(
            "UVLM lift over strip-theory lift at the species' operating points in attached "
            "flow: " + "; ".join(parts) + "."
        )
    if bounds:
        out.append(
            "The strip model separates at "
            + "; ".join(bounds)
            + ": there the UVLM value is an attached-flow bound, not a correction, and the "
            "ratio mixes fidelity with the stall model."
        )
    return " ".join(out) or "No valid operating point."


def _where(ds, mask: np.ndarray) -> str:
    return " and ".join(
        point_label(voltage=v, pitch=p, speed=u)
        for v, p, u in zip(
            ds["voltage"].values[mask],
            ds["pitch"].values[mask],
            ds["speed"].values[mask],
            strict=True,
        )
    )
