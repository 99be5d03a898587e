"""The measured validity limit of the linear beam: the linear and the fast model against the rod.

``docs/model.md`` sec. 9.4. For each wing, drives are chosen by the linear model's
flapping angle ``Gamma_lin`` (the quantity the design stage constrains); at each, the rod's
resonance (:func:`ipmc.physics.rod.rod_resonance`, a drive that tracks resonance), the fast
model's (:func:`ipmc.physics.nonlinear.resonance`) and the linear operating point
(:func:`ipmc.physics.structure.operating_point`) are compared in vacuo, where the rod is
exact. Errors are relative to the rod, raw and with the rod's own small-amplitude bias removed
(its ratio to the linear model at ``Gamma_lin`` = :data:`REFERENCE_ANGLE`: the rod's
discretisation and its softened shear and raised rotary inertia shift its resonance by a
few 1e-3, the same at every amplitude to first order).

The linear model's limit is the ``Gamma_lin`` at which its flapping-angle error first reaches
:data:`LINEAR_TOLERANCE` on any wing (linear interpolation between the measured levels); the
fast model's is the largest level up to which its errors stay within
:data:`FAST_TOLERANCE` on every wing.
"""

from __future__ import annotations

import math
import time

from ipmc.physics import nonlinear, rod
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.structure import operating_point

REFERENCE_ANGLE = 1.0
"""``Gamma_lin`` [deg] of the small-amplitude run that measures the rod's own bias."""

LINEAR_TOLERANCE = 0.05
"""Flapping-angle error that ends the linear model's validity [-] (the issue's 5 %)."""

FAST_TOLERANCE = {"flapping_angle": 0.02, "frequency": 0.005}
"""Errors within which the fast model agrees with the rod [-] (docs/model.md sec. 9)."""


def _point(wing, material, angle_deg, settings):
    """One drive: the three models at the voltage that gives ``Gamma_lin = angle_deg``."""
    unit = operating_point(wing, material, 1.0)
    voltage = math.tan(math.radians(angle_deg)) * float(wing.length) / float(unit.tip_deflection)
    lin = operating_point(wing, material, voltage)
    fast = nonlinear.resonance(wing, material, voltage)
    start = time.perf_counter()
    ref = rod.rod_resonance(wing, material, voltage, settings)
    seconds = time.perf_counter() - start

    def entry(frequency, deflection, angle, slope, chord=None):
        return {
            "frequency_hz": float(frequency),
            "tip_deflection_m": float(deflection),
            "flapping_angle_deg": math.degrees(float(angle)),
            "tip_slope_angle_deg": math.degrees(float(slope)),
            "chord_angle_deg": None if chord is None else math.degrees(float(chord)),
        }

    return {
        "linear_angle_deg": angle_deg,
        "voltage_v": voltage,
        "linear": entry(lin.frequency, lin.tip_deflection, lin.flapping_angle,
                        lin.tip_slope_angle),
        "fast": entry(fast.frequency, fast.tip_deflection, fast.flapping_angle,
                      fast.tip_slope_angle, fast.chord_angle),
        "rod": entry(ref.frequency, ref.tip_deflection, ref.flapping_angle, ref.tip_slope_angle,
                     ref.chord_angle),
        "rod_seconds": seconds,
        "rod_convergence": max(r.convergence for r in ref.runs),
    }  # fmt: skip


def _errors(point, bias):
    """Relative errors of the linear and fast models against the rod, raw and bias-free."""
    out = {}
    for model in ("linear", "fast"):
        for key, name in (("flapping_angle_deg", "flapping_angle"), ("frequency_hz", "frequency")):
            rod_value = point["rod"][key]
            raw = point[model][key] / rod_value - 1.0
            corrected = point[model][key] / (rod_value / bias[key]) - 1.0
            out[f"{model}_{name}"] = raw
            out[f"{model}_{name}_corrected"] = corrected
    return out


