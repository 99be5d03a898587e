"""Newton on the harmonic balance of a point with a separated station (model.md 3.8.3).

On the table of the point's describing function (:mod:`ipmc.physics.aeroelastic_table`, with
its exact derivative): the ``2K`` real equations ``F(z) = den z - e g (g^T z) - m_v g - q(z) =
0`` by Newton with Armijo backtracking on ``|F|`` (:func:`newton`); and the balance as a fixed
point of the station amplitudes (:class:`Stations`), free or with the tip deflection held
(the fixed-amplitude balances of the continuation). Used by
:mod:`ipmc.physics.aeroelastic_separated`.
"""

from __future__ import annotations

import numpy as np

from ipmc.physics.aeroelastic_table import table_gain

__all__ = ["STATUS", "Stations", "newton", "norm", "residual", "stations"]

STATUS = {"converged": 0, "no_root": 1, "stalled": 2, "iterations": 3, "switch": 4}
"""Status codes of a point's balance (:mod:`ipmc.physics.aeroelastic_separated`): converged;
no root: the forcing of the fixed-amplitude balances never reaches ``|m_v|`` below the
table's cap; stalled: Newton did not converge from a crossing of the continuation between
converged fixed-amplitude balances; iterations: the attached iteration ran out of
iterations; switch: the balance sits on the stall switch, where the first harmonic of the
jumping load does not vanish with the amplitude (a relay): the mean angle on a stall angle
(within 1e-9 of the table's cap), or the continuation's crossing where a fixed-amplitude
balance next to it did not converge (its forcing jumps over ``|m_v|`` as the tip station's
switch opens)."""

_MAX_BACKTRACKS = 10
_ARMIJO = 1e-4  # sufficient decrease of |F| per unit step


def stations(c, z):
    """``sum_k psi_jk z_k`` (points, stations): explicit sums over the shapes (a point's
    result is its own)."""
    out = np.zeros((z.shape[0], c.psi.shape[0]), dtype=complex)
    for k in range(z.shape[1]):
        out += z[:, k, None] * c.psi[:, k]
    return out


def _project(c, values):
    """``sum_j w_j psi_jk values_j`` (points, shapes): explicit sums over the stations."""
    weighted = c.weights * c.psi.T  # (shapes, stations)
    out = np.zeros((values.shape[0], c.psi.shape[1]), dtype=complex)
    for j in range(c.psi.shape[0]):
        out += values[:, j, None] * weighted[:, j]
    return out


def residual(c, beam, den, table, rows, z, derivative=False, forcing=None):
    """``F(z)`` of the points ``rows`` (with ``forcing`` [-] in place of ``m_v`` if given),
    their remainder loads ``q``, what the Jacobian needs (the station deflections ``W``,
    gains ``D`` and, with ``derivative``, slopes ``A dD/dA``) and whether every station's
    amplitude lies within the table."""
    w = beam.length[rows, None] * stations(c, z)
    amplitude = c.kappa_abs[rows, None] * np.abs(w)
    gain, slope, valid = table_gain(c, table, rows, amplitude, derivative)
    scale = (beam.length[rows] ** 3 / beam.bending[rows])[:, None]
    q = _project(c, gain * w) * scale
    g = c.basis.tip_slope
    theta = np.sum(g * z, axis=-1)
    m_v = beam.static_slope[rows] if forcing is None else forcing
    f = den[rows] * z - (m_v + beam.feedback[rows] * theta)[:, None] * g - q
    return f, q, (w, gain, slope), valid.all(axis=-1)


def norm(f):
    """``|f|`` over the last axis (complex)."""
    return np.sqrt(np.sum(f.real**2 + f.imag**2, axis=-1))


