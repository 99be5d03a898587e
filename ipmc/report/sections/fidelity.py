"""Section "Fidelity": the strip theory against the unsteady vortex-lattice method (UVLM,
PteraSoftware) at the fidelity stage's design points, and the audit of the multi-fidelity
surrogates ``UVLM = rho f_strip + beta + delta``.

Reads the stage's cube ``results/fidelity/{species}.nc`` (:func:`ipmc.stages.fidelity.
fidelity_cube`: both fidelities side by side, the strip model's attached fraction) and the JSON
that :func:`ipmc.analysis.fidelity.save` writes beside each surrogate (the audit of
:func:`ipmc.stages.fidelity_fit.fit_target` under ``audit``, the species under ``meta``); the
UVLM-level Sobol indices beside the strip theory's are :mod:`ipmc.report.sections.
fidelity_indices`.

The UVLM is attached potential flow: where the strip model separates (attached fraction below
the stage's ``attached_min``) its value is an attached-flow bound, not a correction; those
points are drawn open, counted apart, and left out of the fits and audits.
"""

from __future__ import annotations

import json
from collections.abc import Mapping

from ipmc.analysis.surrogate import AUDIT_KEY, COVERAGE_LEVELS
from ipmc.report import facts
from ipmc.report import figures as F
from ipmc.report import reader as R
from ipmc.report.blocks import Figure, Paragraph, Section, Table, fmt, json_cell, text
from ipmc.report.sections import fidelity_indices, fidelity_points, fidelity_thrust
from ipmc.report.sections.fidelity_points import attached_points, valid_points
from ipmc.report.sections.surrogate import flag_text
from ipmc.report.units import convert, display_unit
from ipmc.study.formats.fidelity import TARGETS, UVLM_OUTPUTS

PREDICTORS = {
    "multi_fidelity": "multi-fidelity",
    "low_fidelity": "strip alone",
    "high_fidelity_gp": "UVLM-only GP",
}
"""The audit's predictors (keys of :func:`ipmc.analysis.fidelity.audit`) and their labels."""

BOUND_NOTE = "the UVLM value is an attached-flow bound, not a correction"
"""What a separated point's UVLM value is (said wherever separated points are shown)."""

DEFAULT_ATTACHED_MIN = 1.0

DISPLAY_UNITS = {"lift": "mN", "thrust": "mN", "power": "mW"}
"""Targets of the discrepancy figure and their display units (net lift is twice the lift's)."""

CONDITION_LABELS = {"speed": ("flight speed", "m/s"), "voltage": ("voltage", "V")}
"""Design inputs the discrepancy is drawn against, with their axis labels."""

HEADER_BIAS = ["species", "target", "attached train points", "rho", "± s.e.", "beta", "± s.e.",
               "units of beta", "strip theory's scale bias"]  # fmt: skip


def _header_audit() -> list[str]:
    level = fmt(100 * 0.9, 2)
    return [
        "species",
        "target",
        "test points (attached)",
        "units",
        *(f"RMSE {label}" for label in PREDICTORS.values()),
        f"coverage {level} % multi-fidelity",
        f"coverage {level} % UVLM-only GP",
        "separated test points: RMSE multi-fidelity / strip",
        "flags",
    ]


