"""The summary's answer on designs: what flies, at which fidelity, and the best design.

:func:`design_facts` reads the design section's files (``front.nc`` of the design search,
``uvlm.nc`` of its UVLM recheck) into :class:`DesignFacts`; :func:`design_sentence` says them
in words. That function is the one place the summary states the design answer: a UVLM-level
design answer (a search that verifies its designs with the UVLM) fills it by adding its
facts to :class:`DesignFacts` and its words here, and the summary follows.

The words go through :mod:`ipmc.report.facts`: a best design at a bound of the box or at the
validity limit is not an optimum (:func:`~ipmc.report.facts.bound_phrase`,
:func:`~ipmc.report.facts.validity_phrase`), a thrust < 0 is drag, a probability has its
interval (:func:`~ipmc.report.facts.robustness_phrase`). Every number of the design search is
the strip model's with the wing's motion in air (the two-way coupling, model.md sec. 3.8),
and the sentence says so; only a UVLM recheck turns "strip screening" into "UVLM-verified".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import xarray as xr

from ipmc.report import facts
from ipmc.report import reader as R
from ipmc.report.blocks import fmt
from ipmc.report.units import convert

__all__ = ["DesignFacts", "design_facts", "design_sentence"]

V, A, U = R.DESIGN_VAR, R.DESIGN_ATTR, R.DESIGN_UVLM_VAR
MAIN = R.DESIGN_FRONTS[0]

MOTION = "with the wing's motion in air, two-way coupled to its loads"
"""How the motion of every number of the design search is computed (model.md sec. 3.8)."""


@dataclass(frozen=True)
class Best:
    """The self-propelled front's most-net-lift design: its strip-model numbers and limits."""

    net_lift_gf: float
    power_mw: float
    where: str
    limits: str  # "" inside the box and the validity limit, else why it is no optimum
    robustness: str | None = None  # facts.robustness_phrase of the design, when computed
    uvlm_net_lift_gf: float | None = None  # the UVLM recheck's net lift of the pair
    uvlm_thrust_mn: float | None = None


@dataclass(frozen=True)
class DesignFacts:
    """What the design search found, at which fidelity.

    ``n_points`` designs evaluated by the strip model; ``n_self_propelled`` on its
    self-propelled front (thrust >= 0, net lift > 0, within validity), ``n_towed`` on the towed
    one; ``uvlm_checked`` the picks the UVLM rechecked and, of those, ``uvlm_self_propelled``
    (UVLM thrust >= 0) and ``uvlm_lifting`` (UVLM net lift > 0) by pick name.
    """

    n_points: int
    n_self_propelled: int
    n_towed: int
    best: Best | None = None
    uvlm_checked: tuple[str, ...] = ()
    uvlm_self_propelled: tuple[str, ...] = ()
    uvlm_lifting: tuple[str, ...] = ()
    uvlm_run: bool = False


def _labels(ds: xr.Dataset, var: str) -> list[str]:
    return [v.decode() if isinstance(v, bytes) else str(v) for v in ds[var].values.tolist()]


def _value(ds: xr.Dataset, name: str, row: int, to: str | None = None) -> float:
    da = ds[V[name]]
    return float(convert(da.values[row], da.attrs.get("units", ""), to))


def _best_row(ds: xr.Dataset) -> int | None:
    fronts, picks = _labels(ds, V["front_name"]), _labels(ds, V["pick_name"])
    if MAIN not in fronts or "most_net_lift" not in picks:
        return None
    row = int(ds[V["pick_design"]].values[fronts.index(MAIN), picks.index("most_net_lift")])
    return row if row >= 0 else None


def _limits(ds: xr.Dataset, row: int) -> str:
    names = _labels(ds, V["variable_name"])
    at = dict(zip(names, ds[V["at_bound"]].values[row].tolist(), strict=True))
    limit = float(ds.attrs[A["max_flapping_angle_deg"]])
    parts = [
        facts.bound_phrase(at),
        facts.validity_phrase(bool(ds[V["at_validity_limit"]].values[row]), limit),
    ]
    return "; ".join(p for p in parts if p)


def _where(ds: xr.Dataset, row: int) -> str:
    geometry = ", ".join(
        f"{name} {fmt(_value(ds, name, row, unit))} {unit}"
        for name, unit in (("length", "mm"), ("width", "mm"), ("thickness", "µm"))
    )
    point = facts.point_label(
        voltage=_value(ds, "voltage", row),
        pitch=_value(ds, "pitch", row, "deg"),
        speed=_value(ds, "speed", row),
    )
    return f"{geometry}; {point}"


def _robustness(ds: xr.Dataset, row: int) -> str | None:
    p = _value(ds, "p_success", row)
    if not math.isfinite(p):
        return None
    return facts.robustness_phrase(
        "success",
        p,
        _value(ds, "p_success_lower", row),
        _value(ds, "p_success_upper", row),
        conf_level=float(ds.attrs[A["robustness_conf_level"]]),
        method=str(ds.attrs[A["robustness_interval"]]),
    )


