"""The UVLM-level half of "Beyond the three species", and the design answer of the summary.

Reads front.nc's variables of the multi-fidelity search
(:data:`ipmc.study.formats.design_search.VERIFIED_NAMES`, written by
:func:`ipmc.stages.design_mf_audit.run_design_front_verified`): the verified front (dim
``verified``: direct UVLM values and the surrogate's 90 % bounds without the run), the closest
design when nothing flies, the held-out audit (dim ``target``) and the UVLM runs per round.
The answer sentence is :func:`ipmc.report.facts.design_answer_phrase`: a design is said to fly
only on its direct UVLM run.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ipmc.report import facts
from ipmc.report import figures as F
from ipmc.report import reader as R
from ipmc.report.blocks import Figure, Paragraph, Table, fmt, text, value_cell
from ipmc.report.units import convert

__all__ = ["answer_text", "verified_blocks"]

FRONT_COLUMNS = (
    ("verified_length", "mm", "length"),
    ("verified_width", "mm", "width"),
    ("verified_thickness", "µm", "thickness"),
    ("verified_voltage", "V", "voltage"),
    ("verified_pitch", "deg", "pitch"),
    ("verified_speed", "m/s", "speed"),
    ("net_lift_pair_uvlm", "gf", "net lift, UVLM"),
    ("net_lift_pair_mf_lower", "gf", "90 % lower"),
    ("net_lift_pair_mf_upper", "gf", "90 % upper"),
    ("power_pair_uvlm", "mW", "power, UVLM"),
    ("power_pair_mf_lower", "mW", "90 % lower"),
    ("power_pair_mf_upper", "mW", "90 % upper"),
    ("thrust_uvlm", "mN", "thrust, UVLM"),
    ("thrust_mf_lower", "mN", "90 % lower"),
    ("thrust_mf_upper", "mN", "90 % upper"),
)
"""Columns of the verified front's table: (front.nc variable, display unit, header)."""

AUDIT_COLUMNS = (
    ("audit_coverage_90", None, "90 % coverage"),
    ("audit_coverage_90_uncalibrated", None, "uncalibrated"),
    ("audit_coverage_90_uvlm_gp", None, "UVLM-only GP"),
    ("audit_rmse_mf", None, "RMSE multi-fidelity"),
    ("audit_rmse_strip", None, "RMSE strip alone"),
    ("audit_rmse_uvlm_gp", None, "RMSE UVLM-only GP"),
)

N = R.DESIGN_VERIFIED_VAR


def _ran(ds: xr.Dataset | None) -> bool:
    return ds is not None and int(ds.attrs.get("mf_ran", 0)) == 1 and N["thrust_uvlm"] in ds


def _value(ds, name, index=None, to=None) -> float:
    da = ds[N[name]]
    v = da.values if index is None else da.values[index]
    return float(convert(v, da.attrs.get("units", ""), to))


def _closest(ds: xr.Dataset) -> tuple[dict | None, str]:
    if not math.isfinite(float(ds[N["closest_thrust_uvlm"]].values)):
        return None, ""
    where = (
        f"{fmt(_value(ds, 'closest_length', to='mm'))} mm x "
        f"{fmt(_value(ds, 'closest_width', to='mm'))} mm x "
        f"{fmt(_value(ds, 'closest_thickness', to='µm'))} µm at "
        f"{fmt(_value(ds, 'closest_voltage'))} V, {fmt(_value(ds, 'closest_pitch'))} deg, "
        f"{fmt(_value(ds, 'closest_speed'))} m/s"
    )
    return {
        "thrust": _value(ds, "closest_thrust_uvlm", to="mN"),
        "net_lift": _value(ds, "closest_net_lift_pair_uvlm", to="gf"),
        "power": _value(ds, "closest_power_pair_uvlm", to="mW"),
    }, where


def answer_text(ds: xr.Dataset | None) -> str:
    """The design answer at the highest fidelity run (one sentence, checked facts)."""
    if not _ran(ds):
        return facts.design_answer_phrase(
            ran=False, n_runs=0, limit_deg=math.nan, verified=[], closest=None, binding=""
        )
    n = ds.sizes.get("verified", 0)
    verified = [
        {
            "thrust": _value(ds, "thrust_uvlm", i, "mN"),
            "net_lift": _value(ds, "net_lift_pair_uvlm", i, "gf"),
            "power": _value(ds, "power_pair_uvlm", i, "mW"),
        }
        for i in range(n)
    ]
    closest, where = _closest(ds) if not n else (None, "")
    return facts.design_answer_phrase(
        ran=True,
        n_runs=int(ds.attrs["n_uvlm_runs"]),
        limit_deg=float(ds.attrs["max_flapping_angle_deg"]),
        verified=verified,
        closest=closest,
        binding=str(ds.attrs.get("binding_constraint", "")),
        where=where,
    )


