"""The IPMC wing in air: two-way aeroelastic coupling of the beam and the strip theory.

docs/model.md sec. 3.8. The beam of :mod:`ipmc.physics.structure` carries the normal force of
DeLaurier's strip theory (:mod:`ipmc.physics.aero`) as a distributed load, so that the flapping
motion comes from structure, actuator and air together.

- Linear part (exact, closed form): in attached flow the first harmonic of the strip normal
  force per unit span, linearised about the steady state, is ``N = Z W`` with one complex
  coefficient ``Z`` per design point, uniform along the span (:func:`strip_impedance`:
  circulatory lift with the lift deficiency and Jones' factor, apparent mass). A uniform
  ``Z`` is a complex added mass per unit length, so on the Ritz basis of
  :mod:`ipmc.physics.ritz` (modes plus the residual static shape) the coupled system stays
  diagonal: ``den_k = kappa_k - Omega^2 m_k - Omega_a^2 a_k`` with
  ``Omega_a^2 = Z L_f^4 / EI``.
- Nonlinear remainder (describing function, harmonic balance): the rest of the strip normal
  force (the flow speed's dependence on the angle, the stall switch and the separated flow)
  is evaluated by the strip kernel itself at ``n_stations`` Gauss-Legendre stations (its
  first harmonic on the motion, :mod:`ipmc.physics.aeroelastic_describing`); the first
  harmonic minus ``Z W`` is projected on the basis and the modal equations are balanced
  (:mod:`ipmc.physics.aeroelastic_balance`; points with a station beyond the stall angle by
  :mod:`ipmc.physics.aeroelastic_separated`), with the iterations, the final relative change
  and a status reported per point.
- Chordwise forces (suction, camber drag, friction) act in the plane of the plate: they do no
  work on the flapping (bending) motion and do not load it.
- Operating point: the phase resonance of the coupled first mode, ``Re(den_1) = 0``: the drive
  frequency at which the first mode's response is in quadrature with its actuation moment.

Energy budget over a cycle (model.md sec. 3.8.5): actuator power (the work of the actuation
moment on the beam) = material dissipation + aerodynamic input power, exactly at the fixed
point of the balance (the budget's residual is reported per point).
"""

from __future__ import annotations

import math

import numpy as np

from ipmc.physics import checks as _checks
from ipmc.physics.aero import AeroParams
from ipmc.physics.aeroelastic_balance import balance
from ipmc.physics.aeroelastic_model import (
    AeroelasticResponse,
    BalanceSettings,
    _impedance,
    strip_impedance,
)
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.modes import DEFAULT_N_MODES
from ipmc.physics.ritz import ritz_basis
from ipmc.physics.structure import natural_frequencies
from ipmc.physics.structure_kernels import _check_model

__all__ = [
    "COUPLINGS",
    "AeroelasticResponse",
    "BalanceSettings",
    "coupled_operating_point",
    "coupled_response",
    "phase_resonance",
    "strip_impedance",
    "vacuum_budget",
]

COUPLINGS = ("aeroelastic", "none")
"""``aeroelastic``: the two-way coupling (default); ``none``: the beam in vacuo (the seed's)."""


# --------------------------------------------------------------------------------------------
# Public functions


def _check(wing, material, aero):
    _check_model(wing, material)
    if not isinstance(aero, AeroParams):
        raise TypeError(f"aero must be an ipmc.physics.aero.AeroParams, got {aero!r}")


def phase_resonance(
    wing: Wing,
    material: IPMC,
    *,
    speed,
    pitch,
    aero: AeroParams = AeroParams(),  # noqa: B008 -- frozen, immutable default
    rtol: float = 1e-12,
    max_iterations: int = 100,
):
    """Phase resonance of the coupled first mode [Hz] (model.md sec. 3.8.4).

    The frequency at which the first mode's dynamic stiffness is purely imaginary, i.e. its
    response is in quadrature with the actuation moment:
    ``omega^2 (m' + Re(Z(omega)) / omega^2) = Y I lambda_1^4 / L_f^4`` with ``m' = rho b h``
    and ``I = b h^3 / 12``, solved by fixed-point iteration from the in-vacuo natural frequency
    (the added mass ``Re(Z)/omega^2`` depends on the frequency through ``k``). In vacuo
    (``air_density -> 0``) it is the natural frequency ``f_1`` (0.06 % above the amplitude peak
    of the seed's operating point at ``eta = 0.045``).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The frequency [Hz] and a boolean ``found`` (False where the effective mass is not
        positive or the iteration did not converge; the frequency is then NaN).
    """
    _check(wing, material, aero)
    speed = _checks.check_positive("speed", speed, "m/s")
    pitch = _checks.check_finite("pitch", pitch, "rad")
    rtol = float(_checks.check_in_range("rtol", rtol, 1e-15, 1e-3))
    f_1 = natural_frequencies(wing, material, 1)[..., 0]
    length, chord = np.asarray(wing.length), np.asarray(wing.width)
    mass = np.asarray(material.density) * chord * np.asarray(wing.thickness)
    shape = np.broadcast_shapes(f_1.shape, speed.shape, pitch.shape, aero.shape)
    stiffness = (2.0 * math.pi * f_1) ** 2 * mass  # Y I lambda_1^4 / L^4
    f = np.broadcast_to(f_1, shape).copy()
    found = np.zeros(shape, dtype=bool)
    aspect = 2.0 * length / chord
    for _ in range(max_iterations):
        z, _ = _impedance(f, speed, chord, aspect, pitch, aero)
        omega = 2.0 * math.pi * f
        effective = mass + np.real(z) / (omega * omega)
        positive = effective > 0.0
        new = np.sqrt(stiffness / np.where(positive, effective, 1.0)) / (2.0 * math.pi)
        # a point stops where it converged: its result must not depend on the other points
        moving = positive & ~found
        found = found | (moving & (np.abs(new - f) <= rtol * f))
        f = np.where(moving, new, f)
        if (found | ~positive).all():
            break
    return np.where(found, f, np.nan), found


