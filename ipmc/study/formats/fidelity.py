"""The files of the fidelity stage (``results/fidelity/``): the names their writers
(:mod:`ipmc.stages.fidelity`, :mod:`ipmc.stages.fidelity_fit`, :mod:`ipmc.stages.fidelity_points`,
:mod:`ipmc.stages.fidelity_sobol`) and their reader (:mod:`ipmc.report`) share.

- the UVLM runs: a point record (:data:`POINT_FORMAT`) in a block file of one job
  (:data:`BLOCK_FORMAT`, ``uvlm/{block}.json``);
- the cube ``{species}.nc``: both fidelities side by side (``uvlm_<name>`` of
  :data:`UVLM_OUTPUTS`, ``strip_<name>``), its global attrs :data:`CUBE_ATTRS`, the strip
  integration beside each UVLM kinematics (:data:`STRIP_METHOD`) and the rounding of an
  attached fraction (:data:`ATTACHED_ROUNDING`);
- the multi-fidelity surrogates ``{species}/{target}.nc`` of :data:`TARGETS` (stored by
  :mod:`ipmc.analysis.fidelity`, which names its own format);
- the species' operating points ``{species}/operating_points.nc`` (:data:`POINTS_FILE`,
  :data:`POINTS_FORMAT`), in the cube's layout;
- the UVLM-level Sobol indices ``{species}_sobol.nc`` and their :data:`INTERVAL_STATUS`.

A format identifier is a string written into files: it stays as it is when code moves (the
module path in it names where the format began).
"""

from __future__ import annotations

from collections.abc import Mapping

__all__ = [
    "ATTACHED_ROUNDING",
    "AUDITED",
    "BLOCK_FORMAT",
    "CUBE_ATTRS",
    "INTERVAL_STATUS",
    "NOT_AUDITED",
    "OPTIMISTIC",
    "POINTS_FILE",
    "POINTS_FORMAT",
    "POINT_FORMAT",
    "STRIP_METHOD",
    "TARGETS",
    "UVLM_OUTPUTS",
]

# --------------------------------------------------------------------------------------------
# UVLM runs, the cube and the surrogates
# --------------------------------------------------------------------------------------------

TARGETS = ("lift", "thrust", "net_lift_pair", "power")
"""Outputs with a multi-fidelity surrogate (both fidelities compute them)."""

STRIP_METHOD = {"rigid": "section75", "elastic": "strip"}
"""UVLM kinematics -> the strip integration it stands beside (the cube's ``strip_method``)."""

ATTACHED_ROUNDING = 1e-9
"""An attached fraction within this of ``attached_min`` counts as reaching it (the strip
method's Gauss-weighted mean of a fully attached wing is 1 - 1e-16)."""

POINT_FORMAT = "ipmc.stages.fidelity/point-1"
"""Identifier of a UVLM point record (:func:`ipmc.stages.fidelity.run_uvlm_point`)."""

BLOCK_FORMAT = "ipmc.stages.fidelity/block-1"
"""Identifier of a file of one UVLM job's point records
(:func:`ipmc.stages.fidelity.run_uvlm_block`)."""

CUBE_ATTRS = ("species", "kinematics", "strip_method", "fixed_inputs", "uvlm_settings",
              "uvlm_run_time_total", "n_points")  # fmt: skip
"""Global attributes of the cube (:func:`ipmc.stages.fidelity.fidelity_cube`) that its readers
use (the report)."""

UVLM_OUTPUTS: Mapping[str, tuple[str, str]] = {
    "lift": ("N", "cycle-mean lift of one wing (inviscid plus the strip model's friction)"),
    "thrust": ("N", "cycle-mean thrust of one wing (inviscid plus the strip model's friction)"),
    "power": ("W", "cycle-mean aerodynamic input power of one wing (the friction does no work)"),
    "net_lift_pair": ("N", "net lift of a pair of wings 2 (lift - wing_mass g)"),
    "lift_inviscid": ("N", "cycle-mean inviscid lift of one wing"),
    "thrust_inviscid": ("N", "cycle-mean inviscid thrust of one wing"),
    "power_inviscid": ("W", "cycle-mean inviscid aerodynamic input power of one wing"),
    "lift_friction": ("N", "the strip model's friction drag resolved into lift"),
    "thrust_friction": ("N", "the strip model's friction drag resolved into thrust"),
    "lift_amplitude": ("N", "amplitude of the first lift harmonic"),
    "frequency": ("Hz", "flapping frequency (first-mode resonance peak of |W(f)|)"),
    "flapping_angle": ("degree", "flapping angle atan(|W(L_f)| / L_f)"),
    "tip_deflection": ("m", "tip deflection amplitude |W(L_f)| at the operating point"),
    "wing_mass": ("kg", "mass of one wing rho b h L_t"),
    "run_time": ("s", "wall time of the UVLM run"),
}
"""Outputs of a UVLM point (cube variables ``uvlm_<name>``), name -> (units, long_name)."""

# --------------------------------------------------------------------------------------------
# The species' operating points
# --------------------------------------------------------------------------------------------

POINTS_FORMAT = "ipmc.stages.fidelity_points/operating-points-1"
"""Value of the ``format`` attribute of an operating-points file (its readers check it)."""

POINTS_FILE = "operating_points.nc"
"""Name of the file of one species (``results/fidelity/{species}/operating_points.nc``)."""

# --------------------------------------------------------------------------------------------
# UVLM-level Sobol indices
# --------------------------------------------------------------------------------------------

AUDITED = "coverage met"
OPTIMISTIC = "intervals optimistic"
NOT_AUDITED = "not audited"
"""Values of ``interval_status``: the held-out 90 % coverage reaches ``coverage_min``, falls
below it, or is unknown (no attached held-out point)."""

INTERVAL_STATUS = "interval_status"
"""The per-target variable holding :data:`AUDITED`, :data:`OPTIMISTIC` or :data:`NOT_AUDITED`
(the report reads it through this name)."""
