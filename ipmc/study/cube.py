"""Study cubes: evaluate a chunk of a design, and assemble the shards into a labelled cube.

A *shard* (:func:`evaluate_chunk`) holds the outputs of a contiguous range of design points
along a ``point`` dimension, plus ``invalid_reason`` (0 where the point was solved) and, for the
performance kinds, ``efficiency_status`` (0 where the efficiency is defined). A *cube*
(:func:`assemble_cube`) is the study's design (:mod:`ipmc.study.experiments`) with every output
reshaped onto the design's dimensions, a boolean ``valid`` mask, and provenance attrs.

What ``valid`` promises: every output of the point is finite, except ``efficiency``, which is
undefined (NaN) exactly where ``efficiency_status`` is not 0 (thrust <= 0 or power <= 0).
An invalid point has every output NaN and ``invalid_reason`` says why; the cube's ``n_invalid``
attrs are counted from its ``invalid_reason`` data.
Every numeric variable and coordinate carries ``units`` (UDUNITS) and ``long_name``; complex
responses are stored as real/imaginary pairs (plus amplitude and phase of the tip deflection).
Angles are stored in degrees, everything else in SI.

Failing points never fail the chunk: a point whose inputs lie outside the model's domain is
not evaluated (reason 1), a non-finite output masks the point (reason 2), and a point on which
the physics raises a ``ValueError``/``ArithmeticError`` is isolated by bisection of the batch
and masked (reason 3); a solved point whose coupled solve did not converge is masked (reason
4), and so is one outside the strip theory's validity domain (reason 5). A chunk in which
*every* point raises re-raises the error (a systematic failure is a bug, not a bad point);
other exceptions (TypeError, ...) are never caught.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping

import numpy as np
import xarray as xr

from ipmc.physics.structure import frequency_response
from ipmc.physics.units import deg_to_rad, rad_to_deg
from ipmc.physics.wing import performance
from ipmc.seed import SPECIES
from ipmc.study.adapters import aero_params, performance_options, wing_material
from ipmc.study.config import canonical_json, result_spec, sha256_of
from ipmc.study.domains import DOMAINS
from ipmc.study.experiments import (
    PARAMETERS,
    build_experiment,
    chunk_bounds,
    chunk_points,
    design_dims,
    n_points,
)
from ipmc.study.validity import OUTSIDE as OUTSIDE_STRIP_VALIDITY
from ipmc.study.validity import valid_points

__all__ = [
    "EFFICIENCY_STATUS",
    "FREQUENCY_OUTPUTS",
    "INVALID_REASON",
    "PERFORMANCE_OUTPUTS",
    "REASONS",
    "VALID",
    "assemble_cube",
    "evaluate_chunk",
    "evaluate_points",
    "sweep",
]

log = logging.getLogger(__name__)

REASONS = {
    0: "ok",
    1: "input_out_of_domain",
    2: "non_finite_output",
    3: "solver_error",
    4: "coupling_not_converged",
    5: OUTSIDE_STRIP_VALIDITY,
}
"""``invalid_reason`` codes (CF ``flag_values`` / ``flag_meanings``); 4: the coupled solve of
the wing's motion in air did not converge (docs/model.md sec. 3.8.3); 5: the solved point lies
outside the strip theory's validity domain (:func:`ipmc.study.validity.valid_points`,
docs/validity.md: too slow a flight for the flapping, too high a reduced frequency or too low
an aspect ratio), so its numbers are not the theory's; judged on the solve's motion whether it
converged or not (5 before 4: far outside the domain the coupled solve need not converge)."""

INVALID_REASON = "invalid_reason"
"""Name of the variable holding each point's :data:`REASONS` code (shards and cubes)."""

VALID = "valid"
"""Name of the cube's boolean mask: the point's outputs are finite (``invalid_reason == 0``)."""

_POINT_ERRORS = (ValueError, ArithmeticError)  # np.linalg.LinAlgError is a ValueError

