"""Harmonic balance of the IPMC wing in air: the strip loads' nonlinear remainder.

docs/model.md sec. 3.8.3. The attached-flow linearisation ``N = Z W`` of the strip normal
force is exact on the Ritz basis (:mod:`ipmc.physics.aeroelastic_model`). What the strip theory
adds beyond it (the flow speed's dependence on the angle, the stall switch, the separated
flow's cross-flow drag and halved apparent mass) is the remainder ``R(y) = N_1(y) - Z W(y)``,
where ``N_1`` is the first harmonic of the normal force ``dN`` that the strip kernel
(:func:`ipmc.physics.aero._strip_kernel`, the one place of its formulas) gives on the current
motion, over ``n_phase`` phases at ``n_stations`` Gauss-Legendre stations. Its projection on
the basis, ``Q_k = L^2 sum_j w_j psi_k(xi_j) R_j``, enters the modal equations as a load:

    den_k z_k = m_act g_k + Q_k L / EI,

iterated from the linear solution (fixed point, relaxation halved wherever the change grows),
point by point until the relative change of ``z`` falls below the tolerance. The state
reported is the one at which the loads were last evaluated, so the energy budget's residual
measures the convergence honestly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ipmc.physics.aero import _NUMERIC_FIELDS, _replace_unchecked, _strip_kernel
from ipmc.physics.aero import skin_friction_coefficient as _friction
from ipmc.physics.aeroelastic_model import (
    AeroelasticResponse,
    _beam,
    _denominators,
    _impedance,
    _linear_state,
    _take,
    energy_budget,
)

__all__ = ["Flow", "balance", "solve"]

# Elements (points x stations x phases) per kernel call: the size at which the strip kernel
# runs best on the project's machines (ipmc.physics.wing._CHUNK_ELEMENTS).
_CHUNK_ELEMENTS = 1 << 16
_MIN_RELAXATION = 1.0 / 64.0
_SERIES_TERMS = 11  # (1/4)^22 ~ 6e-14: the series' truncation at a quarter of its radius
_SERIES_RADIUS = 0.25
_MAX_BACKTRACKS = 6
_NEWTON_STEP = 1e-6  # relative step of the amplitude derivative of the station gains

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
    state, _, iterations, change, power = solve(beam, basis, flow, point_aero, nonlinear, s)
    converged = change <= s.tolerance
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
        iterations=out(iterations),
        converged=out(converged),
        change=out(change),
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
    if nonlinear and n:
        context = _Context(
            basis, s, flow.speed, flow.chord, flow.pitch, z_aero, factors, aero, aero_flat
        )
        _iterate(context, beam, den, state, loads, iterations, change)
    theta_tip = np.sum(basis.tip_slope * state, axis=-1)
    m_act = beam.static_slope + beam.feedback * theta_tip  # m_act = m_v + e Theta
    omega_a2 = z_aero * beam.length**4 / beam.bending
    generalized = omega_a2[:, None] * basis.air_mass * state + loads
    power = energy_budget(beam, basis, state, m_act, generalized)
    return state, loads, iterations, change, power


class _Context:
    """What every chunk of the iteration shares: stations, phases, per-point aerodynamics."""

    def __init__(self, basis, s, speed, chord, pitch, z_aero, factors, aero, aero_flat):
        # ``aero``: the parameters with their array fields flattened to the points
        nodes, weights = np.polynomial.legendre.leggauss(s.n_stations)
        self.weights = 0.5 * weights  # Gauss-Legendre on [0, 1]: sum 1
        self.psi = basis.shape(0.5 * (1.0 + nodes))  # (stations, shapes)
        uniform = np.arange(s.n_phase) * (2.0 * math.pi / s.n_phase)
        self.uniform_cos, self.uniform_sin = np.cos(uniform), np.sin(uniform)
        self.arc_nodes, self.arc_weights = np.polynomial.legendre.leggauss(s.n_arc)
        self.settings, self.basis = s, basis
        self.speed, self.chord, self.pitch, self.z_aero = speed, chord, pitch, z_aero
        self.cos_pitch, self.sin_pitch = np.cos(pitch), np.sin(pitch)
        self.a_v, self.a_a, self.a_0, self.f, self.g_over_k, self.jones, self.downwash = [
            np.broadcast_to(a, speed.shape) for a in factors
        ]
        self.friction = np.broadcast_to(_friction(speed, chord, aero), speed.shape)
        self.aero, self.aero_flat = aero, aero_flat
        self.series, self.radius = _series_coefficients(
            self.a_0,
            self.cos_pitch,
            np.broadcast_to(aero.zero_lift_angle, speed.shape),
            _SERIES_TERMS,
        )
        self.circulatory = (
            math.pi * np.broadcast_to(aero.air_density, speed.shape) * chord * speed**2
        )
        self.stall_max = np.broadcast_to(aero.stall_angle_max, speed.shape)
        self.stall_min = np.broadcast_to(aero.stall_angle_min, speed.shape)
        self.lower_stall = bool(np.any(np.isfinite(self.stall_min)))
        # points per chunk: the series stations cost a few numbers each; a chunk whose
        # stations all need the kernel holds _CHUNK_ELEMENTS x 16 phase evaluations at most
        per_point = s.n_stations * max(s.n_phase, 4 * s.n_arc)
        self.step = max(1, 16 * _CHUNK_ELEMENTS // per_point)


def _normal(c: _Context, point, hd, hdd, angle):
    """Strip normal force ``dN`` of the kernel for items (a point and a station each) from
    their plunge velocity, acceleration and angle (items, phases)."""
    col = (slice(None), None)
    aero = c.aero
    if c.aero_flat:
        aero = _replace_unchecked(aero, {k: v[point][col] for k, v in c.aero_flat.items()})
    return _strip_kernel(
        speed=c.speed[point][col],
        chord=c.chord[point][col],
        f=c.f[point][col],
        g_over_k=c.g_over_k[point][col],
        plunge_velocity=hd,
        plunge_acceleration=hdd,
        cos_pitch=c.cos_pitch[point][col],
        sin_pitch=c.sin_pitch[point][col],
        pitch_minus_mean=None,
        cos_q=None,
        sin_q=None,
        pitch_rate=None,
        pitch_acceleration=None,
        mean_pitch=c.pitch[point][col],
        jones=c.jones[point][col],
        downwash=c.downwash[point][col],
        friction=c.friction[point][col],
        params=aero,
        angle=angle,
        normal_only=True,
    )


def _harmonic_items(c: _Context, point, rule, amplitude, beta, magnitude, omega):
    """``(1/pi) int dN e^{-j psi} dpsi`` for items at the phases ``psi`` of the angle's
    harmonic, where ``angle = a_0 + A cos(psi)``, ``hd = omega |W| sin(psi - beta)`` and
    ``hdd = omega^2 |W| cos(psi - beta)`` with ``beta = arg(omega^2 a_a - j omega a_v)``
    (the identity ``a_v hd + a_a hdd = A cos(psi)`` of DeLaurier eq. 3 for a harmonic
    plunge). ``rule`` is ``"uniform"`` (the periodic trapezoid, for items attached over the
    whole cycle) or ``"arcs"`` (Gauss rules between the stall crossings)."""
    col = (slice(None), None)
    if rule == "uniform":
        cos, sin = c.uniform_cos, c.uniform_sin  # (phases,)
        weights = 2.0 * math.pi / cos.size
        cb, sb = np.cos(beta)[col], np.sin(beta)[col]
        shifted_sin = sin * cb - cos * sb  # sin(psi - beta), by outer products
        shifted_cos = cos * cb + sin * sb
    else:
        psi, weights = _arcs(c, point, amplitude)
        cos, sin = np.cos(psi), np.sin(psi)
        cb, sb = np.cos(beta)[col], np.sin(beta)[col]
        shifted_sin = sin * cb - cos * sb  # sin(psi - beta)
        shifted_cos = cos * cb + sin * sb
    hd = np.multiply((omega * magnitude)[col], shifted_sin, out=shifted_sin)
    hdd = np.multiply((omega * omega * magnitude)[col], shifted_cos, out=shifted_cos)
    angle = amplitude[col] * cos
    angle += c.a_0[point][col]
    normal = _normal(c, point, hd, hdd, angle)
    # explicit sums: a point's result must not depend on how many points share the call
    cos_part = np.sum(normal * (cos * weights), axis=-1)
    sin_part = np.sum(normal * (sin * weights), axis=-1)
    return (cos_part - 1j * sin_part) / math.pi


def _arcs(c: _Context, point, amplitude):
    """Phases and weights (items, 4 n_arc) of Gauss rules on the four arcs between the stall
    crossings of ``angle = a_0 + A cos(psi)`` (model.md sec. 3.8.3): the separated arc around
    ``psi = 0`` (``angle > stall_max``), the one around ``pi`` (``angle < stall_min``) and the
    two attached arcs between them; the integrand is smooth on each, so the first harmonic is
    a continuous function of the amplitude and converges exponentially with ``n_arc``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        upper = (c.stall_max[point] - c.a_0[point]) / amplitude
        lower = (c.stall_min[point] - c.a_0[point]) / amplitude
    psi_1 = np.arccos(np.clip(np.nan_to_num(upper, nan=1.0), -1.0, 1.0))
    psi_2 = np.arccos(np.clip(np.nan_to_num(lower, nan=-1.0), -1.0, 1.0))
    psi_2 = np.maximum(psi_1, psi_2)
    arcs = [(-psi_1, psi_1), (psi_1, psi_2), (-psi_2, -psi_1)]
    if c.lower_stall:  # the arc around pi only where a lower stall angle exists
        arcs.append((psi_2, 2.0 * math.pi - psi_2))
    ends = np.stack(arcs)  # (arc, 2, items)
    middle = 0.5 * (ends[:, 0] + ends[:, 1])  # (arc, items)
    half = 0.5 * (ends[:, 1] - ends[:, 0])
    psi = middle[..., None] + half[..., None] * c.arc_nodes  # (arc, items, nodes)
    weights = half[..., None] * c.arc_weights
    n_items = amplitude.size
    return (
        np.moveaxis(psi, 0, 1).reshape(n_items, -1),
        np.moveaxis(weights, 0, 1).reshape(n_items, -1),
    )


