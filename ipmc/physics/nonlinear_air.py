"""The fast large-amplitude model in air: the elastica's backbone on the coupled linear beam.

``docs/model.md`` sec. 9.8. A single-mode (backbone) reduction [choice]: the wing in air is the
linear coupled beam of :mod:`ipmc.physics.aeroelastic` (the Ritz basis of
:mod:`ipmc.physics.ritz`, the attached-flow strip impedance ``Z`` as a complex added mass, the
electrical feedback), whose first mode's dynamic stiffness takes the amplitude dependence that
the in-vacuo elastica (:mod:`ipmc.physics.nonlinear`) measures on its backbone:

    den_1(a) = den_1 + lambda_1^4 [(beta(a) - 1) + j eta (zeta(a) - 1)] / (1 + j eta)
    beta(a)  = Omega_b(a)^2 / Omega_b(0)^2             the hardening of the first mode
    zeta(a)  = (kappa_b(a) / a) / (kappa_b(0) / 0)     the drive the quadrature needs, per a

with ``a = |W_1| / L_f`` the first harmonic of the tip deflection, ``Omega_b(a)`` and
``kappa_b(a)`` the backbone frequency and drive of :func:`ipmc.physics.nonlinear.response_table`
(ratios to its first amplitude, ``1e-3``, where the elastica is linear to ``1e-6``). The air
enters linearly, as in the coupled model's linear part: in attached flow the first harmonic of
the strip normal force is ``Z W``, linear in the motion; the describing function of the
aerodynamic remainder (:mod:`ipmc.physics.aeroelastic_balance`) is not carried [choice].

Operating point: the phase resonance of the coupled first mode at its amplitude (as the linear
coupled model's, model.md sec. 3.8.4, with the first mode's stiffness ``lambda_1^4
beta(a)``): ``omega^2 (m' + Re Z(omega) / omega^2) = m' (2 pi f_1)^2 beta(a)``; in vacuo this
is the elastica's backbone. The amplitude is the batched fixed point ``a = |W_1(a)| / L_f``,
each point stopping where its relative change falls below the tolerance (a point's result
depends on itself alone). The reported tip deflection is half the peak-to-peak ``z_tip``: the
first harmonic times the backbone's ratio of the two (the third harmonic enters), and the
flapping angle is ``atan(|W| / L_f)`` (model.md sec. 1.10).

Limits: at small amplitude (``beta, zeta -> 1``) the model is the coupled model's linear
part; as the air density vanishes it is the elastica at its phase resonance (its backbone).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ipmc.physics import checks as _checks
from ipmc.physics.aero import _NUMERIC_FIELDS, AeroParams, _replace_unchecked
from ipmc.physics.aeroelastic_model import _beam, _denominators, _impedance, _linear_state
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.modes import DEFAULT_N_MODES
from ipmc.physics.nonlinear import AMPLITUDES, MAX_LOSS_FACTORS, response_table
from ipmc.physics.ritz import ritz_basis
from ipmc.physics.structure import natural_frequencies, wing_mass
from ipmc.physics.units import STANDARD_GRAVITY
from ipmc.physics.wing import _cycle_means

__all__ = [
    "Backbone",
    "LargeAmplitudeResponse",
    "air_resonance",
    "duffing_backbone",
    "elastica_backbone",
    "large_amplitude_performance",
]

_WING_FIELDS = ("length", "clamp_length", "width", "thickness")
_MATERIAL_FIELDS = ("density", "youngs_modulus", "loss_factor", "strain_scale", "permittivity")


@dataclass(frozen=True)
class Backbone:
    """Amplitude dependence of the first mode (module docstring), on increasing amplitudes.

    Attributes
    ----------
    amplitudes : numpy.ndarray
        ``a = |W_1| / L_f`` [-], increasing, the first the linear limit.
    stiffness_ratio : numpy.ndarray
        ``beta(a)`` [-], 1 at the first amplitude.
    damping_ratio : numpy.ndarray
        ``zeta(a)`` [-], 1 at the first amplitude.
    deflection_ratio : numpy.ndarray
        Half the peak-to-peak tip deflection over its first harmonic [-].
    """

    amplitudes: np.ndarray
    stiffness_ratio: np.ndarray
    damping_ratio: np.ndarray
    deflection_ratio: np.ndarray

    def at(self, a):
        """``(beta, zeta, deflection ratio)`` at amplitudes ``a``: interpolated linearly in
        ``a^2`` (the ratios are even in the amplitude), 1 below the first amplitude."""
        x = np.asarray(a, dtype=float) ** 2
        grid = self.amplitudes**2
        return tuple(
            np.interp(x, grid, values, left=1.0)
            for values in (self.stiffness_ratio, self.damping_ratio, self.deflection_ratio)
        )

    @property
    def largest(self) -> float:
        """The largest tabulated amplitude [-]: beyond it the point is out of range."""
        return float(self.amplitudes[-1])


def elastica_backbone(loss_factor: float) -> Backbone:
    """The backbone of the elastica's table for one loss factor ``eta`` [-] in [1e-4, 0.5]."""
    table = response_table(float(loss_factor))
    c = table.detunings.size // 2
    a = table.amplitudes
    omega, drive = table.omega[:, c], table.drive[:, c]
    return Backbone(
        amplitudes=a,
        stiffness_ratio=(omega / omega[0]) ** 2,
        damping_ratio=(drive / a) / (drive[0] / a[0]),
        deflection_ratio=table.tip_deflection[:, c] / a,
    )


