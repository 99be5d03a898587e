"""The strip theory's validity domain at the command line: ``ipmc performance`` refuses a point
outside it (:mod:`ipmc.study.validity`) in one line naming the bound, the point's value and the
fix (docs/validity.md), before any long work (the UVLM's seconds)."""

from __future__ import annotations

import math

import numpy as np

from ipmc.physics import units
from ipmc.physics.material import IPMC

__all__ = ["inside_or_refuse"]

_FIX_SPEEDS = np.geomspace(1e-2, 100.0, 129)
"""Flight speeds [m/s] scanned for the fix of a refused point: 7.5 % steps over the range
where the design box and the studies fly (0.01 m/s is already far below every bound met)."""


def _performance_at(args, wing, speed, method):
    """The strip theory's result of the command's point at flight speed(s) ``speed``."""
    from ipmc.physics.wing import performance

    return performance(
        wing, IPMC(), pitch=units.deg_to_rad(args.pitch), speed=speed,
        voltage=args.voltage, method=method, n_phase=args.n_phase, n_strips=args.n_strips,
        n_modes=args.n_modes, coupling=args.coupling,
    )  # fmt: skip


def inside_or_refuse(args, wing, result, method) -> None:
    """Refuse (exit 2, one line) a point outside the strip theory's validity domain, naming the
    bound, the point's value and the fix (docs/validity.md); ``method``: the span integration
    of the strip numbers that would be printed."""
    from ipmc.physics.validity import MAX_PLUNGE_RATIO, MAX_REDUCED_FREQUENCY, MIN_ASPECT_RATIO
    from ipmc.study.validity import valid_points

    check = valid_points(
        wing, frequency=result.frequency, tip_deflection=result.tip_deflection,
        speed=args.speed, method=method,
    )  # fmt: skip
    if check.mask.all():
        return
    v, code = check.validity, int(check.reason)
    what, value, bound = {
        1: (f"hd/U ({method})", v.plunge_ratio, f"<= {MAX_PLUNGE_RATIO[method]:g}"),
        2: ("the reduced frequency k = pi f c / U", v.reduced_frequency,
            f"<= {MAX_REDUCED_FREQUENCY:g}"),
        3: ("the aspect ratio 2 L_f / c", v.aspect_ratio, f">= {MIN_ASPECT_RATIO:g}"),
    }[code]  # fmt: skip
    if code == 3:
        fix = "the wing is too short for its chord: no speed helps"
    else:
        fix = _speed_fix(args, wing, method, lower_voltage=code == 1)
    raise ValueError(
        f"--speed {args.speed:g} m/s is outside the strip theory's validity domain: {what} is "
        f"{float(value):.3g} here, the theory holds for {bound} (docs/validity.md); {fix}"
    )


def _speed_fix(args, wing, method, *, lower_voltage: bool) -> str:
    """The fix of a speed bound: the lowest speed of :data:`_FIX_SPEEDS` from which every faster
        scanned speed is inside the domain at this voltage and pitch (one batched solve); a lower
    voltage is offered where the bound is the plunge ratio (the amplitude falls with it)."""
    from ipmc.study.validity import valid_points

    speeds = _FIX_SPEEDS[_FIX_SPEEDS > args.speed]
    scan = _performance_at(args, wing, speeds, method)
    ok = valid_points(
        wing, frequency=scan.frequency, tip_deflection=scan.tip_deflection,
        speed=speeds, method=method,
    ).mask  # fmt: skip
    if args.coupling == "aeroelastic":
        ok &= np.asarray(scan.coupling_converged)
    voltage = " (or lower --voltage)" if lower_voltage else ""
    if not ok[-1]:
        return f"no speed up to {speeds[-1]:g} m/s is inside at this point{voltage}"
    lowest = speeds[len(ok) - int(np.argmin(ok[::-1])) if not ok.all() else 0]
    # rounded up to two significant digits, so the printed speed is itself inside
    digits = 1 - math.floor(math.log10(lowest))
    rounded = math.ceil(lowest * 10**digits) / 10**digits
    return f"raise --speed to >= {rounded:g} m/s{voltage}"