def _series_coefficients(a_0, cos_pitch, zero_lift_angle, terms):
    """Describing-function series of the attached circulatory force (model.md sec. 3.8.3).

    DeLaurier's attached circulatory normal force of the no-torsion strip is
    ``pi rho c U^2 f(angle)`` with ``f(x) = sqrt(C^2 + x^2) (x + alpha0)``, ``C = cos(theta)``
    (``g (angle + alpha0)`` of :func:`ipmc.physics.aero._flow_speed_factor`). With
    ``angle = a_0 + A cos(psi)`` and the Taylor series ``f(a_0 + d) = sum_k f_k d^k``, the first
    harmonic of ``f`` is ``A sum_k b_k f_(2k+1) A^(2k)`` with ``b_k = binom(2k+1, k) / 4^k`` (the
    ``cos(psi)`` coefficient of ``cos^(2k+1)``). The ``k = 0`` term is the linearisation in
    ``Z``; returned are ``b_k f_(2k+1)`` for ``k = 1 .. terms`` (points, terms) and the
    series' radius ``sqrt(C^2 + a_0^2)`` (the distance to the branch points ``+-j C``).
    ``sqrt(C^2 + x^2) = sum s_k d^k`` follows from ``s^2 = (C^2 + a_0^2) + 2 a_0 d + d^2``.
    """
    degree = 2 * terms + 1
    s = np.zeros((degree + 1, *np.shape(a_0)))
    s[0] = np.sqrt(cos_pitch * cos_pitch + a_0 * a_0)
    s[1] = a_0 / s[0]
    for k in range(2, degree + 1):
        conv = sum(s[i] * s[k - i] for i in range(1, k))
        s[k] = ((1.0 if k == 2 else 0.0) - conv) / (2.0 * s[0])
    shift = a_0 + zero_lift_angle
    coefficients = []
    for k in range(1, terms + 1):
        n = 2 * k + 1
        f_n = shift * s[n] + s[n - 1]  # the d^n coefficient of (shift + d) s(d)
        coefficients.append(math.comb(n, k) / 4.0**k * f_n)
    return np.stack(coefficients, axis=-1), s[0]


