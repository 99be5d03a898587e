"""Unit conversions: the one place where degrees, hertz and gram-force are converted.

Everything inside :mod:`ipmc` is SI with angles in radians and frequencies in hertz; the
command line and the report convert at their boundary with these helpers.
"""

from __future__ import annotations

import numpy as np

STANDARD_GRAVITY = 9.80665
"""Standard acceleration of gravity [m/s^2] (CGPM 1901); 1 gf = 9.80665e-3 N."""

GRAM_FORCE = STANDARD_GRAVITY * 1e-3
"""One gram-force in newtons [N]."""


def deg_to_rad(angle):
    """Convert an angle from degrees to radians."""
    return np.deg2rad(angle)


def rad_to_deg(angle):
    """Convert an angle from radians to degrees."""
    return np.rad2deg(angle)


def hz_to_rad_s(frequency):
    """Convert a frequency [Hz] to an angular frequency [rad/s]."""
    return 2.0 * np.pi * np.asarray(frequency)


def rad_s_to_hz(omega):
    """Convert an angular frequency [rad/s] to a frequency [Hz]."""
    return np.asarray(omega) / (2.0 * np.pi)


def newton_to_gram_force(force):
    """Convert a force [N] to gram-force [gf]."""
    return np.asarray(force) / GRAM_FORCE


def gram_force_to_newton(force):
    """Convert a force [gf] to newtons [N]."""
    return np.asarray(force) * GRAM_FORCE