def duffing_backbone(cubic: float, largest: float = float(AMPLITUDES[-1])) -> Backbone:
    """A Duffing oscillator's backbone ``beta = 1 + (3/4) c a^2`` (``c`` = ``cubic`` [-],
    the cubic stiffness over the linear one per ``L_f^2``), constant damping and a pure first
    harmonic: the closed-form reference of the reduction (tests)."""
    cubic = float(_checks.check_finite("cubic", cubic, ""))
    a = np.linspace(0.0, float(largest), 4001)
    a[0] = 1e-3 * a[1]
    one = np.ones_like(a)
    return Backbone(a, 1.0 + 0.75 * cubic * a * a, one, one)


@dataclass(frozen=True)
class LargeAmplitudeResponse:
    """The in-air large-amplitude resonance per point (arrays of the broadcast shape).

    Attributes
    ----------
    frequency : numpy.ndarray
        Operating frequency [Hz]: the coupled first mode's phase resonance at its amplitude.
    tip_deflection : numpy.ndarray
        Half the peak-to-peak tip deflection ``|W|`` [m].
    flapping_angle : numpy.ndarray
        ``atan(|W| / L_f)`` [rad].
    first_harmonic : numpy.ndarray
        ``|W_1|`` [m], the tip deflection's first harmonic.
    stiffness_ratio, damping_ratio : numpy.ndarray
        ``beta(a)``, ``zeta(a)`` at the solution [-].
    in_range : numpy.ndarray
        False where the amplitude exceeds the backbone's table (outputs NaN).
    converged : numpy.ndarray
        The fixed point's relative change fell below the tolerance (outputs NaN otherwise).
    iterations : numpy.ndarray
        Fixed-point iterations of the point.
    change : numpy.ndarray
        The last relative change of the amplitude [-].
    """

    frequency: np.ndarray
    tip_deflection: np.ndarray
    flapping_angle: np.ndarray
    first_harmonic: np.ndarray
    stiffness_ratio: np.ndarray
    damping_ratio: np.ndarray
    in_range: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    change: np.ndarray = field(repr=False)


def _flat(value, shape):
    return np.ascontiguousarray(np.broadcast_to(value, shape), dtype=float).reshape(-1)


