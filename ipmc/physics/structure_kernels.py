"""Kernels of the assumed-modes IPMC cantilever (docs/model.md sec. 1.4-1.8).

The input checks, the dimensionless frequency parameter, the modal sums and the blocked
evaluation over broadcast points that :mod:`ipmc.physics.structure` (the in-vacuo beam) and
:mod:`ipmc.physics.aeroelastic` (the beam in air) share. Internal: the public API is in those
modules.
"""

from __future__ import annotations

import numpy as np

from ipmc.physics import checks as _checks
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC, seed_strain_transfer
from ipmc.physics.modes import cantilever_modes, modal_weights

_BLOCK = 4096  # points per evaluation block: keeps every temporary in cache


# --------------------------------------------------------------------------------------------
# Validation of the inputs


def _check_model(wing, material) -> None:
    if not isinstance(wing, Wing):
        raise TypeError(f"wing must be an ipmc.physics.geometry.Wing, got {type(wing).__name__}")
    if not isinstance(material, IPMC):
        raise TypeError(
            f"material must be an ipmc.physics.material.IPMC, got {type(material).__name__}"
        )


def _fields(wing: Wing, material: IPMC) -> dict[str, np.ndarray]:
    """The model's inputs in kernel order, by full name."""
    return {
        "Wing.length": np.asarray(wing.length),
        "Wing.clamp_length": np.asarray(wing.clamp_length),
        "Wing.width": np.asarray(wing.width),
        "Wing.thickness": np.asarray(wing.thickness),
        "IPMC.density": np.asarray(material.density),
        "IPMC.youngs_modulus": np.asarray(material.youngs_modulus),
        "IPMC.loss_factor": np.asarray(material.loss_factor),
        "IPMC.strain_scale": np.asarray(material.strain_scale),
        "IPMC.permittivity": np.asarray(material.permittivity),
    }


def _validated(wing, material, n_modes, **arrays):
    """Check every input before any computation.

    Returns ``(n_modes, model inputs by name, checked frequency/voltage, broadcast shape)``.
    """
    _check_model(wing, material)
    n_modes = _checks.check_int_at_least("n_modes", n_modes, 1)
    inputs = _fields(wing, material)
    checked = {}
    for name, value in arrays.items():
        if name == "frequency":
            checked[name] = _checks.check_positive("frequency", value, "Hz")
        elif name == "voltage":
            checked[name] = _checks.check_finite("voltage", value, "V")
        else:  # pragma: no cover - programming error
            raise TypeError(f"unexpected input {name}")
    shape = _checks.check_broadcastable(
        {**{k: v.shape for k, v in inputs.items()}, **{k: v.shape for k, v in checked.items()}}
    )
    return n_modes, inputs, checked, shape


# --------------------------------------------------------------------------------------------
# Kernels: one block of broadcast points, 1-D arrays


def _modal_sums(omega2_re, omega2_im, weights):
    """``sum_n w_nk / (lambda_n^4 - Omega^2)`` for each column k: complex array (k, points).

    Real arithmetic, mode-major (contiguous over the points): ``1 / (x - j y) =
    (x + j y) / (x^2 + y^2)`` with ``x = lambda_n^4 - Re Omega^2`` and ``y = Im Omega^2``,
    which does not depend on n and factors out of the imaginary part.
    """
    lam4 = cantilever_modes(weights.shape[0]).eigenvalues[:, None] ** 4
    x = lam4 - omega2_re
    inv = np.multiply(x, x)
    inv += omega2_im * omega2_im
    np.reciprocal(inv, out=inv)
    x *= inv
    # Explicit sums over the (few) modes, not a BLAS product: BLAS may pick its kernel by the
    # number of points, and its rounding would then (through the peak search) make a point's
    # result depend on how many points share the call. This order is the same for every point.
    real = weights[0][:, None] * x[0]
    imag = weights[0][:, None] * inv[0]
    for n in range(1, weights.shape[0]):
        real += weights[n][:, None] * x[n]
        imag += weights[n][:, None] * inv[n]
    imag *= omega2_im
    return real + 1j * imag


def _dimensionless(length, thickness, density, modulus, loss, omega):
    """Real and imaginary parts of ``Omega^2 = w^2 rho b h L^4 / EI`` (module docstring)."""
    # EI = c11 b h^3 / 12 with c11 = Y (1 + j eta) (model.md sec. 1); 1/(1 + j eta) =
    # (1 - j eta) / (1 + eta^2)
    l2 = length * length
    real = (
        (omega * omega)
        * (12.0 * density * l2 * l2)
        / (thickness * thickness * modulus * (1.0 + loss * loss))
    )
    return real, -loss * real


