"""The design space of the wing search and its batched evaluation through the solver.

A design is seven numbers: the wing's free length, width (chord), thickness and clamp length
(:class:`ipmc.physics.geometry.Wing`), and its operating point, drive voltage, pitch of the
flapping axis and flight speed; the material and the aerodynamic parameters are fixed (nominal)
inputs of the space. Inside this package every value is SI with angles in radians; at the edges
(the ``bounds`` a caller gives :func:`design_space`, the Datasets of :func:`sample_dataset`)
angles are in degrees.

The *unit box* maps each free variable (``lower < upper``) linearly onto ``[0, 1]``; a variable
with ``lower == upper`` is fixed and not part of the box. The samples of the search are nested
[choice]: ``n_geometries`` space-filling geometries (:func:`ipmc.study.experiments.unit_design` over
the free geometry variables), each with ``n_conditions`` operating points, the same
space-filling set over the free condition variables for every geometry, rotated by a random
shift per geometry (a Cranley-Patterson rotation, modulo 1), so that no two geometries see the
same voltages, pitches and speeds. The solver then finds each wing's operating point (the
structural resonance, ~60 % of the cost of one point) once per geometry instead of once per
point: nested points ran 1.4 to 3.2 times faster than independent ones (measured with
``benchmarks/bench_design.py`` and by hand, on a machine loaded by other jobs).

Outputs of :func:`evaluate` (name -> array of the broadcast shape; :data:`OUTPUTS` gives units):
the net lift of a pair ``net_lift_pair`` and the aerodynamic input power of a pair
``power_pair = 2 power`` are the objectives (a pair, since the seed's vehicle has two wings and
its net lift is the pair's); ``lift``, ``thrust``, ``power`` are per wing, as in the study cubes.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import xarray as xr

from ipmc.physics import checks as _checks
from ipmc.physics.aero import AeroParams
from ipmc.physics.aeroelastic import COUPLINGS, BalanceSettings
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.nonlinear_air import large_amplitude_performance
from ipmc.physics.units import deg_to_rad, rad_to_deg
from ipmc.physics.wing import METHODS, performance
from ipmc.study.experiments import unit_design
from ipmc.study.formats.design_search import OUTPUTS, STRUCTURES, VARIABLES, Variable
from ipmc.study.validity import valid_points

__all__ = [
    "DEFAULT_BOUNDS",
    "OUTPUTS",
    "VARIABLES",
    "DesignSpace",
    "Variable",
    "design_space",
    "edge_values",
    "evaluate",
    "evaluate_sample",
    "nested_unit",
    "sample_dataset",
    "sample_unit",
]


DEFAULT_BOUNDS: Mapping[str, tuple[float, float]] = {
    "length": (20e-3, 80e-3),
    "width": (3e-3, 15e-3),
    "thickness": (0.1e-3, 0.5e-3),
    # [choice] no range is specified for it; 0-10 mm is the material sweeps' range. In this model
    # the clamp adds mass only (model.md sec. 1), so its optimum is the physical limit 0.
    "clamp_length": (0.0, 10e-3),
    "voltage": (0.5, 7.0),
    "pitch": (0.0, 15.0),
    "speed": (1.0, 10.0),
}
"""Default box [edge units: m, V, degree, m/s], as specified for the search: length 20-80 mm,
width 3-15 mm, thickness 0.1-0.5 mm, 0.5-7 V (EMI-Tf IPMCs), pitch 0-15 deg, speed 1-10 m/s."""

# Physical domain of each variable (the box must lie inside): (lower, lower allowed, upper)
_DOMAIN = {
    "length": (0.0, False, math.inf),
    "width": (0.0, False, math.inf),
    "thickness": (0.0, False, math.inf),
    "clamp_length": (0.0, True, math.inf),
    "voltage": (0.0, False, math.inf),
    "pitch": (-math.pi / 2, False, math.pi / 2),
    "speed": (0.0, False, math.inf),
}

_MATERIAL_FIELDS = tuple(f.name for f in dataclasses.fields(IPMC))
_GEOMETRY_FIELDS = tuple(f.name for f in dataclasses.fields(Wing))
_AERO_FIELDS = tuple(
    f.name
    for f in dataclasses.fields(AeroParams)
    if f.name not in ("friction", "exact_theodorsen", "finite_span")
)

# Points per solver call of evaluate(): bounds the outputs and the structure's per-wing
# arrays of one call to a few tens of MiB whatever the sample size [choice].
_MAX_POINTS = 1 << 18


@dataclass(frozen=True)
class DesignSpace:
    """Bounds of the design variables [SI, rad] and the fixed model inputs.

    Build it with :func:`design_space` (which checks everything); ``bounds`` holds one
    ``(name, lower, upper)`` triple per variable of :data:`VARIABLES`, in that order.
    """

    bounds: tuple[tuple[str, float, float], ...]
    material: IPMC
    aero: AeroParams
    method: str = "section75"
    n_phase: int = 180
    n_strips: int = 20
    n_modes: int = 6
    coupling: str = "aeroelastic"
    balance: BalanceSettings = BalanceSettings()  # noqa: RUF009 -- frozen, immutable default
    structure: str = "linear"
    small_slope_limit: float = math.inf
    fast_limit: float = math.pi / 4.0

    @property
    def names(self) -> tuple[str, ...]:
        """Free variables (``lower < upper``), the columns of the unit box, in box order."""
        return tuple(n for n, lo, hi in self.bounds if lo < hi)

    @property
    def fixed(self) -> dict[str, float]:
        """Fixed variables (``lower == upper``) -> value [SI, rad]."""
        return {n: lo for n, lo, hi in self.bounds if lo == hi}

    @property
    def geometry_names(self) -> tuple[str, ...]:
        """Free geometry variables (the first columns of the box)."""
        return tuple(n for n in self.names if VARIABLES[n].group == "geometry")

    @property
    def condition_names(self) -> tuple[str, ...]:
        """Free operating-condition variables (the last columns of the box)."""
        return tuple(n for n in self.names if VARIABLES[n].group == "condition")

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds of the free variables [SI, rad], shape (d,)."""
        return np.array([lo for n, lo, hi in self.bounds if lo < hi])

    @property
    def upper(self) -> np.ndarray:
        """Upper bounds of the free variables [SI, rad], shape (d,)."""
        return np.array([hi for n, lo, hi in self.bounds if lo < hi])

    def from_unit(self, u) -> dict[str, np.ndarray]:
        """Physical values [SI, rad] of unit-box points ``u`` (..., d): every variable, the
        fixed ones as scalars; box coordinates outside [0, 1] are refused."""
        u = _checks.check_in_range("u", u, 0.0, 1.0)
        if u.shape[-1:] != (len(self.names),):
            raise ValueError(
                f"u must have a last axis of length {len(self.names)} (the free variables "
                f"{list(self.names)}), got shape {u.shape}"
            )
        values = dict(
            zip(
                self.names,
                np.moveaxis(self.lower + u * (self.upper - self.lower), -1, 0),
                strict=True,
            )
        )
        return {n: values.get(n, self.fixed.get(n)) for n, _, _ in self.bounds}

    def to_unit(self, values: Mapping[str, np.ndarray]) -> np.ndarray:
        """Unit-box coordinates (..., d) of physical values [SI, rad] (free variables only)."""
        missing = [n for n in self.names if n not in values]
        if missing:
            raise ValueError(f"values lack the free variables {missing}")
        cols = [np.asarray(values[n], dtype=float) for n in self.names]
        cols = np.broadcast_arrays(*cols)
        return (np.stack(cols, axis=-1) - self.lower) / (self.upper - self.lower)

    def bounds_at_edges(self) -> dict[str, tuple[float, float]]:
        """The bounds in edge units (degrees for angles), name -> (lower, upper)."""
        return {n: (_to_edge(n, lo), _to_edge(n, hi)) for n, lo, hi in self.bounds}