def _screening_text(ds: xr.Dataset) -> str:
    a = ds.attrs
    n, k = int(a.get("strip_front_checked_n", 0)), int(a.get("strip_front_refuted_n", 0))
    out = (
        "The strip-model fronts of this section are its screening, not a result: no direct "
        "UVLM run has verified them."
    )
    if n:
        out += (
            f" The UVLM refutes {k} of the {n} rechecked picks of the self-propelled strip front "
            f"(a share of {fmt(k / n)}: thrust < 0 or net lift <= 0 in the direct run)."
        )
    return out


def _domain_text(ds: xr.Dataset) -> str:
    a = ds.attrs
    if "candidate_n_drawn" not in a:
        return ""
    return (
        f"The search's domain is constrained to attached strip flow (the UVLM has no stall), a "
        f"converged coupled solve and the strip theory's validity domain: of the "
        f"{int(a['candidate_n_drawn'])} space-filling candidates, "
        f"{int(a['candidate_n_separated'])} separate, {int(a['candidate_n_not_converged'])} do "
        f"not converge, {int(a['candidate_n_strip_invalid'])} lie outside the validity domain"
        f"{_large_text(a)} and {int(a['candidate_n_flapping_angle_above_limit'])} beyond the "
        "flapping-angle limit; they are left out."
    )


def _large_text(a) -> str:
    """The candidates beyond the fast large-amplitude model's reach (files of a search without
    that count say nothing)."""
    if "candidate_n_beyond_fast_model" not in a:
        return ""
    return (
        f", {int(a['candidate_n_beyond_fast_model'])} flap beyond the fast large-amplitude "
        "model's reach (no motion to fly; the designs it re-evaluated are flown by the UVLM at "
        "its motion)"
    )


def _audit_text(ds: xr.Dataset) -> str:
    cov = ds[N["audit_coverage_90"]].values
    names = [v.decode() if isinstance(v, bytes) else str(v) for v in ds[N["audit_target"]].values]
    inside = [n for n, c in zip(names, cov, strict=True) if 0.80 <= c <= 0.97]
    n_h = int(ds[N["audit_n_holdout"]].values)
    shares = ", ".join(f"{fmt(c)} ({n})" for n, c in zip(names, cov, strict=True))
    out = (
        f"The design-space surrogate (UVLM = rho strip + beta + delta over the free design "
        f"variables, attached strip flow, strip-valid designs) was audited on {n_h} held-out "
        f"space-filling UVLM runs that neither its fit nor the acquisition saw, and trained on "
        f"{int(ds[N['audit_n_train']].values)}. Its 90 % intervals (scaled by the training runs' "
        f"leave-one-out quantile) cover {shares} of them"
    )
    if len(inside) == len(names):
        return out + ": within 0.80-0.97 for every target."
    bad = [n for n in names if n not in inside]
    return (
        out + f"; outside 0.80-0.97 for {facts.join(bad)}: those intervals are not to be trusted."
    )


def _front_table(study: R.Study, ds: xr.Dataset) -> Table:
    rows = [
        [value_cell(study, R.DESIGN, N[v], {"verified": i}, to=u) for v, u, _ in FRONT_COLUMNS]
        for i in range(ds.sizes["verified"])
    ]
    return Table(
        "design-verified-front",
        "The UVLM-level self-propelled front: every design has its own direct UVLM run (thrust "
        ">= 0 and net lift > 0 in that run, flapping angle within the limit), non-dominated in "
        "net lift and power among the search's runs; beside each value the surrogate's 90 % "
        "interval without that run (its exact leave-one-out prediction).",
        [f"{h} [{u}]" for _, u, h in FRONT_COLUMNS],
        rows,
    )


def _converted(ds: xr.Dataset, name: str, to: str) -> np.ndarray:
    var = ds[N[name]]
    return np.asarray(convert(var.values, var.attrs.get("units", ""), to), dtype=float)