def _uvlm(recheck: xr.Dataset | None, row: int | None) -> dict:
    """The recheck's picks (name -> index along ``pick``) and the best design's UVLM values."""
    if recheck is None or not recheck.sizes.get("pick", 0):
        return {"run": False}
    names = _labels(recheck, U["pick_name"])
    index = recheck[U["design_index"]].values
    picks = {n: i for i, n in enumerate(names) if index[i] >= 0}
    thrust, net = recheck[U["uvlm_thrust"]].values, recheck[U["uvlm_net_lift_pair"]].values
    out = {
        "run": True,
        "checked": tuple(picks),
        "self_propelled": tuple(n for n, i in picks.items() if thrust[i] >= 0),
        "lifting": tuple(n for n, i in picks.items() if net[i] > 0),
    }
    best = picks.get("most_net_lift")
    if best is not None and row is not None and int(index[best]) == row:

        def shown(var, to):
            da = recheck[U[var]]
            return float(convert(da.values[best], da.attrs.get("units", ""), to))

        out["best"] = (shown("uvlm_net_lift_pair", "gf"), shown("uvlm_thrust", "mN"))
    return out


def design_facts(study: R.Study) -> DesignFacts | None:
    """The design answer of the study's files, or None without ``front.nc``."""
    ds = study.ds(R.DESIGN)
    if ds is None:
        return None
    row = _best_row(ds)
    uvlm = _uvlm(study.ds(R.DESIGN_UVLM), row)
    best = None
    if row is not None:
        at_uvlm = uvlm.get("best") or (None, None)
        best = Best(
            _value(ds, "net_lift_pair", row, "gf"),
            _value(ds, "power_pair", row, "mW"),
            _where(ds, row),
            _limits(ds, row),
            _robustness(ds, row),
            *at_uvlm,
        )
    return DesignFacts(
        n_points=int(ds.attrs[A["n_points"]]),
        n_self_propelled=int(ds.attrs[A["n_designs_self_propelled"]]),
        n_towed=int(ds.attrs[A["n_designs_towed"]]),
        best=best,
        uvlm_checked=uvlm.get("checked", ()),
        uvlm_self_propelled=uvlm.get("self_propelled", ()),
        uvlm_lifting=uvlm.get("lifting", ()),
        uvlm_run=bool(uvlm["run"]),
    )


def _fidelity_clause(f: DesignFacts) -> str:
    """Strip screening or UVLM-verified: what the UVLM recheck says of the front's picks."""
    if not f.uvlm_run:
        return "strip screening only: no UVLM recheck was run, so none is UVLM-verified"
    n = facts.plural(len(f.uvlm_checked), "pick")
    if not f.uvlm_self_propelled:
        return (
            f"the UVLM rechecked {n} of its front and finds drag at every one: none is "
            "UVLM-verified"
        )
    ok = [p for p in f.uvlm_self_propelled if p in f.uvlm_lifting]
    names = facts.join([p.replace("_", " ") for p in ok]) or "none"
    return (
        f"the UVLM rechecked {n} of its front: self-propelled and lifting by the UVLM too "
        f"(UVLM-verified): {names}"
    )


def design_sentence(f: DesignFacts | None) -> str:
    """The summary's design answer in at most two sentences: what flies at which fidelity, and
    the best design with its limits, its UVLM recheck and its robustness."""
    if f is None:
        return "No design search was run: the summary speaks of the seed's species only."
    head = f"Of {f.n_points:,} designs screened by the strip model {MOTION}, "
    if f.n_self_propelled == 0 or f.best is None:
        return (
            head + "none is self-propelled (thrust ≥ 0) and lifts its weight within the model's "
            f"validity; {facts.plural(f.n_towed, 'design')} lift with drag (towed, not "
            "self-propelled): nothing of the box flies on its own thrust."
        )
    out = (
        head + f"{facts.plural(f.n_self_propelled, 'design')} on the self-propelled front fly "
        f"(thrust ≥ 0, net lift > 0) by strip screening; {_fidelity_clause(f)}."
    )
    b = f.best
    limits = (
        f", {b.limits}; it is the best design inside the box, not an optimum" if b.limits else ""
    )
    out += (
        f" The best by strip screening: a pair with {fmt(b.net_lift_gf)} gf of net lift for "
        f"{fmt(b.power_mw)} mW ({b.where}){limits}"
    )
    if b.uvlm_net_lift_gf is not None and b.uvlm_thrust_mn is not None:
        thrust = facts.thrust_phrase(b.uvlm_thrust_mn, shown=f"{fmt(b.uvlm_thrust_mn)} mN")
        out += f"; by the UVLM its net lift is {fmt(b.uvlm_net_lift_gf)} gf and its {thrust}"
    if b.robustness:
        out += f"; under the uncertain inputs it is {b.robustness}"
    return out + "."