PERFORMANCE_OUTPUTS: Mapping[str, tuple[str, str]] = {
    "frequency": (
        "Hz",
        "flapping frequency (coupled: phase resonance of the first mode in air; in vacuo: the "
        "first-mode peak of |W(f)|)",
    ),
    "tip_deflection": ("m", "tip deflection amplitude |W(L_f)| at the operating point"),
    "flapping_angle": ("degree", "flapping angle atan(|W(L_f)| / L_f)"),
    "lift": ("N", "cycle-mean lift of one wing"),
    "thrust": ("N", "cycle-mean thrust of one wing"),
    "power": ("W", "cycle-mean aerodynamic input power of one wing"),
    "efficiency": (
        "1",
        "propulsive efficiency thrust speed / power (NaN where undefined: see efficiency_status)",
    ),
    "wing_mass": ("kg", "mass of one wing rho b h L_t"),
    "net_lift_pair": ("N", "net lift of a pair of wings 2 (lift - wing_mass g)"),
    "attached_fraction": ("1", "fraction of the cycle (and strips) with attached flow"),
    "power_actuator": ("W", "cycle-mean power of the actuation moment on the beam (one wing)"),
    "power_structural": ("W", "cycle-mean material dissipation of the beam (one wing)"),
    "power_aeroelastic": (
        "W",
        "cycle-mean aerodynamic input power in the beam's energy budget (one wing; 0 in vacuo)",
    ),
}
"""Outputs of the performance studies (operating_grid, material_sweeps, monte_carlo)."""

EFFICIENCY_STATUS = {
    0: "defined",
    1: "thrust_not_positive",
    2: "power_not_positive",
    3: "point_invalid",
}
"""``efficiency_status`` codes: why ``efficiency`` is undefined (NaN) at a point. 1: thrust <= 0
(the wing is towed, no propulsion); 2: thrust > 0 but input power <= 0 (the flow does work on
the wing); 3: the point is invalid (``invalid_reason`` > 0)."""

FREQUENCY_OUTPUTS: Mapping[str, tuple[str, str]] = {
    "tip_deflection_amplitude": ("m", "tip deflection amplitude |W(L_f)|"),
    "tip_deflection_phase": ("degree", "phase of the tip deflection relative to the voltage"),
    "tip_deflection_real": ("m", "real part of the complex tip deflection W(L_f)"),
    "tip_deflection_imag": ("m", "imaginary part of the complex tip deflection W(L_f)"),
    "tip_slope_real": ("1", "real part of the complex tip slope W'(L_f)"),
    "tip_slope_imag": ("1", "imaginary part of the complex tip slope W'(L_f)"),
    "charge_real": ("C", "real part of the complex charge q"),
    "charge_imag": ("C", "imaginary part of the complex charge q"),
    "current_real": ("A", "real part of the complex current i = j omega q"),
    "current_imag": ("A", "imaginary part of the complex current i = j omega q"),
}
"""Outputs of the frequency_response study (complex responses as real/imag pairs)."""


# --------------------------------------------------------------------------------------------
# Evaluation of a chunk
# --------------------------------------------------------------------------------------------


class _Failures:
    """Points the physics raised on, with the first message of each kind."""

    def __init__(self):
        self.index: list[np.ndarray] = []
        self.messages: dict[str, int] = {}

    def add(self, idx: np.ndarray, exc: Exception) -> None:
        self.index.append(idx)
        key = f"{type(exc).__name__}: {exc}"
        self.messages[key] = self.messages.get(key, 0) + len(idx)


