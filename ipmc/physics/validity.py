"""The strip theory's validity domain: a reason code per design point (docs/validity.md).

DeLaurier's (1993) modified strip theory (:mod:`ipmc.physics.aero`, docs/model.md secs 2-3)
is a forward-flight model: each strip sees the free stream ``U`` plus a plunge velocity ``hd``
that is a perturbation of it, and its circulatory loads rest on Theodorsen's planar wake and on
Jones' lifting-line factor for the finite span. docs/validity.md states the domain from those
assumptions and checks it against the UVLM tier (:mod:`ipmc.physics.uvlm`) along lines that
cross each bound (``benchmarks/validity_strip.py``). Its variables, for a wing flapping at
frequency ``f`` with tip deflection amplitude ``|W(L_f)|`` at flight speed ``U``:

- the plunge ratio ``hd/U = 2 pi f |W(L_f)| / U`` (:func:`plunge_ratio`): the peak plunge
  velocity of the tip over the flight speed, the tangent of the largest quasi-steady induced
  angle and the slope of the wake the tip sheds;
- the reduced frequency ``k = pi f c / U`` (:func:`reduced_frequency`, ``c`` the chord);
- the aspect ratio of the pair ``AR = 2 L_f / c`` (:func:`aspect_ratio`).

:func:`strip_validity` gives, batched over any broadcast shape of points, the code of
:data:`REASONS` per point (the first bound a point breaks, in the order of the codes) and the
three variables; :meth:`StripValidity.message` formats the one-line refusal of a point. The
bounds are module constants measured by the benchmark (docs/validity.md sec. 4).

Pure physics: no file access, no config; SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from ipmc.physics import checks as _checks
from ipmc.physics.geometry import Wing

__all__ = [
    "MAX_PLUNGE_RATIO",
    "MAX_REDUCED_FREQUENCY",
    "METHODS",
    "MIN_ASPECT_RATIO",
    "REASONS",
    "TOLERANCE",
    "StripValidity",
    "aspect_ratio",
    "minimum_speed",
    "plunge_ratio",
    "reduced_frequency",
    "strip_validity",
]

TOLERANCE = 0.10
"""Relative departure of the strip/UVLM ratio of a load (lift, flapping thrust increment,
power) from its value in the theory's own limit at which a bound is drawn (docs/validity.md
sec. 3)."""

MAX_PLUNGE_RATIO = MappingProxyType({"section75": 0.5, "strip": 0.8})
"""Largest tip plunge ratio ``hd/U = 2 pi f |W(L_f)| / U`` of the domain per span integration
(``method`` of :func:`ipmc.physics.wing.performance`): the lowest ``hd/U`` at which a load's
strip/UVLM ratio departs from its small-amplitude value by :data:`TOLERANCE` over the
benchmark's lines, at the UVLM's defaults or with twice its steps per cycle, rounded down to
the first decimal (docs/validity.md sec. 4.1). The seed's representative section
(``section75``) moves the whole span like its 75 % station and departs first."""

METHODS = tuple(MAX_PLUNGE_RATIO)
"""The span integrations the bounds are stated for (those of :mod:`ipmc.physics.wing`)."""

MAX_REDUCED_FREQUENCY = 7.0
"""Largest reduced frequency ``k = pi f c / U`` of the domain: the reach of the check, not a
departure. The UVLM finds none up to the highest ``k`` it was run at, 7.13, converged there to
5 % (docs/validity.md sec. 4.2); rounded down. Beyond it the theory is unchecked."""

MIN_ASPECT_RATIO = 5.4
"""Smallest aspect ratio of the pair ``2 L_f / c`` of the domain: where the steady lift ratio
of the lattice to the strip theory (Jones' lifting-line factor) departs by :data:`TOLERANCE`
from its limit ``AR -> inf`` (5.36 on the finest lattice, rounded up; docs/validity.md
sec. 4.3)."""

REASONS = MappingProxyType(
    {
        0: "valid",
        1: "plunge_ratio_too_high",
        2: "reduced_frequency_too_high",
        3: "aspect_ratio_too_low",
    }
)
"""Reason codes (CF ``flag_values`` / ``flag_meanings``): 0 inside the domain; 1 the speed is
too low for the flapping (``hd/U > MAX_PLUNGE_RATIO[method]``); 2 ``k > MAX_REDUCED_FREQUENCY``;
3 ``AR < MIN_ASPECT_RATIO``. A point that breaks several bounds gets the lowest code."""


def plunge_ratio(frequency, tip_deflection, speed):
    """Peak plunge velocity of the tip over the flight speed, ``2 pi f |W(L_f)| / U`` [1].

    Parameters
    ----------
    frequency : array_like
        Flapping frequency ``f`` [Hz], > 0.
    tip_deflection : array_like
        Tip deflection amplitude ``|W(L_f)|`` [m], >= 0.
    speed : array_like
        Flight speed ``U`` [m/s], > 0.
    """
    frequency = _checks.check_positive("frequency", frequency, "Hz")
    tip = _checks.check_nonnegative("tip_deflection", tip_deflection, "m")
    speed = _checks.check_positive("speed", speed, "m/s")
    _broadcast(frequency=frequency, tip_deflection=tip, speed=speed)
    return 2.0 * math.pi * frequency * tip / speed


def reduced_frequency(frequency, chord, speed):
    """Reduced frequency ``k = pi f c / U`` [1] (docs/model.md sec. 2.1).

    Parameters
    ----------
    frequency : array_like
        Flapping frequency ``f`` [Hz], > 0.
    chord : array_like
        Chord ``c`` (the wing width) [m], > 0.
    speed : array_like
        Flight speed ``U`` [m/s], > 0.
    """
    frequency = _checks.check_positive("frequency", frequency, "Hz")
    chord = _checks.check_positive("chord", chord, "m")
    speed = _checks.check_positive("speed", speed, "m/s")
    _broadcast(frequency=frequency, chord=chord, speed=speed)
    return math.pi * frequency * chord / speed


def aspect_ratio(wing: Wing):
    """Aspect ratio of the pair of wings ``(2 L_f)^2 / (2 L_f c) = 2 L_f / c`` [1]."""
    _check_wing(wing)
    return 2.0 * np.asarray(wing.length) / np.asarray(wing.width)


def minimum_speed(frequency, tip_deflection, chord, method="section75"):
    """Lowest flight speed [m/s] at which a given motion lies inside the ``hd/U`` and ``k``
    bounds: ``max(2 pi f |W(L_f)| / MAX_PLUNGE_RATIO[method], pi f c / MAX_REDUCED_FREQUENCY)``.

    For a motion that does not depend on the speed (the beam in vacuo) this is the speed bound
    itself; in air the motion changes with the speed (docs/model.md sec. 3.8), so it is the
    bound for the motion given.
    """
    _checks.check_choice("method", method, set(METHODS))
    frequency = _checks.check_positive("frequency", frequency, "Hz")
    tip = _checks.check_nonnegative("tip_deflection", tip_deflection, "m")
    chord = _checks.check_positive("chord", chord, "m")
    _broadcast(frequency=frequency, tip_deflection=tip, chord=chord)
    return np.maximum(
        2.0 * math.pi * frequency * tip / MAX_PLUNGE_RATIO[method],
        math.pi * frequency * chord / MAX_REDUCED_FREQUENCY,
    )


@dataclass(frozen=True)
class StripValidity:
    """Where points lie against the strip theory's validity domain (arrays of one shape).

    Attributes
    ----------
    reason : ndarray of int8
        Code of :data:`REASONS` per point (0: inside the domain).
    plunge_ratio : ndarray
        ``hd/U = 2 pi f |W(L_f)| / U`` [1].
    reduced_frequency : ndarray
        ``k = pi f c / U`` [1].
    aspect_ratio : ndarray
        ``2 L_f / c`` [1].
    speed : ndarray
        Flight speed ``U`` [m/s].
    minimum_speed : ndarray
        :func:`minimum_speed` of the point's motion [m/s].
    method : str
        The span integration whose ``hd/U`` bound applies (:data:`MAX_PLUNGE_RATIO`).
    """

    reason: np.ndarray
    plunge_ratio: np.ndarray
    reduced_frequency: np.ndarray
    aspect_ratio: np.ndarray
    speed: np.ndarray
    minimum_speed: np.ndarray
    method: str

    @property
    def valid(self) -> np.ndarray:
        """Boolean per point: inside the domain (``reason == 0``)."""
        return self.reason == 0

    @property
    def shape(self) -> tuple[int, ...]:
        return self.reason.shape

    def counts(self) -> dict[str, int]:
        """Points per reason, ``{name: count}`` for every code of :data:`REASONS`."""
        return {name: int(np.count_nonzero(self.reason == code)) for code, name in REASONS.items()}

    def message(self, index=()) -> str:
        """The one-line refusal of point ``index`` (an empty string inside the domain).

        Names the bound, its value, the point's value and speed, and the fix.
        """
        code = int(self.reason[index])
        if code == 0:
            return ""
        speed = float(self.speed[index])
        fix = f"fly faster than {float(self.minimum_speed[index]):.3g} m/s at this motion"
        if code == 1:
            value, what = float(self.plunge_ratio[index]), f"hd/U ({self.method})"
            bound = MAX_PLUNGE_RATIO[self.method]
            cause = "the wing flaps too fast for the flight speed"
            fix += " or flap with less amplitude"
        elif code == 2:
            value, what = float(self.reduced_frequency[index]), "k = pi f c / U"
            bound, cause = MAX_REDUCED_FREQUENCY, "the flight speed is too low for the frequency"
        else:
            value, what = float(self.aspect_ratio[index]), "AR = 2 L_f / c"
            bound, cause = MIN_ASPECT_RATIO, "the wing is too short for its chord"
            fix = "use a longer or narrower wing"
        relation = ">=" if code == 3 else "<="
        return (
            f"the strip theory holds for {what} {relation} {bound:g} (here {value:.3g} at speed "
            f"{speed:.3g} m/s): {cause}; {fix} (docs/validity.md)"
        )


def strip_validity(
    wing: Wing, *, frequency, speed, tip_deflection=None, flapping_angle=None, method="section75"
) -> StripValidity:
    """Reason code of :data:`REASONS` per point, batched over the broadcast shape.

    Parameters
    ----------
    wing : ipmc.physics.geometry.Wing
        Geometry (array fields broadcast): chord = width, span = free length.
    frequency : array_like
        Flapping frequency [Hz], > 0 (e.g. ``Performance.frequency``).
    speed : array_like
        Flight speed ``U`` [m/s], > 0.
    tip_deflection : array_like, optional
        Tip deflection amplitude ``|W(L_f)|`` [m], >= 0 (``Performance.tip_deflection``).
    flapping_angle : array_like, optional
        Flapping amplitude ``atan(|W(L_f)| / L_f)`` [rad] in [0, pi/2), instead of
        ``tip_deflection`` (exactly one of the two).
    method : {"section75", "strip"}
        The span integration of the numbers being checked (``performance``'s ``method``):
        it sets the ``hd/U`` bound (:data:`MAX_PLUNGE_RATIO`).

    Returns
    -------
    StripValidity
    """
    _check_wing(wing)
    _checks.check_choice("method", method, set(METHODS))
    frequency = _checks.check_positive("frequency", frequency, "Hz")
    speed = _checks.check_positive("speed", speed, "m/s")
    if (tip_deflection is None) == (flapping_angle is None):
        raise TypeError("give exactly one of tip_deflection [m] and flapping_angle [rad]")
    if tip_deflection is not None:
        tip = _checks.check_nonnegative("tip_deflection", tip_deflection, "m")
    else:
        angle = _checks.as_float_array("flapping_angle", flapping_angle)
        bad = ~((angle >= 0.0) & (angle < 0.5 * math.pi))
        if bad.any():
            raise ValueError(
                f"flapping_angle must lie in [0, pi/2) rad, got {_checks._describe(angle, bad)}"
            )
        tip = np.asarray(wing.length) * np.tan(angle)
    shape = _broadcast(wing=wing.shape, frequency=frequency, speed=speed, tip=tip)
    chord = np.asarray(wing.width)
    ratio = np.broadcast_to(2.0 * math.pi * frequency * tip / speed, shape)
    k = np.broadcast_to(math.pi * frequency * chord / speed, shape)
    ar = np.broadcast_to(aspect_ratio(wing), shape)
    reason = np.zeros(shape, dtype=np.int8)
    # the lowest code wins: assign from the highest down
    reason[ar < MIN_ASPECT_RATIO] = 3
    reason[k > MAX_REDUCED_FREQUENCY] = 2
    reason[ratio > MAX_PLUNGE_RATIO[method]] = 1
    u_min = minimum_speed(
        np.broadcast_to(frequency, shape),
        np.broadcast_to(tip, shape),
        np.broadcast_to(chord, shape),
        method,
    )
    return StripValidity(
        reason=reason,
        plunge_ratio=ratio.copy(),
        reduced_frequency=k.copy(),
        aspect_ratio=ar.copy(),
        speed=np.broadcast_to(speed, shape).copy(),
        minimum_speed=u_min,
        method=method,
    )


def _check_wing(wing):
    if not isinstance(wing, Wing):
        raise TypeError(f"wing must be an ipmc.physics.geometry.Wing, got {type(wing).__name__}")


def _broadcast(**arrays):
    """The broadcast shape of the named arrays (or shapes), or a ValueError naming each."""
    return _checks.check_broadcastable(
        {
            name: value if isinstance(value, tuple) else np.shape(value)
            for name, value in arrays.items()
        }
    )
