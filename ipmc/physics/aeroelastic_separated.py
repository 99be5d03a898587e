"""Harmonic balance of the points with a station that separates over part of the cycle.

docs/model.md sec. 3.8.3. Beyond the stall angle the describing function ``D(A)`` of a station
changes by O(1) over a small range of amplitudes: the separated arc opens as ``sqrt(A - k)``,
and the jump of the load at its ends makes the aerodynamic damping fall, often below zero.
The balance may then lie far from the linear solution (at several times its amplitude), or
on a fold with other balances below it, and Newton from the linear solution stalls between
them (4.4 % of the design box did not converge so). On the table of each point's ``D``
(:mod:`ipmc.physics.aeroelastic_table`) the balance is found in up to four steps:

1. The amplitude equation. With the shape ``y`` of the entry state (tip deflection 1 m) held,
   the state ``z = s y`` balances the forcing ``lambda(s) g`` of the complex Rayleigh quotient
   ``lambda(s) = s y^T M(s y) y / y^T g`` (``M z = den z - e g g^T z - q(z)`` is complex
   symmetric, so the quotient is stationary in the shape); the balance needs
   ``|lambda(s)| = |m_v|``. ``s`` is marched up from the attached range through the crossing
   (uniformly in ``v`` of the largest station, where ``D`` is smooth) to the first sign
   change of ``|lambda| - |m_v|``, refined by the Illinois method: the smallest amplitude at
   which the one-shape balance closes.
2. Newton on the modal coordinates (:func:`~ipmc.physics.aeroelastic_newton.newton`) from
   ``s y m_v / lambda(s)`` (the phase that closes the one-shape balance).
3. Where it stalls (a station at its stall crossing, where ``|F|`` has a corner), Newton in
   the station amplitudes (:class:`~ipmc.physics.aeroelastic_newton.Stations`, in a variable
   in which the crossing is Lipschitz) from the same start.
4. Where that stalls too (the balance's shape differs from the entry state's, near the stall
   switch), the continuation of the balances of fixed tip deflection ``s`` (the forcing
   ``mu(s)`` they need, the shape free) from the attached range up along the same march; at
   the first sign change of ``|mu| - |m_v|``, refined by Illinois, ``z(s) m_v / mu(s)`` is a
   balance (the strip theory is phase invariant), polished by Newton in the amplitudes.

So the balance reported is the one of smallest amplitude that the one-shape amplitude
equation (or the continuation) reaches from the attached range: the one a voltage raised
from zero reaches before a fold, where the shape is close to the linear one. A point ends
with a status (:data:`ipmc.physics.aeroelastic_newton.STATUS`); one that did not converge
keeps its entry state, with its loads.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from ipmc.physics.aeroelastic_newton import STATUS, Stations, newton, residual, stations
from ipmc.physics.aeroelastic_table import build_table, table_gain

__all__ = ["solve_separated"]

_CAP = 0.5 * math.pi  # [rad]: the largest angle amplitude tabulated
_MARCH = 16  # steps of the march in v up to the cap
_ATTACHED = (-1.0, -0.25)  # the march's attached positions: A = k e^(6 u)
_ILLINOIS = 10  # iterations refining the bracket of the amplitude equation
_FIRST = 20  # Newton iterations of steps 2 and 3 each (then step 4)
_STEPS = 16  # steps of the continuation up to the cap
_CORRECTOR = 3  # Newton iterations per continuation step
_CORRECTOR_BACKTRACKS = 3  # halvings of a corrector's step before it hands its iterate on
_REFINE = 5  # Illinois iterations refining the continuation's crossing
_TRACK = 1e-9  # relative step at which a fixed-amplitude balance has converged


class _Amplitude:
    """The amplitude equation of the points (step 1 of the module docstring)."""

    def __init__(self, c, beam, den, table, state):
        self.c, self.table = c, table
        tip = beam.length * np.sum(c.basis.tip_value * state, axis=-1)
        self.y = state / tip[:, None]  # tip deflection 1 m
        self.p = beam.length[:, None] * stations(c, self.y)  # station deflections per tip
        g, e = c.basis.tip_slope, beam.feedback
        self.yg = np.sum(g * self.y, axis=-1)
        self.rayleigh = np.sum(den * self.y * self.y, axis=-1) - e * self.yg * self.yg
        self.station = (beam.length**2 / beam.bending)[:, None] * c.weights * self.p * self.p
        self.largest = np.max(np.abs(self.p), axis=-1)
        self.ratio = np.abs(self.p) / self.largest[:, None]
        self.target = np.abs(beam.static_slope)
        kink = table.kink[:, 1]
        self.kink = np.where(np.isfinite(kink), kink, _CAP)
        self.v_cap = np.arcsinh(np.sqrt(np.maximum(_CAP / self.kink - 1.0, 0.0)))

    def tip(self, rows, u):
        """The tip deflection [m] at march positions ``u``: the largest station's angle
        amplitude is ``k e^(6 u)`` for ``u < 0`` (attached), ``k cosh^2(u v_cap)`` beyond."""
        k = self.kink[rows]
        a = np.where(u < 0.0, k * np.exp(6.0 * u), k * np.cosh(u * self.v_cap[rows]) ** 2)
        return a / (self.c.kappa_abs[rows] * self.largest[rows])

    def excess(self, rows, u):
        """``|lambda| - |m_v|`` at ``u`` (inf beyond the table), ``lambda`` and the tip."""
        tip = self.tip(rows, u)
        amplitude = (self.c.kappa_abs[rows] * tip * self.largest[rows])[:, None]
        gain, _, valid = table_gain(self.c, self.table, rows, amplitude * self.ratio[rows])
        total = self.rayleigh[rows] - np.sum(self.station[rows] * gain, axis=-1)
        lam = tip * total / self.yg[rows]
        return np.where(valid.all(axis=-1), np.abs(lam) - self.target[rows], np.inf), lam, tip


def _march():
    return np.concatenate([_ATTACHED, np.arange(_MARCH + 1) / _MARCH])


def _bracket(amp, n):
    """The first sign change of ``|lambda| - |m_v|`` along the march of every point (a point
    leaves the march at its first one): the lower and upper ``u`` and their excess (nan where
    there is none below the cap)."""
    grid = _march()
    out = [np.full(n, np.nan) for _ in range(4)]
    active = np.arange(n)
    previous = amp.excess(active, np.full(n, grid[0]))[0]
    for lower, upper in itertools.pairwise(grid):
        excess = amp.excess(active, np.full(active.size, upper))[0]
        change = (excess > 0.0) != (previous > 0.0)
        hit = active[change]
        for o, value in zip(out, (lower, upper, previous[change], excess[change]), strict=True):
            o[hit] = value
        active, previous = active[~change], excess[~change]
        if not active.size:
            break
    return out


def _illinois(evaluate, u0, u1, f0, f1, iterations=_ILLINOIS):
    """A root of ``evaluate(u)[0]`` in ``[u0, u1]`` (a sign change) by the Illinois method
    (regula falsi halving the end that stays twice); returns ``u`` and ``evaluate(u)``."""
    u, out = u0, None
    for _ in range(iterations):
        with np.errstate(invalid="ignore", divide="ignore"):
            u = (u0 * f1 - u1 * f0) / (f1 - f0)
        inside = (u > np.minimum(u0, u1)) & (u < np.maximum(u0, u1))
        u = np.where(inside, u, 0.5 * (u0 + u1))  # bisection where the secant fails
        out = evaluate(u)
        f = out[0]
        same = np.sign(f) == np.sign(f1)
        u0, f0 = np.where(same, u0, u1), np.where(same, 0.5 * f0, f1)
        u1, f1 = u, f
    return u, out


def _continuation(c, amp, system, rows, iterations):
    """Step 4 of the module docstring for the points ``rows`` (sorted): the fixed-amplitude
    balances ``A = Phi_s(A)`` (:class:`~ipmc.physics.aeroelastic_newton.Stations` with the tip
    held) along the march, each from the last one scaled to the new tip; at the first sign
    change of ``|mu| - |m_v|`` the crossing is refined (Illinois) and rotated onto the forcing,
    ``z m_v / mu``. Returns the starts and the outcome per point: 1 a crossing between
    converged balances, 2 one where a balance next to it did not converge (the forcing jumps:
    the stall switch at the tip), 0 none below the cap."""
    grid = np.concatenate([_ATTACHED[-1:], (np.arange(_STEPS) + 0.5) / _STEPS])
    n = rows.size

    def track(pos, a, tip):
        t = system.variable(rows[pos], a)
        t, _, _, ok = system.solve(rows[pos], t, iterations, _TRACK, tip, _CORRECTOR_BACKTRACKS)
        out = system.evaluate(rows[pos], t, tip, False)
        return out["amplitude"], out["mu"], out["z"], ok

    tip = amp.tip(rows, np.full(n, grid[0]))
    start_a = (c.kappa_abs[rows] * tip)[:, None] * np.abs(amp.p[rows])
    a, mu, _, ok = track(np.arange(n), start_a, tip)
    excess = np.abs(mu) - amp.target[rows]
    bracket = np.full((n, 4), np.nan)  # u and excess at both ends
    end_a, end_tip = np.zeros_like(a), np.zeros(n)
    outcome = np.zeros(n, dtype=np.int8)
    u = np.full(n, grid[0])
    for u_next in grid[1:]:
        idx = np.flatnonzero(outcome == 0)
        if not idx.size:
            break
        new_tip = amp.tip(rows[idx], np.full(idx.size, u_next))
        a2, mu2, _, ok2 = track(idx, a[idx] * (new_tip / tip[idx])[:, None], new_tip)
        e2 = np.abs(mu2) - amp.target[rows[idx]]
        cross = (e2 > 0.0) != (excess[idx] > 0.0)
        j = idx[cross]
        bracket[j] = np.stack([u[j], np.full(j.size, u_next), excess[j], e2[cross]], axis=1)
        end_a[j], end_tip[j] = a2[cross], new_tip[cross]
        outcome[j] = np.where(ok[j] & ok2[cross], 1, 2)
        a[idx], mu[idx], tip[idx], u[idx], excess[idx], ok[idx] = a2, mu2, new_tip, u_next, e2, ok2
    start = np.full((n, c.psi.shape[1]), np.nan, dtype=complex)
    j = np.flatnonzero(outcome > 0)
    if j.size:

        def evaluate(uu):
            t = amp.tip(rows[j], uu)
            _, mm, zz, good = track(j, end_a[j] * (t / end_tip[j])[:, None], t)
            return np.abs(mm) - amp.target[rows[j]], zz, mm, good

        _, (_, zz, mm, good) = _illinois(evaluate, *bracket[j].T, _REFINE)
        start[j] = (system.beam.static_slope[rows[j]] / mm)[:, None] * zz
        outcome[j[~good]] = 2
    return start, outcome


def solve_separated(c, beam, den, state, s, used):
    """The balance of the points of ``c`` (every per-point array restricted to them) from
    their entry ``state``, after ``used`` iterations each (the attached iteration's): the
    states, loads, iterations, final change and status per point (module docstring). The
    Newton runs share what is left of ``max_iterations``; the continuation's correctors
    (auxiliary balances, at most :data:`_CORRECTOR` steps each) are not counted."""
    n = state.shape[0]
    table = build_table(c, _CAP, s.n_table)
    amp = _Amplitude(c, beam, den, table, state)
    system = Stations(c, beam, den, table, np.arange(n))
    out = {
        "z": state.copy(),
        "q": residual(c, beam, den, table, np.arange(n), state)[1],
        "iterations": np.asarray(used, dtype=np.int64).copy(),
        "change": np.full(n, np.inf),
        "status": np.full(n, STATUS["no_root"], dtype=np.int8),
    }
    lower, upper, e_lower, e_upper = _bracket(amp, n)
    rows = np.flatnonzero(np.isfinite(lower) & (out["iterations"] < s.max_iterations))
    if rows.size:
        _, (_, lam, tip) = _illinois(
            lambda u: amp.excess(rows, u), lower[rows], upper[rows], e_lower[rows], e_upper[rows]
        )
        start = (tip * beam.static_slope[rows] / lam)[:, None] * amp.y[rows]
        limit = np.minimum(_FIRST, s.max_iterations - out["iterations"][rows])
        z, q, its, rel, ok = newton(c, beam, den, table, rows, start, limit, s.tolerance)
        _record(out, rows, z, q, its, rel, ok)
        # where Newton on the modal coordinates stalls (a station at its stall crossing):
        # Newton in the station amplitudes from the same start
        _amplitude_newton(c, beam, den, table, system, rows[~ok], start[~ok], s, out, _FIRST)
    todo = np.flatnonzero(out["status"] != STATUS["converged"])
    todo = todo[out["iterations"][todo] < s.max_iterations]
    if todo.size:
        corrector = min(_CORRECTOR, s.max_iterations)
        start, outcome = _continuation(c, amp, system, todo, corrector)
        out["status"][todo] = np.where(outcome == 2, STATUS["switch"], STATUS["no_root"])
        found = todo[outcome > 0]
        if found.size:
            _polish(c, beam, den, table, system, found, start[outcome > 0], s, out)
    failed = out["status"] != STATUS["converged"]
    out["status"][failed & (out["iterations"] >= s.max_iterations)] = STATUS["iterations"]
    # a mean angle on the stall angle (the crossing clamped in the table): the relay
    relay = (table.start[:, 1] < table.kink[:, 1]) & failed
    out["status"][relay] = STATUS["switch"]
    return out["z"], out["q"], out["iterations"], out["change"], out["status"]


def _record(out, rows, z, q, its, rel, ok):
    """Count the iterations of ``rows``; keep the converged states (and their loads)."""
    out["iterations"][rows] += its
    hit = rows[ok]
    out["z"][hit], out["q"][hit], out["change"][hit] = z[ok], q[ok], rel[ok]
    out["status"][hit] = STATUS["converged"]


def _amplitude_newton(c, beam, den, table, system, rows, start, s, out, cap=None):
    """Newton in the station amplitudes (:class:`~ipmc.physics.aeroelastic_newton.Stations`)
    from the states ``start`` of the points ``rows``, within what is left of their budget
    (and at most ``cap`` iterations); the converged ones are recorded."""
    limit = s.max_iterations - out["iterations"][rows]
    if cap is not None:
        limit = np.minimum(limit, cap)
    go = limit > 0
    rows, start, limit = rows[go], start[go], limit[go]
    if not rows.size:
        return np.zeros(0, dtype=bool), rows
    a = c.kappa_abs[rows, None] * np.abs(beam.length[rows, None] * stations(c, start))
    t, its, rel, ok = system.solve(rows, system.variable(rows, a), limit, s.tolerance)
    z = system.evaluate(rows, t, derivative=False)["z"]
    _, q, _, _ = residual(c, beam, den, table, rows, z)
    _record(out, rows, z, q, its, rel, ok)
    return ok, rows


def _polish(c, beam, den, table, system, rows, start, s, out):
    """Newton in the station amplitudes from the crossings ``start`` of the continuation; a
    point that does not converge keeps its status (``switch``), or is ``stalled`` if its
    crossing lay between converged fixed-amplitude balances."""
    ok, rows = _amplitude_newton(c, beam, den, table, system, rows, start, s, out)
    clean = out["status"][rows] != STATUS["switch"]
    out["status"][rows[~ok & clean]] = STATUS["stalled"]
