"""Local polishing of front points, so that the front is not limited by the sample's resolution.

:func:`polish_front` runs three stages on a front of the solver: batched local sampling that
moves the whole front (:func:`ipmc.analysis.design_search.local.refine_points`), SLSQP
(``scipy.optimize``, :func:`polish_points`) from a few designs, and batched convergence of
designs spread along it (:func:`ipmc.analysis.design_search.local.converge_points`). Why the
derivative-free stages: the self-propelled front of the default box lies at the onset of
dynamic stall, where the cycle-mean loads jump (module docstring of
:mod:`~ipmc.analysis.design_search.local`); on the smooth analytic test problem SLSQP converges
to 1e-7 of the front; on the default box 3 of the 77 self-propelled front designs and 4 of the
61 towed ones came from SLSQP, the rest from the sampling stages (measured with
``benchmarks/bench_design.py``).

SLSQP: from every start ``u_i`` (a front point, in the unit box) and for every objective ``j``,
an epsilon-constraint problem is solved [choice]:

    minimise F_j(u) / s_j   subject to   F_k(u) <= F_k(u_i) (k != j),   g(u) >= margin,
                                           0 <= u <= 1,

so the result is at least as good as the start in every objective (it weakly dominates it) and
feasible. SLSQP alone, started from a sample point of this problem, wanders: its first
quasi-Newton steps are of the size of the box and land in separated flow (attached fraction
0.46 after the first step from a fully attached front design) where the loads jump (measured: 4
of 4 runs from front points ended infeasible, with "Positive directional derivative" or
"Inequality constraints incompatible"). It therefore runs in a moving trust box [choice]: each
run is bounded to ``u +- r`` (``r`` = ``radius``, 0.05 of every range at first); a feasible
improvement is accepted and the box re-centred on it, an infeasible or worse result shrinks
``r`` four-fold, and the search ends when a run converges strictly inside its box, when
``r`` < 1e-4 or when ``max_iter`` SLSQP iterations are spent. ``s_j`` scales the objectives to
order one; ``g`` are the problem's constraints, already of order one
(:meth:`~ipmc.analysis.design_search.front.Constraints.margins`); ``margin`` (default 1e-9)
keeps the optimiser's converged points on the feasible side of constraints that the caller
checks strictly (``thrust >= 0``, ``net lift > 0``) instead of a rounding error outside.

Gradients are central finite differences in the unit box, ``h`` = 1e-5 by default (one-sided
next to a bound, inside the box): every objective and constraint and all ``2 d`` perturbations
are evaluated in one batched call of the model, which also serves the value (SLSQP asks for the
value and the gradient at the same point; the call is cached). Away from the stall jumps the
solver's outputs are smooth at this scale: forward differences of the net lift and thrust agree
to ~1e-6 relative for steps of 1e-9 to 1e-4 of each variable's range at a front point
(measured), so ``h`` = 1e-5 has both truncation (~h^2) and rounding (~1e-16 / h) errors far
below the optimiser's tolerance.

The caller keeps a polished point only if its strictly checked constraints hold and it is not
dominated (:func:`ipmc.analysis.design_search.search.search_fronts` re-filters the union of the
current front and the polished points).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ipmc.analysis.design_search.front import (
    DEFAULT_OBJECTIVES,
    Constraints,
    Objective,
    nondominated,
    objective_matrix,
)
from ipmc.analysis.design_search.local import (
    MIN_RADIUS,
    _spread_along,
    converge_points,
    front_normals,
    refine_points,
)
from ipmc.analysis.design_search.space import DesignSpace, evaluate
from ipmc.physics import checks as _checks

__all__ = [
    "FrontPolish",
    "PolishResult",
    "polish_front",
    "polish_points",
    "solver_problem",
]

_CAP_TOL = 1e-9  # [scaled objective] violation of an active epsilon cap accepted from SLSQP

Problem = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
"""``fun(u)`` for unit-box points ``u`` (n, d) -> objectives (n, m) in minimisation form and
constraints (n, c), feasible where ``>= 0``."""


@dataclass(frozen=True)
class PolishResult:
    """Outcome of :func:`polish_points`, one row per (start, objective) problem.

    Attributes
    ----------
    u : ndarray
        Polished points in the unit box (k, d).
    start : ndarray
        Index of each problem's start point (k,).
    objective : ndarray
        Index of the objective each problem minimised (k,).
    success : ndarray
        Whether the last SLSQP run converged strictly inside its trust box (k,).
    n_iterations : ndarray
        SLSQP iterations, summed over the trust boxes (k,).
    n_calls : ndarray
        Batched model calls (each 1 + 2 d points) of the problem (k,).
    """

    u: np.ndarray
    start: np.ndarray
    objective: np.ndarray
    success: np.ndarray
    n_iterations: np.ndarray
    n_calls: np.ndarray


class _Stencil:
    """Values and central-difference gradients at a point, one batched call, cached."""

    def __init__(self, fun: Problem, step: float):
        self.fun, self.step = fun, step
        self.key, self.n_calls = None, 0

    def at(self, u: np.ndarray):
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        if self.key is not None and np.array_equal(u, self.key):
            return self.value
        d = u.size
        plus = np.minimum(u + self.step, 1.0)
        minus = np.maximum(u - self.step, 0.0)
        points = np.repeat(u[None, :], 1 + 2 * d, axis=0)
        points[1 + np.arange(d), np.arange(d)] = plus
        points[1 + d + np.arange(d), np.arange(d)] = minus
        F, G = self.fun(points)
        self.n_calls += 1
        F, G = np.asarray(F, dtype=float), np.asarray(G, dtype=float)
        width = (plus - minus)[:, None]
        dF = ((F[1 : 1 + d] - F[1 + d :]) / width).T  # (m, d)
        dG = ((G[1 : 1 + d] - G[1 + d :]) / width).T  # (c, d)
        self.key, self.value = u, (F[0], G[0], dF, dG)
        return self.value


def _slsqp(stencil, u0, j, F_cap, scale, margin, lower, upper, max_iter, ftol):
    """One SLSQP run on objective ``j`` from ``u0`` inside ``[lower, upper]``, the other
    objectives capped at ``F_cap``; returns scipy's result."""
    others = [k for k in range(len(F_cap)) if k != j]

    def objective(u):
        return stencil.at(u)[0][j] / scale[j]

    def gradient(u):
        return stencil.at(u)[2][j] / scale[j]

    def cons(u):
        F, G, _, _ = stencil.at(u)
        return np.concatenate([(F_cap[others] - F[others]) / scale[others], G - margin])

    def cons_jac(u):
        _, _, dF, dG = stencil.at(u)
        return np.concatenate([-dF[others] / scale[others, None], dG])

    # imported here: scipy.optimize takes about 0.5 s to import, and of the jobs that import
    # this module only the polishing ones run SLSQP (every other job start would pay for it)
    from scipy.optimize import minimize

    return minimize(
        objective,
        u0,
        jac=gradient,
        method="SLSQP",
        bounds=list(zip(lower, upper, strict=True)),
        constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac}],
        options={"maxiter": max_iter, "ftol": ftol},
    ), cons