def _to_edge(name: str, value):
    return rad_to_deg(value) if VARIABLES[name].edge_units == "degree" else value


def _from_edge(name: str, value):
    return deg_to_rad(value) if VARIABLES[name].edge_units == "degree" else value


def design_space(
    bounds: Mapping[str, tuple[float, float]] | None = None,
    *,
    material: IPMC | None = None,
    aero: AeroParams | None = None,
    method: str = "section75",
    n_phase: int = 180,
    n_strips: int = 20,
    n_modes: int = 6,
    coupling: str = "aeroelastic",
    balance: BalanceSettings | None = None,
    structure: str = "linear",
    small_slope_limit: float = math.inf,
    fast_limit: float = math.pi / 4.0,
) -> DesignSpace:
    """A checked :class:`DesignSpace`.

    Parameters
    ----------
    bounds : mapping, optional
        Variable name -> ``(lower, upper)`` in edge units [m, V, degree, m/s]; names missing
        here take :data:`DEFAULT_BOUNDS`; ``lower == upper`` fixes a variable.
    material, aero : IPMC, AeroParams, optional
        The fixed (nominal) material and aerodynamic parameters, scalar fields only.
    method, n_phase, n_strips, n_modes, coupling, balance
        Passed to :func:`ipmc.physics.wing.performance` (``balance``: the coupled solve's
        settings, default ``BalanceSettings()``); points whose coupled solve did not converge,
        or that lie outside the strip theory's validity domain
        (:func:`ipmc.study.validity.valid_points`, output ``strip_validity``), get NaN outputs,
        so they are on no front.
    structure : {"linear", "large_amplitude"}
        ``large_amplitude``: every converged point inside the strip theory's domain whose
        (linear) flapping angle exceeds ``small_slope_limit`` [rad] is re-evaluated with the
        fast large-amplitude model (in air; in vacuo with ``coupling="none"``)
        (:func:`ipmc.physics.nonlinear_air.large_amplitude_performance`; ``method`` must be
        ``section75``); a point whose linear angle exceeds ``fast_limit`` [rad] (the fast
        model's measured reach), or whose fast model does not converge, gets NaN outputs.
        Output ``structure`` says which
        (:data:`ipmc.study.formats.design_search.STRUCTURE_CODES`).
    """
    material = IPMC() if material is None else material
    aero = AeroParams() if aero is None else aero
    if not isinstance(material, IPMC):
        raise TypeError(f"material must be an ipmc.physics.material.IPMC, got {material!r}")
    if not isinstance(aero, AeroParams):
        raise TypeError(f"aero must be an ipmc.physics.aero.AeroParams, got {aero!r}")
    if material.shape or aero.shape:
        raise ValueError("material and aero of a design space must have scalar fields")
    _checks.check_choice("method", method, set(METHODS))
    _checks.check_choice("coupling", coupling, set(COUPLINGS))
    _checks.check_choice("structure", structure, set(STRUCTURES))
    if structure == "large_amplitude" and method != "section75":
        raise ValueError(
            f"structure 'large_amplitude' needs method 'section75' (the fast model gives the "
            f"flapping angle and frequency, not the elastic shape); got method {method!r}"
        )
    small_slope_limit = float(
        _checks.check_in_range("small_slope_limit", small_slope_limit, 0.0, math.inf)
    )
    fast_limit = float(_checks.check_in_range("fast_limit", fast_limit, 0.0, math.pi / 2))
    balance = BalanceSettings() if balance is None else balance
    if not isinstance(balance, BalanceSettings):
        raise TypeError(f"balance must be an aeroelastic.BalanceSettings, got {balance!r}")
    bounds = dict(bounds or {})
    unknown = sorted(set(bounds) - set(VARIABLES))
    if unknown:
        raise ValueError(f"unknown design variables {unknown}; allowed: {list(VARIABLES)}")
    triples = []
    for name in VARIABLES:
        pair = bounds.get(name, DEFAULT_BOUNDS[name])
        if len(pair) != 2:
            raise ValueError(f"bounds[{name!r}] must be (lower, upper), got {pair!r}")
        lo, hi = (
            float(_from_edge(name, _checks.check_finite(f"bounds[{name!r}]", v))) for v in pair
        )
        low, low_ok, high = _DOMAIN[name]
        if not (lo >= low if low_ok else lo > low) or hi >= high or lo > hi:
            raise ValueError(
                f"bounds[{name!r}] must satisfy {low:g} {'<=' if low_ok else '<'} lower <= "
                f"upper < {high:g} [{VARIABLES[name].units}], got {pair!r} "
                f"[{VARIABLES[name].edge_units}]"
            )
        triples.append((name, lo, hi))
    return DesignSpace(
        bounds=tuple(triples),
        material=material,
        aero=aero,
        method=method,
        n_phase=_checks.check_int_at_least("n_phase", n_phase, 16),
        n_strips=_checks.check_int_at_least("n_strips", n_strips, 1),
        n_modes=_checks.check_int_at_least("n_modes", n_modes, 1),
        coupling=coupling,
        balance=balance,
        structure=structure,
        small_slope_limit=small_slope_limit,
        fast_limit=fast_limit,
    )