def jacobian(c, beam, den, rows, w, gain, slope):
    """The ``2K x 2K`` real Jacobian of ``F`` (model.md sec. 3.8.3). The strip theory is local
    and phase invariant: ``R_j(W) = D_j(|W|) W`` at each station, so ``dR_j = D_j dW_j + u_j
    (A dD/dA)_j Re(conj(u_j) dW_j)`` with ``u_j = W_j/|W_j|``; the second term is real-linear
    only. ``dW_j = L sum_k psi_jk dz_k``, ``dq_k = (L^3/EI) sum_j w_j psi_jk dR_j``."""
    g = c.basis.tip_slope
    magnitude = np.abs(w)
    with np.errstate(divide="ignore", invalid="ignore"):
        unit = np.where(magnitude > 0.0, w / magnitude, 1.0)
    scale = (beam.length[rows] ** 4 / beam.bending[rows])[:, None, None]
    left = (c.weights[:, None] * c.psi).T  # (shapes, stations): the projection
    a = -((left * gain[:, None, :]) @ c.psi) * scale
    a -= beam.feedback[rows, None, None] * np.outer(g, g)
    diagonal = np.arange(g.size)
    a[:, diagonal, diagonal] += den[rows]
    weighted = left * (unit * slope)[:, None, :]  # (points, shapes, stations)
    row = np.conj(unit)[:, :, None] * c.psi  # (points, stations, shapes)
    b = -(weighted @ row.real) * scale  # times dx
    d = (weighted @ row.imag) * scale  # times dy (- (-Im))
    k = g.size
    jac = np.empty((rows.size, 2 * k, 2 * k))
    np.add(a.real, b.real, out=jac[:, :k, :k])
    np.subtract(d.real, a.imag, out=jac[:, :k, k:])  # -a.imag + d.real
    np.add(a.imag, b.imag, out=jac[:, k:, :k])
    np.add(a.real, d.imag, out=jac[:, k:, k:])
    return jac


def _complex(x, k):
    return x[..., :k] + 1j * x[..., k:]


def newton(c, beam, den, table, rows, z, limit, tolerance):
    """Newton with Armijo backtracking on ``|F|`` from ``z`` for the points ``rows``, at most
    ``limit`` iterations each (an int or one per point).

    Returns the final states, their loads, the iterations, the final relative step and
    whether each converged (its Newton step fell below the tolerance: it stops at the state
    whose loads were evaluated last). A point whose backtracking fails stops (not
    converged)."""
    z = z.copy()
    n, k = z.shape
    limit = np.broadcast_to(limit, (n,))
    iterations = np.zeros(n, dtype=np.int64)
    change = np.full(n, np.inf)
    converged = np.zeros(n, dtype=bool)
    f, loads, parts, _ = residual(c, beam, den, table, rows, z, True)
    size = norm(f)
    active = np.arange(n)
    for it in range(1, int(limit.max(initial=0)) + 1):
        keep = limit[active] >= it
        active, f, parts = active[keep], f[keep], tuple(p[keep] for p in parts)
        if not active.size:
            break
        jac = jacobian(c, beam, den, rows[active], *parts)
        rhs = -np.concatenate([f.real, f.imag], axis=-1)
        step = _complex(np.linalg.solve(jac, rhs[..., None])[..., 0], k)
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.max(np.abs(step), axis=-1) / np.max(np.abs(z[active]), axis=-1)
        iterations[active] = it
        change[active] = rel
        done = rel <= tolerance
        converged[active[done]] = True
        go = ~done
        found, trial = _backtrack(c, beam, den, table, rows, active[go], z, step[go], size)
        moved = active[go][found]
        z[moved], loads[moved], size[moved] = trial["z"], trial["q"], trial["norm"]
        active, f, parts = moved, trial["f"], trial["parts"]
        if not active.size:
            break
    return z, loads, iterations, change, converged


def _backtrack(c, beam, den, table, rows, pos, z, step, size):
    """Armijo backtracking for the points at ``pos``: the first ``t = 2^-i`` with
    ``|F(z + t dz)| <= (1 - 1e-4 t) |F(z)|`` and every station within the table. Returns which
    points found one and, for those (in order), the new state, loads, ``F``, ``|F|`` and the
    Jacobian's parts there (evaluated with the derivative: the next step needs them)."""
    t = np.ones(pos.size)
    found = np.zeros(pos.size, dtype=bool)
    keep = {"z": [], "q": [], "f": [], "norm": [], "w": [], "gain": [], "slope": [], "at": []}
    todo = np.arange(pos.size)
    for _ in range(_MAX_BACKTRACKS + 1):
        trial = z[pos[todo]] + t[todo, None] * step[todo]
        f, q, parts, valid = residual(c, beam, den, table, rows[pos[todo]], trial, True)
        trial_norm = norm(f)
        good = valid & (trial_norm <= (1.0 - _ARMIJO * t[todo]) * size[pos[todo]])
        found[todo[good]] = True
        for name, value in zip(keep, (trial, q, f, trial_norm, *parts, todo), strict=True):
            keep[name].append(value[good])
        todo = todo[~good]
        if not todo.size:
            break
        t[todo] *= 0.5
    order = np.argsort(np.concatenate(keep["at"]), kind="stable")
    out = {name: np.concatenate(value)[order] for name, value in keep.items() if name != "at"}
    out["parts"] = (out.pop("w"), out.pop("gain"), out.pop("slope"))
    return found, out