def _phase_resonance(f, f_1, beta, mass, speed, chord, aspect, pitch, aero, rtol, iterations):
    """Fixed point of ``omega^2 (m' + Re Z / omega^2) = m' (2 pi f_1)^2 beta`` from ``f``
    (flat arrays; each point stops where it converged). Returns ``(f, found)``."""
    stiffness = (2.0 * math.pi * f_1) ** 2 * mass * beta
    found = np.zeros(f.shape, dtype=bool)
    positive = np.ones(f.shape, dtype=bool)
    for _ in range(iterations):
        todo = np.flatnonzero(~found & positive)
        if todo.size == 0:
            break
        ft = f[todo]
        z, _ = _impedance(ft, speed[todo], chord[todo], aspect[todo], pitch[todo], _sub(aero, todo))
        omega = 2.0 * math.pi * ft
        effective = mass[todo] + np.real(z) / (omega * omega)
        ok = effective > 0.0
        new = np.sqrt(stiffness[todo] / np.where(ok, effective, 1.0)) / (2.0 * math.pi)
        positive[todo] = ok
        found[todo] = ok & (np.abs(new - ft) <= rtol * ft)
        f[todo] = np.where(ok, new, ft)
    return f, found & positive


def _sub(aero, index):
    """``aero`` with its per-point fields (flat) restricted to ``index``."""
    arrays = {n: getattr(aero, n)[index] for n in _NUMERIC_FIELDS if np.ndim(getattr(aero, n))}
    return _replace_unchecked(aero, arrays) if arrays else aero


def _tip(fields, points, f, v, beta, zeta, basis, aero, coupling):
    """First harmonic ``|W_1| / L_f`` of the points ``points`` at frequencies ``f``."""
    sub = {name: value[points] for name, value in fields.items()}
    beam = _beam(sub, f, v[points], coupling)
    chord, length = sub["width"], sub["length"]
    z_aero, _ = _impedance(
        f, sub["speed"], chord, 2.0 * length / chord, sub["pitch"], _sub(aero, points)
    )
    den = _denominators(beam, basis, z_aero)
    first = 1 if basis.residual else 0
    eta = sub["loss_factor"]
    lam4 = basis.stiffness[first]
    den[:, first] += lam4 * ((beta - 1.0) + 1j * eta * (zeta - 1.0)) / (1.0 + 1j * eta)
    z, _ = _linear_state(beam, basis, den)
    return np.abs(np.sum(basis.tip_value * z, axis=-1))