# --------------------------------------------------------------------------------------------
# Evaluation
# --------------------------------------------------------------------------------------------


def _solve(space: DesignSpace, values: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """One solver call on broadcastable physical values (all variables present, plus any
    overrides of material or aerodynamic fields)."""
    wing = Wing(**{n: values[n] for n in VARIABLES if VARIABLES[n].group == "geometry"})
    material = dataclasses.replace(
        space.material, **{k: v for k, v in values.items() if k in _MATERIAL_FIELDS}
    )
    aero = dataclasses.replace(space.aero, **{k: v for k, v in values.items() if k in _AERO_FIELDS})
    perf = performance(
        wing,
        material,
        pitch=values["pitch"],
        speed=values["speed"],
        voltage=values["voltage"],
        method=space.method,
        aero=aero,
        n_phase=space.n_phase,
        n_strips=space.n_strips,
        n_modes=space.n_modes,
        coupling=space.coupling,
        balance=space.balance,
    )
    shape = perf.lift.shape
    out = _outputs(perf, wing, shape)
    converged = np.broadcast_to(perf.coupling_converged, shape)
    code = np.zeros(shape)
    # the one validity mask of the search (the sample, polishing, robustness, UVLM candidates)
    inside = _inside(wing, out, values, space)
    if space.structure == "large_amplitude":
        above = converged & inside.mask & (out["flapping_angle"] > space.small_slope_limit)
        beyond = above & (out["flapping_angle"] > space.fast_limit)
        redo = above & ~beyond
        if redo.any():
            with np.errstate(divide="ignore", invalid="ignore"):
                share = perf.power_structural / perf.power_actuator
            ok = _large_amplitude(space, wing, material, aero, values, out, redo, share)
            beyond = beyond | (redo & ~ok)
            inside = _inside(wing, out, values, space)  # judged on the motion reported
        code = np.where(above, 1.0, 0.0) + np.where(beyond, 1.0, 0.0)
        converged = converged & ~beyond
    solved = np.where(converged & inside.mask, 1.0, np.nan)  # NaN: on no front
    out = {
        name: value * solved if value.dtype.kind == "f" else value for name, value in out.items()
    }
    out["strip_validity"] = np.broadcast_to(inside.reason, shape).astype(float)
    out["structure"] = code
    return out


def _inside(wing, out, values, space):
    return valid_points(
        wing,
        frequency=out["frequency"],
        tip_deflection=out["tip_deflection"],
        speed=values["speed"],
        method=space.method,
    )


_LARGE_AMPLITUDE = (
    "net_lift_pair",
    "lift",
    "thrust",
    "power",
    "flapping_angle",
    "frequency",
    "tip_deflection",
    "attached_fraction",
)
"""Outputs the fast large-amplitude model replaces (the others do not depend on the motion)."""


def _large_amplitude(space, wing, material, aero, values, out, redo, share) -> np.ndarray:
    """Re-evaluate the points ``redo`` (boolean, the outputs' shape) with the in-air fast
    model, in place in ``out`` (``share``: the coupled solve's structural share of the
    damping, its first iterate); returns where it converged (the outputs' shape)."""
    shape = redo.shape
    index = np.flatnonzero(redo)

    def take(value):
        return np.broadcast_to(value, shape).reshape(-1)[index]

    def pick(obj, names):
        return {n: take(getattr(obj, n)) for n in names if np.ndim(getattr(obj, n))}

    geometry = {n: take(getattr(wing, n)) for n in _GEOMETRY_FIELDS}
    mat = dataclasses.replace(material, **pick(material, _MATERIAL_FIELDS))
    air = dataclasses.replace(aero, **pick(aero, _AERO_FIELDS))
    fast = large_amplitude_performance(
        Wing(**geometry),
        mat,
        pitch=take(values["pitch"]),
        speed=take(values["speed"]),
        voltage=take(values["voltage"]),
        aero=air,
        n_phase=space.n_phase,
        n_modes=space.n_modes,
        settings=space.balance,
        start=take(out["tip_deflection"]),
        start_share=take(share),
        coupling=space.coupling,
    )
    fast["power_pair"] = 2.0 * fast["power"]
    for name in (*_LARGE_AMPLITUDE, "power_pair"):
        flat = np.array(out[name], dtype=float).reshape(-1)
        flat[index] = np.where(fast["converged"], fast[name], flat[index])
        out[name] = flat.reshape(shape)
    ok = np.zeros(shape, dtype=bool).reshape(-1)
    ok[index] = fast["converged"]
    return ok.reshape(shape)


def _outputs(perf, wing, shape) -> dict[str, np.ndarray]:
    """The outputs of one solver call by name."""
    return {
        "net_lift_pair": perf.net_lift_pair,
        "power_pair": 2.0 * perf.power,
        "lift": perf.lift,
        "thrust": perf.thrust,
        "power": perf.power,
        "flapping_angle": perf.flapping_angle,
        "frequency": perf.frequency,
        "tip_deflection": perf.tip_deflection,
        "attached_fraction": perf.attached_fraction,
        "wing_mass": perf.wing_mass,
        "aspect_ratio": np.broadcast_to(2.0 * np.asarray(wing.length) / wing.width, shape).copy(),
    }


def evaluate(
    space: DesignSpace,
    values: Mapping[str, np.ndarray],
    *,
    overrides: Mapping[str, np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """Outputs (:data:`OUTPUTS`) of designs given by physical values [SI, rad].

    ``values`` maps variable names to arrays that broadcast together; a missing variable takes
    its fixed value (an error if it is free). ``overrides`` replaces fields of the space's
    material (:class:`~ipmc.physics.material.IPMC`) or aerodynamic parameters
    (:class:`~ipmc.physics.aero.AeroParams`) by arrays [SI] that broadcast with ``values`` (a
    Monte-Carlo sample about each design). The solver runs in calls of at most 2^18 points
    along the first axis of the broadcast shape, so a nested sample (geometry arrays of shape
    (G, 1), conditions (G, C)) solves each geometry's structure once and millions of points fit
    in memory.
    """
    if not isinstance(space, DesignSpace):
        raise TypeError(f"space must be a DesignSpace, got {type(space).__name__}")
    missing = [n for n in space.names if n not in values]
    unknown = sorted(set(values) - set(VARIABLES))
    if missing or unknown:
        raise ValueError(
            f"values must give the free variables {list(space.names)}; "
            f"missing {missing}, unknown {unknown}"
        )
    overrides = dict(overrides or {})
    bad = sorted(set(overrides) - set(_MATERIAL_FIELDS) - set(_AERO_FIELDS))
    if bad:
        raise ValueError(
            f"overrides {bad} are not numeric fields of IPMC {_MATERIAL_FIELDS} or "
            f"AeroParams {_AERO_FIELDS}"
        )
    full = {n: np.asarray(values.get(n, space.fixed.get(n)), dtype=float) for n in VARIABLES}
    full.update({n: np.asarray(v, dtype=float) for n, v in overrides.items()})
    shape = _checks.check_broadcastable({n: v.shape for n, v in full.items()})
    if not shape:
        return {k: v.reshape(()) for k, v in _solve(space, full).items()}
    full = {n: v.reshape((1,) * (len(shape) - v.ndim) + v.shape) for n, v in full.items()}
    rows = max(1, _MAX_POINTS // max(1, math.prod(shape[1:])))
    out = {name: np.empty(shape) for name in OUTPUTS}
    for start in range(0, shape[0], rows):
        sl = slice(start, min(shape[0], start + rows))
        part = {n: v[sl] if v.shape[0] > 1 else v for n, v in full.items()}
        for name, value in _solve(space, part).items():
            out[name][sl] = value
    return out


# --------------------------------------------------------------------------------------------
# Nested space-filling samples
# --------------------------------------------------------------------------------------------


def sample_unit(
    space: DesignSpace, n_geometries: int, n_conditions: int, *, kind: str = "sobol", seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """The nested sample in the unit box (module docstring).

    Returns ``u_geometry`` (n_geometries, d_geometry) and ``u_conditions`` (n_geometries,
    n_conditions, d_conditions). Geometries: ``unit_design(kind, n_geometries, d_g, seed)``;
    conditions: ``unit_design(kind, n_conditions, d_c, seed + 1)`` shifted per geometry by
    ``unit_design("random", n_geometries, d_c, seed + 2)`` modulo 1. A part without free
    variables needs a count of 1.
    """
    n_geometries = _checks.check_int_at_least("n_geometries", n_geometries, 1)
    n_conditions = _checks.check_int_at_least("n_conditions", n_conditions, 1)
    seed = _checks.check_int_at_least("seed", seed, 0)
    d_g, d_c = len(space.geometry_names), len(space.condition_names)
    for count, d, what in (
        (n_geometries, d_g, "n_geometries"),
        (n_conditions, d_c, "n_conditions"),
    ):
        if d == 0 and count != 1:
            raise ValueError(
                f"{what} must be 1 when the space has no free variable of that part, got {count}"
            )
    u_g = unit_design(kind, n_geometries, d_g, seed) if d_g else np.zeros((1, 0))
    if not d_c:
        return u_g, np.zeros((n_geometries, 1, 0))
    base = unit_design(kind, n_conditions, d_c, seed + 1)
    shift = unit_design("random", n_geometries, d_c, seed + 2)
    return u_g, np.mod(base[None, :, :] + shift[:, None, :], 1.0)


def nested_unit(u_geometry: np.ndarray, u_conditions: np.ndarray) -> np.ndarray:
    """Full unit-box coordinates (G, C, d) of a nested sample (geometry columns first)."""
    g = np.broadcast_to(u_geometry[:, None, :], (*u_conditions.shape[:2], u_geometry.shape[1]))
    return np.concatenate([g, u_conditions], axis=-1)


def evaluate_sample(
    space: DesignSpace, u_geometry: np.ndarray, u_conditions: np.ndarray
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Physical values and outputs of a nested sample, each (G, C) (geometry values (G, 1)).

    Slice ``u_geometry``/``u_conditions`` along their first axis to evaluate a chunk of
    geometries: every geometry's points depend on nothing else, so chunks compose exactly.
    """
    u_geometry = np.asarray(u_geometry, dtype=float)
    u_conditions = np.asarray(u_conditions, dtype=float)
    if u_geometry.ndim != 2 or u_conditions.ndim != 3 or len(u_geometry) != len(u_conditions):
        raise ValueError(
            f"u_geometry (G, d_g) and u_conditions (G, C, d_c) must share G, got shapes "
            f"{u_geometry.shape} and {u_conditions.shape}"
        )
    values = space.from_unit(nested_unit(u_geometry, u_conditions))
    geometry = set(space.geometry_names)
    values = {n: (v[:, :1] if n in geometry else v) for n, v in values.items()}
    return values, evaluate(space, values)


def edge_values(name: str, value, units_map) -> tuple[np.ndarray, str, str]:
    """``value`` of ``name`` as a float array in edge units (radians become degrees), its
    units and long name; ``units_map``: name -> (units inside, long name), e.g. :data:`OUTPUTS`."""
    units, long_name = units_map[name]
    if units == "rad":
        return rad_to_deg(np.asarray(value, dtype=float)), "degree", long_name
    return np.asarray(value, dtype=float), units, long_name


def _edge_var(name, data, dims, units_map) -> xr.DataArray:
    data, units, long_name = edge_values(name, data, units_map)
    return xr.DataArray(data, dims=dims, attrs={"units": units, "long_name": long_name})


def sample_dataset(
    space: DesignSpace,
    values: Mapping[str, np.ndarray],
    outputs: Mapping[str, np.ndarray],
    *,
    first_geometry: int = 0,
) -> xr.Dataset:
    """The evaluated nested sample as a Dataset with dims ``(geometry, condition)``.

    Geometry variables are on ``geometry``, operating conditions and outputs on both; angles in
    degrees (edge units). ``first_geometry`` numbers a chunk's geometries globally.
    """
    n_g, n_c = np.shape(outputs["net_lift_pair"])
    var_units = {n: (v.units, v.long_name) for n, v in VARIABLES.items()}
    data = {}
    for name in VARIABLES:
        value = np.asarray(values[name], dtype=float)
        if VARIABLES[name].group == "geometry":
            data[name] = _edge_var(
                name, np.broadcast_to(value, (n_g, 1))[:, 0], ("geometry",), var_units
            )
        else:
            data[name] = _edge_var(
                name, np.broadcast_to(value, (n_g, n_c)), ("geometry", "condition"), var_units
            )
    for name in OUTPUTS:
        data[name] = _edge_var(name, outputs[name], ("geometry", "condition"), OUTPUTS)
    coords = {
        "geometry": (
            "geometry",
            np.arange(first_geometry, first_geometry + n_g),
            {"long_name": "geometry index of the nested sample", "units": "1"},
        ),
        "condition": (
            "condition",
            np.arange(n_c),
            {"long_name": "operating-point index within a geometry", "units": "1"},
        ),
    }
    return xr.Dataset(data, coords=coords)
