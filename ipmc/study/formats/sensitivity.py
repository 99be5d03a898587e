"""The files of the sensitivity stage (``results/sensitivity/{species}.nc``,
``{species}_maps.nc``): the names their writers (:mod:`ipmc.stages.sensitivity`,
:mod:`ipmc.stages.sensitivity_surrogate`) and their reader (:mod:`ipmc.report`) share.

The solver's indices use the dims and names of :mod:`ipmc.analysis.sensitivity`
(``INDEX_DIM``, ``INDEX_LONG_NAMES``, ...); the file adds the operating point as global attrs
(:data:`POINT_ATTRS`), the Morris screening under :data:`MORRIS_PREFIX`, and the surrogate's
part: its posterior indices, its gate and its agreement with the solver (the constants below).
"""

from __future__ import annotations

from collections.abc import Mapping

__all__ = [
    "AGREE",
    "AGREEMENT",
    "ATTRS",
    "CHECK_STALLED_FRACTION",
    "DIRECT",
    "DIRECT_CONF",
    "GATE_PASSED",
    "GATE_REASON",
    "MORRIS_PREFIX",
    "N_AGREE",
    "N_CLIPPED",
    "N_INSIDE",
    "POINT_ATTRS",
    "POSTERIOR_VARIABLES",
    "Q2",
    "Q2_BY_SOURCE",
    "RESOLUTION",
    "SOURCE",
    "SOURCE_REASON",
    "STATUS",
    "VARIANCE_RATIO",
    "VARIANCE_RATIO_BY_SOURCE",
    "operating_point",
    "prefixed_name",
]

# --------------------------------------------------------------------------------------------
# The operating point and the Morris part
# --------------------------------------------------------------------------------------------

MORRIS_PREFIX = "morris"
"""Prefix of the Morris variables in the Sobol file (``morris_mu_star``, ...)."""

POINT_ATTRS = {
    "species": "species",
    "aero_method": "method",
    "voltage": "voltage",
    "pitch": "pitch_deg",
    "speed": "speed",
}
"""Global attributes of the Sobol result naming its species and operating point, by the cubes'
dimension names (:data:`ipmc.study.experiments.CONDITIONS`); the maps carry species, method,
pitch."""


def operating_point(attrs: Mapping) -> dict[str, object]:
    """The species and operating point a sensitivity file was computed at (``{dim: value}``,
    pitch [deg], speed [m/s], voltage [V]), from its global attributes."""
    return {dim: attrs[name] for dim, name in POINT_ATTRS.items() if name in attrs}


def prefixed_name(prefix: str, name: str) -> str:
    """The name of variable ``name`` of a part stored under ``prefix`` (``morris_mu_star``)."""
    return f"{prefix}_{name}"


# --------------------------------------------------------------------------------------------
# The surrogate part (ipmc.stages.sensitivity_surrogate)
# --------------------------------------------------------------------------------------------

# -- per (target, input, index) ---------------------------------------------------------------
POSTERIOR_VARIABLES = {
    "mean": "surrogate_mean",
    "lower": "surrogate_lower",
    "upper": "surrogate_upper",
    "var_gp": "surrogate_var_gp",
    "var_mc": "surrogate_var_mc",
    "point": "surrogate_point",
}
"""posterior_sobol's variables -> their names in the file (dims target, input, index)."""
DIRECT = "direct"
"""The solver's S1/ST on the ``index`` dim (the same numbers as ``S1``/``ST``)."""
DIRECT_CONF = "direct_conf"
AGREEMENT = "agreement"
"""Code of :data:`ipmc.analysis.sensitivity.AGREEMENT_CODES`."""
AGREE = "agree"
# -- per target ---------------------------------------------------------------------------------
N_AGREE = "n_agree"
N_INSIDE = "n_inside"
Q2 = "surrogate_q2"
"""Q^2 of the surrogate used, on the check points."""
VARIANCE_RATIO = "surrogate_variance_ratio"
Q2_BY_SOURCE = {"global": "surrogate_q2_global", "local": "surrogate_q2_local"}
VARIANCE_RATIO_BY_SOURCE = {
    "global": "surrogate_variance_ratio_global",
    "local": "surrogate_variance_ratio_local",
}
RESOLUTION = "surrogate_resolution"
"""``max(0, 1 - Q^2)``: the index below which the surrogate resolves no effect."""
GATE_PASSED = "surrogate_gate_passed"
GATE_REASON = "surrogate_gate_reason"
SOURCE = "surrogate_source"
"""``global``, ``local`` or ``none``."""
SOURCE_REASON = "surrogate_source_reason"
STATUS = "surrogate_status"
N_CLIPPED = "surrogate_n_clipped"
ATTRS = {
    "source_setting": "surrogate_source_setting",
    "q2_min": "q2_min",
    "n_check": "n_check",
    "check_seed": "check_seed",
    "n_realizations": "n_realizations",
    "posterior_seed": "posterior_seed",
    "n_base_surrogate": "n_base_surrogate",
    "agreement_rule": "agreement_rule",
    "local_surrogates": "local_surrogates",
}
"""The global attributes the surrogate part adds (``{key: attribute name}``): the settings of
the gate, the posterior and the local GPs (JSON, by target), and the agreement rule's text."""
# -- per species (no dimension) -----------------------------------------------------------------
CHECK_STALLED_FRACTION = "surrogate_check_stalled_fraction"
"""Fraction of the check points with separated flow in part of the cycle (NaN: not known)."""
