"""Per geometry, the lowest drive voltage at which the pair lifts its own weight while it propels
itself (``net_lift_pair >= 0`` and ``thrust >= 0`` at some pitch and speed of a grid).

The structure's response is linear in the voltage (the flapping angle grows as ``V``), but the
forces are not (quadratic aerodynamics, dynamic stall), so feasibility need not be monotone in
the voltage and no closed-form scaling from one voltage applies. The search is therefore on a
voltage grid, all geometries x voltages x pitches x speeds in one batched call (each geometry's
structure solved once): the first grid voltage with a feasible (pitch, speed) brackets the
answer with the grid voltage below it, and a bisection of that bracket (all geometries at once,
the whole pitch x speed grid at each step) narrows it to ``(V_max - V_min) / (n_voltage - 1) /
2^n_bisect``. A feasible window narrower than the grid spacing that lies wholly between two grid
voltages is missed [choice, stated]; such windows are real, since thrust sets in at one voltage
and dynamic stall a little higher (Aeshna at 6 deg, 4.5 m/s: 5.35-5.55 V; a 0.5 V grid put
Sympetrum's lowest voltage at 2.88 V instead of 2.07 V, measured against a 0.01 V sweep), hence
the default grid of 66 voltages, 0.1 V over 0.5-7 V. The flapping angle at the answer is
reported with a ``valid`` flag (the angle grows with ``V``, so a geometry whose lowest voltage
is beyond the validity limit has no valid self-propelled lifting voltage at all).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import xarray as xr

from ipmc.analysis.design_search.front import Constraints
from ipmc.analysis.design_search.space import VARIABLES, DesignSpace, evaluate
from ipmc.physics import checks as _checks
from ipmc.physics.units import rad_to_deg

__all__ = ["lowest_voltage"]

_REPORTED = ("net_lift_pair", "thrust", "power_pair", "flapping_angle", "frequency")


def _grid(space: DesignSpace, name: str, n: int) -> np.ndarray:
    lo, hi = dict((b[0], b[1:]) for b in space.bounds)[name]
    return np.array([lo]) if lo == hi else np.linspace(lo, hi, n)


def _feasible(outputs) -> np.ndarray:
    return (outputs["net_lift_pair"] >= 0.0) & (outputs["thrust"] >= 0.0)


def _at_voltage(space, geometry, voltage, pitch, speed):
    """Outputs on (g, pitch, speed) with one voltage per geometry (g,)."""
    values = {n: geometry[n][:, None, None] for n in geometry}
    values.update(
        voltage=voltage[:, None, None], pitch=pitch[None, :, None], speed=speed[None, None, :]
    )
    return evaluate(space, values)


def _best_point(outputs, ok):
    """Flat (pitch, speed) index of the most net lift among feasible points, per geometry."""
    score = np.where(ok, outputs["net_lift_pair"], -np.inf).reshape(len(ok), -1)
    return np.argmax(score, axis=1)


def lowest_voltage(
    space: DesignSpace,
    geometries: Mapping[str, np.ndarray],
    *,
    n_voltage: int = 66,
    n_pitch: int = 16,
    n_speed: int = 19,
    n_bisect: int = 12,
    constraints: Constraints | None = None,
) -> xr.Dataset:
    """Lowest self-propelled lifting voltage of each geometry (module docstring).

    Parameters
    ----------
    geometries : mapping
        Geometry variables [m] of g geometries, name -> (g,) (missing ones: the space's fixed
        value, or its lower bound when free).
    n_voltage, n_pitch, n_speed : int
        Grid points over the space's voltage, pitch and speed bounds (one where fixed).
    n_bisect : int
        Bisection steps of the voltage bracket, >= 0.
    constraints : Constraints, optional
        Supplies the validity limit of the ``valid`` flag.

    Returns
    -------
    xarray.Dataset
        Along ``geometry``: the geometry (m), ``lowest_voltage`` [V] (NaN: none in the box),
        ``at_lower_bound`` (feasible already at the smallest voltage of the box), the pitch
        [degree] and speed [m/s] of the most net lift there, the outputs there, ``valid``.
    """
    constraints = Constraints() if constraints is None else constraints
    n_voltage = _checks.check_int_at_least("n_voltage", n_voltage, 2)
    n_bisect = _checks.check_int_at_least("n_bisect", n_bisect, 0)
    geometry_names = [n for n in VARIABLES if VARIABLES[n].group == "geometry"]
    lengths = {len(np.atleast_1d(v)) for v in geometries.values()}
    if len(lengths) != 1:
        raise ValueError(f"geometries must be arrays of one length, got lengths {sorted(lengths)}")
    g = lengths.pop()
    geometry = {
        n: np.broadcast_to(np.asarray(geometries.get(n, _grid(space, n, 1)[0]), float), (g,))
        for n in geometry_names
    }
    volts = _grid(space, "voltage", n_voltage)
    pitch = _grid(space, "pitch", _checks.check_int_at_least("n_pitch", n_pitch, 1))
    speed = _grid(space, "speed", _checks.check_int_at_least("n_speed", n_speed, 1))
    values = {n: v[:, None, None, None] for n, v in geometry.items()}
    values.update(
        voltage=volts[None, :, None, None],
        pitch=pitch[None, None, :, None],
        speed=speed[None, None, None, :],
    )
    grid_ok = _feasible(evaluate(space, values)).reshape(g, len(volts), -1).any(axis=2)
    found = grid_ok.any(axis=1)
    first = np.argmax(grid_ok, axis=1)
    hi = np.where(found, volts[first], np.nan)
    lo = np.where(found & (first > 0), volts[np.maximum(first - 1, 0)], hi)
    todo = np.flatnonzero(found & (first > 0))
    sub = {n: v[todo] for n, v in geometry.items()}
    for _ in range(n_bisect if todo.size else 0):
        mid = 0.5 * (lo[todo] + hi[todo])
        ok = _feasible(_at_voltage(space, sub, mid, pitch, speed)).reshape(len(todo), -1).any(1)
        hi[todo] = np.where(ok, mid, hi[todo])
        lo[todo] = np.where(ok, lo[todo], mid)
    out = _at_voltage(space, geometry, np.where(found, hi, volts[0]), pitch, speed)
    best = _best_point(out, _feasible(out))
    flat = {k: np.asarray(out[k]).reshape(g, -1)[np.arange(g), best] for k in _REPORTED}
    p_idx, s_idx = np.unravel_index(best, (len(pitch), len(speed)))
    return _dataset(
        geometry, hi, found, first, flat, pitch[p_idx], speed[s_idx], constraints, volts, n_bisect
    )


def _dataset(geometry, voltage, found, first, flat, pitch, speed, constraints, volts, n_bisect):
    def var(v, units, long_name):
        return ("geometry", np.asarray(v), {"units": units, "long_name": long_name})

    nan = np.where(found, 1.0, np.nan)
    data = {n: var(v, "m", VARIABLES[n].long_name) for n, v in geometry.items()}
    data["lowest_voltage"] = var(voltage, "V", "lowest voltage with net lift >= 0 and thrust >= 0")
    data["at_lower_bound"] = var(
        (found & (first == 0)).astype(np.int8),
        "1",
        "feasible at the box's lowest voltage (the answer may be lower)",
    )
    data["pitch"] = var(rad_to_deg(pitch) * nan, "degree", "pitch of the most net lift there")
    data["speed"] = var(speed * nan, "m s-1", "speed of the most net lift there")
    for k in ("net_lift_pair", "thrust", "power_pair", "frequency"):
        data[k] = var(
            flat[k] * nan,
            {"net_lift_pair": "N", "thrust": "N", "power_pair": "W", "frequency": "Hz"}[k],
            f"{k} there",
        )
    data["flapping_angle"] = var(
        rad_to_deg(flat["flapping_angle"]) * nan, "degree", "flapping angle there"
    )
    data["valid"] = var(
        (found & (flat["flapping_angle"] <= constraints.max_flapping_angle)).astype(np.int8),
        "1",
        "flapping angle within the validity limit there",
    )
    data["found"] = var(found.astype(np.int8), "1", "a feasible voltage exists in the box")
    ds = xr.Dataset(data, coords={"geometry": ("geometry", np.arange(len(voltage)))})
    step = (volts[-1] - volts[0]) / (len(volts) - 1)
    ds.attrs.update(
        {"voltage_grid_step": float(step), "voltage_resolution": float(step / 2**n_bisect)}
    )
    return ds
