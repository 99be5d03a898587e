"""The model of the IPMC wing in air: strip impedance, beam constants, Ritz state, energy.

docs/model.md sec. 3.8. Internal pieces of :mod:`ipmc.physics.aeroelastic` (the public API)
and :mod:`ipmc.physics.aeroelastic_balance` (the harmonic balance of the nonlinear remainder).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ipmc.physics import checks as _checks
from ipmc.physics.aero import AeroParams, _angle_factors, finite_span_terms
from ipmc.physics.deficiency import _deficiency_parts
from ipmc.physics.material import seed_strain_transfer
from ipmc.physics.ritz import RitzBasis

__all__ = ["AeroelasticResponse", "BalanceSettings", "energy_budget", "strip_impedance"]


@dataclass(frozen=True)
class BalanceSettings:
    """Numerical settings of the harmonic balance of the nonlinear remainder [choice].

    Parameters
    ----------
    n_stations : int
        Gauss-Legendre stations over the free length for the remainder's projection, >= 1.
    n_phase : int
        Equally spaced phases per cycle for the first harmonic of a flow state over the whole
        cycle (the periodic trapezoid: exponential convergence) where the series does not
        reach, >= 8.
    n_arc : int
        Gauss-Legendre phases on each arc where the flow differs from its state at vanishing
        amplitude (beyond a stall crossing; the arcs are under pi wide), >= 2.
    n_table : int
        Chebyshev nodes of the widest segment of a separated point's table of its describing
        function (:mod:`ipmc.physics.aeroelastic_table`; narrower segments take fewer), >= 8.
    tolerance : float
        Relative Newton step (or fixed-point change) of the modal coordinates below which a
        point has converged, in [1e-15, 1e-2].
    max_iterations : int
        Iterations a point may take in all (the attached fixed point and the Newton runs of
        :mod:`ipmc.physics.aeroelastic_separated`; the continuation's correctors take at most
        3 each, not counted), after which a point that has not converged is reported so, >= 1.
    """

    n_stations: int = 8
    n_phase: int = 16
    n_arc: int = 8
    n_table: int = 32
    tolerance: float = 1e-10
    max_iterations: int = 60

    def __post_init__(self):
        _checks.check_int_at_least("BalanceSettings.n_stations", self.n_stations, 1)
        _checks.check_int_at_least("BalanceSettings.n_phase", self.n_phase, 8)
        _checks.check_int_at_least("BalanceSettings.n_arc", self.n_arc, 2)
        _checks.check_int_at_least("BalanceSettings.n_table", self.n_table, 8)
        _checks.check_in_range("BalanceSettings.tolerance", self.tolerance, 1e-15, 1e-2)
        _checks.check_int_at_least("BalanceSettings.max_iterations", self.max_iterations, 1)


# --------------------------------------------------------------------------------------------
# The linear strip load


def strip_impedance(frequency, speed, chord, aspect_ratio, pitch, aero: AeroParams):
    """Attached-flow strip normal force per unit span per unit deflection, ``Z`` [N/m^2].

    The first harmonic ``N = Z W`` of DeLaurier's attached normal force (model.md sec. 2.3)
    for a no-torsion strip deflecting as ``w = Re[W e^{j omega t}]`` (plunge ``hd = -dw/dt``),
    linearised about the steady state (mean angle ``a_0 = theta - w0/U``):

        Z = g_1 (-j omega a_v + omega^2 a_a) + rho pi c^2 omega^2 / 4
        g_1 = pi rho c U^2 (C^2 + a_0^2 + a_0 (a_0 + alpha0)) / sqrt(C^2 + a_0^2),  C = cos(theta)

    (``g_1 = d(g (angle + alpha0)) / d angle`` at ``a_0``, the exact tangent of the circulatory
    force ``pi rho c U V (angle + alpha0)`` with ``V = U sqrt(C^2 + angle^2)``; ``a_v = J F / U``,
    ``a_a = J (c/2)(G/k) / U^2`` the factors of DeLaurier eq. 3). In 2-D with the exact
    Theodorsen function this is Theodorsen's plunge lift ``pi rho b^2 omega^2 - 2 j omega pi
    rho U b C(k)`` per unit deflection (``b = c/2``).

    Parameters
    ----------
    frequency : array_like
        Flapping frequency [Hz], > 0.
    speed : array_like
        Flight speed ``U`` [m/s], > 0.
    chord : array_like
        Chord ``c`` [m], > 0.
    aspect_ratio : array_like
        Aspect ratio ``AR`` of the pair [-], > 0 (``inf`` allowed).
    pitch : array_like
        Pitch ``theta`` [rad] (no torsion: the mean pitch).
    aero : AeroParams
        Aerodynamic parameters (array fields broadcast).

    Returns
    -------
    numpy.ndarray
        Complex ``Z`` of the broadcast shape.
    """
    frequency = _checks.check_positive("frequency", frequency, "Hz")
    speed = _checks.check_positive("speed", speed, "m/s")
    chord = _checks.check_positive("chord", chord, "m")
    aspect_ratio = _checks.check_lower_bound("aspect_ratio", aspect_ratio, strict=True)
    pitch = _checks.check_finite("pitch", pitch, "rad")
    if not isinstance(aero, AeroParams):
        raise TypeError(f"aero must be an ipmc.physics.aero.AeroParams, got {aero!r}")
    return _impedance(frequency, speed, chord, aspect_ratio, pitch, aero)[0]


def _impedance(frequency, speed, chord, aspect_ratio, pitch, aero):
    """``Z`` and the per-point factors ``(a_v, a_a, a_0, F, G/k, J, w0/U)`` (no checks)."""
    omega = 2.0 * math.pi * frequency
    k = math.pi * frequency * chord / speed
    f, g_over_k = _deficiency_parts(k, aspect_ratio, aero.exact_theodorsen)
    jones, downwash = finite_span_terms(aspect_ratio, pitch, aero)
    a_v, a_a, a_0 = _angle_factors(
        speed=speed,
        chord=chord,
        f=f,
        g_over_k=g_over_k,
        jones=jones,
        downwash=downwash,
        mean_pitch=pitch,
    )
    rho, alpha0 = aero.air_density, aero.zero_lift_angle
    c2 = np.cos(pitch) ** 2
    root = np.sqrt(c2 + a_0 * a_0)
    g_1 = math.pi * rho * chord * speed * speed * (c2 + a_0 * a_0 + a_0 * (a_0 + alpha0)) / root
    z = g_1 * (-1j * omega * a_v + omega * omega * a_a) + (0.25 * math.pi) * rho * chord**2 * (
        omega * omega
    )
    return z, (a_v, a_a, a_0, f, g_over_k, jones, downwash)


# --------------------------------------------------------------------------------------------
# The coupled beam: linear (attached) part


@dataclass(frozen=True)
class _Beam:
    """Per-point constants of the beam at one frequency (flat arrays, SI)."""

    length: np.ndarray
    omega: np.ndarray
    bending: np.ndarray  # EI = c11 b h^3 / 12, complex [N m^2]
    storage_bending: np.ndarray  # Y b h^3 / 12 [N m^2]
    omega2: np.ndarray  # Omega^2 = w^2 rho b h L^4 / EI, complex
    static_slope: np.ndarray  # m_v = M_v L / EI = 6 d v L / h^2, complex
    feedback: np.ndarray  # e = 3 d^2 c11 L / (eps L_t), complex (0 without coupling)


def _beam(fields, frequency, voltage, coupling):
    """The beam's constants from flat per-point arrays (``fields``: the Wing and IPMC fields by
    name, each of the points' shape), the frequency [Hz] and the voltage [V]."""
    length, b, h = fields["length"], fields["width"], fields["thickness"]
    modulus, eta = fields["youngs_modulus"], fields["loss_factor"]
    omega = 2.0 * math.pi * frequency
    d = fields["strain_scale"] * seed_strain_transfer(omega)  # seed eq. 42 scaled
    c11 = modulus * (1.0 + 1j * eta)  # model.md sec. 1.3
    bending = c11 * b * h**3 / 12.0
    omega2 = omega * omega * fields["density"] * b * h * length**4 / bending
    static_slope = 6.0 * d * voltage * length / (h * h)  # M_v L / EI, M_v = d c11 b h v / 2
    if coupling:
        total = length + fields["clamp_length"]
        feedback = 3.0 * d * d * c11 * length / (fields["permittivity"] * total)
    else:
        feedback = np.zeros(np.shape(d), dtype=complex)
    return _Beam(
        length=length,
        omega=omega,
        bending=bending,
        storage_bending=modulus * b * h**3 / 12.0,
        omega2=omega2,
        static_slope=static_slope,
        feedback=feedback,
    )