def air_resonance(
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
    backbone: Backbone | None = None,
    tolerance: float = 1e-10,
    max_iterations: int = 60,
) -> LargeAmplitudeResponse:
    """The in-air large-amplitude first-mode resonance at a voltage (module docstring).

    Parameters
    ----------
    wing, material : Wing, IPMC
        Model inputs (array fields broadcast).
    speed : array_like
        Flight speed [m/s], > 0.
    pitch : array_like
        Pitch of the wing (no torsion) [rad], finite.
    voltage : array_like
        Voltage amplitude [V], finite.
    aero : AeroParams
        Aerodynamic parameters (array fields broadcast).
    n_modes, static_correction, coupling
        The coupled linear beam's Ritz basis and electrical feedback (as
        :func:`ipmc.physics.aeroelastic.coupled_response`).
    backbone : Backbone, optional
        The first mode's amplitude dependence; default the elastica's of each point's loss
        factor (:func:`elastica_backbone`, at most ``MAX_LOSS_FACTORS`` distinct values).
    tolerance : float
        Relative change of the amplitude at which a point has converged, in [1e-14, 1e-3].
    max_iterations : int
        Fixed-point iterations a point may take, >= 1.
    """
    if not isinstance(wing, Wing):
        raise TypeError(f"wing must be an ipmc.physics.geometry.Wing, got {type(wing).__name__}")
    if not isinstance(material, IPMC):
        raise TypeError(f"material must be an ipmc.physics.material.IPMC, got {type(material)}")
    if not isinstance(aero, AeroParams):
        raise TypeError(f"aero must be an ipmc.physics.aero.AeroParams, got {aero!r}")
    if backbone is not None and not isinstance(backbone, Backbone):
        raise TypeError(f"backbone must be a nonlinear_air.Backbone, got {backbone!r}")
    speed = _checks.check_positive("speed", speed, "m/s")
    pitch = _checks.check_finite("pitch", pitch, "rad")
    voltage = _checks.check_finite("voltage", voltage, "V")
    tolerance = float(_checks.check_in_range("tolerance", tolerance, 1e-14, 1e-3))
    max_iterations = _checks.check_int_at_least("max_iterations", max_iterations, 1)
    n_modes = _checks.check_int_at_least("n_modes", n_modes, 1)
    shape = _checks.check_broadcastable(
        {
            "wing": wing.shape,
            "material": material.shape,
            "speed": speed.shape,
            "pitch": pitch.shape,
            "voltage": voltage.shape,
            "aero": aero.shape,
        }
    )
    fields = {name: _flat(getattr(wing, name), shape) for name in _WING_FIELDS}
    fields.update({name: _flat(getattr(material, name), shape) for name in _MATERIAL_FIELDS})
    fields["speed"], fields["pitch"] = _flat(speed, shape), _flat(pitch, shape)
    v = _flat(voltage, shape)
    aero_flat = {
        n: _flat(getattr(aero, n), shape) for n in _NUMERIC_FIELDS if np.ndim(getattr(aero, n))
    }
    point_aero = _replace_unchecked(aero, aero_flat) if aero_flat else aero
    f_1 = _flat(natural_frequencies(wing, material, 1)[..., 0], shape)
    eta = fields["loss_factor"]
    values = np.unique(eta)
    if backbone is None and values.size > MAX_LOSS_FACTORS:
        raise ValueError(
            f"IPMC.loss_factor: the fast model tabulates each distinct value, at most "
            f"{MAX_LOSS_FACTORS} per call; got {values.size} distinct values"
        )
    backbones = {float(x): backbone or elastica_backbone(float(x)) for x in values}
    group = np.searchsorted(values, eta)
    largest = np.array([backbones[float(x)].largest for x in values])[group]
    basis = ritz_basis(n_modes, bool(static_correction))
    n = eta.size
    mass = fields["density"] * fields["width"] * fields["thickness"]
    chord, aspect = fields["width"], 2.0 * fields["length"] / fields["width"]

    def ratios(a, points):
        out = [np.empty(points.size) for _ in range(3)]
        for k, x in enumerate(values):
            sel = group[points] == k
            if sel.any():
                for arr, r in zip(out, backbones[float(x)].at(a[sel]), strict=True):
                    arr[sel] = r
        return out

    def step(a, f, points):
        """One map ``a -> |W_1(a)| / L_f`` of ``points`` (their frequencies updated)."""
        beta, zeta, _ = ratios(a, points)
        f_new, found = _phase_resonance(
            f.copy(), f_1[points], beta, mass[points], fields["speed"][points], chord[points],
            aspect[points], fields["pitch"][points], _sub(point_aero, points), 1e-13, 100,
        )  # fmt: skip
        tip = _tip({**fields}, points, f_new, v, beta, zeta, basis, _sub(point_aero, points),
                   bool(coupling))  # fmt: skip
        return tip, f_new, found

    everyone = np.arange(n)
    a = np.zeros(n)
    f = f_1.copy()
    a, f, found = step(np.zeros(n), f, everyone)  # the linear coupled model (beta = zeta = 1)
    converged = np.zeros(n, dtype=bool)
    in_range = np.ones(n, dtype=bool)
    change = np.full(n, np.inf)
    iterations = np.zeros(n, dtype=np.int64)
    active = found & (a <= largest)
    in_range &= a <= largest
    for _ in range(max_iterations):
        points = np.flatnonzero(active)
        if points.size == 0:
            break
        new, f_new, ok = step(a[points], f[points], points)
        rel = np.abs(new - a[points]) / a[points]
        iterations[points] += 1
        change[points] = rel
        a[points], f[points] = new, f_new
        found[points] = ok
        out = new > largest[points]
        in_range[points[out]] = False
        done = (rel <= tolerance) | out | ~ok
        converged[points] = (rel <= tolerance) & ok & ~out
        active[points[done]] = False
    good = converged & in_range & found
    beta, zeta, ratio = ratios(a, everyone)
    length = fields["length"]
    tip = np.where(good, a * ratio * length, np.nan)
    nan = np.where(good, 1.0, np.nan)

    def out(x):
        return np.asarray(x).reshape(shape)

    return LargeAmplitudeResponse(
        frequency=out(f * nan),
        tip_deflection=out(tip),
        flapping_angle=out(np.arctan(tip / length)),
        first_harmonic=out(a * length * nan),
        stiffness_ratio=out(beta * nan),
        damping_ratio=out(zeta * nan),
        in_range=out(in_range),
        converged=out(converged & found),
        iterations=out(iterations),
        change=out(change),
    )