def _free_kernel(
    L, Lc, b, h, rho, Y, eta, kd, eps, f, v, *, out, n_modes, static_correction, coupling
):
    """Free response of one block into ``out``: W, Theta, q, i, M_eff, Omega^2 (module doc)."""
    w_out, theta_out, q_out, i_out, moment_out, omega2_out = out
    omega = 2.0 * np.pi * f
    d = kd * seed_strain_transfer(omega)  # seed eq. 42 scaled (model.md sec. 1)
    om2_re, om2_im = _dimensionless(L, h, rho, Y, eta, omega)
    omega2_out.real, omega2_out.imag = om2_re, om2_im
    sums = _modal_sums(om2_re, om2_im, modal_weights(n_modes, static_correction, False))
    if static_correction:
        t_w = np.multiply(omega2_out, sums[0], out=sums[0])
        t_w += 0.5  # G_W EI / L^2
        t_theta = np.multiply(omega2_out, sums[1], out=sums[1])
        t_theta += 1.0  # G_Theta EI / L
    else:
        t_w, t_theta = sums[0], sums[1]
    c11 = Y + 1j * (Y * eta)  # model.md sec. 1: c11 = Y (1 + j eta)
    moment_per_volt = d * c11
    moment_per_volt *= 0.5 * b * h  # M_v / v = d c11 b h / 2
    total = L + Lc
    scale = (6.0 * v) / (h * h) * d
    if coupling:
        # kappa G_Theta = d^2 c11^2 b h^3 / (4 eps L_t) * 12 L t_theta / (c11 b h^3)
        feedback = d * d
        feedback *= c11
        feedback *= t_theta
        feedback *= -3.0 * L / (eps * total)
        feedback += 1.0
        np.reciprocal(feedback, out=feedback)
        # W = G_W M_eff = (12 L^2 t_w / (c11 b h^3)) (d c11 b h v / 2) feedback
        scale *= feedback
        np.multiply(moment_per_volt, feedback, out=moment_out)
        moment_out *= v
    else:
        np.multiply(moment_per_volt, v, out=moment_out)
    np.multiply(scale, t_theta, out=theta_out)
    theta_out *= L
    np.multiply(scale, t_w, out=w_out)
    w_out *= L * L
    q_out[...] = eps * b * total * v / h  # C v, C = 1 / Cinv (seed eq. 27 block)
    if coupling:
        # Cinv q = v - Psi^T A = v + h13 h^2 Theta / (2 L_t)
        q_out += moment_per_volt * theta_out
    np.multiply(q_out, 1j * omega, out=i_out)


def _blocked_kernel(
    L, Lc, b, h, rho, Y, eta, kd, eps, f, v, *, out, n_modes, static_correction, coupling
):
    """Blocked tip force of one block: the force the tip exerts on a support holding W = 0."""
    omega = 2.0 * np.pi * f
    d = kd * seed_strain_transfer(omega)
    om2_re, om2_im = _dimensionless(L, h, rho, Y, eta, omega)
    omega2 = om2_re + 1j * om2_im
    sums = _modal_sums(om2_re, om2_im, modal_weights(n_modes, static_correction, True))
    if static_correction:
        t_w = 0.5 + omega2 * sums[0]
        t_theta = 1.0 + omega2 * sums[1]
        t_force = 1.0 / 3.0 + omega2 * sums[2]  # H_WW EI / L^3 (tip force compliance)
    else:
        t_w, t_theta, t_force = sums[0], sums[1], sums[2]
    c11 = Y + 1j * (Y * eta)
    if coupling:
        # tip slope when blocked: (G_Theta - G_W^2 / H_WW) M_eff (reciprocity H_ThetaF = G_W)
        t_blocked = t_theta - t_w * t_w / t_force
        feedback = 1.0 / (1.0 - 3.0 * d * d * c11 * L * t_blocked / (eps * (L + Lc)))
    else:
        feedback = 1.0
    moment = 0.5 * d * c11 * b * h * v * feedback
    out[0][...] = moment * t_w / (L * t_force)


def _run(kernel, inputs, n_outputs, **options):
    """Evaluate ``kernel`` over the broadcast of ``inputs`` in blocks; return complex arrays."""
    operands = [np.asarray(a, dtype=float) for a in inputs] + [None] * n_outputs
    flags = [["readonly"]] * len(inputs) + [["writeonly", "allocate"]] * n_outputs
    dtypes = [np.float64] * len(inputs) + [np.complex128] * n_outputs
    it = np.nditer(
        operands,
        flags=["external_loop", "buffered", "zerosize_ok"],
        op_flags=flags,
        op_dtypes=dtypes,
        buffersize=_BLOCK,
    )
    n_in = len(inputs)
    with it:
        for block in it:
            kernel(*block[:n_in], out=block[n_in:], **options)
        return tuple(it.operands[n_in:])
