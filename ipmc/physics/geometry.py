"""Wing geometry: a rectangular IPMC cantilever strip (the seed's species are in :mod:`ipmc.seed`).

The wing is clamped at ``x = 0`` over a clamp length ``L_c`` and free over ``L_f`` (``length``);
the electrode covers the total length ``L_t = L_f + L_c`` (model.md sec. 1).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ipmc.physics import checks as _checks


@dataclass(frozen=True)
class Wing:
    """Geometry of a rectangular IPMC wing (cantilever strip), SI units.

    Every field may be a scalar or a numpy array; the arrays broadcast with each other (and
    with the material's fields, the frequency and the voltage in :mod:`ipmc.physics.structure`).
    Scalars are stored as ``float``, arrays as read-only float arrays (copies of the input).

    Parameters
    ----------
    length : float or array_like
        Free (unclamped) length ``L_f`` [m], > 0.
    width : float or array_like
        Width ``b`` [m], > 0 (the chord of the aerodynamic strips).
    thickness : float or array_like
        Thickness ``h`` [m], > 0.
    clamp_length : float or array_like
        Clamped, electroded length ``L_c`` [m], >= 0. Default 0 [choice]. It adds to the
        electrode area (capacitance) and to the mass, not to the free length.
    """

    length: float | np.ndarray
    width: float | np.ndarray
    thickness: float | np.ndarray
    clamp_length: float | np.ndarray = 0.0

    def __post_init__(self):
        checks = {
            "length": _checks.check_positive,
            "width": _checks.check_positive,
            "thickness": _checks.check_positive,
            "clamp_length": _checks.check_nonnegative,
        }
        for name, check in checks.items():
            value = check(f"Wing.{name}", getattr(self, name), "m")
            object.__setattr__(self, name, _checks.frozen_value(value))
        _checks.check_broadcastable(
            {f"Wing.{f.name}": np.shape(getattr(self, f.name)) for f in fields(self)}
        )

    @property
    def shape(self) -> tuple[int, ...]:
        """Broadcast shape of the fields."""
        return np.broadcast_shapes(*(np.shape(getattr(self, f.name)) for f in fields(self)))

    @property
    def total_length(self):
        """Electroded total length ``L_t = L_f + L_c`` [m]."""
        return np.asarray(self.length) + np.asarray(self.clamp_length)

    @property
    def planform_area(self):
        """Free planform area ``L_f b`` [m^2] (the aerodynamic area of one wing)."""
        return np.asarray(self.length) * np.asarray(self.width)