# --------------------------------------------------------------------------------------------
# Newton in the station amplitudes


class Stations:
    """The balance as a fixed point of the station amplitudes (model.md sec. 3.8.3).

    For station amplitudes ``A`` (points, stations) the gains ``D_j(A_j)`` make the modal
    equations linear: ``M(A) z = m_v g`` with ``M = den - e g g^T - (L^4/EI) sum_j w_j D_j
    psi_j psi_j^T``; the balance is ``A = Phi(A) = |kappa| |L psi z(A)|``. Near a stall
    crossing ``D_j`` opens as ``sqrt(A_j - k)``; in the variable ``t_j`` with ``A_j = k + t_j``
    (``t_j <= 0``) and ``k + t_j^2`` beyond, ``A - Phi`` is Lipschitz with bounded one-sided
    derivatives, so Newton in ``t`` does not stall at the crossing. With ``tip`` given, the
    forcing is free and the tip deflection held: ``z = tip v / (L t^T v)``, ``v = M^{-1} g``
    (the fixed-amplitude balances of the continuation), and ``mu = tip / (L t^T v)``.
    """

    def __init__(self, c, beam, den, table, rows):
        self.c, self.beam, self.den, self.table, self.rows = c, beam, den, table, rows
        g = c.basis.tip_slope
        columns = c.weights * c.psi.T  # (shapes, stations): w_j psi_j
        self.rhs = np.concatenate([g[:, None], columns], axis=1).astype(complex)
        self.kink = np.broadcast_to(table.kink[rows, 1][:, None], (rows.size, c.psi.shape[0]))
        self.kinked = np.isfinite(table.start[rows, 1])[:, None] & (self.kink > 0.0)

    def amplitude(self, idx, t):
        """``A(t)`` and ``dA/dt`` of the points ``idx`` (positions in ``rows``)."""
        k, kinked = self.kink[idx], self.kinked[idx]
        a = np.where(kinked, np.where(t > 0.0, k + t * t, k + t), t)
        da = np.where(kinked & (t > 0.0), 2.0 * t, 1.0)
        return a, da

    def variable(self, idx, a):
        """``t(A)`` (the inverse of :meth:`amplitude`)."""
        k, kinked = self.kink[idx], self.kinked[idx]
        return np.where(kinked, np.where(a > k, np.sqrt(np.maximum(a - k, 0.0)), a - k), a)

    def evaluate(self, idx, t, tip=None, derivative=True):
        """At ``t`` of the points ``idx``: ``G = A - Phi(A)``, its Jacobian in ``t`` (with
        ``derivative``), the state ``z``, the forcing ``mu`` (``m_v``, or that of the held tip)
        and whether every amplitude lies within the table."""
        c, beam, r = self.c, self.beam, self.rows[idx]
        a, da = self.amplitude(idx, t)
        inside = (a >= 0.0) & (a <= self.table.cap[r, None])
        a = np.where(inside, a, 0.0)  # outside the table: no load (and the point invalid)
        gain, slope, valid = table_gain(c, self.table, r, a, derivative)
        valid &= inside
        g, psi = c.basis.tip_slope, c.psi
        scale = (beam.length[r] ** 4 / beam.bending[r])[:, None, None]
        columns = self.rhs[:, 1:]  # (shapes, stations): w_j psi_j
        m = -((columns * gain[:, None, :]) @ psi) * scale
        m -= beam.feedback[r, None, None] * np.outer(g, g)
        diagonal = np.arange(g.size)
        m[:, diagonal, diagonal] += self.den[r]
        rhs = self.rhs if derivative else self.rhs[:, :1]  # the columns: for the Jacobian
        x = np.linalg.solve(m, np.broadcast_to(rhs, (r.size, *rhs.shape)))
        v = x[:, :, 0]
        length = beam.length[r]
        if tip is None:
            mu = beam.static_slope[r]
        else:
            mu = tip / (length * np.sum(c.basis.tip_value * v, axis=-1))
        z = mu[:, None] * v
        w = length[:, None] * stations(c, z)
        phi = c.kappa_abs[r, None] * np.abs(w)
        out = {"g": a - phi, "z": z, "mu": mu, "valid": valid.all(axis=-1), "amplitude": a}
        if derivative:
            with np.errstate(divide="ignore", invalid="ignore"):
                d_gain = np.where(a > 0.0, slope / a, 0.0)  # dD/dA
                unit = np.where(phi > 0.0, w / np.abs(w), 1.0)
            # dv/dA_l = (L^4/EI) D'_l (psi_l . v) M^-1 (w_l psi_l)
            dv = x[:, :, 1:] * (scale[:, :, 0] * d_gain * stations(c, v))[:, None, :]
            if tip is not None:  # z = tip v / (L t^T v): the normalisation's derivative
                dtau = length[:, None] * np.sum(c.basis.tip_value[None, :, None] * dv, axis=1)
                tau = length * np.sum(c.basis.tip_value * v, axis=-1)
                dv = dv - v[:, :, None] * (dtau / tau[:, None])[:, None, :]
            dw = length[:, None, None] * (psi @ (mu[:, None, None] * dv))  # (points, j, l)
            dphi = c.kappa_abs[r, None, None] * np.real(np.conj(unit)[:, :, None] * dw)
            jac = -dphi
            stations_ = np.arange(psi.shape[0])
            jac[:, stations_, stations_] += 1.0
            out["jacobian"] = jac * da[:, None, :]
        return out

    def solve(self, idx, t, iterations, tolerance, tip=None, backtracks=_MAX_BACKTRACKS):
        """Newton in ``t`` with Armijo backtracking on ``|G|`` from ``t`` (points ``idx``, sorted
        positions in ``rows``), at most ``iterations`` each (an int or one per point): the
        final ``t``, the iterations, the final relative Newton step of the amplitudes and
        whether it fell below ``tolerance``."""
        t = t.copy()
        n = idx.size
        limit = np.broadcast_to(iterations, (n,))
        iterations_done = np.zeros(n, dtype=np.int64)
        change = np.full(n, np.inf)
        ok = np.zeros(n, dtype=bool)
        active = np.arange(n)
        tips = None if tip is None else np.asarray(tip)

        def tip_of(pos):
            return None if tips is None else tips[pos]

        out = self.evaluate(idx, t, tip_of(active))
        for it in range(1, int(limit.max(initial=0)) + 1):
            keep = limit[active] >= it
            active, out = active[keep], {k: v[keep] for k, v in out.items()}
            if not active.size:
                break
            g, jac = out["g"], out["jacobian"]
            step = np.linalg.solve(jac, -g[..., None])[..., 0]
            _, da = self.amplitude(idx[active], t[active])
            rel = np.max(np.abs(da * step), axis=-1) / np.max(out["amplitude"], axis=-1)
            iterations_done[active] = it
            change[active] = rel
            small = rel <= tolerance
            ok[active[small]] = True
            go = active[~small]
            found, trial = self._search(idx, go, t[go], step[~small], norm(g[~small]),
                                        tip_of(go), backtracks)  # fmt: skip
            t[go[found]] = trial.pop("t")
            active, out = go[found], trial
        return t, iterations_done, change, ok

    def _search(self, idx, pos, t, step, size, tip, backtracks):
        """Armijo backtracking on ``|G|`` (every amplitude within the table) for the points at
        ``pos``: whether one was found and, for those (in order), the new ``t`` and the
        evaluation there (with the Jacobian: the next step needs it)."""
        lam = np.ones(pos.size)
        found = np.zeros(pos.size, dtype=bool)
        kept, at = [], []
        todo = np.arange(pos.size)
        for _ in range(backtracks + 1):
            trial = t[todo] + lam[todo, None] * step[todo]
            out = self.evaluate(idx[pos[todo]], trial, None if tip is None else tip[todo])
            good = out["valid"] & (norm(out["g"]) <= (1.0 - _ARMIJO * lam[todo]) * size[todo])
            found[todo[good]] = True
            out["t"] = trial
            kept.append({k: v[good] for k, v in out.items()})
            at.append(todo[good])
            todo = todo[~good]
            if not todo.size:
                break
            lam[todo] *= 0.5
        order = np.argsort(np.concatenate(at), kind="stable")
        return found, {k: np.concatenate([d[k] for d in kept])[order] for k in kept[0]}