def _station_remainder(c: _Context, index, beam, w):
    """Remainder ``R_j = N_1(W_j) - Z W_j`` (points, stations) of the strip normal force on
    the motion ``w`` (the complex deflection at the stations), and which points have a
    separated station. Stations attached over the whole cycle with ``A`` within a quarter of
    the series' radius use the series (exact to ~1e-13 there, 11 terms); the others the
    kernel itself, on uniform phases (attached) or on the arcs between the stall crossings."""
    omega = beam.omega
    kappa = omega * omega * c.a_a[index] - 1j * omega * c.a_v[index]  # angle / deflection
    magnitude = np.abs(w)
    amplitude = np.abs(kappa)[:, None] * magnitude  # A at every station
    a_0 = c.a_0[index][:, None]
    attached = (a_0 + amplitude <= c.stall_max[index][:, None]) & (
        a_0 - amplitude >= c.stall_min[index][:, None]
    )
    series = attached & (amplitude <= _SERIES_RADIUS * c.radius[index][:, None])
    # series stations: R = pi rho c U^2 alpha_1 sum_k b_k f_(2k+1) A^(2k), alpha_1 = kappa W
    a2 = amplitude * amplitude
    total = np.zeros_like(a2)
    for k in range(c.series.shape[-1] - 1, -1, -1):  # Horner in A^2
        total = (total + c.series[index][:, None, k]) * a2
    remainder = (c.circulatory[index] * kappa)[:, None] * w * total
    kernel = ~series
    if kernel.any():
        n_points, n_stations = w.shape
        point = np.repeat(index, n_stations).reshape(n_points, n_stations)[kernel]
        beta = np.broadcast_to(np.angle(kappa)[:, None], w.shape)[kernel]
        om = np.broadcast_to(omega[:, None], w.shape)[kernel]
        first = np.zeros(point.size, dtype=complex)
        for mask, rule in ((attached[kernel], "uniform"), (~attached[kernel], "arcs")):
            if mask.any():
                first[mask] = _harmonic_items(
                    c,
                    point[mask],
                    rule,
                    amplitude[kernel][mask],
                    beta[mask],
                    magnitude[kernel][mask],
                    om[mask],
                )
        # back to the phase of the deflection: psi = phi + arg(kappa W)
        wk = w[kernel]
        with np.errstate(invalid="ignore", divide="ignore"):
            unit = np.where(
                magnitude[kernel] > 0.0,
                kappa[:, None].repeat(n_stations, 1)[kernel] * wk / amplitude[kernel],
                1.0,
            )
        remainder[kernel] = first * unit - c.z_aero[point] * wk
    return remainder, ~attached.all(axis=-1)


