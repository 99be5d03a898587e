"""Harmonic balance of the IPMC wing in air: the strip loads' nonlinear remainder.

docs/model.md sec. 3.8.3. The attached-flow linearisation ``N = Z W`` of the strip normal
force is exact on the Ritz basis (:mod:`ipmc.physics.aeroelastic_model`). What the strip theory
adds beyond it (the flow speed's dependence on the angle, the stall switch, the separated
flow's cross-flow drag and halved apparent mass) is the remainder ``R(y) = N_1(y) - Z W(y)``,
where ``N_1 = Gamma(A) W`` is the first harmonic of the normal force ``dN`` that the strip
kernel (:func:`ipmc.physics.aero._strip_kernel`, the one place of its formulas) gives on the
motion, at ``n_stations`` Gauss-Legendre stations (the describing function of
:mod:`ipmc.physics.aeroelastic_describing`). Its projection on the basis,
``Q_k = L^2 sum_j w_j psi_k(xi_j) R_j``, enters the modal equations as a load:

    den_k z_k = m_act g_k + Q_k L / EI.

Points whose stations all stay attached are iterated from the linear solution by the fixed
point of these equations (the series of the describing function; relaxation halved wherever
the change grows), point by point until the relative change of ``z`` falls below the
tolerance. A point with a station beyond a stall angle at any iterate is balanced by
:func:`ipmc.physics.aeroelastic_newton.solve_separated` (the amplitude equation, then Newton).
The state reported is the one at which the loads were last evaluated, so the energy budget's
residual measures the convergence honestly; each point carries a status
(:data:`ipmc.physics.aeroelastic_newton.STATUS`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ipmc.physics.aero import _NUMERIC_FIELDS, _replace_unchecked
from ipmc.physics.aero import skin_friction_coefficient as _friction
from ipmc.physics.aeroelastic_describing import gain, series_coefficients, series_gain
from ipmc.physics.aeroelastic_model import (
    AeroelasticResponse,
    _beam,
    _denominators,
    _impedance,
    _linear_state,
    _take,
    energy_budget,
)
from ipmc.physics.aeroelastic_newton import STATUS
from ipmc.physics.aeroelastic_separated import solve_separated

__all__ = ["Flow", "balance", "solve"]

_CHUNK_POINTS = 4096  # points per chunk of the attached iteration (~0.5 MiB per array)
_MIN_RELAXATION = 1.0 / 64.0
_SERIES_TERMS = 11  # (1/4)^22 ~ 6e-14: the series' truncation at a quarter of its radius
_SERIES_RADIUS = 0.25
_TABLE_SERIES_TERMS = 30  # (0.6)^60 ~ 5e-14: the separated points' series, to 0.6 of it
_TABLE_SERIES_RADIUS = 0.6

_WING_FIELDS = ("length", "clamp_length", "width", "thickness")
_MATERIAL_FIELDS = ("density", "youngs_modulus", "loss_factor", "strain_scale", "permittivity")


def _flat(value, shape):
    return np.ascontiguousarray(np.broadcast_to(value, shape), dtype=float).reshape(-1)


def balance(
    wing, material, frequency, speed, pitch, voltage, aero, shape, basis, coupling, nonlinear, s
):
    """The coupled response of every point of ``shape`` (inputs checked by the caller)."""
    fields = {name: _flat(getattr(wing, name), shape) for name in _WING_FIELDS}
    fields.update({name: _flat(getattr(material, name), shape) for name in _MATERIAL_FIELDS})
    f, u, theta, v = (_flat(a, shape) for a in (frequency, speed, pitch, voltage))
    aero_flat = {
        name: _flat(getattr(aero, name), shape)
        for name in _NUMERIC_FIELDS
        if np.ndim(getattr(aero, name))
    }
    point_aero = _replace_unchecked(aero, aero_flat) if aero_flat else aero
    chord, length = fields["width"], fields["length"]
    beam = _beam(fields, f, v, coupling)
    flow = Flow(speed=u, chord=chord, pitch=theta, aspect_ratio=2.0 * length / chord)
    result = _solve(beam, basis, flow, point_aero, nonlinear, s)
    state, power = result["state"], result["power"]
    theta_tip = np.sum(basis.tip_slope * state, axis=-1)
    m_act = beam.static_slope + beam.feedback * theta_tip  # m_act = m_v + e Theta
    scale = beam.bending / beam.length

    def out(a):
        return np.reshape(a, shape)

    return AeroelasticResponse(
        frequency=out(f),
        tip_deflection=out(length * np.sum(basis.tip_value * state, axis=-1)),
        tip_slope=out(theta_tip),
        actuation_moment=out(m_act * scale),
        coordinates=np.reshape(state, (*shape, basis.size)),
        power_actuator=out(power[0]),
        power_structural=out(power[1]),
        power_aerodynamic=out(power[2]),
        iterations=out(result["iterations"]),
        converged=out(result["status"] == STATUS["converged"]),
        change=out(result["change"]),
        status=out(result["status"]),
        length=out(length),
        basis=basis,
    )


@dataclass(frozen=True)
class Flow:
    """The strip theory's inputs per point (flat arrays): speed [m/s], chord [m], pitch [rad]
    and aspect ratio of the pair [-]."""

    speed: np.ndarray
    chord: np.ndarray
    pitch: np.ndarray
    aspect_ratio: np.ndarray


def solve(beam, basis, flow: Flow, aero, nonlinear, s):
    """The balance on any diagonal Ritz basis (model.md sec. 3.8): the cantilever's
    (:func:`balance`) or, in the validation, a rigid plunge mode (a typical section).

    ``beam``: the per-point constants (:class:`~ipmc.physics.aeroelastic_model._Beam`);
    ``aero``: the parameters with array fields flat over the points. Returns the state ``z``,
    the remainder loads, the iterations, the final change and the energy budget.
    """
    r = _solve(beam, basis, flow, aero, nonlinear, s)
    return r["state"], r["loads"], r["iterations"], r["change"], r["power"]


def _solve(beam, basis, flow, aero, nonlinear, s):
    """:func:`solve` with the status per point, as a dict."""
    aero_flat = {
        name: getattr(aero, name) for name in _NUMERIC_FIELDS if np.ndim(getattr(aero, name))
    }
    frequency = beam.omega / (2.0 * math.pi)
    z_aero, factors = _impedance(
        frequency, flow.speed, flow.chord, flow.aspect_ratio, flow.pitch, aero
    )
    den = _denominators(beam, basis, z_aero)
    state, _ = _linear_state(beam, basis, den)
    n = state.shape[0]
    loads = np.zeros_like(state)
    iterations = np.zeros(n, dtype=np.int64)
    change = np.zeros(n)
    status = np.full(n, STATUS["converged"], dtype=np.int8)
    if nonlinear and n:
        c = _Context(basis, s, flow, z_aero, factors, aero, aero_flat, beam.omega)
        separated = _iterate(c, beam, den, state, loads, iterations, change, status)
        if separated.size:
            sub = c.subset(separated, _TABLE_SERIES_TERMS, _TABLE_SERIES_RADIUS)
            z, q, its, rel, code = solve_separated(
                sub, _take(beam, separated), den[separated], state[separated], s,
                iterations[separated],
            )  # fmt: skip
            state[separated], loads[separated] = z, q
            iterations[separated] = its
            change[separated], status[separated] = rel, code
    theta_tip = np.sum(basis.tip_slope * state, axis=-1)
    m_act = beam.static_slope + beam.feedback * theta_tip  # m_act = m_v + e Theta
    omega_a2 = z_aero * beam.length**4 / beam.bending
    generalized = omega_a2[:, None] * basis.air_mass * state + loads
    power = energy_budget(beam, basis, state, m_act, generalized)
    return {
        "state": state,
        "loads": loads,
        "iterations": iterations,
        "change": change,
        "status": status,
        "power": power,
    }


class _Context:
    """What every point's balance uses: stations, phases, per-point aerodynamics (flat)."""

    _POINT_FIELDS = (
        "speed", "chord", "pitch", "z_aero", "cos_pitch", "sin_pitch", "a_v", "a_a", "a_0",
        "f", "g_over_k", "jones", "downwash", "friction", "omega", "kappa", "kappa_abs",
        "cos_beta", "sin_beta", "circulatory", "stall_max", "stall_min", "zero_lift",
    )  # fmt: skip

    def __init__(self, basis, s, flow, z_aero, factors, aero, aero_flat, omega):
        # ``aero``: the parameters with their array fields flattened to the points
        shape = flow.speed.shape
        nodes, weights = np.polynomial.legendre.leggauss(s.n_stations)
        self.weights = 0.5 * weights  # Gauss-Legendre on [0, 1]: sum 1
        self.psi = basis.shape(0.5 * (1.0 + nodes))  # (stations, shapes)
        uniform = np.arange(s.n_phase) * (2.0 * math.pi / s.n_phase)
        self.uniform_cos, self.uniform_sin = np.cos(uniform), np.sin(uniform)
        self.arc_nodes, self.arc_weights = np.polynomial.legendre.leggauss(s.n_arc)
        self.settings, self.basis = s, basis
        self.aero, self.aero_flat = aero, aero_flat
        self.speed, self.chord, self.pitch, self.z_aero = flow.speed, flow.chord, flow.pitch, z_aero
        self.cos_pitch, self.sin_pitch = np.cos(flow.pitch), np.sin(flow.pitch)
        self.a_v, self.a_a, self.a_0, self.f, self.g_over_k, self.jones, self.downwash = [
            np.broadcast_to(a, shape) for a in factors
        ]
        self.friction = np.broadcast_to(_friction(flow.speed, flow.chord, aero), shape)
        self.omega = omega
        self.kappa = omega * omega * self.a_a - 1j * omega * self.a_v  # angle / deflection
        self.kappa_abs = np.abs(self.kappa)
        beta = np.angle(self.kappa)
        self.cos_beta, self.sin_beta = np.cos(beta), np.sin(beta)
        rho = np.broadcast_to(aero.air_density, shape)
        self.circulatory = math.pi * rho * flow.chord * flow.speed**2
        self.stall_max = np.broadcast_to(aero.stall_angle_max, shape)
        self.stall_min = np.broadcast_to(aero.stall_angle_min, shape)
        self.zero_lift = np.broadcast_to(aero.zero_lift_angle, shape)
        self._set_series(_SERIES_TERMS, _SERIES_RADIUS)

    def _set_series(self, terms, fraction):
        self.series, radius = series_coefficients(self.a_0, self.cos_pitch, self.zero_lift, terms)
        self.series_columns = np.ascontiguousarray(self.series.T)  # (terms, points)
        self.series_limit = fraction * radius
        # the attached iteration's series: the first terms, exact to a quarter of the radius
        self.short_terms, self.short_limit = _SERIES_TERMS, _SERIES_RADIUS * radius

    def subset(self, index, terms, fraction):
        """The context of the points ``index`` (aerodynamic arrays sliced alike), with the
        series of ``terms`` terms valid up to ``fraction`` of its radius."""
        new = object.__new__(_Context)
        new.__dict__.update(self.__dict__)
        for name in self._POINT_FIELDS:
            setattr(new, name, np.ascontiguousarray(getattr(self, name)[index]))
        new.aero_flat = {k: v[index] for k, v in self.aero_flat.items()}
        if new.aero_flat:
            new.aero = _replace_unchecked(self.aero, new.aero_flat)
        new._set_series(terms, fraction)
        return new