def build(study: R.Study, sec: Section) -> None:
    sec.note = R.left_out(study, ["fidelity"])
    if sec.note:
        return
    keyed = study.keyed("fidelity")
    cubes = {name: key for name, key in keyed.items() if "/" not in name}
    audits = {name: key for name, key in keyed.items() if "/" in name}
    attached_min = _attached_min(study, audits)
    sec.blocks.append(Paragraph(_intro(study, cubes, attached_min)))
    parity = _parity(study, cubes, attached_min)
    if parity:
        sec.blocks.append(
            Figure(
                "fig-fidelity-parity",
                "Strip theory against the UVLM at every valid design point (training and test), "
                "one row per species, one column per target; open markers: the strip model "
                f"separates there ({BOUND_NOTE}).",
                F.encode(F.fidelity_parity(parity)),
            )
        )
    discrepancy = _discrepancy(study, cubes, attached_min)
    if discrepancy:
        sec.blocks.append(
            Figure(
                "fig-fidelity-discrepancy",
                "The strip theory's error over flight speed and voltage: UVLM minus strip "
                "theory at every valid design point (training and test), per target (net lift "
                "of a pair is twice the lift's: the wing mass cancels); the other inputs vary "
                "over the design box, so each column is a projection, not a slice. Filled: "
                f"attached flow; open: the strip model separates ({BOUND_NOTE}).",
                F.encode(F.fidelity_discrepancy(discrepancy, DISPLAY_UNITS, CONDITION_LABELS)),
            )
        )
    if audits:
        sec.blocks.append(
            Table(
                "fidelity-bias",
                "The strip theory's measured bias: UVLM ≈ rho × strip + beta + delta, rho and "
                "beta by generalised least squares on the attached training points, with their "
                "standard errors.",
                HEADER_BIAS,
                [_bias_row(study, key, name) for name, key in audits.items()],
            )
        )
        sec.blocks.append(
            Table(
                "fidelity-audit",
                "Held-out UVLM points (attached flow): RMSE of the multi-fidelity surrogate, of "
                "the strip theory alone and of a GP fitted to the UVLM training points alone, "
                "and the empirical coverage of the central 90 % predictive intervals (the strip "
                f"theory has none); separated test points scored apart ({BOUND_NOTE}); flags "
                "raised by the audit (90 % coverage outside its range, an RMSE above the strip "
                "theory's or the UVLM-only GP's).",
                _header_audit(),
                [_audit_row(study, key, name) for name, key in audits.items()],
            )
        )
        sec.blocks.append(Paragraph(_verdicts(study, audits)))
    sec.blocks.extend(fidelity_thrust.blocks(study, cubes, audits, attached_min))
    sec.blocks.extend(fidelity_points.blocks(study, attached_min))
    sec.blocks.extend(fidelity_indices.blocks(study))


def _attached_min(study: R.Study, audits: Mapping[str, str]) -> float:
    for key in audits.values():
        value = (study.documents[key].get(AUDIT_KEY) or {}).get("attached_min")
        if isinstance(value, int | float):
            return float(value)
    return float((study.config.get("fidelity") or {}).get("attached_min", DEFAULT_ATTACHED_MIN))


def _intro(study: R.Study, cubes: Mapping[str, str], attached_min: float) -> str:
    if not cubes:
        return "No fidelity cube was produced by this run."
    parts = []
    for name, key in cubes.items():
        cube = study.datasets[key]
        valid, attached = valid_points(cube), attached_points(cube, attached_min)
        n_sep = int((valid & ~attached).sum())
        parts.append(
            f"{F.species_label(name)}: {cube.sizes['point']} points, {int(valid.sum())} valid, "
            f"{n_sep} with separated strip flow"
        )
    cube = study.datasets[next(iter(cubes.values()))]
    settings = json.loads(str(cube.attrs.get("uvlm_settings", "{}")))
    uvlm = ", ".join(f"{k} {v}" for k, v in settings.items() if k != "kinematics")
    return (
        f"The UVLM (PteraSoftware; {settings.get('kinematics', '?')} kinematics beside the "
        f"strip method {cube.attrs.get('strip_method', '?')}; {uvlm}) at the fidelity stage's "
        f"design points. {'; '.join(parts)}. A point counts as attached flow where the strip "
        f"model's attached fraction is at least {fmt(attached_min)}; the fits and audits use "
        f"those points only. The UVLM is attached potential flow with no stall: where the strip "
        f"model separates, {BOUND_NOTE}."
    )


def _parity(study: R.Study, cubes: Mapping[str, str], attached_min: float) -> dict:
    out = {}
    for name, key in cubes.items():
        cube = study.datasets[key]
        valid, attached = valid_points(cube), attached_points(cube, attached_min)
        for target in TARGETS:
            if f"uvlm_{target}" not in cube or f"strip_{target}" not in cube:
                continue
            unit = UVLM_OUTPUTS[target][0]
            shown = display_unit(unit)
            out[(name, target)] = (
                convert(cube[f"uvlm_{target}"].values[valid], unit, shown),
                convert(cube[f"strip_{target}"].values[valid], unit, shown),
                attached[valid],
                shown,
            )
    return out


