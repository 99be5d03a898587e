"""The search: sample -> per-chunk front candidates -> exact fronts -> polishing -> front Dataset.

Chunks compose exactly: the front of a union of point sets is the front of the union of their
fronts (a point dominated inside its chunk is dominated in the union), so a chunk job keeps only
its candidates (:func:`chunk_candidates`: the points of its main and towed fronts, as unit-box
coordinates, plus counts of what the chunk saw), and the merge (:func:`merge_candidates`,
:func:`search_fronts`) re-evaluates those few points, extracts the two fronts exactly, polishes
them (:mod:`ipmc.analysis.design_search.polish`) and re-filters the union of sample and polished
points. :func:`run_search` does all of it in one process (tests, benchmarks, small studies).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from ipmc.analysis.design_search.front import (
    DEFAULT_OBJECTIVES,
    Constraints,
    Objective,
    nondominated,
    objective_matrix,
)
from ipmc.analysis.design_search.polish import polish_front
from ipmc.analysis.design_search.space import (
    OUTPUTS,
    VARIABLES,
    DesignSpace,
    evaluate,
    evaluate_sample,
    nested_unit,
    sample_unit,
)
from ipmc.physics import checks as _checks
from ipmc.physics.units import rad_to_deg
from ipmc.study.formats.design_search import COUNTS, FRONTS

__all__ = [
    "COUNTS",
    "FRONTS",
    "Fronts",
    "chunk_candidates",
    "front_dataset",
    "merge_candidates",
    "run_search",
    "search_front",
    "search_fronts",
]

ORIGINS = {0: "sample", 1: "refined_front", 2: "epsilon_search", 3: "slsqp"}
"""``origin`` codes of a front point (CF flag_values / flag_meanings)."""


def _counts(outputs: Mapping[str, np.ndarray], constraints: Constraints) -> dict[str, int]:
    main = constraints.check(outputs)
    towed = constraints.towed().check(outputs)["feasible"]
    negative = np.asarray(outputs["power_pair"]) < 0.0
    values = (
        negative.size,
        main["self_propelled"].sum(),
        main["lifts"].sum(),
        main["valid"].sum(),
        main["feasible"].sum(),
        towed.sum(),
        negative.sum(),
        (negative & towed).sum(),
        np.count_nonzero(np.asarray(outputs["strip_validity"]) != 0),
        np.count_nonzero(np.asarray(outputs["structure"]) >= 1),
        np.count_nonzero(np.asarray(outputs["structure"]) == 2),
    )
    return {k: int(v) for k, v in zip(COUNTS, values, strict=True)}


def _front_rows(outputs, constraints, objectives) -> np.ndarray:
    """Flat indices of the union of the main and the towed fronts of ``outputs``."""
    F = objective_matrix(outputs, objectives)
    rows = [
        nondominated(F, c.check(outputs)["feasible"].ravel())
        for c in (constraints, constraints.towed())
    ]
    return np.unique(np.concatenate(rows))


def _candidate_dataset(space: DesignSpace, u: np.ndarray, counts: Mapping[str, int]):
    ds = xr.Dataset(
        {"u": (("candidate", "variable"), u, {"units": "1", "long_name": "unit-box coordinates"})},
        coords={
            "variable": (
                "variable",
                np.array(space.names, dtype=str),
                {"long_name": "free design variable (box column)"},
            )
        },
    )
    ds.attrs.update({k: int(v) for k, v in counts.items()})
    return ds


def chunk_candidates(
    space: DesignSpace,
    u_geometry: np.ndarray,
    u_conditions: np.ndarray,
    *,
    constraints: Constraints,
    objectives: Sequence[Objective] = DEFAULT_OBJECTIVES,
    return_sample: bool = False,
):
    """Evaluate a chunk of a nested sample; keep its front candidates.

    Returns a Dataset with ``u`` (candidate, variable) [1] of the points on the chunk's main or
    towed front and the :data:`COUNTS` as attrs; with ``return_sample`` also the chunk's
    ``(values, outputs)`` of :func:`ipmc.analysis.design_search.space.evaluate_sample` (for the
    sample cube, :func:`ipmc.analysis.design_search.space.sample_dataset`).
    """
    values, outputs = evaluate_sample(space, u_geometry, u_conditions)
    rows = _front_rows(outputs, constraints, objectives)
    u = nested_unit(np.asarray(u_geometry, float), np.asarray(u_conditions, float))
    ds = _candidate_dataset(space, u.reshape(-1, u.shape[-1])[rows], _counts(outputs, constraints))
    return (ds, (values, outputs)) if return_sample else ds


def merge_candidates(parts: Sequence[xr.Dataset]) -> xr.Dataset:
    """Concatenate chunk candidates (in chunk order) and sum their counts."""
    if not parts:
        raise ValueError("merge_candidates needs at least one chunk's candidates")
    merged = xr.concat(list(parts), dim="candidate", combine_attrs="drop")
    merged.attrs.update({k: int(sum(int(p.attrs[k]) for p in parts)) for k in COUNTS})
    return merged


@dataclass(frozen=True)
class Fronts:
    """Both fronts of a search, in the unit box, sorted by increasing power of the pair.

    ``u[name]`` (k, d) unit-box points, ``outputs[name]`` their outputs (k,) each,
    ``origin[name]`` (k,) codes of :data:`ORIGINS`; ``polish`` holds each front's
    :class:`~ipmc.analysis.design_search.polish.PolishResult` (None when not polished);
    ``counts`` the sample's :data:`COUNTS`.
    """

    u: dict[str, np.ndarray]
    outputs: dict[str, dict[str, np.ndarray]]
    origin: dict[str, np.ndarray]
    polish: dict[str, object] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)


def _front_of(space, u, constraints, objectives):
    outputs = evaluate(space, space.from_unit(u)) if len(u) else {k: np.empty(0) for k in OUTPUTS}
    if not len(u):
        return np.empty(0, dtype=int), outputs
    rows = nondominated(
        objective_matrix(outputs, objectives), constraints.check(outputs)["feasible"]
    )
    return rows, outputs


def search_front(
    space: DesignSpace,
    candidates: xr.Dataset,
    name: str,
    *,
    constraints: Constraints,
    objectives: Sequence[Objective] = DEFAULT_OBJECTIVES,
    polish: bool = True,
    rounds: int = 2,
    seed: int = 0,
    keep_refined: bool = False,
    **polish_options,
) -> Fronts:
    """One front of :data:`FRONTS` (``name``) of merged candidates, polished ``rounds`` times.

    The front ``"self_propelled"`` takes ``constraints``, ``"towed"`` their
    :meth:`~ipmc.analysis.design_search.front.Constraints.towed` form; the returned
    :class:`Fronts` holds that front only. The two fronts of :func:`search_fronts` are two
    calls of this function with the same arguments, independent of each other (the pipeline
    runs them as two jobs); see :func:`search_fronts` for the rounds.
    """
    _checks.check_choice("name", name, set(FRONTS))
    rounds = _checks.check_int_at_least("rounds", rounds, 0)
    if list(candidates["variable"].values) != list(space.names):
        raise ValueError(
            f"candidates' variables {list(candidates['variable'].values)} are not "
            f"the space's {list(space.names)}"
        )
    cons = constraints if name == FRONTS[0] else constraints.towed()
    u = np.asarray(candidates["u"].values, dtype=float)
    origin = np.zeros(len(u), dtype=np.int8)
    result = Fronts({}, {}, {}, {}, {k: int(candidates.attrs.get(k, 0)) for k in COUNTS})
    rows, outputs = _front_of(space, u, cons, objectives)
    u, origin = u[rows], origin[rows]
    for k in range(rounds if polish else 0):
        res = polish_front(
            space,
            u,
            constraints=cons,
            objectives=objectives,
            seed=seed + 1000 * k,
            **polish_options,
        )
        result.polish[name] = res
        new = {1: res.refined if keep_refined else res.refined[:0], 2: res.epsilon}
        if res.slsqp is not None:
            new[3] = res.slsqp.u
        u = np.concatenate([u, *new.values()])
        codes = [np.full(len(a), c, dtype=np.int8) for c, a in new.items()]
        origin = np.concatenate([origin, *codes])
        rows, outputs = _front_of(space, u, cons, objectives)
        u, origin = u[rows], origin[rows]
    outputs = {k: v[rows] for k, v in outputs.items()}
    order = np.argsort(outputs["power_pair"], kind="stable")
    result.u[name], result.origin[name] = u[order], origin[order]
    result.outputs[name] = {k: v[order] for k, v in outputs.items()}
    return result


def search_fronts(
    space: DesignSpace,
    candidates: xr.Dataset,
    *,
    constraints: Constraints,
    objectives: Sequence[Objective] = DEFAULT_OBJECTIVES,
    polish: bool = True,
    rounds: int = 2,
    seed: int = 0,
    keep_refined: bool = False,
    **polish_options,
) -> Fronts:
    """The exact main and towed fronts of merged candidates, polished ``rounds`` times.

    Default 2 rounds [choice]: on the default box a second round raised the hypervolume of the
    self-propelled front by 4.5 % (2^21-point sample), where the two seeds of one round agreed
    to 1 %; see ``benchmarks/bench_design.py``.

    Each round polishes the current front (both fronts, each with its own constraints) with
    :func:`~ipmc.analysis.design_search.polish.polish_front` (``seed``, ``polish_options``) and
    re-extracts the exact front of the union of the current front and the polished points
    (the converged epsilon-constraint and SLSQP designs; also the whole refined front with
    ``keep_refined``, whose points between the converged ones are less converged), so a polished
    point stays only if it is feasible (checked strictly) and not dominated. Each front is one
    :func:`search_front`.
    """
    options = dict(
        constraints=constraints,
        objectives=objectives,
        polish=polish,
        rounds=rounds,
        seed=seed,
        keep_refined=keep_refined,
        **polish_options,
    )
    parts = [search_front(space, candidates, name, **options) for name in FRONTS]
    result = Fronts({}, {}, {}, {}, parts[0].counts)
    for part in parts:
        for field_name in ("u", "outputs", "origin", "polish"):
            getattr(result, field_name).update(getattr(part, field_name))
    return result


def run_search(
    space: DesignSpace,
    *,
    n_geometries: int,
    n_conditions: int,
    seed: int,
    kind: str = "sobol",
    constraints: Constraints | None = None,
    objectives: Sequence[Objective] = DEFAULT_OBJECTIVES,
    n_chunks: int = 1,
    **search_options,
) -> Fronts:
    """Sample, extract and polish in one process (``n_chunks`` chunks of geometries).

    The sample is :func:`~ipmc.analysis.design_search.space.sample_unit` with ``seed``; the
    polishing draws from ``seed + 3`` on. ``search_options`` go to :func:`search_fronts`.
    """
    constraints = Constraints() if constraints is None else constraints
    u_g, u_c = sample_unit(space, n_geometries, n_conditions, kind=kind, seed=seed)
    n_chunks = _checks.check_int_at_least("n_chunks", n_chunks, 1)
    parts = [
        chunk_candidates(space, g, c, constraints=constraints, objectives=objectives)
        for g, c in zip(np.array_split(u_g, n_chunks), np.array_split(u_c, n_chunks), strict=True)
        if len(g)
    ]
    return search_fronts(
        space,
        merge_candidates(parts),
        constraints=constraints,
        objectives=objectives,
        seed=seed + 3,  # the sample uses seed, seed + 1 and seed + 2
        **search_options,
    )


def _var(data, dims, units, long_name, **extra) -> xr.DataArray:
    return xr.DataArray(
        np.asarray(data), dims=dims, attrs={"units": units, "long_name": long_name, **extra}
    )


def front_dataset(
    space: DesignSpace, fronts: Fronts, constraints: Constraints, name: str = "self_propelled"
) -> xr.Dataset:
    """One front as a Dataset along ``design`` (sorted by power), edge units (degrees).

    Variables: every design variable (the full operating point), every output of
    :data:`~ipmc.study.formats.design_search.OUTPUTS`, the constraint flags
    ``self_propelled``, ``lifts``, ``valid`` (int8), ``u`` (design, variable) and ``origin``.
    """
    _checks.check_choice("name", name, set(FRONTS))
    u, outputs = fronts.u[name], fronts.outputs[name]
    values = space.from_unit(u) if len(u) else {n: np.empty(0) for n in VARIABLES}
    dims = ("design",)
    data = {}
    for var, info in VARIABLES.items():
        v = np.broadcast_to(np.asarray(values[var], dtype=float), (len(u),))
        v = rad_to_deg(v) if info.units == "rad" else v
        data[var] = _var(v, dims, info.edge_units, info.long_name)
    for out, (units, long_name) in OUTPUTS.items():
        v = rad_to_deg(outputs[out]) if units == "rad" else outputs[out]
        data[out] = _var(v, dims, "degree" if units == "rad" else units, long_name)
    flags = constraints.check(outputs)
    for flag, text in (
        ("self_propelled", "thrust >= 0"),
        ("lifts", "net lift of the pair > 0"),
        ("valid", "flapping angle <= the model-validity limit"),
    ):
        data[flag] = _var(flags[flag].astype(np.int8), dims, "1", text)
    data["u"] = _var(u, ("design", "variable"), "1", "unit-box coordinates of the design")
    data["origin"] = _var(
        fronts.origin[name],
        dims,
        "1",
        "where the design comes from",
        flag_values=np.array(list(ORIGINS), dtype=np.int8),
        flag_meanings=" ".join(ORIGINS.values()),
    )
    ds = xr.Dataset(
        data,
        coords={
            "design": (
                "design",
                np.arange(len(u)),
                {"long_name": "front design index", "units": "1"},
            ),
            "variable": (
                "variable",
                np.array(space.names, dtype=str),
                {"long_name": "free design variable (box column)"},
            ),
        },
    )
    limit_deg = float(rad_to_deg(constraints.max_flapping_angle))
    ds.attrs.update(
        {
            "front": name,
            "constraints": ("thrust >= 0, " if name == FRONTS[0] else "")
            + f"net_lift_pair > 0, flapping_angle <= {limit_deg:g} deg",
            "max_flapping_angle_deg": limit_deg,
            **{f"{k}": int(v) for k, v in fronts.counts.items()},
        }
    )
    return ds