def large_amplitude_performance(
    wing: Wing,
    material: IPMC,
    *,
    pitch,
    speed,
    voltage=1.0,
    aero: AeroParams = AeroParams(),  # noqa: B008 -- frozen, immutable default
    n_phase: int = 180,
    n_modes: int = DEFAULT_N_MODES,
) -> dict[str, np.ndarray]:
    """Cycle means of the wing on its in-air large-amplitude motion (section75 kinematics).

    The motion of :func:`air_resonance` (its frequency and flapping angle) drives the seed's
    representative-section strip theory exactly as :func:`ipmc.physics.wing.performance` does
    with ``method="section75"`` (rigid flapping at the flapping angle, the 3/4-span section).
    Returns a dict: ``frequency``, ``tip_deflection``, ``flapping_angle``, ``lift``,
    ``thrust``, ``power``, ``attached_fraction``, ``wing_mass``, ``net_lift_pair`` (SI, per
    wing but the pair's net lift), ``converged`` (bool: in range and converged) and
    ``iterations``; NaN outputs where not converged.
    """
    motion = air_resonance(
        wing, material, speed=speed, pitch=pitch, voltage=voltage, aero=aero, n_modes=n_modes
    )
    shape = motion.frequency.shape
    n_phase = _checks.check_int_at_least("n_phase", n_phase, 16)
    ok = motion.converged & motion.in_range
    length = np.broadcast_to(wing.length, shape)
    response = {
        "flat": {
            "frequency": np.where(ok, motion.frequency, 1.0).reshape(-1),
            "length": np.ascontiguousarray(length, dtype=float).reshape(-1),
            "chord": _flat(wing.width, shape),
            "tip_deflection": np.where(ok, motion.tip_deflection, 0.0).reshape(-1),
        }
    }
    pitch_b = np.broadcast_to(pitch, shape)
    speed_b = np.broadcast_to(speed, shape)
    lift, thrust, power, attached = _cycle_means(
        response, shape, shape, pitch_b, speed_b, np.ones(shape), aero, "section75", n_phase, 0
    )
    nan = np.where(ok, 1.0, np.nan)
    mass = np.broadcast_to(wing_mass(wing, material), shape)
    return {
        "frequency": motion.frequency,
        "tip_deflection": motion.tip_deflection,
        "flapping_angle": motion.flapping_angle,
        "lift": lift * nan,
        "thrust": thrust * nan,
        "power": power * nan,
        "attached_fraction": attached * nan,
        "wing_mass": mass.copy(),
        "net_lift_pair": 2.0 * (lift - mass * STANDARD_GRAVITY) * nan,
        "converged": ok,
        "iterations": motion.iterations,
    }
