"""The files of the design search (stage ``design``, ``results/design/``): the names their
writer (:mod:`ipmc.stages.design_search`, :mod:`ipmc.stages.design_search_files`,
:mod:`ipmc.stages.design_search_uvlm`) and their reader (:mod:`ipmc.report`) share.

The search's vocabulary comes first, since every file is labelled with it: the design
variables (:data:`VARIABLES`, with their units inside the search and in the files), the outputs
(:data:`OUTPUTS`), the fronts (:data:`FRONTS`), the chunk counts (:data:`COUNTS`) and the picks
(:data:`PICKS`); :mod:`ipmc.analysis.design_search` computes with them. Then the files:
``sample.nc`` (:data:`SAMPLE_OUTPUTS`, :data:`FEASIBILITY_MASKS`), ``front.nc``
(:data:`FRONT_NAMES`, :data:`FRONT_ATTRS`) and ``uvlm.nc`` (:data:`UVLM_NAMES`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

__all__ = [
    "CONDITIONS",
    "COUNTS",
    "DESIGN_FIELDS",
    "FEASIBILITY_MASKS",
    "FLAG_NAMES",
    "FRONTS",
    "FRONT_ATTRS",
    "FRONT_NAMES",
    "GEOMETRY",
    "MF_BLOCK_FORMAT",
    "MF_DOMAIN_REASONS",
    "MF_SPLITS",
    "MF_UVLM_OUTPUTS",
    "OUTPUTS",
    "PICKS",
    "ROBUST_FIELDS",
    "SAMPLE_OUTPUTS",
    "SPECIES_PREFIX",
    "STATS",
    "STRUCTURES",
    "STRUCTURE_CODES",
    "UVLM_COMPARED",
    "UVLM_NAMES",
    "UVLM_RATIOS",
    "VARIABLES",
    "VERIFIED_ATTRS",
    "VERIFIED_NAMES",
    "VERIFIED_VARIABLES",
    "Variable",
]

# --------------------------------------------------------------------------------------------
# The search's vocabulary
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Variable:
    """A design variable: which object it belongs to, its units inside and at the edges."""

    group: str
    units: str
    edge_units: str
    long_name: str


VARIABLES: Mapping[str, Variable] = {
    "length": Variable("geometry", "m", "m", "free wing length L_f"),
    "width": Variable("geometry", "m", "m", "wing width (chord) b"),
    "thickness": Variable("geometry", "m", "m", "IPMC thickness h"),
    "clamp_length": Variable("geometry", "m", "m", "clamped electroded length L_c"),
    "voltage": Variable("condition", "V", "V", "amplitude of the harmonic drive voltage"),
    "pitch": Variable("condition", "rad", "degree", "pitch angle of the flapping axis theta_a"),
    "speed": Variable("condition", "m s-1", "m s-1", "flight speed U"),
}
"""The design variables in box order (geometry first), name -> :class:`Variable`."""

GEOMETRY = tuple(name for name, v in VARIABLES.items() if v.group == "geometry")
"""The wing's variables (length, width, thickness, clamp length), in box order."""

CONDITIONS = tuple(name for name, v in VARIABLES.items() if v.group == "condition")
"""The operating point's variables (voltage, pitch, speed), in box order."""

OUTPUTS: Mapping[str, tuple[str, str]] = {
    "net_lift_pair": ("N", "net lift of a pair of wings 2 (lift - wing_mass g)"),
    "power_pair": ("W", "cycle-mean aerodynamic input power of a pair of wings 2 power"),
    "lift": ("N", "cycle-mean lift of one wing"),
    "thrust": ("N", "cycle-mean thrust of one wing"),
    "power": ("W", "cycle-mean aerodynamic input power of one wing"),
    "flapping_angle": ("rad", "flapping angle atan(|W(L_f)| / L_f)"),
    "frequency": ("Hz", "flapping frequency (first-mode resonance peak of |W(f)|)"),
    "tip_deflection": ("m", "tip deflection amplitude |W(L_f)|"),
    "attached_fraction": ("1", "fraction of the cycle with attached flow"),
    "wing_mass": ("kg", "mass of one wing rho b h L_t"),
    "aspect_ratio": ("1", "aspect ratio of the pair 2 L_f / b"),
    "strip_validity": (
        "1",
        "the strip theory's validity code of the point (ipmc.physics.validity.REASONS: 0 inside "
        "the domain; elsewhere every other output is NaN, so the point is on no front)",
    ),
    "structure": (
        "1",
        "the structural model of the point (STRUCTURE_CODES: 0 the linear beam, 1 re-evaluated "
        "by the in-air fast large-amplitude model, 2 beyond the fast model's reach: every other "
        "output NaN, on no front)",
    ),
}
"""Outputs of :func:`ipmc.analysis.design_search.space.evaluate`, name -> (units inside,
long_name); angles in rad inside."""

STRUCTURES = ("linear", "large_amplitude")
"""Values of ``design.structure``: the linear beam everywhere, or the in-air fast
large-amplitude model for the points whose linear flapping angle exceeds the small-slope
threshold (``ipmc.physics.nonlinear_air``; docs/model.md sec. 9.8)."""

