"""The large-amplitude reference: the IPMC wing as a clamped-free Cosserat rod (PyElastica).

``docs/model.md`` sec. 9.2. One call is one wing at one drive (scalars only): the rod is
the reference the fast model (:mod:`ipmc.physics.nonlinear`) and the linear model
(:mod:`ipmc.physics.structure`) are checked against, never a study's solver. PyElastica (the
Gazzola lab's Cosserat-rod library, numba-compiled) is imported lazily, on the first run.

The rod [lit: Gazzola et al. 2018, R. Soc. open sci. 5:171628; choices marked]:

- Straight along the lab ``x`` axis, normal ``d1 = z`` (the thickness direction, the flapping
  direction), ``d2 = d3 x d1 = -y`` (the chord), ``d3 = x``. Planar bending in the ``x``-``z``
  plane is rotation about ``d2``, curvature ``kappa_2``, stiffness ``B_22 = Y b h^3 / 12``.
- Rectangular section: area ``b h``, mass per length ``rho b h``, rotary inertia per length
  ``rho b h^3 / 12`` about ``d2``. PyElastica's factory assumes a circular section; every
  sectional array is overwritten before the rod is finalised.
- Clamp and tip [choice, second order]: the clamp is the centre of element 0 (PyElastica's
  ``OneEndFixedBC`` holds node 0 and element 0's directors), the tip the centre of the last
  element, so ``n`` elements of length ``L_f / (n - 1)`` and the curvature lumped at the
  interior nodes form a midpoint rule over ``[0, L_f]`` (the usual clamp-at-node-0 reading is
  first order: its tip rotation under a pure moment is ``(n - 1)/n`` of the exact one). The
  half element beyond the tip carries a quarter of an element's mass, taken from the node
  before it (second order; the node keeps the axial time-step limit of the interior nodes).
- Affordable [choice, justified by ``tests/validation/test_rod_convergence.py``]: the axial
  and shear stiffnesses are softened and the rotary inertia about ``d2`` is raised to fixed
  fractions of the bending stiffness (:attr:`RodSettings.axial_ratio`,
  :attr:`RodSettings.shear_ratio`, :attr:`RodSettings.rotary_ratio`, each relative to
  ``L_f^2``, so their effect and the steps per cycle are the same for every design), and the
  in-plane bending stiffness about ``d1`` is set to ``B_22`` (planar motion never bends the
  rod about ``d1``; the plate's ``(b/h)^2`` times stiffer value would only shrink the stable
  time step). Euler-Bernoulli beams have no shear, extension or rotary inertia; the three
  ratios lower the first resonance by about 1.7e-3, the same at every amplitude to first
  order (``benchmarks/rod_checks.py``), which the comparisons divide out.

Actuation [choice]: the electrically induced curvature ``kappa_e(t) = Re[K e^{j w t}]``,
``K = M_eff / (c11 I)`` with ``M_eff`` the linear electromechanical model's actuation moment
at that frequency and voltage (:attr:`ipmc.physics.structure.FrequencyResponse.actuation_moment`;
``K = 6 d v / h^2`` times the coupling factor). A uniform rest curvature is a follower tip
moment ``B kappa_e`` on the last element (and its reaction on the clamped one), in the
material frame.

Material loss [choice]: Kelvin-Voigt on the bending strain, the couple
``B (kappa - kappa_e) + B tau d(kappa - kappa_e)/dt`` with ``tau = eta / w`` (``w`` the drive's
angular frequency), so that at the drive frequency the modulus is exactly ``c11 = Y (1 + j
eta)``. The viscous part is a PyElastica damper (``Damping`` module): one backward-Euler step
of the element rotation rates per time step, unconditionally stable, because as an explicit
torque it would need a far smaller step (the rotary inertia of a thin element is tiny).

Forcing convention (why a tip torque "did not move the rod"): PyElastica's
``external_torques`` are in the material (director) frame, not the lab frame; index 0 is about
``d1``, 1 about ``d2``, 2 about ``d3`` (twist). A torque meant about a lab axis that is, in the
material frame, the rod's own axis only twists it, and the positions do not change. Here the
actuation is added as material-frame torques about ``d2`` (index 1),
``Delta(delta_c)`` over the elements for a couple ``delta_c`` at the interior nodes, the
discrete form PyElastica uses for its own bending couple. ``tests/unit/test_rod.py`` shows
both.

Periodic steady state [choice]: started from a given state (the fast model's periodic orbit)
or from rest with a smooth ramp of the drive; the first harmonic of each full cycle of the tip
signals is extrapolated to the limit cycle with one geometric ratio (Aitken's delta-squared on
the fundamental of the tip deflection, applied to every harmonic of the cycle), and the cycle
count is stated in :attr:`RodResponse.cycles`.
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
from dataclasses import dataclass, field

import numpy as np

from ipmc.physics import checks as _checks
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.rod_elastica import (
    _import_elastica,
    _set_state,
    _simulator,
    _stable_step,
    _tip,
)

__all__ = [
    "RodResponse",
    "RodSettings",
    "RodStatic",
    "rod_response",
    "rod_static",
]


@dataclass(frozen=True)
class RodSettings:
    """Discretisation and run settings of the rod (``docs/model.md`` sec. 9.2).

    Parameters
    ----------
    n_elements : int
        Elements ``n`` >= 6 (the free length is ``n - 1`` of them).
    courant : float
        Time step as a fraction of the explicit stability limit ``2 / omega_max`` [-], in
        (0, 0.9]; ``omega_max`` is estimated from the rod's fastest axial, shear, rotational
        and bending element modes.
    axial_ratio, shear_ratio : float
        ``B_22 / (EA L_f^2)`` and ``B_22 / (alpha G A L_f^2)`` of the rod [-], in [0, 0.01]:
        the axial and shear stiffnesses are lowered to these (never raised above the plate's
        ``Y b h`` and ``alpha G b h``, ``G = Y / 3``).
    rotary_ratio : float
        Squared radius of gyration about ``d2`` over ``L_f^2`` [-], in [0, 0.01]: the rotary
        inertia is raised to it (never below the plate's ``h^2 / 12``).
    n_cycles : int
        Full drive cycles simulated, >= 4. The default 12 is for a start on the fast model's
        periodic orbit (:func:`rod_resonance`); from rest, with the ramp, use 30 or more.
    ramp_cycles : float
        Cycles of the raised-cosine ramp of the drive when starting from rest [-], >= 0.
    """

    n_elements: int = 30
    courant: float = 0.5
    axial_ratio: float = 2.7e-4
    shear_ratio: float = 1.7e-4
    rotary_ratio: float = 5.3e-4
    n_cycles: int = 12
    ramp_cycles: float = 4.0

    def __post_init__(self):
        _checks.check_int_at_least("RodSettings.n_elements", self.n_elements, 6)
        _checks.check_int_at_least("RodSettings.n_cycles", self.n_cycles, 4)
        for name, low, high in (
            ("courant", 1e-6, 0.9),
            ("axial_ratio", 0.0, 0.01),
            ("shear_ratio", 0.0, 0.01),
            ("rotary_ratio", 0.0, 0.01),
            ("ramp_cycles", 0.0, 1e3),
        ):
            _checks.check_in_range(f"RodSettings.{name}", getattr(self, name), low, high)


@dataclass(frozen=True)
class RodStatic:
    """Static equilibrium of the rod under a uniform induced curvature.

    Attributes
    ----------
    curvature : float
        The induced curvature ``kappa_e`` [1/m].
    tip_position : numpy.ndarray
        Tip ``(x, z)`` [m] from the clamp, ``x`` along the undeformed rod.
    tip_rotation : float
        Rotation of the tip element [rad].
    residual_speed : float
        Largest node speed at the end of the relaxation [m/s] (0 at equilibrium).
    steps : int
        Time steps run.
    """

    curvature: float
    tip_position: np.ndarray
    tip_rotation: float
    residual_speed: float
    steps: int


@dataclass(frozen=True)
class RodResponse:
    """Periodic steady state of the driven rod at one frequency (``docs/model.md`` sec. 9).

    Complex amplitudes are first harmonics: ``X`` means ``Re[X e^{j w t}]``, the phase relative
    to the induced curvature ``kappa_e(t) = Re[K e^{j w t}]``.

    Attributes
    ----------
    frequency : float
        Drive frequency ``f`` [Hz].
    curvature_amplitude : complex
        ``K`` [1/m].
    tip_deflection : complex
        First harmonic of the tip's vertical displacement ``z_tip`` [m].
    tip_deflection_amplitude : float
        Half the peak-to-peak ``z_tip`` of the steady cycle [m]: the project's ``|W|``.
    tip_rotation : complex
        First harmonic of the tip rotation [rad].
    tip_rotation_amplitude : float
        Half the peak-to-peak tip rotation [rad].
    chord_angle : float
        Largest ``atan2(z_tip, x_tip)`` of the steady cycle [rad]: the exact chord angle.
    flapping_angle : float
        ``atan(tip_deflection_amplitude / L_f)`` [rad] (the project's definition).
    tip_slope_angle : float
        ``tip_rotation_amplitude`` [rad] (``atan |W'(L_f)|`` in the linear model).
    harmonics : numpy.ndarray
        Odd harmonics 1, 3, 5 of ``z_tip`` of the steady cycle [m], complex.
    cycle_harmonics : numpy.ndarray
        First harmonic of ``z_tip`` of every simulated cycle [m] (convergence record).
    convergence : float
        ``|extrapolated - last cycle| / |extrapolated|`` of the first harmonic [-].
    cycles, steps_per_cycle : int
        Cycles run and time steps per cycle.
    time_step : float
        ``dt`` [s].
    run_time : float
        Wall time of the time stepping [s].
    """

    frequency: float
    curvature_amplitude: complex
    tip_deflection: complex
    tip_deflection_amplitude: float
    tip_rotation: complex
    tip_rotation_amplitude: float
    chord_angle: float
    flapping_angle: float
    tip_slope_angle: float
    harmonics: np.ndarray = field(repr=False)
    cycle_harmonics: np.ndarray = field(repr=False)
    convergence: float = 0.0
    cycles: int = 0
    steps_per_cycle: int = 0
    time_step: float = 0.0
    run_time: float = 0.0


# --------------------------------------------------------------------------------------------
# Construction


def _scalar(name, value, check, unit):
    arr = check(name, value, unit)
    if arr.ndim != 0:
        raise ValueError(f"{name} must be a scalar for the rod (one design per run), got {value!r}")
    return float(arr)


def _section(wing: Wing, material: IPMC):
    """Scalars of one design: L, b, h, Y, rho, eta."""
    if not isinstance(wing, Wing):
        raise TypeError(f"wing must be an ipmc.physics.geometry.Wing, got {type(wing).__name__}")
    if not isinstance(material, IPMC):
        raise TypeError(f"material must be an ipmc.physics.material.IPMC, got {type(material)}")
    pos = _checks.check_positive
    return dict(
        L=_scalar("Wing.length", wing.length, pos, "m"),
        b=_scalar("Wing.width", wing.width, pos, "m"),
        h=_scalar("Wing.thickness", wing.thickness, pos, "m"),
        Y=_scalar("IPMC.youngs_modulus", material.youngs_modulus, pos, "Pa"),
        rho=_scalar("IPMC.density", material.density, pos, "kg/m^3"),
        eta=_scalar("IPMC.loss_factor", material.loss_factor, _checks.check_nonnegative, ""),
    )


# --------------------------------------------------------------------------------------------
# Runs


_HARMONICS = 8  # harmonics 0..7 of the tip signals are kept per cycle
_PHASES = 512  # phases of the reconstructed steady cycle


def first_natural_frequency(wing: Wing, material: IPMC) -> float:
    """First natural frequency of the Euler-Bernoulli cantilever [Hz] (model.md sec. 1.5)."""
    sec = _section(wing, material)
    return (
        1.875104068711961**2
        / (2.0 * math.pi * sec["L"] ** 2)
        * math.sqrt(sec["Y"] * sec["h"] ** 2 / (12.0 * sec["rho"]))
    )


def element_centres(wing: Wing, settings: RodSettings = RodSettings()) -> np.ndarray:
    """Arc length of the element centres from the clamp [m] (0 and ``L_f`` included)."""
    sec = _section(wing, IPMC())
    return np.linspace(0.0, sec["L"], settings.n_elements)


def rod_static(
    wing: Wing, material: IPMC, curvature, settings: RodSettings = RodSettings(), periods=6.0
) -> RodStatic:
    """Equilibrium under a constant induced curvature ``kappa_e`` (a pure follower moment).

    Dynamic relaxation from the straight rod with PyElastica's analytical linear damper at
    twice the first natural angular frequency (critical for the first mode; the damper does
    not move the equilibrium) for ``periods`` first-mode periods, the curvature ramped over the
    first period. The rotary inertia does not enter the equilibrium either: the relaxation
    runs with the largest ``rotary_ratio`` (0.01), which allows a larger stable step.

    Parameters
    ----------
    wing, material : Wing, IPMC
        One design (scalar fields).
    curvature : float
        ``kappa_e`` [1/m], finite; the exact tip rotation is ``kappa_e L_f``.
    settings : RodSettings
        Discretisation.
    periods : float
        Relaxation time in first-mode periods, in [2, 100].
    """
    sec = _section(wing, material)
    kappa = _scalar("curvature", curvature, _checks.check_finite, "1/m")
    periods = float(_checks.check_in_range("periods", periods, 2.0, 100.0))
    ea = _import_elastica()
    settings = dataclasses.replace(settings, rotary_ratio=0.01)
    f1 = first_natural_frequency(wing, material)
    ramp = 1.0 / f1

    def load(t):
        if t >= ramp:
            return kappa, 0.0
        return kappa * 0.5 * (1.0 - math.cos(math.pi * t / ramp)), 0.0

    dt = _stable_step(sec, settings)
    sim, rod = _simulator(ea, sec, settings, load, 0.0, dt, static_damping=4.0 * math.pi * f1)
    sim.finalize()
    stepper = ea.PositionVerlet()
    steps = math.ceil(periods / f1 / dt)
    t = 0.0
    for _ in range(steps):
        t = stepper.step(sim, t, dt)
    x, z, rotation = _tip(rod)
    speed = float(np.max(np.linalg.norm(rod.velocity_collection, axis=0)))
    return RodStatic(kappa, np.array([x, z]), rotation, speed, steps)


def _drive(wing, material, frequency, voltage, curvature_amplitude):
    """``K`` [1/m]: given, or ``M_eff / (c11 I)`` of the linear model at ``voltage``."""
    if (voltage is None) == (curvature_amplitude is None):
        raise ValueError("give exactly one of voltage [V] and curvature_amplitude [1/m]")
    if curvature_amplitude is not None:
        value = complex(curvature_amplitude)
        if not (math.isfinite(value.real) and math.isfinite(value.imag)):
            raise ValueError(f"curvature_amplitude must be finite, got {curvature_amplitude!r}")
        return value
    from ipmc.physics.structure import frequency_response

    v = _scalar("voltage", voltage, _checks.check_finite, "V")
    response = frequency_response(wing, material, frequency, v)
    c11 = complex(material.complex_modulus)
    bending = c11 * float(wing.width) * float(wing.thickness) ** 3 / 12.0
    return complex(response.actuation_moment) / bending


def _check_initial(initial, n):
    if initial is None:
        return None
    harmonics, theta = initial
    harmonics = tuple(int(k) for k in harmonics)
    theta = np.asarray(theta, dtype=complex)
    if theta.shape != (len(harmonics), n) or any(k < 1 for k in harmonics):
        raise ValueError(
            f"initial must be (harmonics >= 1, complex tangent angles of shape (len(harmonics), "
            f"{n})) at the element centres, got shape {theta.shape} for harmonics {harmonics}"
        )
    return harmonics, theta


def _extrapolate(cycles):
    """Limit cycle of per-cycle harmonics (n_cycles, ...) by one geometric ratio (docstring)."""
    fundamental = cycles[:, 1, 1]  # z_tip, first harmonic
    d1 = fundamental[-1] - fundamental[-2]
    d0 = fundamental[-2] - fundamental[-3]
    last = cycles[-1]
    if d0 == 0 or not np.isfinite(d1 / d0) or abs(d1 / d0) >= 0.95:
        return last, abs(d1) / max(abs(fundamental[-1]), 1e-300)
    ratio = d1 / d0
    limit = last + (cycles[-1] - cycles[-2]) * (ratio / (1.0 - ratio))
    return limit, abs(limit[1, 1] - last[1, 1]) / max(abs(limit[1, 1]), 1e-300)


def _cycle(harmonics):
    """Signals on ``_PHASES`` phases of one cycle from harmonics 0..7 (complex)."""
    phase = np.linspace(0.0, 2.0 * np.pi, _PHASES, endpoint=False)
    basis = np.exp(1j * np.arange(_HARMONICS)[:, None] * phase[None, :])
    return np.real(harmonics @ basis)


def rod_response(
    wing: Wing,
    material: IPMC,
    frequency,
    voltage=None,
    *,
    curvature_amplitude=None,
    settings: RodSettings = RodSettings(),
    initial=None,
) -> RodResponse:
    """Periodic steady state of the rod driven at ``frequency`` (``docs/model.md`` sec. 9).

    Parameters
    ----------
    wing, material : Wing, IPMC
        One design (scalar fields).
    frequency : float
        Drive frequency ``f`` [Hz], > 0.
    voltage : float, optional
        Voltage amplitude [V]; the induced curvature is the linear electromechanical model's
        ``K = M_eff / (c11 I)`` at ``frequency``. Give this or ``curvature_amplitude``.
    curvature_amplitude : complex, optional
        ``K`` [1/m] directly.
    settings : RodSettings
        Discretisation and cycles.
    initial : tuple, optional
        ``(harmonics, theta)``: the tangent angle ``theta(s, t) = Re sum_k theta_k(s) e^{j k w
        t}`` at the element centres (:func:`element_centres`), ``theta`` complex of shape
        ``(len(harmonics), n_elements)``, e.g. the fast model's periodic orbit. The drive then
        starts at full amplitude; without it the rod starts straight at rest and the drive is
        ramped over ``settings.ramp_cycles``.

    Returns
    -------
    RodResponse
    """
    sec = _section(wing, material)
    f = _scalar("frequency", frequency, _checks.check_positive, "Hz")
    K = _drive(wing, material, f, voltage, curvature_amplitude)
    n = settings.n_elements
    initial = _check_initial(initial, n)
    ea = _import_elastica()
    omega = 2.0 * math.pi * f
    ramp = 0.0 if initial is not None else settings.ramp_cycles / f

    def load(t):
        c, s = math.cos(omega * t), math.sin(omega * t)
        kappa = K.real * c - K.imag * s
        rate = -omega * (K.real * s + K.imag * c)
        if t < ramp:
            g = 0.5 * (1.0 - math.cos(math.pi * t / ramp))
            dg = 0.5 * math.pi / ramp * math.sin(math.pi * t / ramp)
            return g * kappa, g * rate + dg * kappa
        return kappa, rate

    steps = math.ceil(1.0 / f / _stable_step(sec, settings))
    dt = 1.0 / f / steps
    sim, rod = _simulator(ea, sec, settings, load, sec["eta"] / omega, dt)
    dl = sec["L"] / (n - 1)
    if initial is not None:
        k = np.asarray(initial[0], dtype=float)[:, None]
        angle = np.real(initial[1]).sum(axis=0)
        rate = np.real(1j * k * omega * initial[1]).sum(axis=0)
        angle[0] = rate[0] = 0.0  # the clamped element
        _set_state(rod, angle, rate, dl)
    sim.finalize()
    stepper = ea.PositionVerlet()
    phases = np.exp(-1j * np.outer(np.arange(_HARMONICS), omega * dt * np.arange(1, steps + 1)))
    weights = np.where(np.arange(_HARMONICS) == 0, 1.0, 2.0)[:, None] / steps
    record = np.empty((3, steps))
    cycles = np.empty((settings.n_cycles, 3, _HARMONICS), dtype=complex)
    t = 0.0
    start = _time.perf_counter()
    for cycle in range(settings.n_cycles):
        for i in range(steps):
            t = stepper.step(sim, t, dt)
            record[:, i] = _tip(rod)
        # harmonics of (x, z, rotation) over this cycle; the phase of cycle c starts at c T
        cycles[cycle] = record @ (weights * phases).T
    run_time = _time.perf_counter() - start
    return _response(sec, f, K, cycles, steps, dt, run_time)


def _response(sec, f, K, cycles, steps, dt, run_time):
    limit, convergence = _extrapolate(cycles)
    x, z, rotation = _cycle(limit)
    amplitude = 0.5 * float(z.max() - z.min())
    rot_amplitude = 0.5 * float(rotation.max() - rotation.min())
    return RodResponse(
        frequency=f,
        curvature_amplitude=K,
        tip_deflection=complex(limit[1, 1]),
        tip_deflection_amplitude=amplitude,
        tip_rotation=complex(limit[2, 1]),
        tip_rotation_amplitude=rot_amplitude,
        chord_angle=float(np.max(np.arctan2(z, x))),
        flapping_angle=math.atan(amplitude / sec["L"]),
        tip_slope_angle=rot_amplitude,
        harmonics=limit[1, 1::2].copy(),
        cycle_harmonics=cycles[:, 1, 1].copy(),
        convergence=float(convergence),
        cycles=int(cycles.shape[0]),
        steps_per_cycle=int(steps),
        time_step=float(dt),
        run_time=float(run_time),
    )


@dataclass(frozen=True)
class RodResonance:
    """The rod's first-mode resonance at a voltage: the peak of its response curve.

    Attributes
    ----------
    frequency : float
        Frequency of the largest tip deflection [Hz].
    tip_deflection : float
        Half the peak-to-peak tip displacement there, ``|W|`` [m].
    flapping_angle : float
        ``atan(|W| / L_f)`` [rad].
    tip_slope_angle : float
        Half the peak-to-peak tip rotation there [rad].
    chord_angle : float
        Largest exact chord angle there [rad].
    phase : float
        ``arg(Z_1 / K)`` there [rad]: the tip's first harmonic against the induced curvature.
    runs : tuple of RodResponse
        The runs the peak was fitted through.
    """

    frequency: float
    tip_deflection: float
    flapping_angle: float
    tip_slope_angle: float
    chord_angle: float
    phase: float
    runs: tuple = field(repr=False)


RESONANCE_OFFSETS = (-0.25, 0.0, 0.25)
"""Run frequencies of :func:`rod_resonance`: ``f_fast (1 + eta x)`` for these ``x`` [-]."""


def rod_resonance(
    wing: Wing, material: IPMC, voltage, settings: RodSettings = RodSettings()
) -> RodResonance:
    """The rod's resonance at ``voltage``: three runs about the fast model's, a parabola fit.

    The fast model (:func:`ipmc.physics.nonlinear.resonance`) gives the frequency ``f_fast``
    and the periodic orbit that starts every run; the runs sit at ``f_fast (1 + eta x)``,
    ``x`` in :data:`RESONANCE_OFFSETS` (a quarter of the half-power width, where the curve is
    nearly quadratic); ``1 / |W|^2``, exactly quadratic in ``f^2`` for a linear oscillator, is
    fitted by a parabola in ``f`` whose vertex is the peak; the other outputs are interpolated
    there by the parabola through their three values.
    """
    from ipmc.physics import nonlinear

    sec = _section(wing, material)
    v = _scalar("voltage", voltage, _checks.check_finite, "V")
    fast = nonlinear.resonance(wing, material, v)
    if not bool(fast.in_range):
        raise ValueError(f"voltage {v} V: the fast model's table does not reach this amplitude")
    centres = element_centres(wing, settings)
    theta = fast.tangent_angle(centres)  # (N_h, n), drive-referenced
    k = np.asarray(nonlinear.HARMONICS, dtype=float)[:, None]
    runs = []
    for x in RESONANCE_OFFSETS:
        f = float(fast.frequency) * (1.0 + sec["eta"] * x)
        K = _drive(wing, material, f, v, None)
        # off the peak: the single-mode curve's amplitude and phase lag at x (a closer start)
        lag = math.atan(2.0 * x)
        rotated = theta * np.exp(1j * k * (np.angle(K) - lag)) / math.sqrt(1.0 + 4.0 * x * x)
        initial = (nonlinear.HARMONICS, rotated)
        runs.append(rod_response(wing, material, f, v, settings=settings, initial=initial))
    freqs = np.array([r.frequency for r in runs])
    inv = np.array([r.tip_deflection_amplitude**-2 for r in runs])
    c2, c1, _ = np.polyfit(freqs, inv, 2)
    f_peak = -c1 / (2.0 * c2) if c2 > 0 else freqs[np.argmin(inv)]
    f_peak = float(np.clip(f_peak, freqs[0], freqs[-1]))

    def at(values):
        return float(np.polyval(np.polyfit(freqs, np.asarray(values), 2), f_peak))

    W = (
        at(1.0 / np.sqrt(inv))
        if c2 <= 0
        else float(np.polyval(np.polyfit(freqs, inv, 2), f_peak)) ** -0.5
    )
    return RodResonance(
        frequency=f_peak,
        tip_deflection=W,
        flapping_angle=math.atan(W / sec["L"]),
        tip_slope_angle=at([r.tip_slope_angle for r in runs]),
        chord_angle=at([r.chord_angle for r in runs]),
        phase=at(np.unwrap([np.angle(r.tip_deflection / r.curvature_amplitude) for r in runs])),
        runs=tuple(runs),
    )