def _bisect(solve: Callable, idx: np.ndarray, failures: _Failures) -> dict | None:
    """``solve(idx)``; on a point error, split the batch to isolate the failing points."""
    try:
        return {"idx": idx, **solve(idx)}
    except _POINT_ERRORS as exc:
        if len(idx) == 1:
            failures.add(idx, exc)
            return None
        half = len(idx) // 2
        parts = [p for p in (_bisect(solve, s, failures) for s in (idx[:half], idx[half:])) if p]
        if not parts:
            return None
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def _species_values(species: np.ndarray, name: str) -> np.ndarray:
    names, inverse = np.unique(species, return_inverse=True)
    return np.array([float(getattr(SPECIES[s], name)) for s in names])[inverse]


def _inputs(points: Mapping[str, np.ndarray], model: Mapping) -> dict[str, np.ndarray]:
    """Every parameter of :data:`PARAMETERS` per point, SI (radians for the angles)."""
    n = len(points["point"])
    values = {}
    for name, p in PARAMETERS.items():
        if name in points:
            values[name] = np.asarray(points[name], dtype=float)
        elif p.group == "geometry":
            values[name] = _species_values(points["species"], name)
        elif p.group in model:  # a frequency_response spec has no `aero` section
            values[name] = np.full(n, float(model[p.group][name]))
    return values


def _in_domain(values: Mapping[str, np.ndarray]) -> np.ndarray:
    ok = np.ones(len(next(iter(values.values()))), dtype=bool)
    for name, v in values.items():
        ok &= PARAMETERS[name].contains(v)
    return ok


_CONVERGED = "coupling_converged"
_INSIDE = "inside_strip_validity"


def _evaluate_performance(points, spec, reason, failures):
    model = spec["model"]
    options = performance_options(model)
    values = _inputs(points, model)
    voltage = np.asarray(points["voltage"], dtype=float)
    pitch = deg_to_rad(np.asarray(points["pitch"], dtype=float))
    speed = np.asarray(points["speed"], dtype=float)
    # operating conditions in the table's (config) units: the pitch in degrees
    ok = (
        _in_domain(values) & DOMAINS["voltage"].contains(voltage) & DOMAINS["speed"].contains(speed)
    )
    ok &= DOMAINS["pitch"].contains(points["pitch"])
    reason[~ok] = 1
    n = len(voltage)
    out = {name: np.full(n, np.nan) for name in PERFORMANCE_OUTPUTS}

    # the aerodynamic inputs that vary go to AeroParams as per-point arrays (they broadcast)
    varying = [k for k, p in PARAMETERS.items() if p.group == "aero" and k in points]
    methods = np.asarray(points["aero_method"])
    for method in np.unique(methods):

        def solve(idx, method=str(method)):
            wing, material = wing_material(values, idx)
            aero = aero_params(model["aero"], {k: values[k][idx] for k in varying})
            with np.errstate(all="ignore"):
                result = performance(
                    wing,
                    material,
                    pitch=pitch[idx],
                    speed=speed[idx],
                    voltage=voltage[idx],
                    method=method,
                    aero=aero,
                    **options,
                )
            solved = {name: np.asarray(getattr(result, name)) for name in PERFORMANCE_OUTPUTS}
            inside = valid_points(
                wing,
                frequency=result.frequency,
                tip_deflection=result.tip_deflection,
                speed=speed[idx],
                method=method,
            ).mask
            return {
                **solved,
                _CONVERGED: np.asarray(result.coupling_converged),
                _INSIDE: np.broadcast_to(inside, np.shape(result.lift)),
            }

        idx = np.flatnonzero(ok & (methods == method))
        solved = _bisect(solve, idx, failures) if len(idx) else None
        if solved:
            for name in PERFORMANCE_OUTPUTS:
                out[name][solved["idx"]] = solved[name]
            # the domain first: far outside it (e.g. 1e-9 m/s) the coupled solve need not
            # converge, and the bound is the cause to name; then the solve's convergence
            converged, inside = solved[_CONVERGED], solved[_INSIDE]
            reason[solved["idx"][~inside]] = 5
            reason[solved["idx"][inside & ~converged]] = 4
    out["flapping_angle"] = rad_to_deg(out["flapping_angle"])
    # every output must be finite at a solved point, efficiency only where it is defined
    required = {k: None for k in PERFORMANCE_OUTPUTS}
    with np.errstate(invalid="ignore"):
        required["efficiency"] = (out["thrust"] > 0) & (out["power"] > 0)
    return out, required


