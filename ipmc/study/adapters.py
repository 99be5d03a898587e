"""Adapters from the study layer's inputs to the physics' objects.

The config's ``model`` section (angles in degrees, ``null`` for an absent stall angle) becomes
:class:`~ipmc.physics.aero.AeroParams` and :class:`~ipmc.physics.material.IPMC`
(:func:`aero_params`, :func:`nominal_model`); a dict of named input arrays becomes a
:class:`~ipmc.physics.geometry.Wing`, an :class:`~ipmc.physics.material.IPMC`, aerodynamic
overrides and operating conditions (:func:`build_physics`, :func:`wing_material`). A ``gp``
block of the config becomes the keyword arguments of the Gaussian-process fits
(:func:`gp_settings`). Every stage and analysis goes through these, so the mapping exists once.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from ipmc.physics.aero import AeroParams
from ipmc.physics.aeroelastic import BalanceSettings
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.seed import SPECIES
from ipmc.study.experiments import PARAMETERS

__all__ = [
    "CONDITIONS",
    "aero_params",
    "build_physics",
    "gp_settings",
    "nominal_model",
    "point_model",
    "wing_material",
]


def _angle(value_deg, default: float) -> float:
    """Config angle [deg] (``None``: +-inf) to the physics' radians."""
    return default if value_deg is None else math.radians(value_deg)


def _aero(model_aero: Mapping, overrides: Mapping[str, np.ndarray]) -> AeroParams:
    """AeroParams from the model section (degrees -> radians) and per-point overrides (SI)."""
    a = model_aero
    kwargs = {
        "air_density": a["air_density"],
        "zero_lift_angle": math.radians(a["zero_lift_angle"]),
        "suction_efficiency": a["suction_efficiency"],
        "friction": a["friction"],
        "kinematic_viscosity": a["kinematic_viscosity"],
        "moment_coefficient": a["moment_coefficient"],
        "stall_angle_max": _angle(a["stall_angle_max"], math.inf),
        "stall_angle_min": _angle(a["stall_angle_min"], -math.inf),
        "crossflow_drag": a["crossflow_drag"],
        "exact_theodorsen": bool(a["exact_theodorsen"]),
        "finite_span": bool(a["finite_span"]),
    }
    kwargs.update(overrides)
    return AeroParams(**kwargs)


def aero_params(
    model_aero: Mapping, overrides: Mapping[str, np.ndarray] | None = None
) -> AeroParams:
    """:class:`~ipmc.physics.aero.AeroParams` of the config's ``model.aero`` section (angles in
    degrees
    there, radians here), with optional per-point overrides in SI units (arrays broadcast)."""
    return _aero(model_aero, overrides or {})


def nominal_model(model_config: Mapping) -> tuple[IPMC, AeroParams]:
    """The nominal material and aerodynamic parameters of the config's ``model`` section."""
    material = IPMC(**{k: float(v) for k, v in model_config["material"].items()})
    return material, aero_params(model_config["aero"])


def performance_options(model_config: Mapping) -> dict:
    """Keyword arguments of :func:`ipmc.physics.wing.performance` from the config's ``model``
    section: ``n_phase``, ``n_strips``, ``n_modes`` as int, ``coupling`` and ``balance`` (the
    coupled solve's :class:`~ipmc.physics.aeroelastic.BalanceSettings`)."""
    balance = model_config.get("balance", {})
    return {
        "n_phase": int(model_config["n_phase"]),
        "n_strips": int(model_config["n_strips"]),
        "n_modes": int(model_config["n_modes"]),
        "coupling": str(model_config.get("coupling", "aeroelastic")),
        "balance": BalanceSettings(
            **{k: (float(v) if k == "tolerance" else int(v)) for k, v in balance.items()}
        ),
    }


