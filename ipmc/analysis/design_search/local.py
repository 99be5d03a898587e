"""Batched local search about a front: derivative-free, robust to the solver's small jumps.

Why not gradients alone: on the default box the self-propelled front lies at the onset of
dynamic stall (every sampled feasible design has attached flow over the whole cycle, and a
step towards more lift separates the flow at one more of the ``n_phase`` phases), where the
cycle-mean loads jump: one phase more of separated flow moved the thrust of a front design by
25 % and its net lift by 4 % (measured at a sample front point). A gradient step across such a
jump is meaningless, and SLSQP from the sample's front points ended infeasible or stuck
(:mod:`ipmc.analysis.design_search.polish`). Sampling sees the jumps as they are.

Two searches, every point of a round in one batched call of the problem:

- :func:`refine_points` moves the whole front: each round samples ``n_local`` points in a box
  about at most ``max_centers`` front points spread along the front's arc length, and keeps the
  non-dominated feasible points of the union; the box shrinks geometrically (``radius``,
  ``shrink``) so that the front travels early and sharpens late.
- :func:`converge_points` converges single designs: each start minimises a weighted sum of the
  objectives with weights normal to the front at the start (or one objective alone, for the front's
  ends) by a (1 + n_local) evolution step per round: the best feasible sample that improves replaces
  the point and widens its box by 1.25 (up to ``radius``), a round without one shrinks it by 0.7; a
  start stops when its box is below ``min_radius``. [choice] Not the epsilon-constraint problem of
  the SLSQP polish, nor a Chebyshev scalarisation: near the front the gradients of the objectives
  are nearly opposite, so the region that improves one while capping the other (or improves both) is
  a thin wedge that random samples rarely hit (measured on the analytic test problem: the excess
  over the front stalled at ~5e-4 for both), whereas the set that lowers a weighted sum is a
  half-space.
"""

from __future__ import annotations

import numpy as np

from ipmc.analysis.design_search.front import nondominated
from ipmc.physics import checks as _checks
from ipmc.study.experiments import unit_design

__all__ = ["converge_points", "front_normals", "refine_points"]

# Box update of converge_points [choice]: grow after a success, shrink after a failure (the
# "1/5 success rule" family; 1.25 / 0.7 reached an excess ~1e-6 on the analytic test problem
# where halving on failure stalled at ~1e-5)
_GROW, _SHRINK = 1.25, 0.7

MIN_RADIUS = 1e-4
"""Smallest box half-width [unit box]: 1e-4 of a variable's range is below any design's use."""


def _spread(n: int, k: int) -> np.ndarray:
    """``min(n, k)`` indices spread evenly over ``range(n)`` (both ends included)."""
    if n <= k:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, k)).astype(int))