def _figure(ds: xr.Dataset) -> Figure:
    """The verified front (direct UVLM runs, the surrogate's 90 % intervals) over the strip
    model's self-propelled front, in the units of the strip fronts' figure."""
    V = R.DESIGN_VAR
    main = ds[V["design_front"]].values == 0  # 0: the self-propelled front (design.py)
    screening = tuple(
        np.asarray(convert(ds[V[n]].values[main], ds[V[n]].attrs.get("units", ""), u), float)
        for n, u in (("power_pair", "mW"), ("net_lift_pair", "gf"))
    )
    parts = (("", "uvlm"), ("_lower", "mf_lower"), ("_upper", "mf_upper"))
    verified = {
        f"{axis}{end}": _converted(ds, f"{name}_{part}", unit)
        for axis, name, unit in (("x", "power_pair", "mW"), ("y", "net_lift_pair", "gf"))
        for end, part in parts
    }
    closest = None
    if not ds.sizes.get("verified", 0):
        closest = (
            float(_converted(ds, "closest_power_pair_uvlm", "mW")),
            float(_converted(ds, "closest_net_lift_pair_uvlm", "gf")),
        )
    image = F.verified_front(
        screening,
        verified,
        closest,
        xlabel=("input power of the pair", "mW"),
        ylabel=("net lift of the pair", "gf"),
    )
    n = ds.sizes.get("verified", 0)
    what = (
        f"the {n} design{'s' if n != 1 else ''} of the UVLM-verified front (squares: the direct "
        "UVLM run; bars: the surrogate's 90 % interval without that run)"
        if n
        else "no verified design flies: the cross is the closest design's direct UVLM run"
    )
    return Figure(
        "fig-design-verified",
        "Net lift against input power of the pair: the strip model's self-propelled front "
        f"(circles, a screening at strip level) and {what}. The strip front's designs are "
        "not UVLM-verified; where it lies above the verified values, the strip model "
        "overstates what the wing does.",
        F.encode(image),
    )


def _audit_table(study: R.Study, ds: xr.Dataset) -> Table:
    names = [v.decode() if isinstance(v, bytes) else str(v) for v in ds[N["audit_target"]].values]
    rows = []
    for i, name in enumerate(names):
        cells = [text(name.replace("_", " "))]
        for v, _, _ in AUDIT_COLUMNS:
            cells.append(value_cell(study, R.DESIGN, N[v], {"target": i}))
        rows.append(cells)
    return Table(
        "design-mf-audit",
        "The design-space surrogate on the held-out UVLM runs (results/design/mf_audit.nc): "
        "the share inside its 90 % intervals (calibrated by leave-one-out on the training runs; "
        "uncalibrated: the GP's own; a UVLM-only GP's), and the RMSE of the multi-fidelity "
        "surrogate, of the strip model alone and of a UVLM-only GP on the same training runs "
        "in SI units (lift and thrust per wing and net lift of the pair [N], power per wing "
        "[W]).",
        ["target", *(h for _, _, h in AUDIT_COLUMNS)],
        rows,
    )


def _rounds_table(ds: xr.Dataset) -> Table:
    rows = []
    for r in range(ds.sizes.get("round", 0)):
        counts = [
            int(ds[N[f"uvlm_runs_{k}"]].values[r]) for k in ("initial", "holdout", "acquired")
        ]
        rows.append([text(str(r)), *(text(str(c)) for c in counts)])
    return Table(
        "design-mf-rounds",
        "UVLM runs of the multi-fidelity search per round: round 0 the initial space-filling "
        "training runs and the held-out ones, then the batches the acquisition chose (expected "
        "improvement of net lift at fixed power levels x P(thrust >= 0)).",
        ["round", "initial", "held out", "acquired"],
        rows,
    )


def verified_blocks(study: R.Study, ds: xr.Dataset) -> list:
    """The UVLM-level blocks of the design section: the answer, the screening's refutation,
    the verified front (or the closest design), the audit and the runs per round."""
    blocks: list = [Paragraph(answer_text(ds))]
    if not _ran(ds):
        return blocks
    blocks.append(Paragraph(_screening_text(ds)))
    if _domain_text(ds):
        blocks.append(Paragraph(_domain_text(ds)))
    blocks.append(Paragraph(_audit_text(ds)))
    if ds.sizes.get("verified", 0):
        blocks.append(_front_table(study, ds))
    blocks.append(_figure(ds))
    blocks.append(_audit_table(study, ds))
    blocks.append(_rounds_table(ds))
    return blocks
