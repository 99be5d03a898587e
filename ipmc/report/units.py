"""Display units of the report: the report's only unit conversion.

The study files are SI with UDUNITS spellings (``m s-1``, ``degree``); the report shows
gram-force, millimetres, degrees and m/s. :func:`convert` converts between the pairs it knows
and refuses the others, so a number is never shown in a unit it was not converted to.

One set of units for a reader (:data:`DISPLAY_UNITS`, :func:`display_unit`): forces in mN
(lift also in gf), angles in deg, power in mW, everywhere in the report; a number read in N,
W or rad is shown converted, never in the file's unit.
"""

from __future__ import annotations

import numpy as np

from ipmc.physics.units import GRAM_FORCE

__all__ = ["DISPLAY_UNITS", "FORBIDDEN_UNITS", "canonical_unit", "convert", "display_unit"]

# Conversion factors from the files' SI units to the report's display units.
_SCALE: dict[tuple[str, str], float] = {
    ("m", "mm"): 1e3,
    ("m", "µm"): 1e6,
    ("N", "gf"): 1.0 / GRAM_FORCE,
    ("N", "mN"): 1e3,
    ("kg", "mg"): 1e6,
    ("kg", "g"): 1e3,
    ("Pa", "GPa"): 1e-9,
    ("W", "mW"): 1e3,
    ("1", "%"): 1e2,
}
_ALIASES = {
    "m s-1": "m/s",
    "m/s": "m/s",
    "meter": "m",
    "metre": "m",
    "degrees": "deg",
    "degree": "deg",
    "radian": "rad",
    "radians": "rad",
    "newton": "N",
    "hertz": "Hz",
    "": "1",
    "dimensionless": "1",
}


DISPLAY_UNITS: dict[str, str] = {"N": "mN", "W": "mW", "rad": "deg"}
"""The report's unit of a quantity read in a file unit (the keys); other units stay as read."""

FORBIDDEN_UNITS = frozenset(DISPLAY_UNITS)
"""Units no number of the report is shown in (``tests/unit/test_report_units.py`` scans the
generated HTML for them, and :func:`ipmc.report.figures.common.axis_label` refuses them)."""


def display_unit(unit: str | None) -> str:
    """The report's unit for a value read in ``unit``: ``'N'`` -> ``'mN'``, ``'W'`` -> ``'mW'``,
    ``'radian'`` -> ``'deg'``; any other unit in its report spelling (:func:`canonical_unit`)."""
    unit = canonical_unit(unit)
    return DISPLAY_UNITS.get(unit, unit)


def canonical_unit(unit: str | None) -> str:
    """The report's spelling of a UDUNITS string (``'m s-1'`` -> ``'m/s'``, ``''`` -> ``'1'``)."""
    unit = "" if unit is None else str(unit).strip()
    return _ALIASES.get(unit, unit)


def convert(values, from_unit: str | None, to_unit: str | None):
    """``values`` (float array) converted from ``from_unit`` to ``to_unit``.

    Angles convert between ``rad`` and ``deg``; the other pairs are those of ``_SCALE`` (both
    directions). Equal units, or ``to_unit=None``, return the values unchanged; an unknown pair
    raises ``ValueError``.
    """
    src, dst = canonical_unit(from_unit), canonical_unit(to_unit) if to_unit else None
    arr = np.asarray(values, dtype=float)
    if dst is None or src == dst:
        return arr
    if (src, dst) == ("rad", "deg"):
        return np.rad2deg(arr)
    if (src, dst) == ("deg", "rad"):
        return np.deg2rad(arr)
    if (src, dst) in _SCALE:
        return arr * _SCALE[(src, dst)]
    if (dst, src) in _SCALE:
        return arr / _SCALE[(dst, src)]
    raise ValueError(f"no conversion from {from_unit!r} to {to_unit!r}")
