"""The strip theory's validity domain at the command line: ``ipmc performance`` refuses a point
outside it (:mod:`ipmc.study.validity`) in one line naming the bound, the point's value and the
fix (docs/validity.md sec. 7), before any long work (the UVLM's seconds)."""

from __future__ import annotations

from ipmc.physics import units
from ipmc.physics.material import IPMC

__all__ = ["inside_or_refuse"]


def _performance_at(args, wing, speed, method):
    """The strip theory's result of the command's point at flight speed(s) ``speed``."""
    from ipmc.physics.wing import performance

    return performance(
        wing, IPMC(), pitch=units.deg_to_rad(args.pitch), speed=speed,
        voltage=args.voltage, method=method, n_phase=args.n_phase, n_strips=args.n_strips,
        n_modes=args.n_modes, coupling=args.coupling,
    )  # fmt: skip


def inside_or_refuse(args, wing, result, method) -> None:
    """Refuse (ValueError: exit 2, one line) a point outside the strip theory's validity domain,
    naming the bound, the point's value and the fix: the lowest scanned speed from which the
    point is inside (one batched solve), a lower voltage where the bound is the plunge ratio;
    ``method``: the span integration of the strip numbers to be printed."""
    from ipmc.study.validity import FIX_SPEEDS, lowest_speed_inside, valid_points

    check = valid_points(
        wing, frequency=result.frequency, tip_deflection=result.tip_deflection,
        speed=args.speed, method=method,
    )  # fmt: skip
    if check.mask.all():
        return
    what, value, bound = check.bound()
    code = int(check.reason)
    voltage = " (or lower --voltage)" if code == 1 else ""
    if code == 3:
        fix = "the wing is too short for its chord: no speed helps"
    else:
        speeds = FIX_SPEEDS[FIX_SPEEDS > args.speed]
        scan = _performance_at(args, wing, speeds, method)
        lowest = lowest_speed_inside(wing, scan, speeds, method)
        fix = (
            f"no speed up to {speeds[-1]:g} m/s is inside at this point{voltage}"
            if lowest is None
            else f"raise --speed to >= {lowest:g} m/s{voltage}"
        )
    raise ValueError(
        f"--speed {args.speed:g} m/s is outside the strip theory's validity domain: {what} is "
        f"{value:.3g} here, the theory holds for {bound} (docs/validity.md); {fix}"
    )