def _solve_one(stencil, u0, j, scale, margin, max_iter, ftol, radius):
    """Objective ``j`` from ``u0`` by SLSQP in a moving trust box (module docstring).

    Returns the best accepted point, whether the last run converged inside its box, and the
    number of SLSQP iterations.
    """
    F0 = stencil.at(u0)[0]
    u, f, r, nit, converged = u0.copy(), F0[j], radius, 0, False
    while r >= MIN_RADIUS and nit < max_iter:
        lower, upper = np.maximum(u - r, 0.0), np.minimum(u + r, 1.0)
        res, cons = _slsqp(stencil, u, j, F0, scale, margin, lower, upper, max_iter - nit, ftol)
        nit += max(1, int(res.nit))
        x = np.clip(res.x, lower, upper)
        F_x = stencil.at(x)[0]
        # the model's constraints strictly (the margin is their slack), the caps on the other
        # objectives to SLSQP's precision (a cap is active at the solution)
        g = cons(x)
        n_caps = len(F0) - 1
        if np.all(g[n_caps:] >= -margin) and np.all(g[:n_caps] >= -_CAP_TOL) and F_x[j] < f:
            inside = np.all((x > lower + 0.1 * r) | (lower == 0.0)) and np.all(
                (x < upper - 0.1 * r) | (upper == 1.0)
            )
            u, f = x, F_x[j]
            if res.success and inside:
                converged = True
                break
        else:
            r *= 0.25
    return u, converged, nit