def coupled_response(
    wing: Wing,
    material: IPMC,
    frequency,
    *,
    speed,
    pitch,
    voltage=1.0,
    aero: AeroParams = AeroParams(),  # noqa: B008 -- frozen, immutable default
    n_modes: int = DEFAULT_N_MODES,
    static_correction: bool = True,
    coupling: bool = True,
    nonlinear: bool = True,
    settings: BalanceSettings = BalanceSettings(),  # noqa: B008 -- frozen, immutable default
) -> AeroelasticResponse:
    """The IPMC wing's response in air at a given frequency (model.md sec. 3.8).

    Parameters
    ----------
    wing, material : Wing, IPMC
        Model inputs (array fields broadcast).
    frequency : array_like
        Drive frequency [Hz], > 0.
    speed : array_like
        Flight speed [m/s], > 0.
    pitch : array_like
        Pitch of the wing (no torsion) [rad], finite.
    voltage : array_like
        Voltage amplitude [V], finite.
    aero : AeroParams
        Aerodynamic parameters (array fields broadcast).
    n_modes : int
        Assumed modes, >= 1.
    static_correction : bool
        Include the residual static shape (the structure's default, model.md sec. 1.6).
    coupling : bool
        Electromechanical feedback (model.md sec. 1.4).
    nonlinear : bool
        Balance the nonlinear remainder of the strip normal force (default); False keeps the
        attached-flow linearisation alone.
    settings : BalanceSettings
        Stations, phases and tolerance of the balance.
    """
    _check(wing, material, aero)
    frequency = _checks.check_positive("frequency", frequency, "Hz")
    speed = _checks.check_positive("speed", speed, "m/s")
    pitch = _checks.check_finite("pitch", pitch, "rad")
    voltage = _checks.check_finite("voltage", voltage, "V")
    n_modes = _checks.check_int_at_least("n_modes", n_modes, 1)
    if not isinstance(settings, BalanceSettings):
        raise TypeError(f"settings must be an aeroelastic.BalanceSettings, got {settings!r}")
    shape = _checks.check_broadcastable(
        {
            "wing": wing.shape,
            "material": material.shape,
            "frequency": frequency.shape,
            "speed": speed.shape,
            "pitch": pitch.shape,
            "voltage": voltage.shape,
            "aero": aero.shape,
        }
    )
    return balance(
        wing,
        material,
        np.broadcast_to(frequency, shape),
        speed,
        pitch,
        voltage,
        aero,
        shape,
        ritz_basis(n_modes, bool(static_correction)),
        bool(coupling),
        bool(nonlinear),
        settings,
    )


def coupled_operating_point(
    wing: Wing,
    material: IPMC,
    *,
    speed,
    pitch,
    voltage=1.0,
    aero: AeroParams = AeroParams(),  # noqa: B008 -- frozen, immutable default
    n_modes: int = DEFAULT_N_MODES,
    static_correction: bool = True,
    coupling: bool = True,
    nonlinear: bool = True,
    settings: BalanceSettings = BalanceSettings(),  # noqa: B008 -- frozen, immutable default
):
    """The coupled response at the phase resonance of the coupled first mode.

    Returns ``(response, found)``: the :class:`AeroelasticResponse` at
    :func:`phase_resonance` (points without a resonance are evaluated at the in-vacuo natural
    frequency and flagged by ``found = False``).
    """
    _check(wing, material, aero)
    frequency, found = phase_resonance(wing, material, speed=speed, pitch=pitch, aero=aero)
    f_1 = natural_frequencies(wing, material, 1)[..., 0]
    frequency = np.where(found, frequency, np.broadcast_to(f_1, frequency.shape))
    response = coupled_response(
        wing,
        material,
        frequency,
        speed=speed,
        pitch=pitch,
        voltage=voltage,
        aero=aero,
        n_modes=n_modes,
        static_correction=static_correction,
        coupling=coupling,
        nonlinear=nonlinear,
        settings=settings,
    )
    return response, np.broadcast_to(found, response.shape)


def vacuum_budget(response):
    """Actuator power and material dissipation [W] of an in-vacuo response (model.md 3.8.5).

    ``response`` is a :class:`ipmc.physics.structure.FrequencyResponse`. The actuator power is
    the work rate of the actuation moment on the tip slope, ``(omega / 2) Im(M_eff conj(Theta))``;
    the dissipation ``(omega / 2) (eta Y I / L_f) sum_k kappa_k |z_k|^2`` from the response's Ritz
    coordinates (the modal amplitudes ``A_n / L_f`` and, with the static correction, the
    residual coordinate ``M_eff L_f / EI``). In vacuo the two are equal: the budget has no
    other term.
    """
    wing, material = response.wing, response.material
    basis = ritz_basis(response.n_modes, response.static_correction)
    length = np.asarray(wing.length)
    omega = 2.0 * math.pi * np.asarray(response.frequency)
    modal = response.modal_amplitudes / length[..., None]
    bending = material.complex_modulus * wing.width * np.asarray(wing.thickness) ** 3 / 12.0
    if basis.residual:
        residual = response.actuation_moment * length / bending
        modal = np.concatenate([residual[..., None], modal], axis=-1)
    actuator = 0.5 * omega * np.imag(response.actuation_moment * np.conj(response.tip_slope))
    loss = np.imag(bending) / length
    structural = 0.5 * omega * loss * np.sum(basis.stiffness * np.abs(modal) ** 2, axis=-1)
    return actuator, structural
