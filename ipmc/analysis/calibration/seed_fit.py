"""The seed's reproduction targets (model.md sec. 5) and their fast vectorized evaluation.

:func:`seed_calibration` fits :data:`DEFAULT_PARAMETERS` (optionally
:data:`OPTIONAL_PARAMETERS`) to the targets of :data:`SEED_TARGETS`, whose values are read
from :data:`ipmc.seed.SEED_VALUES` and converted to SI, per species and jointly for the three
species; the model is :func:`seed_model`, the reproduction's procedure re-written for an
optimizer.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ipmc.analysis.calibration.core import (
    FitParameter,
    Model,
    Target,
    calibrate,
    calibrate_joint,
)
from ipmc.analysis.calibration.verdict import consistency_verdict
from ipmc.physics import units
from ipmc.physics.aero import AeroParams
from ipmc.physics.checks import check_choice
from ipmc.physics.material import IPMC
from ipmc.physics.structure import wing_mass
from ipmc.physics.wing import performance
from ipmc.seed import (
    DRAGONFLIES,
    NET_LIFT_HIGH_VOLTAGE,
    SEED_VALUES,
    SPECIES,
    SweepSettings,
    net_lift_at_high_voltage,
)
from ipmc.study.adapters import build_physics

__all__ = [
    "COARSE_STEPS",
    "DEFAULT_PARAMETERS",
    "DEFAULT_WEIGHTS",
    "OPTIONAL_PARAMETERS",
    "SEED_TARGETS",
    "STRUCTURE_TARGETS",
    "parameters_from_names",
    "refined_peak",
    "seed_calibration",
    "seed_model",
    "seed_targets",
]

SEED_TARGETS = {
    # name: (SeedValue.quantity, residual kind, factor seed unit -> SI)
    "wing_mass": ("wing mass", "log", 1e-6),
    "tip_deflection": ("peak tip deflection at 1 V", "log", 1e-3),
    "frequency": ("frequency of the peak", "log", 1.0),
    "flapping_angle": ("flapping angle at 1 V", "log", math.pi / 180.0),
    "pitch_of_max_lift": ("pitch of max lift at 3 m/s", "log", math.pi / 180.0),
    "max_lift": ("max lift vs speed at 6.5 deg", "log", None),  # gf -> N via ipmc.physics.units
    "speed_of_max_lift": ("speed of max lift", "log", 1.0),
    "thrust_at_max_lift": ("thrust at the max-lift speed", "relative", 1.0),
    "net_lift_pair": ("net lift of a pair", "relative", None),
}
"""Calibration target name -> (quantity in :data:`ipmc.seed.SEED_VALUES`, residual kind,
factor from the seed's unit to SI; None: gram-force). For the wing the seed quotes at 5 V
(Aeshna) the net lift is the seed's 5 V value (:data:`ipmc.seed.NET_LIFT_HIGH_VOLTAGE`)."""

STRUCTURE_TARGETS = ("wing_mass", "tip_deflection", "frequency", "flapping_angle")

DEFAULT_WEIGHTS = {name: (1.0 if name in STRUCTURE_TARGETS else 0.0) for name in SEED_TARGETS}
"""Default target weights: 1 for the structural targets, 0 (reported, not fitted) for the
targets of the seed's aerodynamic procedure. The fitted parameters act on the aerodynamics
only through frequency, amplitude and mass, and the aerodynamic targets carry the
aerodynamic model's own discrepancies (the lift still rises at the end of the speed sweep, the
thrust at 1 V is negative, ipmc.analysis.reproduction's notes): fitting them biases the material to
compensate for the strip theory. Pass weights (e.g. all 1) to include them."""

COARSE_STEPS = {"pitch_step_deg": 0.1, "speed_step": 0.1}
"""Sweep steps of the fast evaluation (the reproduction uses 0.05 deg and 0.05 m/s); peaks are
refined by a parabola through the three grid points around the discrete maximum."""


def seed_targets(species: str, weights: Mapping[str, float] | None = None) -> list[Target]:
    """The seed's reported numbers for ``species`` as :class:`Target` objects (SI units).

    Values come from :data:`ipmc.seed.SEED_VALUES` (not duplicated here); ``weights`` maps
    target names of :data:`SEED_TARGETS` to weights, over :data:`DEFAULT_WEIGHTS` (weight 0
    reports the target without fitting it).
    """
    check_choice("species", species, set(DRAGONFLIES))
    weights = dict(weights or {})
    unknown = [k for k in weights if k not in SEED_TARGETS]
    if unknown:
        raise ValueError(f"weights name unknown targets {unknown!r}; allowed {list(SEED_TARGETS)}")
    out = []
    for name, (quantity, kind, factor) in SEED_TARGETS.items():
        q = quantity
        if name == "net_lift_pair" and net_lift_at_high_voltage(species):
            q = NET_LIFT_HIGH_VOLTAGE
        rows = [v for v in SEED_VALUES if v.quantity == q and v.species == species]
        if not rows:
            continue
        value = rows[0].value
        si = float(units.gram_force_to_newton(value)) if factor is None else value * factor
        out.append(Target(name, si, float(weights.get(name, DEFAULT_WEIGHTS[name])), kind))
    return out


def refined_peak(x: np.ndarray, y: np.ndarray, *others: np.ndarray):
    """Maximum of ``y`` along the last axis on grid ``x`` with parabolic refinement.

    Returns ``(x_peak, y_peak, at_edge, *others_at_peak)``: at an interior discrete maximum a
    parabola through its two neighbours gives the location and the value (other curves are
    interpolated quadratically at that location); at an edge the edge point is returned.
    """
    k = np.argmax(y, axis=-1)
    n = y.shape[-1]
    edge = (k == 0) | (k == n - 1)
    kc = np.clip(k, 1, n - 2)

    def at(arr, off):
        return np.take_along_axis(arr, (kc + off)[..., None], axis=-1)[..., 0]

    y0, y1, y2 = at(y, -1), at(y, 0), at(y, 1)
    h = x[1] - x[0]
    curv = y0 - 2.0 * y1 + y2
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(curv < 0, 0.5 * (y0 - y2) / curv, 0.0)
    s = np.clip(s, -1.0, 1.0)
    # Lagrange weights of the three points at offset s (in grid steps) from the centre
    w0, w1, w2 = 0.5 * s * (s - 1.0), 1.0 - s * s, 0.5 * s * (s + 1.0)
    xk = x[kc] + s * h
    y_pk = w0 * y0 + w1 * y1 + w2 * y2
    x_edge = x[k]
    y_edge = np.take_along_axis(y, k[..., None], axis=-1)[..., 0]
    res = [np.where(edge, x_edge, xk), np.where(edge, y_edge, y_pk), edge]
    for o in others:
        o_pk = w0 * at(o, -1) + w1 * at(o, 0) + w2 * at(o, 1)
        o_edge = np.take_along_axis(o, k[..., None], axis=-1)[..., 0]
        res.append(np.where(edge, o_edge, o_pk))
    return tuple(res)


def seed_model(
    species: str,
    material=None,
    aero=None,
    *,
    method: str = "section75",
    n_phase: int = 180,
    sweeps=None,
) -> Model:
    """The seed's procedure (:mod:`ipmc.analysis.reproduction`) as a vectorized calibration model.

    Same quantities and sweep ranges as :func:`ipmc.analysis.reproduction.reproduce` (pitch sweep
    at 3 m/s and 1 V for the pitch of maximum lift; speed sweep at 6.5 deg and 1 V for the maximum
    lift, its speed and the thrust there; the net lift of a pair at the maximum-lift speed of
    its voltage, 5 V for Aeshna), but written for an optimizer: all ``m`` parameter sets and
    every sweep point in ONE broadcast :func:`ipmc.physics.wing.performance` call, on coarser
    sweeps (:data:`COARSE_STEPS`) with parabolic peak refinement, which makes the peak quantities
    continuous in the parameters (the reproduction's fine-grid argmax is a staircase that a
    gradient-based fit cannot use). A maximum on the edge of a sweep is returned as that edge.
    Aero parameters (``suction_efficiency``, ``zero_lift_angle``, ...) vary per set like the
    material (array fields of :class:`ipmc.physics.aero.AeroParams`, one value per set).

    Outputs (SI): ``wing_mass`` [kg], ``tip_deflection`` [m], ``frequency`` [Hz],
    ``flapping_angle`` [rad], ``pitch_of_max_lift`` [rad], ``max_lift`` [N],
    ``speed_of_max_lift`` [m/s], ``thrust_at_max_lift`` [N], ``net_lift_pair`` [N], and the
    diagnostics ``pitch_at_edge``, ``speed_at_edge`` (1.0 where the maximum is on the edge).
    """
    check_choice("species", species, set(DRAGONFLIES))
    material = IPMC() if material is None else material
    aero = AeroParams() if aero is None else aero
    sweeps = dataclasses.replace(SweepSettings(), **COARSE_STEPS) if sweeps is None else sweeps
    wing = SPECIES[species]
    cases = _seed_cases(species, sweeps)

    def model(params):
        w, m, aero_over, cond = build_physics(params, wing, material, aero)
        if cond:
            raise ValueError(f"seed_model fixes the operating conditions, got {sorted(cond)!r}")
        shape = np.broadcast_shapes(w.shape, m.shape, *(v.shape for v in aero_over.values()))
        a = dataclasses.replace(
            aero,
            **{k: np.reshape(np.broadcast_to(v, shape), (-1, 1)) for k, v in aero_over.items()},
        )
        w2 = dataclasses.replace(w, **{f: _column(getattr(w, f), shape) for f in _W})
        m2 = dataclasses.replace(m, **{f: _column(getattr(m, f), shape) for f in _M})
        perf = performance(
            w2,
            m2,
            pitch=cases.pitch[None, :],
            speed=cases.speed[None, :],
            voltage=cases.voltage[None, :],
            method=method,
            aero=a,
            n_phase=n_phase,
            coupling="none",  # the seed's procedure: the motion in vacuo (model.md sec. 3.8)
        )
        mass = np.broadcast_to(wing_mass(w2, m2)[:, 0], (int(np.prod(shape)),))
        return _seed_outputs({f: getattr(perf, f) for f in _PERF}, mass, cases)

    return model


_PERF = ("frequency", "tip_deflection", "flapping_angle", "lift", "thrust", "net_lift_pair")
_W = ("length", "width", "thickness", "clamp_length")
_M = ("density", "youngs_modulus", "loss_factor", "strain_scale", "permittivity")


def _column(value, shape) -> np.ndarray:
    """A field broadcast to the parameter sets' ``shape``, as an ``(m, 1)`` column."""
    return np.reshape(np.broadcast_to(value, shape), (-1, 1))


@dataclass(frozen=True)
class _SeedCases:
    """The sweep points of :func:`seed_model`, concatenated: the pitch sweep, then one speed
    sweep per voltage (1 V, and the net-lift voltage when it is not 1 V)."""

    pitch_grid: np.ndarray  # [rad] the pitch sweep
    speed_grid: np.ndarray  # [m/s] the speed sweep
    n_voltages: int
    pitch: np.ndarray  # [rad] per case
    speed: np.ndarray  # [m/s] per case
    voltage: np.ndarray  # [V] per case


def _seed_cases(species: str, sweeps) -> _SeedCases:
    pitch_deg = sweeps.pitch_values()
    speed = sweeps.speed_values()
    v_net = sweeps.high_voltage if net_lift_at_high_voltage(species) else 1.0
    n_p, n_s = pitch_deg.size, speed.size
    volts = [1.0] if v_net == 1.0 else [1.0, v_net]
    case_pitch = np.r_[units.deg_to_rad(pitch_deg), np.full(n_s * len(volts), 0.0)]
    case_pitch[n_p:] = units.deg_to_rad(sweeps.speed_sweep_pitch_deg)
    case_speed = np.r_[np.full(n_p, sweeps.pitch_sweep_speed), np.tile(speed, len(volts))]
    case_volt = np.r_[np.ones(n_p), np.repeat(volts, n_s)]
    return _SeedCases(
        units.deg_to_rad(pitch_deg), speed, len(volts), case_pitch, case_speed, case_volt
    )


def _seed_outputs(perf: dict, mass: np.ndarray, cases: _SeedCases) -> dict:
    """The seed's quantities from the performance over all cases (``(m, n_cases)`` arrays)."""
    n_p, n_s = cases.pitch_grid.size, cases.speed_grid.size
    lift, thrust, net = perf["lift"], perf["thrust"], perf["net_lift_pair"]
    pitch_pk, _, pitch_edge = refined_peak(cases.pitch_grid, lift[:, :n_p])
    sl1 = slice(n_p, n_p + n_s)
    speed_pk, lift_pk, speed_edge, thrust_pk = refined_peak(
        cases.speed_grid, lift[:, sl1], thrust[:, sl1]
    )
    sln = slice(n_p + (cases.n_voltages - 1) * n_s, n_p + cases.n_voltages * n_s)
    *_, net_pk = refined_peak(cases.speed_grid, lift[:, sln], net[:, sln])
    return {
        "wing_mass": mass,
        "tip_deflection": perf["tip_deflection"][:, 0],
        "frequency": perf["frequency"][:, 0],
        "flapping_angle": perf["flapping_angle"][:, 0],
        "pitch_of_max_lift": pitch_pk,
        "max_lift": lift_pk,
        "speed_of_max_lift": speed_pk,
        "thrust_at_max_lift": thrust_pk,
        "net_lift_pair": net_pk,
        "pitch_at_edge": pitch_edge.astype(float),
        "speed_at_edge": speed_edge.astype(float),
    }


DEFAULT_PARAMETERS = (
    FitParameter("youngs_modulus", 1e8, 5e9, "log", 4.546e8),
    FitParameter("loss_factor", 5e-3, 0.5, "log", 0.045),
    FitParameter("strain_scale", 1e-7, 1e-3, "log", 1e-5),
    FitParameter("clamp_length", 0.0, 5e-3, "linear", 0.0),
)
"""The fitted parameters by default: Young's modulus [Pa], loss factor [-], strain scale [-]
(log scale) and clamp length [m] (linear: its default is 0)."""

OPTIONAL_PARAMETERS = (
    FitParameter("suction_efficiency", 0.1, 1.0, "log", 0.98),
    FitParameter("zero_lift_angle", -math.radians(5.0), math.radians(5.0), "linear", 0.0),
)
"""Aerodynamic parameters that may be added (suction efficiency [-], zero-lift angle [rad])."""


def seed_calibration(
    species: Sequence[str] | None = None,
    parameters: Sequence[FitParameter] = DEFAULT_PARAMETERS,
    *,
    weights: Mapping[str, float] | None = None,
    per_group: Sequence[str] = (),
    n_starts: int = 8,
    seed: int = 0,
    method: str = "section75",
    n_phase: int = 180,
    max_nfev: int = 200,
    material=None,
    aero=None,
) -> dict:
    """Calibrate to the seed's numbers, per species and jointly, with the consistency verdict.

    ``parameters`` are fitted (see :data:`DEFAULT_PARAMETERS`, :data:`OPTIONAL_PARAMETERS`)
    about the nominal ``material`` and ``aero`` (defaults: the package defaults); ``weights``
    per target name (:data:`SEED_TARGETS`, over :data:`DEFAULT_WEIGHTS`); in the joint fit
    every parameter is shared by the species ("one material", one clamp fixture) except those
    in ``per_group``. Returns ``{"per_species": {species: result}, "joint": result}`` with the
    joint result carrying ``verdict`` (:func:`consistency_verdict` on the peak frequency and
    on Young's modulus). JSON-serializable.
    """
    names = list(DRAGONFLIES if species is None else species)
    for s in names:
        check_choice("species", s, set(DRAGONFLIES))
    models = {s: seed_model(s, material, aero, method=method, n_phase=n_phase) for s in names}
    targets = {s: seed_targets(s, weights) for s in names}
    opts = {"n_starts": n_starts, "seed": seed, "max_nfev": max_nfev}
    per_species = {s: calibrate(models[s], parameters, targets[s], **opts) for s in names}
    joint = calibrate_joint(models, parameters, targets, per_group=per_group, **opts)
    joint["verdict"] = consistency_verdict(joint, per_species, focus="frequency")
    setup = {
        "species": names,
        "weights": {t.name: t.weight for t in targets[names[0]]},
        "method": method,
        "n_phase": n_phase,
        "sweep_steps": dict(COARSE_STEPS),
        "evaluation": "ipmc.analysis.calibration.seed_model (one broadcast performance call per "
        "set batch; coarse sweeps with parabolic peak refinement)",
    }
    for s, res in per_species.items():
        res["setup"] = setup
        res["diagnostics"] = _edge_diagnostics(models[s], res["parameters"], s, per_group=())
    joint["setup"] = setup
    joint["diagnostics"] = {
        s: _edge_diagnostics(models[s], joint["parameters"], s, per_group=per_group) for s in names
    }
    return {"per_species": per_species, "joint": joint}


def _edge_diagnostics(model, fitted, group, *, per_group) -> dict:
    """Whether the seed-procedure maxima sit on a sweep edge at the fitted parameters."""
    params = {}
    for name, entry in fitted.items():
        base = name.split("[", 1)[0]
        if "[" in name and not name.endswith(f"[{group}]"):
            continue
        if base in per_group or "[" not in name:
            params[base] = np.array([entry["value"]])
    out = model(params)
    return {
        "pitch_of_max_lift_at_sweep_edge": bool(out["pitch_at_edge"][0]),
        "speed_of_max_lift_at_sweep_edge": bool(out["speed_at_edge"][0]),
    }


def parameters_from_names(
    names: Sequence[str], bounds: Mapping | None = None
) -> list[FitParameter]:
    """Calibration parameters by name (:data:`DEFAULT_PARAMETERS` + :data:`OPTIONAL_PARAMETERS`),
    with optional ``bounds`` overrides ``{name: [lower, upper]}`` in SI units (radians for the
    zero-lift angle)."""
    known = {p.name: p for p in (*DEFAULT_PARAMETERS, *OPTIONAL_PARAMETERS)}
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ValueError(f"unknown calibration parameters {unknown!r}; allowed {list(known)!r}")
    bounds = dict(bounds or {})
    extra = [n for n in bounds if n not in names]
    if extra:
        raise ValueError(f"bounds given for parameters that are not fitted: {extra!r}")
    out = []
    for n in names:
        p = known[n]
        if n in bounds:
            lo, hi = (float(v) for v in bounds[n])
            initial = p.initial if p.initial is not None and lo <= p.initial <= hi else None
            p = FitParameter(n, lo, hi, p.scale, initial)
        out.append(p)
    return out