def polish_points(
    fun: Problem,
    u_start,
    *,
    scale=None,
    which: Sequence[int] | None = None,
    max_iter: int = 100,
    step: float = 1e-5,
    margin: float = 1e-9,
    ftol: float = 1e-10,
    radius: float = 0.05,
) -> PolishResult:
    """Polish every start point on every objective (module docstring).

    Parameters
    ----------
    fun : callable
        The problem (:data:`Problem`): vectorised over rows of unit-box points.
    u_start : array_like
        Feasible start points (k, d) in the unit box.
    scale : array_like, optional
        Objective scales ``s`` (m,) > 0; default ``max |F|`` over the start points (1 where 0).
    which : sequence of int, optional
        Indices of the objectives to minimise (default all), each one problem per start.
    max_iter : int
        SLSQP iterations per problem, >= 1.
    step : float
        Finite-difference step in the unit box, in [1e-8, 1e-2].
    margin : float
        Constraints are solved as ``g >= margin`` (>= 0).
    ftol : float
        SLSQP's objective tolerance (> 0), relative to the scaled objective of order one.
    radius : float
        Initial half-width of the trust box in the unit box, in (0, 1].
    """
    u_start = _checks.check_in_range("u_start", u_start, 0.0, 1.0)
    if u_start.ndim != 2:
        raise ValueError(f"u_start must be a 2-D array (points, variables), got {u_start.shape}")
    max_iter = _checks.check_int_at_least("max_iter", max_iter, 1)
    step = float(_checks.check_in_range("step", step, 1e-8, 1e-2))
    margin = float(_checks.check_in_range("margin", margin, 0.0, np.inf))
    ftol = float(_checks.check_positive("ftol", ftol))
    radius = float(_checks.check_in_range("radius", radius, MIN_RADIUS, 1.0))
    empty = np.empty(0, dtype=int)
    if len(u_start) == 0:
        return PolishResult(u_start.copy(), empty, empty, empty.astype(bool), empty, empty)
    F_start = np.asarray(fun(u_start)[0], dtype=float)
    if scale is None:
        scale = np.max(np.abs(F_start), axis=0)
        scale = np.where(scale > 0, scale, 1.0)
    scale = _checks.check_positive("scale", scale)
    js = list(range(F_start.shape[1])) if which is None else [int(j) for j in which]
    rows = {"u": [], "start": [], "objective": [], "success": [], "nit": [], "calls": []}
    for i, u0 in enumerate(u_start):
        for j in js:
            stencil = _Stencil(fun, step)
            x, ok, nit = _solve_one(stencil, u0, j, scale, margin, max_iter, ftol, radius)
            for key, value in zip(rows, (x, i, j, ok, nit, stencil.n_calls), strict=True):
                rows[key].append(value)
    return PolishResult(
        u=np.array(rows["u"]).reshape(-1, u_start.shape[1]),
        start=np.array(rows["start"], dtype=int),
        objective=np.array(rows["objective"], dtype=int),
        success=np.array(rows["success"], dtype=bool),
        n_iterations=np.array(rows["nit"], dtype=int),
        n_calls=np.array(rows["calls"], dtype=int),
    )