def gp_settings(block: Mapping) -> dict:
    """Keyword arguments of the GP fits (``ipmc.analysis.surrogate.fit``,
    ``ipmc.analysis.fidelity.fit``) of a config ``gp`` block (``surrogates.gp``,
    ``fidelity.gp``, ``sensitivity.local_surrogate.gp``): ``nu`` [1] as float, ``n_starts`` and
    ``seed`` as int, the ``length_scale_bounds``, ``constant_bounds`` and ``noise_bounds`` [1]
    as tuples, ``variance_calibration`` as given (the fits check the values)."""
    return {
        "nu": float(block["nu"]),
        "n_starts": int(block["n_starts"]),
        "seed": int(block["seed"]),
        "length_scale_bounds": tuple(block["length_scale_bounds"]),
        "constant_bounds": tuple(block["constant_bounds"]),
        "noise_bounds": tuple(block["noise_bounds"]),
        "variance_calibration": block["variance_calibration"],
    }


def wing_material(values: Mapping[str, np.ndarray], idx: np.ndarray) -> tuple[Wing, IPMC]:
    """Wing and IPMC of the points ``idx`` (1-D array fields)."""
    fields = {
        group: {k: values[k][idx] for k, p in PARAMETERS.items() if p.group == group}
        for group in ("geometry", "material")
    }
    return Wing(**fields["geometry"]), IPMC(**fields["material"])


def point_model(
    point: Mapping[str, float], species: str, model: Mapping
) -> tuple[Wing, IPMC, AeroParams]:
    """Wing, IPMC and AeroParams (scalar fields) of one design point.

    The point's inputs of :data:`ipmc.study.experiments.PARAMETERS` (absolute, SI) replace the
    species' geometry (:data:`ipmc.seed.SPECIES`) and the ``model`` section's material and
    aerodynamics, as :func:`ipmc.study.cube.evaluate_points` maps them; other keys of ``point``
    (operating conditions) are ignored.
    """
    values = {}
    for name, p in PARAMETERS.items():
        if name in point:
            values[name] = float(point[name])
        elif p.group == "geometry":
            values[name] = float(getattr(SPECIES[species], name))
        else:
            values[name] = float(model[p.group][name])
    fields = {
        group: {k: values[k] for k, p in PARAMETERS.items() if p.group == group}
        for group in ("geometry", "material", "aero")
    }
    aero = aero_params(model["aero"], {k: v for k, v in fields["aero"].items() if k in point})
    return Wing(**fields["geometry"]), IPMC(**fields["material"]), aero


_MATERIAL_FIELDS = tuple(f.name for f in dataclasses.fields(IPMC))
_WING_FIELDS = tuple(f.name for f in dataclasses.fields(Wing))
_AERO_FIELDS = tuple(f.name for f in dataclasses.fields(AeroParams))
CONDITIONS = ("pitch", "speed", "voltage")
"""Operating conditions a model input dict may carry: pitch [rad], speed [m/s], voltage [V]."""


def build_physics(
    inputs: Mapping[str, np.ndarray],
    wing: Wing,
    material: IPMC,
    aero: AeroParams,
) -> tuple[Wing, IPMC, dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Split an input dict into a Wing, an IPMC, aero overrides and operating conditions.

    Names of :class:`~ipmc.physics.geometry.Wing` and :class:`~ipmc.physics.material.IPMC` fields
    replace the
    fields of ``wing``/``material`` (arrays broadcast); names of
    :class:`~ipmc.physics.aero.AeroParams` fields are returned as aero overrides; ``pitch`` [rad],
    ``speed`` [m/s] and ``voltage`` [V] as conditions. Any other name is a ValueError.
    """
    known = set(_MATERIAL_FIELDS) | set(_WING_FIELDS) | set(_AERO_FIELDS) | set(CONDITIONS)
    unknown = sorted(k for k in inputs if k not in known)
    if unknown:
        raise ValueError(
            f"unknown model inputs {unknown!r}; allowed: fields of IPMC {_MATERIAL_FIELDS}, "
            f"of Wing {_WING_FIELDS}, of AeroParams {_AERO_FIELDS}, and {CONDITIONS}"
        )
    w = dataclasses.replace(wing, **{k: v for k, v in inputs.items() if k in _WING_FIELDS})
    m = dataclasses.replace(material, **{k: v for k, v in inputs.items() if k in _MATERIAL_FIELDS})
    aero_over = {k: np.asarray(v, dtype=float) for k, v in inputs.items() if k in _AERO_FIELDS}
    cond = {k: np.asarray(v, dtype=float) for k, v in inputs.items() if k in CONDITIONS}
    return w, m, aero_over, cond