def _stations(c, z):
    """``sum_k psi_jk z_k`` (points, stations): explicit sums over the shapes."""
    out = np.zeros((z.shape[0], c.psi.shape[0]), dtype=complex)
    for k in range(z.shape[1]):
        out += z[:, k, None] * c.psi[:, k]
    return out


def _attached_remainder(c, index, beam, state):
    """Remainder loads ``q_k = (L^3/EI) sum_j w_j psi_jk R_j`` (points, shapes) on the state,
    and which points have a station beyond a stall angle (their loads are not formed)."""
    w = beam.length[:, None] * _stations(c, state)
    amplitude = c.kappa_abs[index][:, None] * np.abs(w)
    a_0 = c.a_0[index][:, None]
    attached = (a_0 + amplitude <= c.stall_max[index][:, None]) & (
        a_0 - amplitude >= c.stall_min[index][:, None]
    )
    stalled = ~attached.all(axis=-1)
    row = np.broadcast_to(index[:, None], w.shape)
    series = attached & (amplitude <= c.series_limit[index][:, None])
    d = np.zeros_like(w)
    d[series] = series_gain(c, row[series], amplitude[series])
    kernel = attached & ~series & ~stalled[:, None]  # attached beyond the series' reach
    if kernel.any():
        d[kernel] = gain(c, row[kernel], amplitude[kernel])
    residual = d * w
    weighted = c.weights * c.psi.T  # (shapes, stations)
    q = np.zeros_like(state)
    for j in range(c.psi.shape[0]):
        q += residual[:, j, None] * weighted[:, j]
    return q * (beam.length**3 / beam.bending)[:, None], stalled