def _discrepancy(study: R.Study, cubes: Mapping[str, str], attached_min: float) -> dict:
    """``{(target, condition): {species: (x, UVLM - strip, attached)}}`` at the valid points."""
    out: dict = {}
    for name, key in cubes.items():
        cube = study.datasets[key]
        valid, attached = valid_points(cube), attached_points(cube, attached_min)
        for target, unit in DISPLAY_UNITS.items():
            if f"uvlm_{target}" not in cube or f"strip_{target}" not in cube:
                continue
            d = cube[f"uvlm_{target}"].values - cube[f"strip_{target}"].values
            d = convert(d[valid], cube[f"uvlm_{target}"].attrs.get("units"), unit)
            for condition in CONDITION_LABELS:
                if condition in cube and cube[condition].dims == ("point",):
                    x = cube[condition].values[valid]
                    out.setdefault((target, condition), {})[name] = (x, d, attached[valid])
    return out


def _bias_row(study: R.Study, key: str, label: str) -> list:
    name, target = label.split("/", 1)
    audit = study.documents[key].get(AUDIT_KEY) or {}
    bias = audit.get("bias") or {}
    unit = bias.get("target_units") or audit.get("target_units", "")
    row = [text(F.species_label(name)), text(target), text(audit.get("n_train"))]
    for k, u, sig in (("rho", "1", 3), ("rho_se", "1", 2), ("beta", unit, 3), ("beta_se", unit, 2)):
        ok = isinstance(bias.get(k), int | float)
        cell = json_cell(study, key, [AUDIT_KEY, "bias", k], unit=u, sig=sig)
        row.append(cell if ok else text(None))
    row.append(text(display_unit(unit)))
    phrase = facts.scale_bias_phrase(
        bias.get("rho"), bias.get("rho_se"), model="strip theory", reference="UVLM"
    )
    row.append(text(phrase))
    return row


def _audit_row(study: R.Study, key: str, label: str) -> list:
    name, target = label.split("/", 1)
    audit = study.documents[key].get(AUDIT_KEY) or {}
    unit = audit.get("target_units", "")
    shown = display_unit(unit)
    row = [text(F.species_label(name)), text(target), text(audit.get("n_test")), text(shown)]
    for k in PREDICTORS:
        ok = isinstance((audit.get(k) or {}).get("rmse"), int | float)
        row.append(json_cell(study, key, [AUDIT_KEY, k, "rmse"], unit=unit) if ok else text(None))
    level = str(0.9) if 0.9 in COVERAGE_LEVELS else str(COVERAGE_LEVELS[-1])
    for k in ("multi_fidelity", "high_fidelity_gp"):
        ok = level in ((audit.get(k) or {}).get("coverage") or {})
        path = [AUDIT_KEY, k, "coverage", level]
        row.append(json_cell(study, key, path, sig=2) if ok else text(None))
    sep = ((audit.get("separated") or {}).get("test")) or {}
    if sep.get("n"):
        mf = (sep.get("multi_fidelity") or {}).get("rmse")
        low = (sep.get("low_fidelity") or {}).get("rmse")
        mf, low = (None if v is None else float(convert(v, unit, shown)) for v in (mf, low))
        points = facts.plural(sep["n"], "point")
        row.append(text(f"{points}: {fmt(mf)} / {fmt(low)} {shown} (bound only)"))
    else:
        row.append(text("none"))
    cov90 = ((audit.get("multi_fidelity") or {}).get("coverage") or {}).get("0.9")
    row.append(text(flag_text(audit.get("flags"), None, coverage=cov90)))
    return row


def _verdicts(study: R.Study, audits: Mapping[str, str]) -> str:
    """Which predictor has the smallest held-out RMSE per species and target (ties said)."""
    out = []
    for label, key in audits.items():
        name, target = label.split("/", 1)
        audit = study.documents[key].get(AUDIT_KEY) or {}
        rmse = {PREDICTORS[k]: (audit.get(k) or {}).get("rmse") for k in PREDICTORS}
        ranking = facts.rank(rmse, largest=False)
        if ranking is None:
            continue
        best = facts.join(ranking.leaders)
        verb = "tie for" if len(ranking.leaders) > 1 else "has"
        out.append(f"{F.species_label(name)}, {target}: {best} {verb} the smallest RMSE")
    if not out:
        return "No held-out UVLM point was scored."
    return "Held-out RMSE, best predictor: " + "; ".join(out) + "."