def solver_problem(
    space: DesignSpace,
    constraints: Constraints,
    objectives: Sequence[Objective] = DEFAULT_OBJECTIVES,
    *,
    force_scale: float,
) -> Problem:
    """The design search as a :data:`Problem`: the solver on unit-box points, the objectives in
    minimisation form and :meth:`Constraints.margins` scaled by ``force_scale`` [N]."""

    def fun(u):
        outputs = evaluate(space, space.from_unit(u))
        return objective_matrix(outputs, objectives), constraints.margins(outputs, force_scale)

    return fun


@dataclass(frozen=True)
class FrontPolish:
    """Outcome of :func:`polish_front`, unit-box points (k, d) of each stage.

    ``refined``: the front after :func:`~ipmc.analysis.design_search.local.refine_points`;
    ``epsilon``: the converged designs of
    :func:`~ipmc.analysis.design_search.local.converge_points` (aimed from the centres, and the
    front's end in each objective); ``slsqp``: the SLSQP runs (None when ``max_starts`` is 0).
    """

    refined: np.ndarray
    epsilon: np.ndarray
    slsqp: PolishResult | None


def polish_front(
    space: DesignSpace,
    u_start,
    *,
    constraints: Constraints,
    objectives: Sequence[Objective] = DEFAULT_OBJECTIVES,
    seed: int = 0,
    max_centers: int = 64,
    max_starts: int = 4,
    refine_options: Mapping | None = None,
    epsilon_options: Mapping | None = None,
    slsqp_options: Mapping | None = None,
) -> FrontPolish:
    """Polish a front of the solver in three stages.

    1. :func:`~ipmc.analysis.design_search.local.refine_points` moves the front
       (``refine_options``: ``rounds``, ``n_local``, ``radius``, ``shrink``; ``max_centers``);
    2. :func:`polish_points` (SLSQP) from at most ``max_starts`` designs spread along it
       (``slsqp_options``: ``max_iter``, default 20 here, ``step``, ``margin``, ``ftol``,
       ``radius``, ``which``);
    3. :func:`~ipmc.analysis.design_search.local.converge_points` converges at most
       ``max_centers`` designs spread along the front (refined and SLSQP points together),
       each on a weighted sum normal to the front there, and the front's best design in each
       objective on that objective alone (``epsilon_options``: ``rounds``, ``n_local``, ``radius``,
       ``min_radius``).

    Objective scales are ``max |objective|`` over the starts; the force scale of the
    constraints is ``max |net_lift_pair|`` over the starts.
    """
    u_start = _checks.check_in_range("u_start", u_start, 0.0, 1.0)
    max_starts = _checks.check_int_at_least("max_starts", max_starts, 0)
    max_centers = _checks.check_int_at_least("max_centers", max_centers, 1)
    if len(u_start) == 0:
        return FrontPolish(u_start.copy(), u_start.copy(), None)
    outputs = evaluate(space, space.from_unit(u_start))
    force = float(np.max(np.abs(outputs["net_lift_pair"])))
    fun = solver_problem(space, constraints, objectives, force_scale=force if force > 0 else 1.0)
    refined = refine_points(
        fun, u_start, seed=seed, max_centers=max_centers, **dict(refine_options or {})
    )
    slsqp = None
    pool = refined
    if max_starts and len(refined):
        starts = refined[_spread_along(fun(refined)[0], max_starts)]
        slsqp = polish_points(fun, starts, **{"max_iter": 20, **dict(slsqp_options or {})})
        pool = np.concatenate([refined, slsqp.u])
    F, G = fun(pool)
    keep = nondominated(F, np.all(G >= 0.0, axis=1))
    pool, F = pool[keep], F[keep]
    if len(pool) == 0:
        return FrontPolish(refined, pool, slsqp)
    options = dict(epsilon_options or {})
    chosen = _spread_along(F, max_centers)
    weights = front_normals(F)[chosen]
    aimed = converge_points(fun, pool[chosen], weights=weights, seed=seed + 100, **options)
    ends = [
        converge_points(
            fun, pool[np.argmin(F[:, j])][None, :], objective=j, seed=seed + 200 + j, **options
        )
        for j in range(F.shape[1])
    ]
    return FrontPolish(refined, np.concatenate([aimed, *ends]), slsqp)
