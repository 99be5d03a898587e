"""Objectives, constraints and the exact non-dominated set of the design search.

Objectives are outputs of :func:`ipmc.analysis.design_search.space.evaluate` to maximise or
minimise; internally every objective is minimised (a maximised one is negated), so a row of the
objective matrix ``F`` (n, m) is a point in minimisation form.

The rule [choice, stated]: point ``i`` stays on the front unless another point ``j``
*weakly dominates* it, ``F_j <= F_i`` in every objective; among points with identical objective
vectors exactly one is kept, the one with the lowest index (a duplicate is not dominated by
itself, but two copies of a point are one front point). The front therefore holds distinct
objective vectors, none of which weakly dominates another. Non-finite objectives and points
outside ``feasible`` never enter.

Algorithms: order the points lexicographically by ``(f_1, ..., f_m, index)``; a point can only be
weakly dominated by a point earlier in that order, and the relation is transitive, so

- ``m = 2``: a point is kept iff its ``f_2`` is below the running minimum of ``f_2`` over the
  earlier points: sort plus running minimum, O(n log n);
- ``m >= 3``: blocks of the ordered points are compared with the front found so far and with the
  earlier points of their own block (vectorised, O(n (|front| + block) m));
- ``m = 1``: the first point of the order.

Constraints (:class:`Constraints`): self-propelled ``thrust >= 0`` (per wing, hence of the pair),
net lift of the pair ``> 0`` and the model-validity limit ``flapping_angle <= max_flapping_angle``
(default 20 deg: beyond it the linear Euler-Bernoulli beam of model.md sec. 1, small slopes, no
longer describes the wing). The *towed* front drops the thrust constraint (wings that are towed
or glide), keeping the other two.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ipmc.analysis.design_search.space import OUTPUTS
from ipmc.physics import checks as _checks

__all__ = [
    "DEFAULT_OBJECTIVES",
    "Constraints",
    "Objective",
    "dominates_by",
    "front_gap",
    "hypervolume_2d",
    "nondominated",
    "objective_matrix",
]

_BLOCK = 512  # points per block of the m >= 3 filter: (block x block x m) booleans ~ 1 MiB


@dataclass(frozen=True)
class Objective:
    """An output of the search to maximise (``sense="max"``) or minimise (``"min"``)."""

    name: str
    sense: str

    def __post_init__(self):
        _checks.check_choice("Objective.name", self.name, set(OUTPUTS))
        _checks.check_choice("Objective.sense", self.sense, {"max", "min"})

    @property
    def sign(self) -> float:
        """+1 for a minimised objective, -1 for a maximised one (minimisation form)."""
        return -1.0 if self.sense == "max" else 1.0


DEFAULT_OBJECTIVES = (Objective("net_lift_pair", "max"), Objective("power_pair", "min"))
"""The default objectives: most net lift of a pair for the least input power of a pair."""


@dataclass(frozen=True)
class Constraints:
    """Feasibility of a design.

    Attributes
    ----------
    max_flapping_angle : float
        Model-validity limit on the flapping angle [rad], in (0, pi/2). Default 20 deg.
    self_propelled : bool
        Require ``thrust >= 0`` (the main front); False gives the towed front's constraints.
    """

    max_flapping_angle: float = math.radians(20.0)
    self_propelled: bool = True

    def __post_init__(self):
        _checks.check_in_range("max_flapping_angle", self.max_flapping_angle, 1e-6, math.pi / 2)
        if not isinstance(self.self_propelled, bool):
            raise TypeError(f"self_propelled must be a bool, got {self.self_propelled!r}")

    def towed(self) -> Constraints:
        """The same constraints without ``thrust >= 0``."""
        return dataclasses.replace(self, self_propelled=False)

    def check(self, outputs: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Boolean masks ``self_propelled`` (thrust >= 0), ``lifts`` (net lift > 0), ``valid``
        (flapping angle <= limit) and ``feasible`` (all that apply); NaN fails every test."""
        thrust = np.asarray(outputs["thrust"])
        lifts = np.asarray(outputs["net_lift_pair"]) > 0.0
        valid = np.asarray(outputs["flapping_angle"]) <= self.max_flapping_angle
        propelled = thrust >= 0.0
        feasible = lifts & valid & (propelled if self.self_propelled else np.isfinite(thrust))
        return {"self_propelled": propelled, "lifts": lifts, "valid": valid, "feasible": feasible}

    def margins(self, outputs: Mapping[str, np.ndarray], force_scale: float) -> np.ndarray:
        """Constraint values ``g >= 0`` where satisfied, shape (..., c), each of order one:
        ``[thrust / force_scale]`` (self-propelled only), ``net_lift_pair / force_scale``,
        ``1 - flapping_angle / max_flapping_angle``. ``force_scale`` [N] > 0."""
        force_scale = float(_checks.check_positive("force_scale", force_scale, "N"))
        cols = [
            np.asarray(outputs["net_lift_pair"]) / force_scale,
            1.0 - np.asarray(outputs["flapping_angle"]) / self.max_flapping_angle,
        ]
        if self.self_propelled:
            cols.insert(0, 2.0 * np.asarray(outputs["thrust"]) / force_scale)
        return np.stack(cols, axis=-1)


def objective_matrix(
    outputs: Mapping[str, np.ndarray], objectives: Sequence[Objective] = DEFAULT_OBJECTIVES
) -> np.ndarray:
    """The objectives in minimisation form, shape (n, m) for outputs of shape (...) flattened."""
    if not objectives:
        raise ValueError("objectives must name at least one Objective")
    return np.stack(
        [o.sign * np.asarray(outputs[o.name], dtype=float).ravel() for o in objectives], axis=-1
    )


