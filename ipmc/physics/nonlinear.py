"""The fast large-amplitude model: the inextensible elastica cantilever by harmonic balance.

``docs/model.md`` sec. 9.3. The wing is the planar, inextensible, unshearable
cantilever of exact geometry (the elastica; no rotary inertia), written in its tangent angle
``theta(s, t)`` along the arc length ``s`` [lit: the planar Kirchhoff rod; Crespo da Silva &
Glynn 1978 expand the same kinematics to third order, kept exact here]:

    x' = cos theta,   z' = sin theta,   kappa = theta'              (' = d/ds)
    int rho A r_tt . delta r ds + int M delta theta' ds = 0,   delta r = int_0^s e_n delta theta
    M = Y I (1 + tau d/dt)(theta' - kappa_e),   tau = eta / w       (Kelvin-Voigt, as the rod)

with ``e_n = (-sin theta, cos theta)`` and the induced curvature ``kappa_e(t) = Re[K e^{j w
t}]`` of :mod:`ipmc.physics.rod`. The curvature is exact and linear in ``theta``; every
nonlinearity is in the inertia (the exact kinematics). At the drive frequency the loss is the
complex modulus ``c11 = Y (1 + j eta)``; its harmonic ``k`` sees ``1 + j k eta``.

Galerkin [choice]: ``theta = sum_n q_n(t) psi_n(s)`` with ``psi_0 = s / L_f`` (the arc of a
pure moment, the static correction of model.md sec. 1.6 in this variable) and ``psi_n = L_f
Phi_n'(s)``, the slopes of the clamped-free modes of :mod:`ipmc.physics.modes`; ``theta(0) =
0`` holds, the free end's ``theta'(L_f) = kappa_e`` is natural. Harmonic balance [choice]: odd
harmonics ``k`` of :data:`HARMONICS` (the motion is symmetric, ``theta -> -theta`` with
``kappa_e -> -kappa_e``), residuals formed in time on ``N_t`` phases and projected back
(alternating frequency-time), the span integrals by Gauss-Legendre quadrature and a spectral
cumulative-integration matrix.

Scaling. In ``xi = s / L_f`` and the phase ``w t``, the problem depends only on
``Omega^2 = 12 rho w^2 L_f^4 / (Y h^2)``, the drive ``K L_f`` and ``eta``: one table serves
every design. For each loss factor the module solves, once, the response at fixed amplitudes
``a = |Z_1| / L_f`` (``Z_1`` the first harmonic of the tip's vertical displacement) on the
backbone (the frequency where the tip is in quadrature with the drive) and at frequencies
``Omega_b(a) (1 + eta x)`` around it, with the drive ``|K| L_f`` that each needs
(:func:`response_table`). A design's response at a voltage (:func:`resonance`) is then
batched interpolation: the largest ``a`` whose required drive, minimised over the frequency,
the voltage supplies at that frequency (``K(f) = 6 d(j 2 pi f) v / h^2`` with the linear
model's coupling), which is the frequency of largest response, a drive that tracks resonance.

Frame of the deflection: ``z(s, t)`` is the vertical displacement of the material point at
arc length ``s``; ``W = z(L_f)`` is the project's tip deflection and ``atan(|W| / L_f)`` its
flapping angle (model.md sec. 1.10), where ``|W|`` is half the peak-to-peak tip displacement.
The tip also moves inward (``x_tip < L_f``); the exact chord angle ``atan2(z_tip, x_tip)`` and
the tip rotation ``theta(L_f)`` are returned too.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ipmc.physics import checks as _checks
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC, seed_strain_transfer
from ipmc.physics.modes import cantilever_modes

HARMONICS = (1, 3)
"""Odd harmonics of the harmonic balance [choice; docs/model.md sec. 9.3]."""

N_MODES = 4
"""Mode slopes in the Galerkin basis besides the arc [choice]."""

N_NODES = 24
"""Gauss-Legendre nodes along the span [choice]."""

N_PHASES = 16
"""Phases per cycle of the alternating frequency-time residual [choice]."""

AMPLITUDES = np.concatenate([[1e-3, 3e-3], np.linspace(0.01, 0.90, 90)])
"""Table amplitudes ``a = |Z_1| / L_f`` [-] (:func:`response_table`)."""

DETUNINGS = np.linspace(-1.0, 1.0, 9)
"""Table frequencies ``Omega_b(a) (1 + eta x)``, the ``x`` [-]."""

_PHASES_OUT = 128  # phases of the reconstructed cycle (amplitudes, chord angle)
_CHUNK = 2**14  # designs per batch of resonance(): about 20 MiB of temporaries


# --------------------------------------------------------------------------------------------
# Discretisation


@dataclass(frozen=True)
class _Basis:
    nodes: np.ndarray  # xi_i (N_s,)
    weights: np.ndarray  # Gauss weights on [0, 1]
    psi: np.ndarray  # (N_q, N_s)
    dpsi: np.ndarray  # (N_q, N_s), d psi / d xi
    tip: np.ndarray  # psi_n(1)
    cumulative: np.ndarray  # (N_s, N_s): int_0^{xi_i} f = cumulative @ f
    stiffness: np.ndarray  # int psi_n' psi_m'
    load: np.ndarray  # int psi_n'


@lru_cache(maxsize=8)
def _basis(n_modes: int = N_MODES, n_nodes: int = N_NODES) -> _Basis:
    x, w = np.polynomial.legendre.leggauss(n_nodes)
    xi, weights = 0.5 * (x + 1.0), 0.5 * w
    modes = cantilever_modes(n_modes)
    scale = np.abs(modes.tip_slope)  # psi_n(1) = +-1
    psi = np.vstack([xi, (modes.slope(xi) / scale).T])
    dpsi = np.vstack([np.ones_like(xi), (modes.curvature(xi) / scale).T])
    tip = np.concatenate([[1.0], modes.tip_slope / scale])
    # spectral cumulative integral: Legendre fit at the nodes, integrated from x = -1
    vander = np.polynomial.legendre.legvander(x, n_nodes - 1)
    integrated = np.stack(
        [
            np.polynomial.legendre.legval(
                x, np.polynomial.legendre.legint(np.eye(n_nodes)[k], lbnd=-1)
            )
            for k in range(n_nodes)
        ],
        axis=1,
    )
    cumulative = 0.5 * integrated @ np.linalg.inv(vander)
    stiffness = (dpsi * weights) @ dpsi.T
    load = dpsi @ weights
    return _Basis(xi, weights, psi, dpsi, tip, cumulative, stiffness, load)


def _phases(n_phases, harmonics):
    tau = 2.0 * np.pi * np.arange(n_phases) / n_phases
    k = np.asarray(harmonics, dtype=float)
    return k, np.exp(1j * np.outer(k, tau))  # (N_h,), (N_h, N_t)


def _kinematics(Q, basis, k, expo):
    """theta, theta_tau, theta_tautau on (P, N_t, N_s) from coefficients Q (P, N_q, N_h)."""
    q = np.real(Q @ expo)  # (P, N_q, N_t)
    q1 = np.real((Q * (1j * k)) @ expo)
    q2 = np.real((Q * (-(k**2))) @ expo)
    psi = basis.psi
    return (
        np.einsum("pnt,ns->pts", q, psi),
        np.einsum("pnt,ns->pts", q1, psi),
        np.einsum("pnt,ns->pts", q2, psi),
    )


def _inertia(theta, rate, accel, basis):
    """Generalized inertia forces int psi_n e_n . F (P, N_q, N_t), per Omega^2."""
    cos, sin = np.cos(theta), np.sin(theta)
    rate2 = rate * rate
    ax = -sin * accel - cos * rate2  # d2 x / d tau2 of the material point, before integration
    az = cos * accel - sin * rate2
    c0 = basis.cumulative
    total = basis.weights
    # a(xi) = int_0^xi (...), F(xi) = int_xi^1 a = int_0^1 a - int_0^xi a
    ax = ax @ c0.T
    az = az @ c0.T
    fx = (ax @ total)[..., None] - ax @ c0.T
    fz = (az @ total)[..., None] - az @ c0.T
    normal = -sin * fx + cos * fz
    return np.einsum("pts,ns->pnt", normal * total, basis.psi)


def _unpack(u, n_q, n_h):
    m = n_q * n_h
    Q = (u[:, :m] + 1j * u[:, m : 2 * m]).reshape(-1, n_q, n_h)
    return Q, u[:, 2 * m], u[:, 2 * m + 1]


def _residual(u, amplitude, omega2, eta, backbone, basis, harmonics, n_phases):
    """HB residual (P, n_u): harmonic residuals and the amplitude condition ``Z_1 = a``.

    ``backbone``: the extra unknowns are ``(kappa, Omega^2)`` with ``K = j kappa`` (quadrature);
    otherwise ``(Re K, Im K)`` at the given ``omega2``.
    """
    n_q, n_h = basis.psi.shape[0], len(harmonics)
    Q, e1, e2 = _unpack(u, n_q, n_h)
    k, expo = _phases(n_phases, harmonics)
    if backbone:
        drive, om2 = 1j * e1, e2
    else:
        drive, om2 = e1 + 1j * e2, omega2
    theta, rate, accel = _kinematics(Q, basis, k, expo)
    inertia = _inertia(theta, rate, accel, basis) @ expo.conj().T * (2.0 / n_phases)
    loss = 1.0 + 1j * k * eta  # Kelvin-Voigt at harmonic k: Y (1 + j k eta)
    elastic = np.einsum("nm,pmk->pnk", basis.stiffness, Q) * loss
    res = om2[:, None, None] * inertia + elastic
    res[:, :, 0] -= loss[0] * drive[:, None] * basis.load
    z1 = (np.sin(theta) @ basis.weights) @ expo[0].conj() * (2.0 / n_phases)
    cond = z1 - amplitude
    flat = res.reshape(res.shape[0], -1)
    return np.concatenate([flat.real, flat.imag, cond.real[:, None], cond.imag[:, None]], axis=1)


def _newton(u, args, tol=1e-11, max_iter=30):
    """Batched Newton with a forward-difference Jacobian; returns (u, converged)."""
    n_u = u.shape[1]
    for _ in range(max_iter):
        r = _residual(u, *args)
        if np.all(np.max(np.abs(r), axis=1) < tol):
            return u, np.ones(u.shape[0], dtype=bool)
        step = 1e-7 * np.maximum(np.abs(u), 1e-3)
        perturbed = u[:, None, :] + np.eye(n_u)[None] * step[:, None, :]
        rep = [np.repeat(a, n_u) for a in args[:2]]
        rp = _residual(perturbed.reshape(-1, n_u), *rep, *args[2:]).reshape(-1, n_u, n_u)
        jac = np.swapaxes((rp - r[:, None, :]) / step[:, :, None], 1, 2)
        u = u - np.linalg.solve(jac, r[..., None])[..., 0]
    r = _residual(u, *args)
    return u, np.max(np.abs(r), axis=1) < 1e-8


# --------------------------------------------------------------------------------------------
# The table


@dataclass(frozen=True)
class ResponseTable:
    """Dimensionless responses at fixed amplitudes and frequencies (module docstring).

    Arrays are ``(len(amplitudes), len(detunings))``; ``[:, centre]`` is the backbone.

    Attributes
    ----------
    loss_factor : float
        ``eta`` [-].
    amplitudes, detunings : numpy.ndarray
        ``a = |Z_1| / L_f`` and ``x`` in ``Omega = Omega_b(a) (1 + eta x)`` [-].
    omega : numpy.ndarray
        ``Omega = w sqrt(12 rho L_f^4 / (Y h^2))`` [-].
    drive : numpy.ndarray
        ``|K| L_f`` needed [-].
    drive_phase : numpy.ndarray
        ``arg K`` relative to ``Z_1`` [rad] (``+pi/2`` on the backbone).
    tip_deflection, tip_rotation, chord_angle, tip_inward : numpy.ndarray
        Half peak-to-peak ``z_tip / L_f``, half peak-to-peak tip rotation [rad], largest
        ``atan2(z_tip, x_tip)`` [rad] and largest ``1 - x_tip / L_f`` of the cycle [-].
    coefficients : numpy.ndarray
        ``Q_nk`` (complex, ``(..., N_q, N_h)``), the phase of ``Z_1`` as reference.
    converged : numpy.ndarray
        Newton converged (every entry, or the table is refused).
    """

    loss_factor: float
    amplitudes: np.ndarray
    detunings: np.ndarray
    omega: np.ndarray
    drive: np.ndarray
    drive_phase: np.ndarray
    tip_deflection: np.ndarray
    tip_rotation: np.ndarray
    chord_angle: np.ndarray
    tip_inward: np.ndarray
    coefficients: np.ndarray = field(repr=False)
    converged: np.ndarray = field(repr=False)


def _linear_start(amplitude, basis, n_h):
    """Initial unknowns at a small amplitude: the first mode slope, linear frequency."""
    n_q = basis.psi.shape[0]
    u = np.zeros(2 * n_q * n_h + 2)
    u[1 * n_h] = amplitude / (basis.psi[1] @ basis.weights)  # Q_{1,1}, real: Z_1 = a
    u[-1] = cantilever_modes(1).eigenvalues[0] ** 4  # Omega^2 of the first mode
    return u


def _outputs(Q, basis, harmonics):
    """Tip amplitudes, chord angle, inward motion on a fine cycle from coefficients Q."""
    _, expo = _phases(_PHASES_OUT, harmonics)
    theta = np.einsum("pnt,ns->pts", np.real(Q @ expo), basis.psi)
    z = np.sin(theta) @ basis.weights
    x = np.cos(theta) @ basis.weights
    rot = np.real(Q @ expo).transpose(0, 2, 1) @ basis.tip
    half = lambda v: 0.5 * (v.max(axis=1) - v.min(axis=1))  # noqa: E731
    return half(z), half(rot), np.max(np.arctan2(z, x), axis=1), np.max(1.0 - x, axis=1)


@lru_cache(maxsize=16)
def response_table(loss_factor: float, harmonics=HARMONICS, n_modes=N_MODES) -> ResponseTable:
    """Solve the dimensionless problem once for a loss factor (module docstring).

    Backbone by continuation in the amplitude (unknowns: the coefficients, the quadrature
    drive ``K = j kappa`` and ``Omega^2``), then every detuned frequency in one batched Newton
    solve started from it (unknowns: the coefficients and the complex drive).

    Parameters
    ----------
    loss_factor : float
        ``eta`` [-], in (0, 0.5].
    harmonics : tuple of int
        Odd harmonics of the balance.
    n_modes : int
        Mode slopes besides the arc, in [1, 12].
    """
    eta = float(_checks.check_in_range("loss_factor", loss_factor, 1e-4, 0.5))
    n_modes = _checks.check_int_at_least("n_modes", n_modes, 1)
    harmonics = tuple(int(h) for h in harmonics)
    basis = _basis(n_modes)
    n_h = len(harmonics)
    fixed = (eta, basis, harmonics, N_PHASES)
    u = _linear_start(AMPLITUDES[0], basis, n_h)[None]
    backbone = []
    prev = None
    for a in AMPLITUDES:
        if prev is not None:  # secant predictor in the amplitude
            u = u * (a / prev)
            u[:, -1] = (
                backbone[-1][-1] if len(backbone) < 2 else 2 * backbone[-1][-1] - backbone[-2][-1]
            )
        u, ok = _newton(u, (np.array([a]), np.array([0.0]), *fixed[:1], True, *fixed[1:]))
        if not ok[0]:
            raise ArithmeticError(f"the backbone did not converge at amplitude {a}")
        backbone.append(u[0].copy())
        prev = a
    backbone = np.array(backbone)
    n_a, n_x = AMPLITUDES.size, DETUNINGS.size
    omega_b = np.sqrt(backbone[:, -1])
    omega = omega_b[:, None] * (1.0 + eta * DETUNINGS[None, :])
    start = np.repeat(backbone[:, None, :], n_x, axis=1).reshape(n_a * n_x, -1).copy()
    start[:, -1], start[:, -2] = start[:, -2], 0.0  # K = j kappa -> (Re K, Im K) = (0, kappa)
    amps = np.repeat(AMPLITUDES, n_x)
    sol, ok = _newton(start, (amps, (omega**2).ravel(), eta, False, basis, harmonics, N_PHASES))
    if not ok.all():
        raise ArithmeticError("the detuned responses did not converge")
    n_q = basis.psi.shape[0]
    Q, re_k, im_k = _unpack(sol, n_q, n_h)
    drive = re_k + 1j * im_k
    z, rot, chord, inward = _outputs(Q, basis, harmonics)
    shape = (n_a, n_x)
    table = ResponseTable(
        loss_factor=eta,
        amplitudes=AMPLITUDES.copy(),
        detunings=DETUNINGS.copy(),
        omega=omega,
        drive=np.abs(drive).reshape(shape),
        drive_phase=np.angle(drive).reshape(shape),
        tip_deflection=z.reshape(shape),
        tip_rotation=rot.reshape(shape),
        chord_angle=chord.reshape(shape),
        tip_inward=inward.reshape(shape),
        coefficients=Q.reshape(*shape, n_q, n_h),
        converged=ok.reshape(shape),
    )
    for name in ("omega", "drive", "drive_phase", "tip_deflection", "tip_rotation",
                 "chord_angle", "tip_inward", "coefficients", "converged"):  # fmt: skip
        getattr(table, name).setflags(write=False)
    return table


# --------------------------------------------------------------------------------------------
# Designs


@dataclass(frozen=True)
class NonlinearResponse:
    """Large-amplitude first-mode resonance of IPMC wings at a voltage (module docstring).

    Arrays have the broadcast shape of wing, material and voltage.

    Attributes
    ----------
    frequency : numpy.ndarray
        Frequency of largest tip deflection at the voltage [Hz] (the nonlinear resonance).
    tip_deflection : numpy.ndarray
        Half the peak-to-peak vertical tip displacement ``|W|`` [m].
    flapping_angle : numpy.ndarray
        ``atan(|W| / L_f)`` [rad] (model.md sec. 1.10).
    tip_slope_angle : numpy.ndarray
        Half the peak-to-peak tip rotation [rad].
    chord_angle : numpy.ndarray
        Largest exact chord angle ``atan2(z_tip, x_tip)`` [rad].
    tip_inward : numpy.ndarray
        Largest inward tip motion ``L_f - x_tip`` [m].
    first_harmonic : numpy.ndarray
        ``|Z_1|``, the first harmonic of ``z_tip`` [m].
    phase : numpy.ndarray
        ``arg(Z_1 / K)`` [rad]: the tip's first harmonic against the induced curvature.
    in_range : numpy.ndarray
        False where the response exceeds the table (``|Z_1| / L_f`` > ``AMPLITUDES[-1]``); the
        outputs are NaN there.
    coefficients : numpy.ndarray
        ``Q_nk`` [-], complex, shape ``shape + (N_q, N_h)``, phases relative to the drive
        (``theta(s, t) = Re sum_nk Q_nk psi_n(s / L_f) e^{j k w t}``).
    """

    frequency: np.ndarray
    tip_deflection: np.ndarray
    flapping_angle: np.ndarray
    tip_slope_angle: np.ndarray
    chord_angle: np.ndarray
    tip_inward: np.ndarray
    first_harmonic: np.ndarray
    phase: np.ndarray
    in_range: np.ndarray
    coefficients: np.ndarray = field(repr=False)
    length: np.ndarray = field(repr=False)
    harmonics: tuple = HARMONICS

    def tangent_angle(self, s, n_modes: int = N_MODES):
        """Complex harmonics of the tangent angle ``theta`` [rad] at arc lengths ``s`` [m].

        Returns shape ``shape + (N_h, len(s))`` for ``s`` of shape ``(len(s),)``; ``s`` in
        ``[0, L_f]``, broadcast against each wing's free length.
        """
        s = np.asarray(s, dtype=float)
        xi = s / np.asarray(self.length)[..., None]
        modes = cantilever_modes(n_modes)
        scale = np.abs(modes.tip_slope)
        psi = np.concatenate([xi[..., None], modes.slope(xi) / scale], axis=-1)  # (..., S, N_q)
        return np.einsum("...nk,...sn->...ks", self.coefficients, psi)


def _drive_scale(wing, material, voltage):
    """``K(f) L_f`` per unit ``d(j w) / d(j w_1)``, its reference frequency, ``Omega / f``."""
    from ipmc.physics.structure import frequency_response, natural_frequencies

    f1 = natural_frequencies(wing, material, 1)[..., 0]
    response = frequency_response(wing, material, f1, voltage)
    L, h = np.asarray(wing.length), np.asarray(wing.thickness)
    bending = material.complex_modulus * np.asarray(wing.width) * h**3 / 12.0
    k_ref = response.actuation_moment / bending * L  # K L_f at f_1 (coupling included)
    per_hz = (
        2.0
        * np.pi
        * np.sqrt(
            12.0
            * np.asarray(material.density)
            * L**4
            / (np.asarray(material.youngs_modulus) * h * h)
        )
    )
    return k_ref, f1, per_hz


def _available(k_ref, f1, omega, per_hz):
    """``|K(f)| L_f`` at dimensionless frequencies ``omega`` (the d(j w) dependence)."""
    f = omega / per_hz
    return np.abs(
        k_ref * seed_strain_transfer(2.0 * np.pi * f) / seed_strain_transfer(2.0 * np.pi * f1)
    )


def _row_minimum(ratio, detunings):
    """Minimum over the detunings of each row (parabola through the discrete minimum)."""
    j = np.clip(np.argmin(ratio, axis=-1), 1, detunings.size - 2)
    take = lambda o: np.take_along_axis(ratio, (j + o)[..., None], axis=-1)[..., 0]  # noqa: E731
    r0, r1, r2 = take(-1), take(0), take(1)
    curv = r0 - 2.0 * r1 + r2
    shift = np.where(curv > 0, 0.5 * (r0 - r2) / np.where(curv > 0, curv, 1.0), 0.0)
    shift = np.clip(shift, -1.0, 1.0)
    step = detunings[1] - detunings[0]
    return r1 - 0.25 * (r0 - r2) * shift, detunings[j] + shift * step


def _interp_rows(values, x, detunings):
    """Linear interpolation of table rows ``values[..., :]`` at detunings ``x``."""
    step = detunings[1] - detunings[0]
    pos = np.clip((x - detunings[0]) / step, 0.0, detunings.size - 1 - 1e-12)
    j = np.floor(pos).astype(int)
    w = pos - j
    lo = np.take_along_axis(values, j[..., None], axis=-1)[..., 0]
    hi = np.take_along_axis(values, (j + 1)[..., None], axis=-1)[..., 0]
    return (1.0 - w) * lo + w * hi


MAX_LOSS_FACTORS = 32
"""Distinct loss factors one :func:`resonance` call tabulates at most (one table each)."""

_OUTPUTS = ("tip_deflection", "tip_rotation", "chord_angle", "tip_inward")


def _solve_group(table, k_ref, f1, per_hz):
    """Peak of the response of the designs of one loss factor (1-D arrays)."""
    a, c = table.amplitudes, table.detunings.size // 2
    avail = _available(k_ref[:, None], f1[:, None], table.omega[None, :, c], per_hz[:, None])
    ratio_c = table.drive[None, :, c] / avail  # required / available drive on the backbone
    in_range = ratio_c[:, -1] >= 1.0
    i0 = np.clip(np.count_nonzero(ratio_c < 1.0, axis=1) - 1, 0, a.size - 2)
    rows = np.stack([i0, i0 + 1], axis=1)  # (P, 2)
    om = table.omega[rows]  # (P, 2, N_x)
    avail = _available(k_ref[:, None, None], f1[:, None, None], om, per_hz[:, None, None])
    m, xs = _row_minimum(table.drive[rows] / avail, table.detunings)
    la = np.log(a[rows])
    w = -np.log(m[:, 0]) / (np.log(m[:, 1]) - np.log(m[:, 0]))  # log m is linear in log a
    log_a = la[:, 0] + w * (la[:, 1] - la[:, 0])
    # below the table's first amplitude the response is linear: required drive ~ amplitude
    log_a = np.where(w < 0.0, la[:, 0] - np.log(m[:, 0]), log_a)
    wc = np.clip(w, 0.0, 1.0)
    x = xs[:, 0] + wc * (xs[:, 1] - xs[:, 0])
    amp = np.exp(log_a)

    def at(values, power=0):
        """Interpolate ``values / a^power`` (smooth in the amplitude), times ``amp^power``."""
        per = values / a[:, None] ** power
        v0 = _interp_rows(per[rows[:, 0]], x, table.detunings)
        v1 = _interp_rows(per[rows[:, 1]], x, table.detunings)
        return (v0 + wc * (v1 - v0)) * amp**power

    out = {name: at(getattr(table, name), 1) for name in _OUTPUTS}
    out["tip_inward"] = at(table.tip_inward, 2)
    out["omega"] = at(table.omega)
    out["first_harmonic"] = np.exp(log_a)
    phase = at(table.drive_phase)
    out["phase"] = -phase
    Q = np.stack(
        [at(table.coefficients[..., n, h], 1) for n in range(table.coefficients.shape[-2])
         for h in range(table.coefficients.shape[-1])], axis=-1,
    ).reshape(-1, *table.coefficients.shape[-2:])  # fmt: skip
    k = np.asarray(HARMONICS)[: Q.shape[-1]]
    out["coefficients"] = Q * np.exp(-1j * k * phase[:, None, None])  # the drive as reference
    for name, value in out.items():
        if name != "coefficients":
            out[name] = np.where(in_range, value, np.nan)
    return out, in_range


def resonance(wing: Wing, material: IPMC, voltage=1.0) -> NonlinearResponse:
    """Large-amplitude first-mode resonance at a voltage: the peak of ``|W(f)|`` (batched).

    Parameters
    ----------
    wing, material : Wing, IPMC
        Model inputs (array fields broadcast).
    voltage : float or array_like
        Voltage amplitude [V], finite, nonzero; broadcasts with wing and material.

    Returns
    -------
    NonlinearResponse
    """
    if not isinstance(wing, Wing):
        raise TypeError(f"wing must be an ipmc.physics.geometry.Wing, got {type(wing).__name__}")
    if not isinstance(material, IPMC):
        raise TypeError(f"material must be an ipmc.physics.material.IPMC, got {type(material)}")
    v = _checks.check_finite("voltage", voltage, "V")
    if np.any(v == 0):
        raise ValueError("voltage must be nonzero (the response at 0 V is 0); got 0 V")
    k_ref, f1, per_hz = _drive_scale(wing, material, np.abs(v))
    shape = np.broadcast_shapes(k_ref.shape, np.shape(material.loss_factor))
    eta = np.broadcast_to(material.loss_factor, shape).ravel()
    values = np.unique(eta)
    if values.size > MAX_LOSS_FACTORS or np.any(values < 1e-4) or np.any(values > 0.5):
        raise ValueError(
            f"IPMC.loss_factor: the fast model tabulates each distinct value in [1e-4, 0.5], "
            f"at most {MAX_LOSS_FACTORS} per call; got {values.size} distinct values in "
            f"[{values.min()!r}, {values.max()!r}]"
        )
    flat = [np.broadcast_to(arr, shape).ravel() for arr in (k_ref, f1, per_hz)]
    n_q, n_h = N_MODES + 1, len(HARMONICS)
    names = (*_OUTPUTS, "omega", "first_harmonic", "phase")
    result = {name: np.full(eta.size, np.nan) for name in names}
    result["coefficients"] = np.full((eta.size, n_q, n_h), np.nan, dtype=complex)
    in_range = np.zeros(eta.size, dtype=bool)
    for value in values:
        table = response_table(float(value))
        index = np.flatnonzero(eta == value)
        for start in range(0, index.size, _CHUNK):  # bounded temporaries (points x amplitudes)
            part = index[start : start + _CHUNK]
            out, ok = _solve_group(table, *(arr[part] for arr in flat))
            for name, arr in out.items():
                result[name][part] = arr
            in_range[part] = ok
    L = np.broadcast_to(wing.length, shape)
    per = np.broadcast_to(per_hz, shape)
    r = {name: arr.reshape(shape + arr.shape[1:]) for name, arr in result.items()}
    W = r["tip_deflection"] * L
    return NonlinearResponse(
        frequency=r["omega"] / per,
        tip_deflection=W,
        flapping_angle=np.arctan(W / L),
        tip_slope_angle=r["tip_rotation"],
        chord_angle=r["chord_angle"],
        tip_inward=r["tip_inward"] * L,
        first_harmonic=r["first_harmonic"] * L,
        phase=r["phase"],
        in_range=in_range.reshape(shape),
        coefficients=r["coefficients"],
        length=np.array(L),
    )


def static_tip(curvature_length, n_modes: int = N_MODES):
    """Galerkin statics of the elastica under a pure induced curvature (the static check).

    Solves the model's elastic equations ``sum_m S_nm q_m = K L_f b_n`` (inertia and loss
    vanish at rest) in the basis of the module docstring and integrates the exact kinematics
    by the same quadrature.

    Parameters
    ----------
    curvature_length : float or array_like
        ``kappa_e L_f`` [-], finite (the exact tip rotation).

    Returns
    -------
    tuple of numpy.ndarray
        ``(x_tip / L_f, z_tip / L_f, tip rotation [rad])``.
    """
    k = _checks.check_finite("curvature_length", curvature_length, "")
    basis = _basis(n_modes)
    q = np.linalg.solve(basis.stiffness, basis.load)  # per unit K L_f
    theta = k[..., None] * (q @ basis.psi)
    return (
        np.cos(theta) @ basis.weights,
        np.sin(theta) @ basis.weights,
        k * (q @ basis.tip),
    )
