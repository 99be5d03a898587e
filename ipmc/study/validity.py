"""The strip theory's validity mask of design points: the one place every number-maker applies.

:func:`ipmc.physics.validity.strip_validity` states, per point, where DeLaurier's strip theory
holds (docs/validity.md: ``hd/U``, ``k = pi f c / U``, ``AR = 2 L_f / c``). This module turns it
into the mask the study layer and everything above it apply to solved points: the cubes
(``invalid_reason`` 5, ``outside_strip_validity``, :mod:`ipmc.study.cube`), the sensitivity
models, the design search (its sample, polishing, robustness and UVLM candidates), the CLI.

:func:`valid_points` takes the solved motion of the points (``Performance.frequency`` and
``Performance.tip_deflection``, which may be NaN where the solve failed or did not converge:
such points are *not judged* here, their own mask removes them) and returns the boolean mask,
the physics reason code per point and the counts. The ``method`` is the span integration of the
numbers being checked (:data:`ipmc.physics.validity.MAX_PLUNGE_RATIO`), a string or one per
point.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ipmc.physics.geometry import Wing
from ipmc.physics.validity import (
    MAX_PLUNGE_RATIO,
    MAX_REDUCED_FREQUENCY,
    METHODS,
    MIN_ASPECT_RATIO,
    REASONS,
    StripValidity,
    strip_validity,
)

__all__ = [
    "FIX_SPEEDS",
    "NOT_JUDGED",
    "OUTSIDE",
    "ValidPoints",
    "lowest_speed_inside",
    "valid_points",
]

FIX_SPEEDS = np.geomspace(1e-2, 100.0, 129)
"""Flight speeds [m/s] a refusal scans for its fix (:func:`lowest_speed_inside`): 7.5 % steps
over 0.01-100 m/s (the config schema's upper bound; 0.01 m/s lies far below every bound met)."""

OUTSIDE = "outside_strip_validity"
"""Name of the study layer's reason for a point outside the domain (``invalid_reason`` 5)."""

NOT_JUDGED = "not_judged"
"""Key of :attr:`ValidPoints.counts` for points whose motion is not finite (not judged)."""


@dataclass(frozen=True)
class ValidPoints:
    """The validity mask of a set of points (arrays of the points' broadcast shape).

    Attributes
    ----------
    mask : ndarray of bool
        True where the point is inside the domain or not judged (non-finite motion).
    reason : ndarray of int8
        :data:`ipmc.physics.validity.REASONS` code per point (0 inside or not judged).
    counts : dict of str to int
        Points per reason name of :data:`~ipmc.physics.validity.REASONS` (``valid``: inside),
        plus :data:`NOT_JUDGED`.
    validity : StripValidity or None
        The physics' verdict under the method of the first point outside the domain (or of
        the first method when none is): what :meth:`message` formats; None without points.
    """

    mask: np.ndarray
    reason: np.ndarray
    counts: Mapping[str, int]
    validity: StripValidity | None

    @property
    def n_outside(self) -> int:
        """Points outside the domain (``~mask``)."""
        return int(np.count_nonzero(~self.mask))

    def bound(self) -> tuple[str, float, str]:
        """``(what, value, bound)`` of the first point outside the domain: the variable's name,
        its value there and the bound it breaks (``"<= 0.5"``); a ValueError when none is."""
        if self.validity is None or self.mask.all():
            raise ValueError("every point lies inside the strip theory's validity domain")
        index = np.unravel_index(int(np.argmax(~self.mask)), self.mask.shape)
        v, code = self.validity, int(self.reason[index])
        if code == 1:
            return (
                f"hd/U ({v.method})",
                float(v.plunge_ratio[index]),
                (f"<= {MAX_PLUNGE_RATIO[v.method]:g}"),
            )
        if code == 2:
            return (
                "the reduced frequency k = pi f c / U",
                float(v.reduced_frequency[index]),
                (f"<= {MAX_REDUCED_FREQUENCY:g}"),
            )
        return (
            "the aspect ratio 2 L_f / c",
            float(v.aspect_ratio[index]),
            (f">= {MIN_ASPECT_RATIO:g}"),
        )

    def message(self) -> str:
        """The one-line refusal of the first point outside the domain ('' when none is)."""
        if self.validity is None or self.mask.all():
            return ""
        first = np.unravel_index(int(np.argmax(~self.mask)), self.mask.shape)
        return self.validity.message(first)


def valid_points(wing: Wing, *, frequency, tip_deflection, speed, method) -> ValidPoints:
    """The strip-validity mask of solved points, batched over their broadcast shape.

    Parameters
    ----------
    wing : ipmc.physics.geometry.Wing
        Geometry of the points (array fields broadcast with the others).
    frequency : array_like
        Flapping frequency of the solved motion [Hz] (NaN: not judged).
    tip_deflection : array_like
        Tip deflection amplitude of the solved motion [m] (NaN: not judged).
    speed : array_like
        Flight speed [m/s], > 0.
    method : str or array_like of str
        Span integration of the numbers checked (``section75`` or ``strip``), or one per point.

    Returns
    -------
    ValidPoints
    """
    if not isinstance(wing, Wing):
        raise TypeError(f"wing must be an ipmc.physics.geometry.Wing, got {type(wing).__name__}")
    frequency = np.asarray(frequency, dtype=float)
    tip = np.asarray(tip_deflection, dtype=float)
    speed = np.asarray(speed, dtype=float)
    methods = np.asarray(method)
    unknown = sorted(set(np.unique(methods).tolist()) - set(METHODS))
    if unknown:
        raise ValueError(f"method must be one of {list(METHODS)}, got {unknown}")
    shape = np.broadcast_shapes(wing.shape, frequency.shape, tip.shape, speed.shape, methods.shape)
    judged = np.broadcast_to(np.isfinite(frequency) & np.isfinite(tip), shape)
    # points not judged get a harmless motion (1 Hz, no deflection), then reason 0
    f = np.where(judged, frequency, 1.0)
    w = np.where(judged, tip, 0.0)
    reason = np.zeros(shape, dtype=np.int8)
    verdicts = {}
    for name in np.unique(methods).tolist():  # at most the two span integrations
        verdicts[name] = strip_validity(
            wing, frequency=f, speed=speed, tip_deflection=w, method=name
        )
        here = np.broadcast_to(methods == name, shape) & judged
        reason[here] = verdicts[name].reason[here]
    counts = {n: int(np.count_nonzero((reason == c) & judged)) for c, n in REASONS.items()}
    counts[NOT_JUDGED] = int(np.count_nonzero(~judged))
    # the verdict that formats the refusal: that of the first point outside, under its method
    outside = np.flatnonzero(reason.ravel() != 0)
    if len(outside):
        first = verdicts[str(np.broadcast_to(methods, shape).ravel()[outside[0]])]
    else:
        first = next(iter(verdicts.values()), None)
    return ValidPoints(mask=reason == 0, reason=reason, counts=counts, validity=first)


def lowest_speed_inside(wing: Wing, scan, speeds, method: str) -> float | None:
    """The lowest of ``speeds`` [m/s, increasing] from which every faster one is inside the
    domain and converged, rounded up to two significant digits; None when the fastest is not.

    ``scan`` is the :class:`ipmc.physics.wing.Performance` of one point at ``speeds`` (one
    batched solve: in air the motion changes with the speed, so the bound is found on the
    solved motions, not extrapolated from one).
    """
    speeds = np.asarray(speeds, dtype=float)
    ok = valid_points(
        wing,
        frequency=scan.frequency,
        tip_deflection=scan.tip_deflection,
        speed=speeds,
        method=method,
    ).mask & np.asarray(scan.coupling_converged)
    if not ok[-1]:
        return None
    lowest = float(speeds[0 if ok.all() else len(ok) - int(np.argmin(ok[::-1]))])
    digits = 1 - math.floor(math.log10(lowest))  # rounded up: the printed speed is inside too
    return math.ceil(lowest * 10**digits) / 10**digits