def _evaluate_frequency_response(points, spec, reason, failures):
    model = spec["model"]
    values = _inputs(points, model)
    frequency = np.asarray(points["frequency"], dtype=float)
    voltage = np.asarray(points["voltage"], dtype=float)
    ok = _in_domain(values) & DOMAINS["voltage"].contains(voltage)
    ok &= DOMAINS["frequency"].contains(frequency)
    reason[~ok] = 1
    n = len(frequency)
    out = {name: np.full(n, np.nan) for name in FREQUENCY_OUTPUTS}

    def solve(idx):
        wing, material = wing_material(values, idx)
        with np.errstate(all="ignore"):
            r = frequency_response(
                wing, material, frequency[idx], voltage[idx], int(model["n_modes"])
            )
        w = np.asarray(r.tip_deflection)
        return {
            "tip_deflection_amplitude": np.abs(w),
            "tip_deflection_phase": rad_to_deg(np.angle(w)),
            "tip_deflection_real": w.real,
            "tip_deflection_imag": w.imag,
            "tip_slope_real": np.real(r.tip_slope),
            "tip_slope_imag": np.imag(r.tip_slope),
            "charge_real": np.real(r.charge),
            "charge_imag": np.imag(r.charge),
            "current_real": np.real(r.current),
            "current_imag": np.imag(r.current),
        }

    idx = np.flatnonzero(ok)
    if len(idx):
        solved = _bisect(solve, idx, failures)
        if solved:
            for name in FREQUENCY_OUTPUTS:
                out[name][solved["idx"]] = solved[name]
    return out, dict.fromkeys(FREQUENCY_OUTPUTS)


_EVALUATORS = {
    "frequency_response": (_evaluate_frequency_response, FREQUENCY_OUTPUTS),
    "operating_grid": (_evaluate_performance, PERFORMANCE_OUTPUTS),
    "material_sweeps": (_evaluate_performance, PERFORMANCE_OUTPUTS),
    "monte_carlo": (_evaluate_performance, PERFORMANCE_OUTPUTS),
}


def _flag_attrs(flags: Mapping[int, str], long_name: str) -> dict:
    return {
        "long_name": long_name,
        "units": "1",
        "flag_values": np.array(list(flags), dtype=np.int8),
        "flag_meanings": " ".join(flags.values()),
    }


def _reason_attrs() -> dict:
    return _flag_attrs(REASONS, "why the point has no valid outputs (0: it has)")


def _efficiency_status(out: Mapping[str, np.ndarray], reason: np.ndarray) -> np.ndarray:
    """:data:`EFFICIENCY_STATUS` code per point, from the masked outputs."""
    status = np.zeros(len(reason), dtype=np.int8)
    with np.errstate(invalid="ignore"):
        thrust, power = out["thrust"] > 0, out["power"] > 0
    status[~thrust] = 1
    status[thrust & ~power] = 2
    status[reason != 0] = 3
    return status


def _mask_invalid(out, required, reason, failures: _Failures, what: str) -> None:
    """Set the reason codes of failed (3) and non-finite (2) points and NaN their outputs, in
    place; raise when every evaluated point failed (a systematic error, not a bad point).
    ``required`` maps each output to the points where it must be finite (None: every point)."""
    evaluated = reason == 0
    if failures.index:
        reason[np.concatenate(failures.index)] = 3
        if evaluated.any() and np.all(reason[evaluated] == 3):
            raise RuntimeError(
                f"every evaluated point of {what} failed: {next(iter(failures.messages))}"
            )
    finite = np.ones(len(reason), dtype=bool)
    for name, where in required.items():
        ok = np.isfinite(out[name])
        finite &= ok if where is None else ok | ~where
    reason[(reason == 0) & ~finite] = 2
    for name in out:
        out[name][reason != 0] = np.nan