def _remainder(c: _Context, index, beam, state):
    """Remainder loads ``q_k = (L^3/EI) sum_j w_j psi_k(xi_j) R_j`` (points, shapes), the
    station remainders ``R_j``, the deflection ``W_j`` and which points have a separated
    station."""
    w = beam.length[:, None] * np.sum(state[:, None, :] * c.psi, axis=-1)
    residual, stalled = _station_remainder(c, index, beam, w)
    return _project(c, beam, residual), residual, w, stalled


def _project(c: _Context, beam, residual):
    """``q_k = (L^3/EI) sum_j w_j psi_k(xi_j) R_j``: the remainder on the basis."""
    scale = (beam.length**3 / beam.bending)[:, None]
    return np.sum((c.weights[:, None] * c.psi) * residual[..., None], axis=1) * scale


def _newton(c: _Context, index, beam, den, state, q, residual, w, before):
    """Newton step of the points with a separated station (model.md sec. 3.8.3).

    The equations ``F(z) = den z - e g (g^T z) - m_v g - q(z) = 0``. The strip theory is
    local and phase invariant: ``R_j(W) = D_j(|W|) W`` at each station, so
    ``dR_j = D_j dW_j + u_j (|W_j| dD_j/d|W|) Re(conj(u_j) dW_j)`` with ``u_j = W_j/|W_j|``;
    ``|W| dD/d|W|`` by the secant through the point's previous evaluation ``before = (|W|,
    D)`` of each station (0 where the amplitude did not move: the first step is the
    equivalent-linear one). The second term is real-linear only, so the step solves the
    ``2K x 2K`` real system. Returns the target state ``z + dz``, the residual norm
    ``|F(z)|`` and this evaluation ``(|W|, D)``.
    """
    g = c.basis.tip_slope
    magnitude = np.abs(w)
    moving = magnitude > 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        gain = np.where(moving, residual / w, 0.0)  # D_j
        unit = np.where(moving, w / magnitude, 1.0)
    plus, _ = _station_remainder(c, index, beam, w * (1.0 + _NEWTON_STEP))
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.where(
            moving, (plus / (w * (1.0 + _NEWTON_STEP)) - gain) / _NEWTON_STEP, 0.0
        )  # |W| dD/d|W|
    theta = np.sum(g * state, axis=-1)
    forcing = (beam.static_slope + beam.feedback * theta)[:, None] * g
    f = den * state - forcing - q
    # dW_j = L sum_k psi_jk dz_k;  dq_k = (L^3/EI) sum_j w_j psi_jk dR_j
    scale = (beam.length**4 / beam.bending)[:, None, None]
    left = (c.weights[:, None] * c.psi).T  # (shapes, stations): the projection
    a = -((left * gain[:, None, :]) @ c.psi) * scale
    a -= beam.feedback[:, None, None] * np.outer(g, g)
    diagonal = np.arange(g.size)
    a[:, diagonal, diagonal] += den
    # the real-linear part: - (L^4/EI) sum_j w_j psi_jk u_j s_j Re(conj(u_j) psi_jl dz_l)
    weighted = left * (unit * slope)[:, None, :]  # (points, shapes, stations)
    row = np.conj(unit)[:, :, None] * c.psi  # (points, stations, shapes)
    b = -(weighted @ row.real) * scale  # times dx
    d = (weighted @ row.imag) * scale  # times dy (- (-Im))
    k = g.size
    jac = np.empty((state.shape[0], 2 * k, 2 * k))
    jac[:, :k, :k] = a.real + b.real
    jac[:, :k, k:] = -a.imag + d.real
    jac[:, k:, :k] = a.imag + b.imag
    jac[:, k:, k:] = a.real + d.imag
    rhs = -np.concatenate([f.real, f.imag], axis=-1)
    step = np.linalg.solve(jac, rhs[..., None])[..., 0]
    norm = np.sqrt(np.sum(np.abs(f) ** 2, axis=-1))
    return state + (step[:, :k] + 1j * step[:, k:]), norm, (magnitude, gain)


