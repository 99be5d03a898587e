"""Unsteady vortex-lattice (UVLM) evaluation of one flapping IPMC wing pair (PteraSoftware).

The higher-fidelity counterpart of :func:`ipmc.physics.wing.performance`: the same wing (flat
rectangular plate, chord = width ``b``, span = free length ``L_f``), flapping at the operating
point of :func:`ipmc.physics.structure.operating_point`, solved with PteraSoftware's
``UnsteadyRingVortexLatticeMethodSolver`` (prescribed wake) instead of DeLaurier's strip
theory (``docs/model.md`` secs 2-3), on a symmetric pair of wings
(:func:`ipmc.physics.uvlm_lattice.flapping_pair`).

Kinematics (``kinematics``):

- ``"rigid"``: rotation about the root hinge (the chord-wise x axis through the root leading
  edge), ``Gamma(t) = Gamma_max cos(wt)`` with ``Gamma_max`` the operating flapping angle,
  the kinematics of the seed's ``section75`` integration;
- ``"elastic"``: the beam's first-mode deflection ``w(y, t) = Re[W(y) e^{jwt}]`` (the
  operating point's complex shape, :meth:`ipmc.physics.structure.FrequencyResponse.deflection`)
  given at the spanwise cross-section stations as their heave, the kinematics of the
  ``strip`` integration.

Loads and sign conventions are those of :func:`ipmc.physics.wing.performance`: per wing, lift up
and thrust forward [N] (perpendicular and anti-parallel to the free stream), input power [W]
positive when the wing works on the air, cycle means over the last full cycle of the run.

Like for like. The UVLM is inviscid with full leading-edge suction; the strip model adds
laminar skin friction and a suction efficiency of 0.98. The results here are the inviscid
UVLM loads plus the strip model's own friction drag ``(Cd)_f (rho Vx^2/2) c dy`` (same formula
and coefficient, :func:`ipmc.physics.aero.skin_friction_coefficient`, resolved into lift and
thrust as the strip kernel does for this no-torsion wing; it does no work, so the power has no
friction part), with the inviscid parts returned separately. The strip model's inviscid
counterpart at the same point is :func:`strip_inviscid` (``performance`` with ``friction=0``
and ``suction_efficiency=1``; its stall model stays on, so where the strip flow separates the
two differ by more than fidelity).

Discretisation, time-step extrapolation, lazy import, numba cache and threads: see
:mod:`ipmc.physics.uvlm_lattice` (the PteraSoftware side). One call is one design point
(scalars only): a study maps it over points in separate jobs, each pinned to its threads.

Typical use::

    from ipmc.physics import uvlm
    r = uvlm.uvlm_performance(wing, material, pitch=0.113, speed=3.0, kinematics="elastic")
    strip = uvlm.strip_inviscid(wing, material, pitch=0.113, speed=3.0, kinematics="elastic")
    r.lift_inviscid / strip.lift, r.thrust_inviscid, r.lift_harmonic
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from ipmc.physics import checks as _checks
from ipmc.physics import structure
from ipmc.physics.aero import AeroParams, skin_friction_coefficient
from ipmc.physics.aeroelastic import COUPLINGS, coupled_operating_point
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.units import STANDARD_GRAVITY
from ipmc.physics.uvlm_lattice import (
    DEFAULTS,
    PairLoads,
    _check_discretisation,
    _check_flight,
    _check_scalar,
    _check_threads,
    flapping_pair,
    span_stations,
)
from ipmc.physics.wing import performance

__all__ = [
    "DEFAULTS",
    "KINEMATICS",
    "PairLoads",
    "UVLMPerformance",
    "flapping_pair",
    "span_stations",
    "strip_inviscid",
    "uvlm_performance",
]

KINEMATICS = ("rigid", "elastic")

_N_PHASE = 180  # phases of the friction's cos(Gamma) weight, as ipmc.physics.wing's default
_N_STRIPS = 20  # Gauss-Legendre strips of the elastic cos(Gamma) weight, as wing's default


@dataclass(frozen=True)
class UVLMPerformance:
    """UVLM cycle means of one wing at its operating point, with the strip model's friction.

    ``lift = lift_inviscid + lift_friction`` and ``thrust = thrust_inviscid + thrust_friction``;
    the friction does no work (``power = power_inviscid``). Signs and units as
    :class:`ipmc.physics.wing.Performance`.

    Attributes
    ----------
    frequency : float
        Flapping (operating) frequency [Hz].
    flapping_angle : float
        ``atan(|W(L_f)| / L_f)`` at the voltage [rad] (the rigid kinematics' ``Gamma_max``).
    tip_deflection : float
        ``|W(L_f)|`` at the voltage [m].
    lift, thrust, power : float
        Totals per wing [N, N, W].
    lift_inviscid, thrust_inviscid, power_inviscid : float
        The UVLM's own (inviscid, full-suction) parts [N, N, W].
    lift_friction, thrust_friction : float
        The strip model's laminar friction drag resolved into lift and thrust [N].
    lift_harmonic : complex
        First harmonic of the lift [N] (``lift(t) ~ lift + Re[lift_harmonic e^{jwt}]``, time
        origin of the structure's complex amplitudes); the friction adds none.
    efficiency : float
        ``thrust * speed / power`` where both are positive, else NaN.
    wing_mass : float
        ``rho b h L_t`` [kg].
    net_lift_pair : float
        ``2 (lift - m g)`` [N].
    kinematics : str
        ``"rigid"`` or ``"elastic"``.
    settings : dict
        ``n_chordwise``, ``n_spanwise``, ``steps_per_cycle``, ``n_cycles``, ``wake_chords``.
    run_time : float
        Wall time of the call [s].
    timings : dict
        Split of the UVLM's wall time (:attr:`PairLoads.timings`).
    """

    frequency: float
    flapping_angle: float
    tip_deflection: float
    lift: float
    thrust: float
    power: float
    lift_inviscid: float
    thrust_inviscid: float
    power_inviscid: float
    lift_friction: float
    thrust_friction: float
    lift_harmonic: complex
    efficiency: float
    wing_mass: float
    net_lift_pair: float
    kinematics: str
    settings: dict
    run_time: float
    timings: dict

    @property
    def lift_amplitude(self) -> float:
        """Amplitude of the first lift harmonic [N]."""
        return abs(self.lift_harmonic)

    @property
    def lift_phase(self) -> float:
        """Phase of the first lift harmonic [rad], in (-pi, pi]."""
        return math.atan2(self.lift_harmonic.imag, self.lift_harmonic.real)


# --------------------------------------------------------------------------------------------
# Validation


def _check_aero(aero):
    if not isinstance(aero, AeroParams):
        raise TypeError(f"aero must be an ipmc.physics.aero.AeroParams, got {type(aero).__name__}")
    if aero.shape != ():
        raise ValueError(
            f"aero must have scalar fields (one UVLM run per call), got fields of shape "
            f"{aero.shape}"
        )
    if aero.zero_lift_angle != 0.0:
        raise ValueError(
            f"aero.zero_lift_angle must be 0 for the flat-plate UVLM, got "
            f"{aero.zero_lift_angle!r} rad"
        )


def _check_model(wing, material):
    if not isinstance(wing, Wing):
        raise TypeError(f"wing must be an ipmc.physics.geometry.Wing, got {type(wing).__name__}")
    if not isinstance(material, IPMC):
        raise TypeError(
            f"material must be an ipmc.physics.material.IPMC, got {type(material).__name__}"
        )
    for name, shape in (("wing", wing.shape), ("material", material.shape)):
        if shape != ():
            raise ValueError(
                f"{name} must have scalar fields (one UVLM run per call), got shape {shape}"
            )


def _friction_parts(speed, chord, length, pitch, aero, cos_gamma):
    """The strip model's friction drag of the no-torsion wing resolved into (lift, thrust) [N].

    ``dDf = (Cd)_f (rho Vx^2/2) c dy`` with ``Vx = U cos(theta)`` (docs/model.md sec. 2) acts
    along the chord, against the flight: ``dT = -dDf cos(theta)``, ``dL = -dDf sin(theta)``
    weighted by the span and cycle mean of ``cos(Gamma)`` (seed eq. 37), as in
    :mod:`ipmc.physics.wing`.
    """
    cdf = float(skin_friction_coefficient(speed, chord, aero))
    vx = speed * math.cos(pitch)
    drag = cdf * 0.5 * aero.air_density * vx * vx * chord * length
    return -drag * math.sin(pitch) * cos_gamma, -drag * math.cos(pitch)


def _mean_cos_gamma(slope_of, length, kinematics, gamma_max):
    """Span and cycle mean of ``cos(Gamma)``: rigid ``Gamma = Gamma_max cos(wt)``; elastic
    ``Gamma = atan(dw/dy)`` on the strip model's default Gauss-Legendre strips and phases
    (``slope_of(y)``: the complex ``dw/dy`` at the voltage)."""
    phase = np.arange(_N_PHASE) * (2.0 * math.pi / _N_PHASE)
    if kinematics == "rigid":
        return float(np.mean(np.cos(gamma_max * np.cos(phase))))
    nodes, weights = np.polynomial.legendre.leggauss(_N_STRIPS)
    slope = slope_of(0.5 * (1.0 + nodes) * length)  # (strips,)
    dw = (slope[:, None] * np.exp(1j * phase)).real
    return float(np.sum(0.5 * weights * np.mean(1.0 / np.sqrt(1.0 + dw * dw), axis=-1)))


def uvlm_performance(
    wing,
    material,
    *,
    pitch,
    speed,
    voltage=1.0,
    kinematics="rigid",
    aero: AeroParams = AeroParams(),  # noqa: B008 -- frozen, immutable default
    n_chordwise=DEFAULTS["n_chordwise"],
    n_spanwise=DEFAULTS["n_spanwise"],
    steps_per_cycle=DEFAULTS["steps_per_cycle"],
    n_cycles=DEFAULTS["n_cycles"],
    wake_chords=DEFAULTS["wake_chords"],
    time_extrapolation=DEFAULTS["time_extrapolation"],
    n_modes=structure.DEFAULT_N_MODES,
    threads=1,
    coupling="aeroelastic",
    motion=None,
) -> UVLMPerformance:
    """UVLM cycle means of one IPMC wing of a flapping pair at its operating point.

    The UVLM counterpart of :func:`ipmc.physics.wing.performance` for one design point (scalars
    only). ``kinematics="rigid"`` is ``method="section75"``, ``"elastic"`` ``method="strip"``.

    Parameters
    ----------
    wing : ipmc.physics.geometry.Wing
        Wing geometry (scalar fields): span = free length, chord = width [m].
    material : ipmc.physics.material.IPMC
        IPMC material (scalar fields).
    pitch : float
        Pitch angle of the flapping axis and chord ``theta_a`` [rad], in [-45, 45] deg.
    speed : float
        Flight speed ``U`` [m/s], > 0.
    voltage : float
        Drive voltage amplitude [V], finite; 0 gives the steady wing.
    kinematics : {"rigid", "elastic"}
        Rotation about the root hinge at the flapping angle, or the beam's deflection shape.
    aero : ipmc.physics.aero.AeroParams
        Scalar fields; the UVLM uses ``air_density``, the friction uses ``friction`` and
        ``kinematic_viscosity``; ``zero_lift_angle`` must be 0 (flat plate); the suction,
        stall and moment parameters of the strip model do not apply (full suction, no stall).
    n_chordwise, n_spanwise, steps_per_cycle, n_cycles, wake_chords, time_extrapolation, threads
        Discretisation and threads, as :func:`ipmc.physics.uvlm_lattice.flapping_pair`
        (defaults :data:`DEFAULTS`).
    n_modes : int
        Assumed modes of the structure, >= 1.
    coupling : {"aeroelastic", "none"}
        The motion: the strip model's coupled motion in air at this point (default, with
        ``aero``; model.md sec. 3.8), or the in-vacuo operating point (the seed's).
    motion : (float, float), optional
        ``(frequency [Hz], tip deflection amplitude [m])`` of another structural model (the
        fast large-amplitude one, :mod:`ipmc.physics.nonlinear_air`) replacing the beam's
        (``coupling`` then unused). Rigid kinematics only (no deflection shape).

    Returns
    -------
    UVLMPerformance
    """
    start = time.perf_counter()
    _check_model(wing, material)
    pitch, speed = _check_flight(pitch, speed)
    voltage = _check_scalar("voltage", voltage, _checks.check_finite, "V")
    _check_choices(kinematics, coupling, aero)
    n_modes, threads = _checks.check_int_at_least("n_modes", n_modes, 1), _check_threads(threads)
    grid = (n_chordwise, n_spanwise, steps_per_cycle, n_cycles, wake_chords, time_extrapolation)
    settings = _check_discretisation(*grid)
    length, chord = float(wing.length), float(wing.width)
    frequency, tip, deflection, slope = (
        _motion(wing, material, pitch, speed, voltage, aero, n_modes, coupling)
        if motion is None
        else (*_check_motion(motion, kinematics), None, None)  # rigid: the rotation alone
    )
    gamma_max = math.atan(tip / length)
    loads = flapping_pair(
        chord=chord,
        span=length,
        frequency=frequency,
        pitch=pitch,
        speed=speed,
        air_density=aero.air_density,
        threads=threads,
        **settings,
        **_lattice_motion(kinematics, gamma_max, deflection, voltage),
    )
    cos_gamma = _mean_cos_gamma(slope, length, kinematics, gamma_max)
    lift_f, thrust_f = _friction_parts(speed, chord, length, pitch, aero, cos_gamma)
    return _assemble(
        loads,
        friction=(lift_f, thrust_f),
        speed=speed,
        frequency=frequency,
        gamma_max=gamma_max,
        tip=tip,
        mass=float(structure.wing_mass(wing, material)),
        kinematics=kinematics,
        settings=settings,
        start=start,
    )


def _lattice_motion(kinematics, gamma_max, deflection, voltage) -> dict:
    """The motion keywords of :func:`flapping_pair`: the rotation amplitude (rigid) or the
    deflection shape (elastic, none for the steady wing)."""
    if kinematics == "rigid":
        return {"rotation_amplitude": gamma_max}
    return {"deflection": deflection} if voltage != 0.0 else {}


def _check_motion(motion, kinematics) -> tuple[float, float]:
    """``motion`` as (frequency, tip deflection): two finite values, the frequency > 0 and the
    tip >= 0, with rigid kinematics (ValueError naming what is wrong)."""
    if kinematics != "rigid":
        raise ValueError(f"motion: given with kinematics {kinematics!r}; allowed: 'rigid' only")
    try:
        frequency, tip = (float(v) for v in motion)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"motion: {motion!r}; allowed: (frequency [Hz], tip [m])") from exc
    frequency = _check_scalar("motion frequency", frequency, _checks.check_positive, "Hz")
    if not (math.isfinite(tip) and tip >= 0.0):
        raise ValueError(f"motion tip deflection: {tip!r} m; allowed: finite and >= 0")
    return frequency, tip


def _check_choices(kinematics, coupling, aero):
    _checks.check_choice("kinematics", kinematics, set(KINEMATICS))
    _checks.check_choice("coupling", coupling, set(COUPLINGS))
    _check_aero(aero)


def _motion(wing, material, pitch, speed, voltage, aero, n_modes, coupling):
    """Frequency [Hz], tip deflection amplitude [m] and the complex ``w(y)``, ``dw/dy`` (as
    functions of ``y`` [m]) of the motion the UVLM is given, at the voltage."""
    if coupling == "none":
        op = structure.operating_point(wing, material, voltage=1.0, n_modes=n_modes)
        return (
            float(op.frequency),
            abs(voltage) * float(op.tip_deflection),
            lambda y: voltage * op.response.deflection(y),
            lambda y: voltage * op.response.slope(y),
        )
    response, found = coupled_operating_point(
        wing, material, speed=speed, pitch=pitch, voltage=voltage, aero=aero, n_modes=n_modes
    )
    if not (bool(found) and bool(response.converged)):
        raise ValueError(
            "the coupled motion of this point did not converge (resonance found: "
            f"{bool(found)}, relative change {float(response.change):.3g}); the UVLM needs a "
            "motion: use coupling='none' or another operating point"
        )
    length = float(wing.length)
    return (
        float(response.frequency),
        float(np.abs(response.tip_deflection)),
        lambda y: response.deflection(np.asarray(y) / length),
        lambda y: response.slope(np.asarray(y) / length),
    )


def _assemble(
    loads, *, friction, speed, frequency, gamma_max, tip, mass, kinematics, settings, start
):
    """The :class:`UVLMPerformance` of the inviscid ``loads`` and the strip model's friction."""
    lift, thrust = loads.lift + friction[0], loads.thrust + friction[1]
    efficiency = thrust * speed / loads.power if thrust > 0 and loads.power > 0 else math.nan
    return UVLMPerformance(
        frequency=frequency,
        flapping_angle=gamma_max,
        tip_deflection=tip,
        lift=lift,
        thrust=thrust,
        power=loads.power,
        lift_inviscid=loads.lift,
        thrust_inviscid=loads.thrust,
        power_inviscid=loads.power,
        lift_friction=friction[0],
        thrust_friction=friction[1],
        lift_harmonic=loads.lift_harmonic,
        efficiency=efficiency,
        wing_mass=mass,
        net_lift_pair=2.0 * (lift - mass * STANDARD_GRAVITY),
        kinematics=kinematics,
        settings=settings,
        run_time=time.perf_counter() - start,
        timings=loads.timings,
    )


def strip_inviscid(
    wing,
    material,
    *,
    pitch,
    speed,
    voltage=1.0,
    kinematics="rigid",
    aero: AeroParams = AeroParams(),  # noqa: B008 -- frozen, immutable default
    **options,
):
    """The strip model's inviscid counterpart of :func:`uvlm_performance` at the same point.

    :func:`ipmc.physics.wing.performance` with ``friction=0`` and ``suction_efficiency=1``
    (``method="section75"`` for ``"rigid"``, ``"strip"`` for ``"elastic"``); compare it with
    the ``*_inviscid`` fields. The strip model's stall switch stays as ``aero`` sets it (set
    ``stall_angle_max=inf`` for the attached-flow theory). ``options`` go to ``performance``
    (``n_phase``, ``n_strips``, ``n_modes``); inputs broadcast as there.
    """
    _checks.check_choice("kinematics", kinematics, set(KINEMATICS))
    if not isinstance(aero, AeroParams):
        raise TypeError(f"aero must be an ipmc.physics.aero.AeroParams, got {type(aero).__name__}")
    inviscid = dataclasses.replace(aero, friction=0.0, suction_efficiency=1.0)
    return performance(
        wing,
        material,
        pitch=pitch,
        speed=speed,
        voltage=voltage,
        method="section75" if kinematics == "rigid" else "strip",
        aero=inviscid,
        **options,
    )
