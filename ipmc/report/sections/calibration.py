"""Section "Calibration": best-fit parameters with their standard errors, the residual of every
target, and the consistency verdict of one material for the three species.

Reads what :func:`ipmc.stages.calibration.run_calibration` writes: ``per_species.json``
(``PER_SPECIES_KEY``: ``{species: result}``) and ``joint.json`` (``JOINT_KEY``: the joint result
with ``by_group`` and ``verdict``); a result of :func:`ipmc.analysis.calibration.calibrate` has
``parameters[name] = {value, se, se_status, at_bound, ...}`` and ``targets[name] = {reported,
model, ratio, residual, ...}``.
"""

from __future__ import annotations

from collections.abc import Mapping

from ipmc.report import figures as F
from ipmc.report import reader as R
from ipmc.report.blocks import Figure, Paragraph, Section, Table, fmt, json_cell, text
from ipmc.report.units import canonical_unit
from ipmc.study.experiments import PARAMETERS
from ipmc.study.formats.calibration import JOINT_KEY, PER_SPECIES_KEY

JOINT = "joint"
"""The label of the joint fit in the tables."""

TARGET_UNITS = {
    "wing_mass": ("kg", "mg"),
    "tip_deflection": ("m", "mm"),
    "frequency": ("Hz", "Hz"),
    "flapping_angle": ("rad", "deg"),
    "pitch_of_max_lift": ("rad", "deg"),
    "max_lift": ("N", "mN"),
    "speed_of_max_lift": ("m/s", "m/s"),
    "thrust_at_max_lift": ("N", "mN"),
    "net_lift_pair": ("N", "mN"),
}
"""Each calibration target (:data:`ipmc.analysis.calibration.seed_fit.SEED_TARGETS`): the SI
unit of its reported and model values in the files (the outputs of
:func:`~ipmc.analysis.calibration.seed_fit.seed_model`) and the unit the table shows them in
(forces in mN, angles in deg, as the whole report)."""


def build(study: R.Study, sec: Section) -> None:
    fits = _fits(study)
    if not fits:
        sec.note = R.left_out(study, ["calibration"])
        return
    prow, rrow, resid = [], [], {}
    for key, label, pre, res in fits:
        shown = "joint (all species)" if label == JOINT else F.species_label(label)
        prow += _parameter_rows(study, key, shown, pre, res)
        rows, joint_resid = _residual_rows(study, key, shown, label, pre, res)
        rrow += rows
        if label == JOINT:
            resid = joint_resid
    joint = study.doc("calibration_joint")
    if joint is not None:
        sec.blocks.append(Paragraph(verdict_text(joint[JOINT_KEY].get("verdict") or {})))
    sec.blocks.append(
        Table(
            "calibration-parameters",
            "Best-fit parameters and their standard errors (delta method for log-scaled "
            "parameters; 'underdetermined' when there are no more targets than parameters).",
            ["fit", "parameter", "value", "standard error", "unit", "at a bound"],
            prow,
        )
    )
    sec.blocks.append(
        Table(
            "calibration-residuals",
            "Residual per target: the seed's reported value and the calibrated model's in the "
            "unit of the row, their ratio and the weighted residual (dimensionless: log or "
            "relative, see ipmc.analysis.calibration).",
            ["fit", "species", "target", "unit", "reported", "model", "ratio", "residual [-]"],
            rrow,
        )
    )
    if resid:
        sec.blocks.append(
            Figure(
                "fig-residuals",
                "Weighted residuals of the joint calibration per target and species.",
                F.encode(F.residual_bars(resid, xlabel="weighted residual [-]")),
            )
        )


def _fits(study: R.Study) -> list[tuple[str, str, list, Mapping]]:
    """(file key, label, JSON path prefix, result) of every fit in the files."""
    fits = []
    per = study.doc("calibration_per_species")
    if per is not None:
        for name, res in per[PER_SPECIES_KEY].items():
            fits.append(("calibration_per_species", name, [PER_SPECIES_KEY, name], res))
    joint = study.doc("calibration_joint")
    if joint is not None:
        fits.append(("calibration_joint", JOINT, [JOINT_KEY], joint[JOINT_KEY]))
    return fits


def _parameter_rows(study: R.Study, key: str, shown: str, pre: list, res: Mapping) -> list:
    rows = []
    for pname, p in (res.get("parameters") or {}).items():
        unit = canonical_unit(PARAMETERS[pname].units) if pname in PARAMETERS else ""
        base = [*pre, "parameters", pname]
        se = p.get("se")
        rows.append(
            [
                text(shown),
                text(pname),
                json_cell(study, key, [*base, "value"], unit=unit),
                json_cell(study, key, [*base, "se"], unit=unit)
                if isinstance(se, int | float)
                else text(p.get("se_status", "–")),
                text(unit),
                text("yes" if p.get("at_bound") else "no"),
            ]
        )
    return rows


def _residual_rows(study, key, shown, label, pre, res) -> tuple[list, dict]:
    groups = res.get("by_group")
    if isinstance(groups, Mapping):
        items = [(g, [*pre, "by_group", g], t) for g, t in groups.items()]
    else:
        items = [(label, [*pre, "targets"], res.get("targets") or {})]
    rows, resid = [], {}
    for group, tpath, targets in items:
        for tname, t in targets.items():
            si, unit = TARGET_UNITS.get(tname, ("", ""))
            row = [text(shown), text(F.species_label(group)), text(tname), text(unit or "–")]
            for item in ("reported", "model", "ratio", "residual"):
                ok = isinstance(t.get(item), int | float)
                kind = {"unit": si, "to": unit} if item in ("reported", "model") and si else {}
                row.append(
                    json_cell(study, key, [*tpath, tname, item], **kind) if ok else text(None)
                )
            rows.append(row)
            if isinstance(t.get("residual"), int | float):
                resid.setdefault(group, {})[tname] = float(t["residual"])
    return rows, resid


def verdict_text(verdict: Mapping) -> str:
    """The verdict of :func:`ipmc.analysis.calibration.consistency_verdict` in words."""
    cons = verdict.get("consistent_within_10pct")
    head = {True: "Consistent", False: "Not consistent"}.get(cons, "Verdict")
    extra = ""
    if isinstance(verdict.get("max_factor_off"), int | float):
        extra = (
            " One set of parameters misses the worst species "
            f"({F.species_label(str(verdict.get('worst_group')))}) by a factor "
            f"{fmt(verdict['max_factor_off'])}."
        )
    summary = verdict.get("summary") or ""
    return f"{head} (the seed's numbers under one set of parameters, within 10 %): {summary}{extra}"