def _iterate(c: _Context, beam, den, state, loads, iterations, change):
    """Iteration of every point to the balance, in place: ``state``, ``loads``,
    ``iterations`` and ``change`` (model.md sec. 3.8.3). Points attached at every station:
    the fixed point ``den z = m_act g + q(z)`` (its contraction is of the order of the
    remainder), relaxation halved wherever the change grows. Points with a separated
    station: Newton (:func:`_newton`) with backtracking, the step halved along the last
    direction wherever the residual ``|F|`` did not decrease."""
    s = c.settings
    n = state.shape[0]
    relaxation = np.ones(n)
    previous = state.copy()  # Newton: the last accepted state, its step and |F|
    direction = np.zeros_like(state)
    norm = np.full(n, np.inf)
    last = (np.zeros((n, c.psi.shape[0])), np.zeros((n, c.psi.shape[0]), dtype=complex))
    change[:] = np.inf
    active = np.arange(n)
    for it in range(1, s.max_iterations + 1):
        still = []
        for start in range(0, active.size, c.step):
            index = active[start : start + c.step]
            sub = _take(beam, index)
            current = state[index]
            q, residual, w, stalled = _remainder(c, index, sub, current)
            target, _ = _linear_state(sub, c.basis, den[index], q)
            new = current + relaxation[index][:, None] * (target - current)
            size = np.max(np.abs(target), axis=-1)
            delta = np.max(np.abs(target - current), axis=-1)
            if stalled.any():
                at = np.flatnonzero(stalled)
                points = index[at]
                t_newton, f_norm, seen = _newton(
                    c, points, _take(sub, at), den[index][at], current[at], q[at],
                    residual[at], w[at], (last[0][points], last[1][points]),
                )  # fmt: skip
                last[0][points], last[1][points] = seen
                accept = f_norm <= norm[points]
                relaxation[points] = np.where(accept, 1.0, 0.5 * relaxation[points])
                step = t_newton - current[at]
                previous[points] = np.where(accept[:, None], current[at], previous[points])
                direction[points] = np.where(accept[:, None], step, direction[points])
                norm[points] = np.where(accept, f_norm, norm[points])
                back = previous[points] + relaxation[points][:, None] * direction[points]
                new[at] = np.where(accept[:, None], t_newton, back)
                size[at] = np.max(np.abs(t_newton), axis=-1)
                delta[at] = np.where(accept, np.max(np.abs(step), axis=-1), np.inf)
            with np.errstate(divide="ignore", invalid="ignore"):
                rel = np.where(size > 0.0, delta / size, 0.0)
            explicit = ~stalled
            grew = explicit & (rel > change[index])
            relaxation[index] = np.where(
                grew, np.maximum(0.5 * relaxation[index], _MIN_RELAXATION), relaxation[index]
            )
            loads[index] = q
            iterations[index] = it
            change[index] = rel
            done = rel <= s.tolerance
            # a converged point stays where its loads were evaluated (model.md sec. 3.8.3)
            state[index] = np.where(done[:, None], current, new)
            # a Newton point whose step was halved _MAX_BACKTRACKS times in a row has stalled
            # (the stall switch's jump can leave the first-harmonic balance without a
            # solution, model.md sec. 3.8.3): it stops, not converged
            stuck = stalled & (relaxation[index] < 0.5**_MAX_BACKTRACKS)
            state[index[stuck]] = previous[index[stuck]]
            still.append(index[~(done | stuck)])
        active = np.concatenate(still) if still else active[:0]
        if not active.size:
            break