def _take(beam: _Beam, index) -> _Beam:
    """The constants of the points ``index``."""
    return _Beam(**{name: getattr(beam, name)[index] for name in _Beam.__dataclass_fields__})


def _denominators(beam: _Beam, basis: RitzBasis, z_aero):
    """``den_k = kappa_k - Omega^2 m_k - Omega_a^2 a_k``, shape (points, shapes)."""
    omega_a2 = z_aero * beam.length**4 / beam.bending
    return (
        basis.stiffness
        - beam.omega2[:, None] * basis.structural_mass
        - omega_a2[:, None] * basis.air_mass
    )


def _linear_state(beam: _Beam, basis: RitzBasis, den, loads=None):
    """Modal coordinates ``z`` and the actuation ``m_act = M_act L / EI`` of the equations
    ``den_k z_k = m_act g_k + q_k`` with ``m_act = m_v + e Theta`` (rank-one electrical
    feedback, model.md sec. 1.4); ``loads`` are the dimensionless remainder loads ``q_k``."""
    g = basis.tip_slope
    t_theta = np.sum(g * g / den, axis=-1)
    theta_r = 0.0 if loads is None else np.sum(g * loads / den, axis=-1)
    m_act = (beam.static_slope + beam.feedback * theta_r) / (1.0 - beam.feedback * t_theta)
    forcing = m_act[:, None] * g
    if loads is not None:
        forcing = forcing + loads
    return forcing / den, m_act


