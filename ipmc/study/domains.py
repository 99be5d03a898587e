"""The allowed range of every model input, written once: config checks, CLI and domain masking.

:data:`DOMAINS` maps an input's name (the config key, the CLI option without ``--``) to its
:class:`Domain`: an interval in the units of the config file and of the command line (SI,
except angles in degrees), the UDUNITS units and a long name. Its users:

- the JSON schema ``workflow/schemas/config.schema.yaml``: every bounded number that is one of
  these inputs carries ``x-domain: <name>`` and the table's bounds;
  ``tests/unit/test_domains.py`` fails with a diff when a bound or its description disagrees
  (the schema stays the hand-written, commented document that Snakemake's ``validate`` and
  the users read; the test keeps it honest);
- :mod:`ipmc.study.config`: sweep values, absolute Monte-Carlo bounds and calibration bounds;
- :mod:`ipmc.study.experiments` (:data:`~ipmc.study.experiments.PARAMETERS`, the inputs a study
  may vary) and :mod:`ipmc.study.cube`, which masks a point outside the table instead of
  evaluating it;
- :mod:`ipmc.cli`, whose options are parsed by :func:`Domain.parse`.

The physics' own checks (``__post_init__`` of the dataclasses, ``check_int_at_least`` in the
solvers) stay: they are the physics' domain (finite, > 0, ...). The table lies inside it and
is often narrower: a bound that is not the physics' is a plausibility limit of the project,
named by its reason below (``tests/unit/test_domains.py`` shows that the two agree where
they overlap).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

__all__ = ["DOMAINS", "Domain"]


@dataclass(frozen=True)
class Domain:
    """The allowed values of one input: ``lower .. upper`` in config units, finite.

    Attributes
    ----------
    group : str
        Where the input belongs: ``material`` (:class:`ipmc.physics.material.IPMC`),
        ``geometry`` (:class:`ipmc.physics.geometry.Wing`), ``aero``
        (:class:`ipmc.physics.aero.AeroParams`), ``condition`` (operating conditions) or
        ``discretisation`` (the solvers' counts).
    units : str
        UDUNITS units of the value in the config and on the command line (``degree``, not rad).
    long_name : str
        What the input is (the cubes' ``long_name``).
    lower, upper : float
        Bounds; ``upper = inf`` means any finite value above ``lower``.
    lower_inclusive, upper_inclusive : bool
        Whether the bound itself is allowed.
    integer : bool
        Whether only whole numbers are allowed (the counts).
    """

    group: str
    units: str
    long_name: str
    lower: float
    upper: float = math.inf
    lower_inclusive: bool = False
    upper_inclusive: bool = True
    integer: bool = False

    @property
    def interval(self) -> str:
        """The interval in mathematical notation, e.g. ``(0, 7]``, ``[16, 3600]``, ``(0, inf)``."""
        closed = self.upper_inclusive and math.isfinite(self.upper)
        return (
            f"{'[' if self.lower_inclusive else '('}{_number(self.lower)}, "
            f"{_number(self.upper)}{']' if closed else ')'}"
        )

    @property
    def allowed(self) -> str:
        """What is allowed, for messages: ``an integer in [16, 3600]``, ``(0, 7] V``."""
        units = "" if self.units == "1" else f" {self.units}"
        return f"an integer in {self.interval}" if self.integer else f"{self.interval}{units}"

    def contains(self, value) -> np.ndarray:
        """Whether each entry of ``value`` lies in the domain (NaN and +-inf never do)."""
        v = np.asarray(value, dtype=float)
        with np.errstate(invalid="ignore"):
            ok = np.isfinite(v)
            ok &= (v >= self.lower) if self.lower_inclusive else (v > self.lower)
            ok &= (v <= self.upper) if self.upper_inclusive else (v < self.upper)
            if self.integer:
                ok &= np.where(ok, v, 0.0) == np.round(np.where(ok, v, 0.0))
        return ok

    def check(self, name: str, value):
        """``value`` if it lies in the domain, else a ValueError naming ``name`` and the domain.

        A TypeError for a value that is not a (real) number, or a non-integer for a count.
        """
        if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
            kind = "an integer" if self.integer else "a number"
            raise TypeError(f"{name} must be {kind}, got {value!r}")
        if self.integer and not isinstance(value, int | np.integer):
            raise TypeError(f"{name} must be an integer, got {value!r}")
        if not bool(self.contains(value)):
            raise ValueError(f"{name} = {value!r} is {self._fault(value)}")
        return value

    def parse(self, text: str):
        """A command-line value: ``text`` as an int (counts) or float, checked (ValueError)."""
        # Python's int() and float() also read "1_0" (as 10), " 5 " and non-ASCII digits
        # ("\u0665" as 5): a command-line number is the plain ASCII form only
        pattern = _INTEGER if self.integer else _NUMBER
        if pattern.fullmatch(text) is None and text.lower().lstrip("+-") not in _NON_FINITE:
            kind = "an integer" if self.integer else "a number"
            raise ValueError(
                f"{_shown(text)} is not {kind}; allowed: {self.allowed} ({self.long_name}), "
                "in plain ASCII digits (no '_' separators, no spaces)"
            )
        # (an integer of more than 18 digits is out of every count's range: read as a float,
        # which has no 4300-digit limit)
        value = int(text) if self.integer and len(text) <= 18 else float(text)
        if not bool(self.contains(value)):
            shown = text if len(text) <= SHOWN_CHARACTERS else _shown(text)
            raise ValueError(f"{shown} is {self._fault(value)}")
        return value

    def _fault(self, value) -> str:
        what = "not a finite number" if not math.isfinite(value) else "out of range"
        return f"{what}; allowed: {self.allowed} ({self.long_name})"


_INTEGER = re.compile(r"[+-]?[0-9]+")
# (no nested or adjacent optional repeats: linear time on a 100 kB argument, no backtracking)
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NON_FINITE = {"inf", "infinity", "nan"}  # read, then refused as not finite by name
SHOWN_CHARACTERS = 40
"""The most characters of a bad value a message repeats (a 100 kB argument is not echoed)."""


def _shown(text: str) -> str:
    """``text`` quoted for a message, cut to :data:`SHOWN_CHARACTERS` with its length."""
    if len(text) <= SHOWN_CHARACTERS:
        return repr(text)
    return f"{text[:SHOWN_CHARACTERS]!r}... ({len(text)} characters)"


def _number(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:g}"


def _count(long_name: str, lower: int, upper: int) -> Domain:
    return Domain("discretisation", "1", long_name, lower, upper, True, True, integer=True)


_MATERIAL = "material"
_GEOMETRY = "geometry"
_AERO = "aero"
_CONDITION = "condition"

DOMAINS: Mapping[str, Domain] = {
    # discretisation: the physics needs n_phase >= 16 (ipmc.physics.wing.performance: the
    # harmonic fit of the loads), n_strips >= 1, n_modes >= 1; model.md sec. 1 asks for >= 4
    # modes. Upper bounds cap the cost: 3600 phases is 0.1 deg of the cycle, 500 strips and 50
    # modes are far beyond convergence (docs/model.md sec. 4); above them a point costs
    # seconds and a CLI call gigabytes.
    "n_modes": _count("number of assumed clamped-free modes", 4, 50),
    "n_phase": _count("phases per flapping cycle", 16, 3600),
    "n_strips": _count("span strips of the strip method", 1, 500),
    # the UVLM lattice and time stepping (ipmc.physics.uvlm_lattice, its own limits): a run of
    # 64 x 64 panels or 512 steps per cycle costs minutes to hours; the converged defaults are
    # 3 x 8 panels, 32 steps, 2 cycles (docs/model.md sec. 6.2)
    "n_chordwise": _count("chordwise panels per wing of the UVLM lattice", 1, 64),
    "n_spanwise": _count("spanwise panels per wing of the UVLM lattice", 1, 64),
    "steps_per_cycle": _count("UVLM time steps per flapping cycle", 8, 512),
    "n_cycles": _count("flapping cycles of a UVLM run", 1, 20),
    # material (> 0 or >= 0 is the physics'; the upper bounds are far outside any IPMC and
    # stop a typo of exponent, e.g. 4.5e+18 Pa)
    "density": Domain(_MATERIAL, "kg m-3", "IPMC mass density", 0.0, 20000.0),
    "youngs_modulus": Domain(_MATERIAL, "Pa", "IPMC storage (Young's) modulus", 0.0, 1.0e12),
    "loss_factor": Domain(_MATERIAL, "1", "IPMC hysteretic loss factor", 0.0, 10.0, True),
    "strain_scale": Domain(_MATERIAL, "1", "scale k_d of the seed's strain coefficient", 0.0, 1.0),
    "permittivity": Domain(_MATERIAL, "F m-1", "IPMC dielectric permittivity", 0.0, 1000.0),
    # geometry: the physics' own domain (the species fix the nominal values)
    "length": Domain(_GEOMETRY, "m", "free wing length L_f", 0.0),
    "width": Domain(_GEOMETRY, "m", "wing width (chord) b", 0.0),
    "thickness": Domain(_GEOMETRY, "m", "IPMC thickness h", 0.0),
    "clamp_length": Domain(_GEOMETRY, "m", "clamped electroded length L_c", 0.0, math.inf, True),
    # aerodynamics (angles in degrees; the physics takes radians)
    "air_density": Domain(_AERO, "kg m-3", "air density", 0.0, 100.0),
    "zero_lift_angle": Domain(
        _AERO, "degree", "zero-lift angle alpha0 of the section", -30.0, 30.0, True
    ),
    "suction_efficiency": Domain(
        _AERO, "1", "leading-edge suction efficiency eta_s", 0.0, 1.0, True
    ),
    "friction": Domain(_AERO, "1", "constant skin-friction drag coefficient", 0.0, 1.0, True),
    "kinematic_viscosity": Domain(_AERO, "m2 s-1", "kinematic viscosity of air", 0.0, 1.0e-2),
    "moment_coefficient": Domain(
        _AERO, "1", "section moment coefficient about the aerodynamic centre", -1.0, 1.0, True
    ),
    # stall off is null in the config (-inf/+inf in the physics), never an infinite number
    "stall_angle_max": Domain(_AERO, "degree", "upper stall angle of alpha_LE", -90.0, 90.0, True),
    "stall_angle_min": Domain(_AERO, "degree", "lower stall angle of alpha_LE", -90.0, 90.0, True),
    "crossflow_drag": Domain(
        _AERO, "1", "cross-flow drag coefficient of the separated plate", 0.0, 10.0, True
    ),
    # operating conditions: EMI-Tf ionic-liquid IPMCs work up to 7 V (seed sec. 1); the pitch
    # range covers the seed's sweeps (0-15 deg) with margin; 100 m/s and 1 kHz are far above
    # any flapping IPMC wing
    "voltage": Domain(_CONDITION, "V", "amplitude of the harmonic drive voltage", 0.0, 7.0),
    "pitch": Domain(
        _CONDITION, "degree", "pitch angle of the flapping axis theta_a", -45.0, 45.0, True
    ),
    "speed": Domain(_CONDITION, "m s-1", "flight speed U", 0.0, 100.0),
    "frequency": Domain(_CONDITION, "Hz", "drive frequency", 0.0, 1000.0),
}
"""Input name -> :class:`Domain`, in config units (SI, angles in degrees)."""