STRUCTURE_CODES = {0: "linear", 1: "large_amplitude", 2: "beyond_fast_model"}
"""The output ``structure`` per point: the linear beam's outputs; the fast model's; none (the
linear flapping angle beyond the fast model's measured reach, or its fixed point not
converged)."""

FRONTS = ("self_propelled", "towed")
"""The two fronts: with ``thrust >= 0`` (the main one) and without (towed or gliding wings)."""

COUNTS = (
    "n_points",
    "n_self_propelled",
    "n_lifts",
    "n_valid",
    "n_feasible",
    "n_feasible_towed",
    "n_negative_power",
    "n_negative_power_feasible_towed",
    "n_outside_strip_validity",
    "n_large_amplitude",
    "n_beyond_fast_model",
)
"""Counts a chunk records (summed by :func:`ipmc.analysis.design_search.search.merge_candidates`):
every point, thrust >= 0, net lift > 0, flapping angle within the limit, all three, the towed
constraints, power < 0, power < 0 among the towed-feasible points, the points excluded as
outside the strip theory's validity domain (:func:`ipmc.study.validity.valid_points`), the
points re-evaluated by the in-air fast large-amplitude model (output ``structure`` 1 or 2) and
those of them beyond its reach (``structure`` 2, on no front)."""

PICKS = ("most_net_lift", "least_power", "best_lift_per_power", "lowest_voltage", "most_robust")
"""Names of the picked designs, in report order."""

# --------------------------------------------------------------------------------------------
# sample.nc
# --------------------------------------------------------------------------------------------

SAMPLE_OUTPUTS = (
    "net_lift_pair",
    "power_pair",
    "lift",
    "thrust",
    "flapping_angle",
    "frequency",
    "tip_deflection",
    "attached_fraction",
)
"""Outputs of the sample cube on ``(geometry, condition)`` (``power`` = power_pair / 2 left out)."""

FEASIBILITY_MASKS = {1: "self_propelled", 2: "lifts", 4: "valid"}
"""Bits of the sample cube's ``feasibility``: thrust >= 0, net lift of the pair > 0, flapping
angle within the validity limit (7: feasible on the main front, 6: on the towed one)."""

# --------------------------------------------------------------------------------------------
# front.nc
# --------------------------------------------------------------------------------------------

FLAG_NAMES = {
    "self_propelled": "thrust >= 0",
    "lifts": "net lift of the pair > 0",
    "valid": "flapping angle <= the model-validity limit",
}
"""The constraint flags of a design, name -> long_name."""

DESIGN_FIELDS = (*VARIABLES, *OUTPUTS, *FLAG_NAMES, "origin")
"""front.nc's variables along ``design`` taken from the fronts as they are."""

ROBUST_FIELDS = ("p_success", "p_success_lower", "p_success_upper", "p_valid")
"""front.nc's robustness variables along ``design`` (NaN on the towed front)."""

STATS = ("net_lift_pair_stats", "power_pair_stats")
"""front.nc's statistics under uncertainty, ``(design, statistic)``."""

SPECIES_PREFIX = "species_"
"""Prefix of front.nc's variables along ``species`` (``species_thrust``, ...)."""

FRONT_NAMES = (
    *DESIGN_FIELDS,
    "u",
    "design_front",
    "at_bound",
    "physical_limit",
    "negative_power",
    "at_validity_limit",
    "outside_validity",
    *ROBUST_FIELDS,
    "n_draws_valid",
    *STATS,
    "pick_design",
    "pick_bounds",
    *(f"{SPECIES_PREFIX}{n}" for n in (*VARIABLES, *OUTPUTS, *FLAG_NAMES, "in_box")),
    *(f"{SPECIES_PREFIX}{n}" for n in ("front_net_lift_at_power", "front_power_at_net_lift")),
    "variable_name",
    "front_name",
    "pick_name",
    "species_name",
    "statistic_name",
)
"""Every variable and coordinate of front.nc
(:func:`ipmc.stages.design_search_files.front_cube`; the report reads them by these names)."""

FRONT_ATTRS = (
    *COUNTS,
    *(f"n_designs_{name}" for name in FRONTS),
    "objectives",
    "constraints_self_propelled",
    "constraints_towed",
    "max_flapping_angle_deg",
    "structure",
    "small_slope_deg",
    "small_slope_tolerance",
    "fast_limit_deg",
    "bound_tol",
    "negative_power_note",
    "species_operating_point",
    "robustness_n_samples",
    "robustness_design",
    "robustness_seed",
    "robustness_uncertain_inputs",
    "robustness_study",
    "robustness_conf_level",
    "robustness_interval",
)
"""The global attrs of front.nc besides the provenance
(:func:`ipmc.stages.design_search.run_design_front`; the report reads them by these names)."""

# --------------------------------------------------------------------------------------------
# uvlm.nc
# --------------------------------------------------------------------------------------------