def _iterate(c: _Context, beam, den, state, loads, iterations, change, status):
    """Fixed-point iteration of the attached points, in place: ``state``, ``loads``,
    ``iterations``, ``change`` and ``status`` (model.md sec. 3.8.3): ``den z = m_act g +
    q(z)`` (its contraction is of the order of the remainder), relaxation halved wherever the
    change grows. Returns the points with a station beyond a stall angle at some iterate
    (they stop there, for :func:`~ipmc.physics.aeroelastic_newton.solve_separated`)."""
    s = c.settings
    n = state.shape[0]
    relaxation = np.ones(n)
    change[:] = np.inf
    active = np.arange(n)
    separated = []
    for it in range(1, s.max_iterations + 1):
        still = []
        for start in range(0, active.size, _CHUNK_POINTS):
            index = active[start : start + _CHUNK_POINTS]
            sub = _take(beam, index)
            current = state[index]
            q, stalled = _attached_remainder(c, index, sub, current)
            separated.append(index[stalled])
            target, _ = _linear_state(sub, c.basis, den[index], q)
            new = current + relaxation[index][:, None] * (target - current)
            size = np.max(np.abs(target), axis=-1)
            delta = np.max(np.abs(target - current), axis=-1)
            with np.errstate(divide="ignore", invalid="ignore"):
                rel = np.where(size > 0.0, delta / size, 0.0)
            grew = rel > change[index]
            relaxation[index] = np.where(
                grew, np.maximum(0.5 * relaxation[index], _MIN_RELAXATION), relaxation[index]
            )
            keep = ~stalled
            loads[index[keep]] = q[keep]
            iterations[index[keep]] = it
            change[index[keep]] = rel[keep]
            done = rel <= s.tolerance
            # a converged point stays where its loads were evaluated (model.md sec. 3.8.3)
            state[index] = np.where((done | stalled)[:, None], current, new)
            still.append(index[~(done | stalled)])
        active = np.concatenate(still) if still else active[:0]
        if not active.size:
            break
    status[active] = STATUS["iterations"]
    return np.sort(np.concatenate(separated)) if separated else active[:0]