def evaluate_points(
    points: Mapping[str, np.ndarray], spec: Mapping
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Solve arbitrary design points of study ``spec`` (e.g. a surrogate's training set).

    The same evaluation and failure masking as :func:`evaluate_chunk`, for points that are not
    in the study's design.

    Parameters
    ----------
    points : mapping of str to array
        Inputs per point, all broadcasting to one 1-D shape ``(n,)``, in the cube's units:
        ``species`` (a key of :data:`ipmc.seed.SPECIES`) and, for the performance kinds,
        ``aero_method`` (``section75`` or ``strip``), ``voltage`` [V], ``pitch`` [deg] and
        ``speed`` [m/s]; for ``frequency_response``, ``voltage`` [V] and ``frequency`` [Hz].
        Any input of :data:`ipmc.study.experiments.PARAMETERS` given here (absolute values, SI)
        replaces its nominal (the species' geometry, the spec's ``model`` material and aero).
    spec : mapping
        A study specification (:func:`ipmc.study.config.study_spec`): its ``kind`` selects the
        outputs and its ``model`` section supplies the nominal inputs.

    Returns
    -------
    (dict of str to ndarray, ndarray of int8)
        The outputs by name (:data:`PERFORMANCE_OUTPUTS` or :data:`FREQUENCY_OUTPUTS`), in the
        cube's units (angles in degrees), NaN where the point is invalid; and the
        ``invalid_reason`` code of every point (:data:`REASONS`, 0 = valid).

    Raises
    ------
    RuntimeError
        When every evaluated point raised (a systematic failure, as in :func:`evaluate_chunk`).
    """
    evaluator, _ = _EVALUATORS[spec["kind"]]
    keys = list(points)
    arrays = np.broadcast_arrays(*(np.asarray(points[k]) for k in keys))
    if arrays[0].ndim != 1:
        raise ValueError(f"points must broadcast to one 1-D shape, got {arrays[0].shape}")
    pts = dict(zip(keys, arrays, strict=True))
    n = arrays[0].shape[0]
    pts["point"] = np.arange(n)
    reason = np.zeros(n, dtype=np.int8)
    failures = _Failures()
    out, required = evaluator(pts, spec, reason, failures)
    _mask_invalid(out, required, reason, failures, f"study {spec['name']!r}")
    for message, count in failures.messages.items():
        log.warning("%d point(s) raised %s", count, message)
    return out, reason


def evaluate_chunk(
    spec: Mapping,
    chunk: int,
    *,
    bounds: tuple[int, int] | None = None,
    delay: float = 0.0,
) -> xr.Dataset:
    """Solve the points of chunk ``chunk`` of study ``spec``: the shard Dataset.

    Parameters
    ----------
    spec : mapping
        A study specification (:func:`ipmc.study.config.study_spec`, or its
        :func:`ipmc.study.config.result_spec` when ``bounds`` is given).
    chunk : int
        Chunk number, ``0 <= chunk < ipmc.study.experiments.n_chunks(spec)``.
    bounds : (int, int), optional
        The chunk's flat point range ``[start, stop)``; default
        ``ipmc.study.experiments.chunk_bounds(spec, chunk)`` (which needs ``chunk_size``).
    delay : float
        TEST AID [s]: sleep before solving (``execution.debug_delay_s``), 0 otherwise.

    Returns
    -------
    xarray.Dataset
        Dims ``(point,)``; every output variable (units, long_name), ``invalid_reason``
        (int8 flags), for the performance kinds ``efficiency_status`` (int8 flags); attrs
        ``config_sha256`` (of the result spec), ``chunk``, ``point_start``, ``point_stop`` and
        ``n_invalid_<reason>`` counts. Values do not depend on the chunking (up to the last
        bits: numpy's SIMD kernels treat the tail of an array differently).
    """
    if delay > 0:
        time.sleep(delay)
    start, stop = chunk_bounds(spec, chunk) if bounds is None else (int(bounds[0]), int(bounds[1]))
    if not 0 <= start < stop <= n_points(spec):
        raise ValueError(f"bounds must satisfy 0 <= start < stop <= {n_points(spec)}, got {bounds}")
    points = chunk_points(build_experiment(spec), start, stop)
    evaluator, registry = _EVALUATORS[spec["kind"]]
    reason = np.zeros(stop - start, dtype=np.int8)
    failures = _Failures()
    t0 = time.perf_counter()
    out, required = evaluator(points, spec, reason, failures)
    elapsed = time.perf_counter() - t0

    _mask_invalid(out, required, reason, failures, f"chunk {chunk} of study {spec['name']!r}")

    counts = {f"n_invalid_{REASONS[k]}": int(np.count_nonzero(reason == k)) for k in REASONS if k}
    log.info(
        "study %s chunk %d: points [%d, %d) solved in %.2f s; %d invalid (%s)",
        spec["name"],
        chunk,
        start,
        stop,
        elapsed,
        sum(counts.values()),
        ", ".join(f"{k[10:]}={v}" for k, v in counts.items()),
    )
    for message, count in failures.messages.items():
        log.warning("%d point(s) raised %s", count, message)

    data_vars = {
        name: xr.Variable(("point",), out[name], {"units": u, "long_name": ln})
        for name, (u, ln) in registry.items()
    }
    data_vars[INVALID_REASON] = xr.Variable(("point",), reason, _reason_attrs())
    if "efficiency" in out:
        data_vars["efficiency_status"] = xr.Variable(
            ("point",),
            _efficiency_status(out, reason),
            _flag_attrs(EFFICIENCY_STATUS, "why efficiency is undefined (0: it is defined)"),
        )
    attrs = {
        "title": f"IPMC flapping wing: chunk {chunk} of {spec['kind']} study '{spec['name']}'",
        "Conventions": "CF-1.8",
        "study": spec["name"],
        "config_sha256": sha256_of(result_spec(spec)),
        "chunk": int(chunk),
        "point_start": int(start),
        "point_stop": int(stop),
        **counts,
    }
    point = xr.Variable(
        ("point",),
        np.arange(start, stop),
        {
            "long_name": "flat index of the design point (C order of the design's dims)",
            "units": "1",
        },
    )
    return xr.Dataset(data_vars, coords={"point": point}, attrs=attrs)


# --------------------------------------------------------------------------------------------
# Assembly of a cube
# --------------------------------------------------------------------------------------------


def _counts_from_data(reason, spec: Mapping, given: Mapping[str, int]) -> dict[str, int]:
    """``n_invalid_<reason>`` of the cube. Lazy shards (dask, from :func:`ipmc.study.io.
    open_shards`) come with counts taken from each verified shard's data; shards in memory are
    counted here, and the given counts must agree."""
    if not isinstance(reason, np.ndarray):
        return {k: int(v) for k, v in given.items()}
    unknown = sorted(set(np.unique(reason).tolist()) - set(REASONS))
    if unknown:
        raise ValueError(
            f"study {spec['name']!r}: invalid_reason holds {unknown}, not a flag of {REASONS}"
        )
    counts = {f"n_invalid_{REASONS[k]}": int(np.count_nonzero(reason == k)) for k in REASONS if k}
    if given and {k: int(v) for k, v in given.items()} != counts:
        raise ValueError(
            f"study {spec['name']!r}: the shards' attrs count {dict(given)} invalid points, "
            f"their invalid_reason data {counts}"
        )
    return counts


def _valid_attrs(kind: str) -> dict:
    promise = "every output of the point is finite"
    if kind != "frequency_response":
        promise += (
            ", except efficiency, which is NaN exactly where efficiency_status is not 0 "
            "(thrust <= 0 or power <= 0: efficiency undefined)"
        )
    return {
        "long_name": "the point was solved (invalid_reason == 0)",
        "units": "1",
        "comment": f"true: {promise}; false: every output is NaN, invalid_reason says why",
    }


def assemble_cube(
    shards: xr.Dataset, spec: Mapping, provenance: Mapping, counts: Mapping[str, int]
) -> xr.Dataset:
    """The study cube from its concatenated shards (lazy: dask arrays stay dask arrays).

    Parameters
    ----------
    shards : xarray.Dataset
        All shards of the study concatenated along ``point`` in point order
        (:func:`ipmc.study.io.open_shards`).
    spec : mapping
        The study specification (``chunk_size`` is not needed).
    provenance : mapping
        Global attrs from :func:`ipmc.study.provenance.provenance` (source, history, versions, ...).
    counts : mapping
        ``n_invalid_<reason>`` of the shards, counted in their ``invalid_reason`` data
        (:func:`ipmc.study.io.open_shards` does); shards in memory are recounted here and must
        agree.
    """
    design = build_experiment(spec)
    dims = design_dims(design)
    shape = tuple(design.sizes[d] for d in dims)
    if shards.sizes.get("point") != n_points(spec):
        raise ValueError(
            f"study {spec['name']!r}: the shards hold {shards.sizes.get('point')} points, "
            f"the design has {n_points(spec)}"
        )
    counts = _counts_from_data(shards[INVALID_REASON].data, spec, counts)
    outputs = {}
    for name in shards.data_vars:
        var = shards[name]
        outputs[name] = xr.Variable(dims, var.data.reshape(shape), dict(var.attrs))
    # dimension coordinates first, so the file declares its dimensions in point order
    cube = xr.Dataset(coords={d: design[d] for d in dims}).merge(design).assign(outputs)
    cube = cube.transpose(*dims)
    kind = spec["kind"]
    cube[VALID] = xr.Variable(dims, cube[INVALID_REASON].data == 0, _valid_attrs(kind))
    n_invalid = int(sum(counts.values()))
    identity = result_spec(spec)
    cube.attrs = {
        "title": f"IPMC flapping wing: {kind} study '{spec['name']}'",
        "Conventions": "CF-1.8",
        **provenance,
        "study": spec["name"],
        "study_kind": kind,
        "design_dims": " ".join(dims),
        "config": canonical_json(identity),
        "config_sha256": sha256_of(identity),
        "seed": int(spec["seed"]) if "seed" in spec else "none (deterministic grid)",
        "n_points": int(n_points(spec)),
        "n_invalid": n_invalid,
        **counts,
        "invalid_fraction": n_invalid / max(1, n_points(spec)),
    }
    return cube


def sweep(cube: xr.Dataset, name: str) -> xr.Dataset:
    """One sweep of a material_sweeps cube on dimensions named after its parameters.

    ``name`` is a parameter (a one-at-a-time sweep) or ``"a:b"`` (a two-way grid). The result
    has dims ``(species, aero_method, <a>_factor | <a>_value [, <b>_...])``.
    """
    sub = cube.isel(case=np.flatnonzero(cube["sweep"].values == name))
    if sub.sizes["case"] == 0:
        raise ValueError(
            f"no sweep {name!r} in the cube; sweeps: {sorted(set(cube['sweep'].values))}"
        )
    axes = []
    for param in name.split(":"):
        axes.append(f"{param}_factor" if f"{param}_factor" in cube.coords else f"{param}_value")
    keep = [c for c in sub.coords if c in axes or "case" not in sub[c].dims]
    sub = sub.reset_coords([c for c in sub.coords if c not in keep and c != "case"], drop=True)
    if len(axes) == 1:
        return sub.swap_dims(case=axes[0]).drop_vars("case")
    return sub.set_index(case=axes).unstack("case")