UVLM_COMPARED = {
    "lift": ("N", "cycle-mean lift per wing"),
    "thrust": ("N", "cycle-mean thrust per wing"),
    "net_lift_pair": ("N", "net lift of the pair"),
    "power_pair": ("W", "input power of the pair"),
}
"""The outputs uvlm.nc gives at both fidelities (``uvlm_<name>``, ``strip_<name>``), name ->
(units, long_name)."""

UVLM_RATIOS = ("lift", "power_pair")
"""The outputs uvlm.nc gives as UVLM / strip ratios (``ratio_<name>``)."""

UVLM_NAMES = (
    *(f"uvlm_{n}" for n in UVLM_COMPARED),
    *(f"strip_{n}" for n in UVLM_COMPARED),
    *(f"ratio_{n}" for n in UVLM_RATIOS),
    "strip_attached_fraction",
    "strip_separated",
    "design_index",
    "pick_name",
)
"""The variables of ``uvlm.nc`` along ``pick`` (the report reads them by these names)."""

# --------------------------------------------------------------------------------------------
# The multi-fidelity UVLM-level search: mf/points.nc, mf/uvlm/{round}_{block}.json,
# mf/rounds/{round}.nc, mf/search.nc, mf_audit.nc and the verified front in front.nc
# --------------------------------------------------------------------------------------------

MF_BLOCK_FORMAT = "ipmc.stages.design_mf/block-1"
"""Identifier of a file of one UVLM job of the search
(:func:`ipmc.stages.design_mf.run_mf_uvlm`)."""

MF_DOMAIN_REASONS: Mapping[int, str] = {
    0: "in_domain",
    1: "not_converged",
    2: "separated",
    3: "strip_invalid",
    5: "beyond_fast_model",
}
"""Why a drawn point is outside the design-space surrogate's domain (counted in points.nc as
``{initial,holdout,candidate}_n_<name>``): 1 the coupled strip solve did not converge, 2 the strip
flow separates in part of the cycle, 3 outside the strip theory's validity domain, 5 beyond the
fast large-amplitude model's reach (output ``structure`` 2: no motion to fly; a point the fast
model re-evaluated, ``structure`` 1, is flown by the UVLM at that model's motion). Code 4 is the
candidates' flapping angle beyond the limit (``candidate_n_flapping_angle_above_limit``)."""

MF_UVLM_OUTPUTS: Mapping[str, tuple[str, str]] = {
    "lift": ("N", "cycle-mean lift of one wing, UVLM level (inviscid plus the strip friction)"),
    "thrust": ("N", "cycle-mean thrust of one wing, UVLM level"),
    "power": ("W", "cycle-mean aerodynamic input power of one wing, UVLM"),
    "net_lift_pair": ("N", "net lift of a pair of wings 2 (lift - wing_mass g), UVLM level"),
    "power_pair": ("W", "aerodynamic input power of a pair of wings, UVLM"),
    "flapping_angle": ("rad", "flapping angle of the coupled motion"),
}
"""Outputs of one UVLM run of the search, name -> (units, long_name)."""

MF_SPLITS = ("initial", "holdout", "acquired")
"""``split`` of a run: the initial space-filling set, the held-out set, a round's batch."""

VERIFIED_VARIABLES = (
    "thrust_uvlm",
    "net_lift_pair_uvlm",
    "power_pair_uvlm",
    "thrust_mf_lower",
    "thrust_mf_upper",
    "net_lift_pair_mf_lower",
    "net_lift_pair_mf_upper",
    "power_pair_mf_lower",
    "power_pair_mf_upper",
)
"""Per design of the verified front in front.nc (dim ``verified``): the direct UVLM runs and the
surrogate's 90 % bounds."""

VERIFIED_NAMES = (
    *VERIFIED_VARIABLES,
    *(f"verified_{name}" for name in VARIABLES),
    *(f"closest_{name}_uvlm" for name in ("thrust", "net_lift_pair", "power_pair")),
    *(f"closest_{name}" for name in VARIABLES),
    *(
        f"audit_{name}"
        for name in (
            "coverage_90",
            "coverage_90_uncalibrated",
            "coverage_90_uvlm_gp",
            "rmse_mf",
            "rmse_strip",
            "rmse_uvlm_gp",
            "interval_scale",
            "target",
            "n_train",
            "n_holdout",
        )
    ),
    "uvlm_runs_initial",
    "uvlm_runs_holdout",
    "uvlm_runs_acquired",
)
"""front.nc's variables of the UVLM-level search (:func:`ipmc.stages.design_mf_audit.
run_design_front_verified`): the verified front (dim ``verified``), the closest design, the
held-out audit (dim ``target``) and the UVLM runs per round (dim ``round``)."""

VERIFIED_ATTRS = (
    "strip_front_label",
    "strip_front_checked_n",
    "strip_front_refuted_n",
    "strip_front_refuted_fraction",
    "mf_ran",
    "n_verified",
    "binding_constraint",
    "n_uvlm_runs",
    "candidate_n_drawn",
    "candidate_n_not_converged",
    "candidate_n_separated",
    "candidate_n_strip_invalid",
    "candidate_n_flapping_angle_above_limit",
)
"""front.nc's global attrs of the UVLM-level search (the candidates' counts: drawn and excluded
per reason)."""