def _lex_order(F: np.ndarray) -> np.ndarray:
    """Indices sorting the rows of F by (f_1, ..., f_m, index)."""
    keys = (np.arange(len(F)), *(F[:, k] for k in range(F.shape[1] - 1, -1, -1)))
    return np.lexsort(keys)


def _filter_blocks(S: np.ndarray) -> np.ndarray:
    """Keep-mask of lexicographically ordered rows S under the weak-dominance rule (m >= 3)."""
    keep = np.zeros(len(S), dtype=bool)
    front = np.empty((0, S.shape[1]))
    for start in range(0, len(S), _BLOCK):
        block = S[start : start + _BLOCK]
        by_front = np.all(front[:, None, :] <= block[None, :, :], axis=-1).any(axis=0)
        within = np.all(block[:, None, :] <= block[None, :, :], axis=-1)  # [j, i]: j <= i
        within = np.triu(within, k=1).any(axis=0)  # only earlier j count
        kept = ~(by_front | within)
        keep[start : start + len(block)] = kept
        front = np.concatenate([front, block[kept]])
    return keep


def nondominated(F, feasible=None) -> np.ndarray:
    """Indices of the non-dominated rows of ``F`` (n, m) (minimisation; module rule).

    Parameters
    ----------
    F : array_like
        Objective matrix in minimisation form (:func:`objective_matrix`).
    feasible : array_like of bool, optional
        Rows allowed on the front (default all); rows with a non-finite objective never are.

    Returns
    -------
    numpy.ndarray
        Row indices of the front, in lexicographic order of ``(f_1, ..., f_m)``.
    """
    F = np.asarray(F, dtype=float)
    if F.ndim != 2 or F.shape[1] < 1:
        raise ValueError(f"F must be a 2-D array (points, objectives), got shape {F.shape}")
    ok = np.all(np.isfinite(F), axis=1)
    if feasible is not None:
        feasible = np.asarray(feasible)
        if feasible.dtype != bool or feasible.shape != (len(F),):
            raise ValueError(
                f"feasible must be a boolean array of shape ({len(F)},), got "
                f"{feasible.dtype} {feasible.shape}"
            )
        ok &= feasible
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return idx
    order = idx[_lex_order(F[idx])]
    S = F[order]
    if S.shape[1] == 1:
        return order[:1]
    if S.shape[1] == 2:
        earlier_min = np.concatenate([[np.inf], np.minimum.accumulate(S[:-1, 1])])
        return order[S[:, 1] < earlier_min]
    return order[_filter_blocks(S)]


def dominates_by(front_F, points_F, rtol: float = 0.01) -> np.ndarray:
    """Which ``points_F`` (k, m) dominate some front row by more than ``rtol`` in every objective.

    Point ``p`` dominates front point ``f`` by more than ``rtol`` when
    ``p_k < f_k - rtol |f_k|`` for every objective ``k`` (minimisation form). Returns a boolean
    array (k,); the search's acceptance check is that it is all False for feasible random
    designs (none dominates a front design by more than 1 % in both objectives).
    """
    front_F = np.asarray(front_F, dtype=float)
    points_F = np.asarray(points_F, dtype=float)
    rtol = float(_checks.check_in_range("rtol", rtol, 0.0, 1.0))
    limit = front_F - rtol * np.abs(front_F)  # (f, m)
    out = np.zeros(len(points_F), dtype=bool)
    for start in range(0, len(points_F), _BLOCK):
        p = points_F[start : start + _BLOCK]
        out[start : start + len(p)] = np.all(p[:, None, :] < limit[None, :, :], axis=-1).any(1)
    return out


def front_gap(front_F, point_F) -> tuple[np.ndarray, np.ndarray]:
    """How far points lie from a two-objective front, read on the front's points.

    For each point ``q`` (k, 2): the best ``f_1`` among front points with ``f_2 <= q_2`` (what
    the front achieves at no more of the second objective) and the best ``f_2`` among front
    points with ``f_1 <= q_1``; NaN where no front point qualifies. Minimisation form.
    """
    front_F = np.asarray(front_F, dtype=float)
    point_F = np.atleast_2d(np.asarray(point_F, dtype=float))
    if front_F.shape[1:] != (2,) or point_F.shape[1:] != (2,):
        raise ValueError("front_gap takes two-objective arrays (n, 2) and (k, 2)")
    f1, f2 = front_F[:, 0], front_F[:, 1]
    q1, q2 = point_F[:, 0][:, None], point_F[:, 1][:, None]
    best1 = np.where(f2[None, :] <= q2, f1[None, :], np.inf).min(axis=1, initial=np.inf)
    best2 = np.where(f1[None, :] <= q1, f2[None, :], np.inf).min(axis=1, initial=np.inf)
    return np.where(np.isinf(best1), np.nan, best1), np.where(np.isinf(best2), np.nan, best2)


def hypervolume_2d(F, reference) -> float:
    """Area dominated by the rows of ``F`` (n, 2) and bounded by ``reference`` (2,), both in
    minimisation form (rows not below the reference in both objectives add nothing)."""
    F = np.asarray(F, dtype=float)
    ref = np.asarray(reference, dtype=float)
    if F.ndim != 2 or F.shape[1] != 2 or ref.shape != (2,):
        raise ValueError(
            f"hypervolume_2d takes F (n, 2) and reference (2,), got {F.shape}, {ref.shape}"
        )
    F = F[np.all(F < ref, axis=1)]
    if len(F) == 0:
        return 0.0
    front = F[nondominated(F)]  # increasing f1, decreasing f2
    widths = np.diff(np.append(front[:, 0], ref[0]))
    return float(np.sum(widths * (ref[1] - front[:, 1])))