def _spread_along(F: np.ndarray, k: int) -> np.ndarray:
    """``<= k`` rows of a front ``F`` (in its lexicographic order) spread evenly along its
    arc length in objective space, each objective scaled by its range: a front sampled densely
    in one stretch and sparsely in another gets centres everywhere."""
    if len(F) <= k:
        return np.arange(len(F))
    span = np.ptp(F, axis=0)
    steps = np.linalg.norm(np.diff(F / np.where(span > 0, span, 1.0), axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    if arc[-1] == 0.0:
        return _spread(len(F), k)
    return np.unique(np.searchsorted(arc, np.linspace(0.0, arc[-1], k)).clip(0, len(F) - 1))


def refine_points(
    fun,
    u_front,
    *,
    rounds: int = 24,
    n_local: int = 256,
    radius: float = 0.1,
    shrink: float = 0.75,
    max_centers: int = 64,
    seed: int = 0,
) -> np.ndarray:
    """Batched local sampling about a front (module docstring); returns the final front (k, d).

    Round ``k`` draws ``n_local`` points uniformly in the box ``u +- radius shrink^k`` (clipped
    to the unit box) about each of at most ``max_centers`` front points spread evenly along the
    front's arc length in scaled objective space (``unit_design("random", ..., seed + k)``),
    evaluates all of them in one call of ``fun`` and keeps the non-dominated feasible
    (``g >= 0``) points of the union with the current front.
    """
    u = _checks.check_in_range("u_front", u_front, 0.0, 1.0)
    rounds = _checks.check_int_at_least("rounds", rounds, 0)
    n_local = _checks.check_int_at_least("n_local", n_local, 1)
    max_centers = _checks.check_int_at_least("max_centers", max_centers, 1)
    radius = float(_checks.check_in_range("radius", radius, MIN_RADIUS, 1.0))
    shrink = float(_checks.check_in_range("shrink", shrink, 0.01, 0.99))
    seed = _checks.check_int_at_least("seed", seed, 0)
    if len(u) == 0:
        return u.copy()
    F, G = (np.asarray(a, dtype=float) for a in fun(u))
    for k in range(rounds + 1):
        keep = nondominated(F, np.all(G >= 0.0, axis=1))
        u, F, G = u[keep], F[keep], G[keep]
        if k == rounds or len(u) == 0:
            break
        centers = u[_spread_along(F, max_centers)]
        offsets = 2.0 * unit_design("random", len(centers) * n_local, u.shape[1], seed + k) - 1.0
        trial = np.clip(np.repeat(centers, n_local, axis=0) + radius * shrink**k * offsets, 0, 1)
        F_t, G_t = (np.asarray(a, dtype=float) for a in fun(trial))
        u, F, G = np.concatenate([u, trial]), np.concatenate([F, F_t]), np.concatenate([G, G_t])
    return u


def front_normals(F) -> np.ndarray:
    """Weights (n, m) normal to a front ``F`` (n, m) (lexicographic order, minimisation) at each
    point, for :func:`converge_points`.

    Each objective is scaled by the front's range; for two objectives the normal at a point is
    perpendicular to the chord between its neighbours (one-sided at the ends), both components
    made >= 0 and summing to 1; for more objectives (or a front of one point) equal scaled
    weights.
    """
    F = np.asarray(F, dtype=float)
    span = np.ptp(F, axis=0)
    span = np.where(span > 0, span, 1.0)
    weights = np.full(F.shape, 1.0) / span
    if F.shape[1] == 2 and len(F) >= 2:
        S = F / span
        ahead = S[np.minimum(np.arange(len(S)) + 1, len(S) - 1)]
        behind = S[np.maximum(np.arange(len(S)) - 1, 0)]
        chord = ahead - behind
        normal = np.abs(np.stack([chord[:, 1], chord[:, 0]], axis=-1)) + 1e-9
        weights = normal / span
    return weights / weights.sum(axis=1, keepdims=True)


def converge_points(
    fun,
    u_start,
    *,
    weights=None,
    objective: int | None = None,
    rounds: int = 40,
    n_local: int = 64,
    radius: float = 0.02,
    min_radius: float = MIN_RADIUS,
    seed: int = 0,
) -> np.ndarray:
    """Converge every start onto the front (module docstring).

    With ``weights`` (k, m) > 0, start ``i`` minimises the weighted sum ``weights[i] . F``
    (:func:`front_normals` aims it at the front point nearest to the start whose tangent it is
    normal to; the box keeps the search local); with an ``objective`` index ``j``, every start
    minimises ``F_j`` alone (the front's end in ``j``). Near its optimum the set that lowers a
    weighted sum is a half-space, so random samples keep hitting it as the box shrinks.

    Parameters
    ----------
    fun : callable
        ``fun(u) -> (F, G)``, objectives (n, m) in minimisation form and constraints (n, c),
        feasible where ``>= 0``, vectorised over rows of unit-box points.
    u_start : array_like
        Feasible start points (k, d).
    rounds, n_local, radius, min_radius, seed
        Rounds, samples per start and round, initial and final box half-width, seed of the
        ``unit_design("random", ...)`` draws (``seed + round``).

    Returns
    -------
    numpy.ndarray
        The converged points (k, d).
    """
    u = _checks.check_in_range("u_start", u_start, 0.0, 1.0).copy()
    rounds = _checks.check_int_at_least("rounds", rounds, 0)
    n_local = _checks.check_int_at_least("n_local", n_local, 1)
    radius = float(_checks.check_in_range("radius", radius, 1e-12, 1.0))
    min_radius = float(_checks.check_in_range("min_radius", min_radius, 1e-12, radius))
    seed = _checks.check_int_at_least("seed", seed, 0)
    if (weights is None) == (objective is None):
        raise ValueError("converge_points needs exactly one of weights and objective")
    if len(u) == 0:
        return u
    F = np.asarray(fun(u)[0], dtype=float)
    if objective is None:
        weights = _checks.check_positive("weights", weights)
        if weights.shape != F.shape:
            raise ValueError(f"weights must have shape {F.shape}, got {weights.shape}")

        def score(F_t, rows):
            return np.sum(F_t * weights[rows, None, :], axis=-1)
    else:
        j = _checks.check_int_at_least("objective", objective, 0)

        def score(F_t, rows):
            return F_t[..., j]

    current = score(F[:, None, :], np.arange(len(u)))[:, 0]
    r = np.full(len(u), radius)
    for k in range(rounds):
        active = np.flatnonzero(r >= min_radius)
        if active.size == 0:
            break
        offsets = 2.0 * unit_design("random", active.size * n_local, u.shape[1], seed + k) - 1.0
        trial = np.clip(
            u[active, None, :] + offsets.reshape(active.size, n_local, -1) * r[active, None, None],
            0.0,
            1.0,
        )
        F_t, G_t = (np.asarray(a, dtype=float) for a in fun(trial.reshape(-1, u.shape[1])))
        s_t = score(F_t.reshape(active.size, n_local, -1), active)
        ok = np.all(G_t.reshape(active.size, n_local, -1) >= 0.0, axis=-1)
        s_t = np.where(ok & (s_t < current[active, None]), s_t, np.inf)
        best = np.argmin(s_t, axis=1)
        moved = np.isfinite(s_t[np.arange(active.size), best])
        u[active[moved]] = trial[moved, best[moved]]
        current[active[moved]] = s_t[moved, best[moved]]
        r[active[moved]] = np.minimum(radius, r[active[moved]] * _GROW)
        r[active[~moved]] *= _SHRINK
    return u