# --------------------------------------------------------------------------------------------
# Results


@dataclass(frozen=True)
class AeroelasticResponse:
    """The coupled response at one frequency per point (flat arrays reshaped to :attr:`shape`).

    Complex amplitudes ``X`` mean ``Re[X e^{j 2 pi f t}]``.

    Attributes
    ----------
    frequency : numpy.ndarray
        Drive frequency [Hz].
    tip_deflection : numpy.ndarray
        ``W(L_f)`` [m], complex.
    tip_slope : numpy.ndarray
        ``W'(L_f)`` [rad], complex.
    actuation_moment : numpy.ndarray
        ``M_act`` [N m], complex: the voltage's uniform bending moment with the electrical
        feedback.
    coordinates : numpy.ndarray
        Dimensionless Ritz coordinates ``z_k``, shape ``shape + (basis.size,)``:
        ``w(y) = L_f sum_k psi_k(y/L_f) z_k``.
    power_actuator, power_structural, power_aerodynamic : numpy.ndarray
        Cycle means [W]: the work rate of the actuation moment on the beam, the material
        dissipation, and the aerodynamic input power (the work the beam does on the air).
    iterations : numpy.ndarray
        Harmonic-balance iterations of the point (0: linear part only).
    converged : numpy.ndarray
        Boolean: the relative change fell below the tolerance.
    change : numpy.ndarray
        Final relative change of the coordinates [-].
    status : numpy.ndarray
        Outcome of the balance per point (int8, :data:`ipmc.physics.aeroelastic_newton.STATUS`):
        0 converged, 1 no root of the amplitude equation below the table's cap, 2 Newton
        stalled from every root, 3 the attached iteration ran out of iterations.
    basis : RitzBasis
        The basis of :attr:`coordinates`.
    """

    frequency: np.ndarray
    tip_deflection: np.ndarray
    tip_slope: np.ndarray
    actuation_moment: np.ndarray
    coordinates: np.ndarray = field(repr=False)
    power_actuator: np.ndarray
    power_structural: np.ndarray
    power_aerodynamic: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray
    change: np.ndarray
    status: np.ndarray
    length: np.ndarray = field(repr=False)
    basis: RitzBasis = field(repr=False)

    @property
    def shape(self) -> tuple[int, ...]:
        """Broadcast shape of the points."""
        return np.shape(self.tip_deflection)

    def deflection(self, xi):
        """``w(xi L_f)`` [m], complex, at ``xi = y / L_f`` (last axis) in [0, 1]."""
        return self.length[..., None] * np.sum(
            self.basis.shape(xi) * self.coordinates[..., None, :], axis=-1
        )

    def slope(self, xi):
        """``dw/dy`` [rad], complex, at ``xi = y / L_f`` (last axis) in [0, 1]."""
        return np.sum(self.basis.slope(xi) * self.coordinates[..., None, :], axis=-1)

    @property
    def flapping_angle(self):
        """``atan(|W(L_f)| / L_f)`` [rad] (model.md sec. 1.10)."""
        return np.arctan(np.abs(self.tip_deflection) / self.length)


def energy_budget(beam: _Beam, basis: RitzBasis, z, m_act, generalized):
    """Cycle means ``(P_actuator, P_structural, P_aerodynamic)`` [W] of the Ritz state.

    ``generalized`` are the dimensionless aerodynamic generalized forces ``Q_k L / EI`` on the
    state (linear plus remainder). With ``den_k z_k = m_act g_k + q_k`` the three balance
    exactly (model.md sec. 3.8.5).
    """
    half_omega = 0.5 * beam.omega
    scale = beam.bending / beam.length  # EI / L [N m]
    theta = np.sum(basis.tip_slope * z, axis=-1)
    actuator = half_omega * np.imag(m_act * scale * np.conj(theta))
    loss = np.imag(beam.bending) / beam.length
    structural = half_omega * loss * np.sum(basis.stiffness * np.abs(z) ** 2, axis=-1)
    aerodynamic = -half_omega * np.imag(scale * np.sum(np.conj(z) * generalized, axis=-1))
    return actuator, structural, aerodynamic