def measure_wing(name: str, wing: Wing, material: IPMC, angles_deg, settings) -> dict:
    """Every level of one wing, with the rod's bias from the :data:`REFERENCE_ANGLE` run."""
    reference = _point(wing, material, REFERENCE_ANGLE, settings)
    bias = {
        key: reference["rod"][key] / reference["linear"][key]
        for key in ("flapping_angle_deg", "frequency_hz")
    }
    points = []
    for angle in angles_deg:
        point = _point(wing, material, float(angle), settings)
        point["errors"] = _errors(point, bias)
        points.append(point)
    return {
        "name": name,
        "length_m": float(wing.length),
        "width_m": float(wing.width),
        "thickness_m": float(wing.thickness),
        "rod_bias": bias,
        "reference": reference,
        "points": points,
    }


def linear_limit(wings: list[dict], tolerance: float = LINEAR_TOLERANCE, corrected=True):
    """``Gamma_lin`` [deg] where the linear flapping-angle error first reaches ``tolerance``.

    Per wing the first crossing between measured levels, linearly interpolated; the limit is
    the smallest over the wings (None where no wing reaches it).
    """
    key = "linear_flapping_angle" + ("_corrected" if corrected else "")
    limits = []
    for wing in wings:
        levels = [0.0] + [p["linear_angle_deg"] for p in wing["points"]]
        errors = [0.0] + [abs(p["errors"][key]) for p in wing["points"]]
        for i in range(1, len(levels)):
            if errors[i] >= tolerance:
                w = (tolerance - errors[i - 1]) / (errors[i] - errors[i - 1])
                limits.append(levels[i - 1] + w * (levels[i] - levels[i - 1]))
                break
    return min(limits) if limits else None


def rod_angle_at(wings: list[dict], level: float | None):
    """The rod's flapping angle [deg] at ``Gamma_lin = level``, interpolated, per wing (max)."""
    if level is None:
        return None
    values = []
    for wing in wings:
        x = [0.0] + [p["linear_angle_deg"] for p in wing["points"]]
        y = [0.0] + [p["rod"]["flapping_angle_deg"] for p in wing["points"]]
        for i in range(1, len(x)):
            if x[i - 1] <= level <= x[i]:
                w = (level - x[i - 1]) / (x[i] - x[i - 1])
                values.append(y[i - 1] + w * (y[i] - y[i - 1]))
                break
    return max(values) if values else None


def fast_limit(wings: list[dict], tolerance=FAST_TOLERANCE, corrected=True):
    """Largest measured ``Gamma_lin`` [deg] up to which the fast model agrees on every wing."""
    suffix = "_corrected" if corrected else ""
    levels = sorted({p["linear_angle_deg"] for w in wings for p in w["points"]})
    agreed = None
    for level in levels:
        ok = all(
            abs(p["errors"][f"fast_{name}{suffix}"]) <= tol
            for w in wings
            for p in w["points"]
            if p["linear_angle_deg"] <= level
            for name, tol in tolerance.items()
        )
        if not ok:
            break
        agreed = level
    return agreed


def error_curves(wings: list[dict]) -> dict:
    """The figure's data: per wing, error against ``Gamma_lin`` for both models (lists)."""
    keys = ("linear_flapping_angle", "linear_frequency", "fast_flapping_angle", "fast_frequency")
    return {
        w["name"]: {
            "linear_angle_deg": [p["linear_angle_deg"] for p in w["points"]],
            "rod_angle_deg": [p["rod"]["flapping_angle_deg"] for p in w["points"]],
            **{k: [p["errors"][k + "_corrected"] for p in w["points"]] for k in keys},
            **{k + "_raw": [p["errors"][k] for p in w["points"]] for k in keys},
        }
        for w in wings
    }


def summary(wings: list[dict]) -> dict:
    """The limits and the largest errors, for the JSON document and the docs."""
    return {
        "linear_tolerance": LINEAR_TOLERANCE,
        "fast_tolerance": dict(FAST_TOLERANCE),
        "linear_limit_deg": linear_limit(wings),
        "linear_limit_raw_deg": linear_limit(wings, corrected=False),
        "rod_angle_at_linear_limit_deg": rod_angle_at(wings, linear_limit(wings)),
        "fast_limit_deg": fast_limit(wings),
        "fast_limit_raw_deg": fast_limit(wings, corrected=False),
        "largest_fast_errors": {
            name: max(
                abs(p["errors"][f"fast_{name}_corrected"]) for w in wings for p in w["points"]
            )
            for name in FAST_TOLERANCE
        },
    }
