"""The PteraSoftware side of the UVLM tier: lattice, kinematics, runs and cycle means.

:func:`flapping_pair` runs PteraSoftware's ``UnsteadyRingVortexLatticeMethodSolver`` (prescribed
wake, no streamlines, no progress bar) on a symmetric pair of flat rectangular plates and
returns the inviscid loads of one wing; :mod:`ipmc.physics.uvlm` builds its kinematics from
the IPMC wing's operating point and adds the strip model's friction.

The pair is one symmetric PteraSoftware wing whose root leading edge sits a hair
(:data:`ROOT_GAP`) off the symmetry plane, so that the library splits it into two wings that
both flap. Each wing has ``n_spanwise + 1`` cross sections at :func:`span_stations` (one panel
between neighbours, so that every station can heave on its own) and ``n_chordwise`` uniform
chordwise panels.

Time stepping. PteraSoftware's scheme is first order in the time step: the motion's
velocities and the rate of the circulation are backward differences over one step, and the
shed trailing-edge vortex sits a quarter of a step's travel behind the trailing edge.
Measured here, the thrust increment and the power of Anax's flapping fall short by about
``1.9 / steps_per_cycle`` (6 % at 32 steps per cycle, 3 % at 64), as does Garrick's plunge
thrust. With ``time_extrapolation`` (the default) each result is Richardson's
``2 X(n) - X(n/2)`` from a second run at half the steps, which costs about half a run more and
removes that term: the extrapolations from 16/32 and 32/64 steps then agree within 0.4 %.

PteraSoftware (with pyvista, vtk, mujoco and numba) is imported on the first call only: it
takes about 2 s and ``import ipmc`` must stay fast. Its numba JIT cache goes to
``$NUMBA_CACHE_DIR``, by default a user cache folder (``$XDG_CACHE_HOME/ipmc/numba`` or
``~/.cache/ipmc/numba``), never into the repository; numba's threads are pinned per call
(``threads``); PteraSoftware's logger is held at WARNING unless the caller set its level.
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ipmc.physics import checks as _checks

__all__ = ["DEFAULTS", "PairLoads", "flapping_pair", "project_normal_force", "span_stations"]

DEFAULTS = {
    "n_chordwise": 3,
    "n_spanwise": 8,
    "steps_per_cycle": 32,
    "n_cycles": 2,
    "wake_chords": None,
    "time_extrapolation": True,
}
"""Default discretisation [choice], from the convergence study of ``benchmarks/bench_uvlm.py``
(docs/model.md sec. 6.2): at the three species' operating points (1 V, 6.5 deg, 3 and 5 m/s)
the lift changes by less than 1 % and the flapping thrust increment by less than 3 % to the
next refinement of each parameter. Few chordwise panels on purpose: PteraSoftware's bound
vortices carry a fixed core of 3 % of the chord, which raises the lift by about 1 % per
chordwise refinement beyond 4 panels (against the core-free steady solver, itself converged at
3 panels), so the coarse chordwise mesh is the one closest to the inviscid limit."""

ROOT_GAP = 1e-5
"""Distance of the root leading edge from the symmetry plane, as a fraction of the span [-]
(at least :data:`ROOT_GAP_MIN`).

A root exactly on the plane cannot flap in PteraSoftware (its symmetry type would change), so
the pair is two wings with a slot of twice this width between their roots. Measured with the
steady ring solver (53 x 12 mm, 6.5 deg): the slot costs 0.016 % of the lift with 24 spanwise
panels and 0.04 % with 48 at 1e-5 span, 0.2 % with 48 at 1e-4 span."""

ROOT_GAP_MIN = 1e-7
"""Smallest root gap [m]: ten times the absolute tolerance (1e-8 m, ``numpy.allclose``) below
which PteraSoftware takes the root to lie on the symmetry plane."""

KINEMATIC_VISCOSITY_CORES = 1e-12
"""``nu`` [m^2/s] given to PteraSoftware's vortex-core growth model: the UVLM here is inviscid,
and with air's ``nu`` the wake cores grow with age so that the mean lift depends on the time
step; with a vanishing ``nu`` only the library's Squire term (1e-4 of the circulation) grows
them. The bound vortices keep the library's fixed core of 3 % of the chord."""

_LIMITS = {
    "n_chordwise": (1, 64),
    "n_spanwise": (1, 64),
    "steps_per_cycle": (8, 512),
    "n_cycles": (1, 20),
}
_PITCH_LIMIT = math.radians(45.0)  # attached-flow panel method; the library allows (-180, 180]
_LOGGER_LEVEL_SET = False
_LOAD_NAMES = ("lift", "thrust", "power", "lift_harmonic", "normal_harmonic")


@dataclass(frozen=True)
class PairLoads:
    """Inviscid UVLM loads of one wing of a symmetric flapping pair (cycle means, SI).

    Attributes
    ----------
    lift, thrust : float
        Mean lift (up) and thrust (forward) of one wing over the last full cycle [N].
    power : float
        Mean input power of one wing [W], ``-sum F . v`` over its panels (``F`` the air's
        force on a panel, ``v`` the velocity of the panel centre, as the solver differences
        it: :func:`_cycle_means`).
    lift_harmonic : complex
        First harmonic of the lift [N]: ``lift(t) ~ lift + Re[lift_harmonic e^{jwt}]`` with the
        time origin of the kinematics (``Gamma = Gamma_max``, ``w = Re[W]`` at ``t = 0``).
    normal_harmonic : numpy.ndarray
        First harmonic [N] (complex, same time origin and last cycle) of the air's force normal
        to the wing plane at rest, on each spanwise strip of panels of one wing, root to tip
        (strip ``i`` between the stations ``y_i`` and ``y_(i+1)`` of :func:`span_stations`,
        summed over its chordwise panels); shape ``(n_spanwise,)``. Positive up (the geometry
        axes' +z: the direction of the heave ``w`` and the plunge, so ``N`` and ``w`` are both
        positive up), so ``-(omega/2) Im(sum_i N_i conj(W_i))`` is the input power of a heave
        ``W_i`` of the strips' panel centres. :func:`project_normal_force` gives the
        generalized forces ``int psi_k N dy``.
    delta_time : float
        Time step [s] of the (finer) run.
    n_steps : int
        Time steps of the (finer) run.
    runs : tuple of dict
        The cycle means of each PteraSoftware run (``steps_per_cycle``, ``lift``, ``thrust``,
        ``power``, ``lift_harmonic``, ``normal_harmonic``): one run, or the run at
        ``steps_per_cycle`` and the one at half of it whose extrapolation the loads are.
    timings : dict
        Wall time [s] of ``"import"`` (PteraSoftware, first call only), ``"build"`` (geometry
        and movement of every step), ``"solve"`` (the solver, JIT compilation included when
        numba's cache is cold) and ``"loads"`` (cycle means).
    """

    lift: float
    thrust: float
    power: float
    lift_harmonic: complex
    normal_harmonic: np.ndarray
    delta_time: float
    n_steps: int
    runs: tuple
    timings: dict


# --------------------------------------------------------------------------------------------
# Validation


def _check_int_range(name, value, low, high):
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name} must be an integer in [{low}, {high}], got {value!r}")
    if not low <= value <= high:
        raise ValueError(f"{name} must be an integer in [{low}, {high}], got {value!r}")
    return int(value)


def _check_scalar(name, value, check, unit):
    arr = check(name, value, unit)
    if arr.ndim:
        raise ValueError(
            f"{name} must be a scalar (one UVLM run per call), got an array of shape {arr.shape}"
        )
    return float(arr)


def _check_discretisation(
    n_chordwise, n_spanwise, steps_per_cycle, n_cycles, wake_chords, time_extrapolation
):
    values = {
        name: _check_int_range(name, value, *_LIMITS[name])
        for name, value in (
            ("n_chordwise", n_chordwise),
            ("n_spanwise", n_spanwise),
            ("steps_per_cycle", steps_per_cycle),
            ("n_cycles", n_cycles),
        )
    }
    if wake_chords is not None:
        wake_chords = _check_scalar("wake_chords", wake_chords, _checks.check_positive, "chords")
    values["wake_chords"] = wake_chords
    if not isinstance(time_extrapolation, bool | np.bool_):
        raise TypeError(f"time_extrapolation must be True or False, got {time_extrapolation!r}")
    low = 2 * _LIMITS["steps_per_cycle"][0]
    if time_extrapolation and (values["steps_per_cycle"] % 2 or values["steps_per_cycle"] < low):
        raise ValueError(
            f"steps_per_cycle must be even and >= {low} with time_extrapolation (its second "
            f"run takes half the steps), got {values['steps_per_cycle']}"
        )
    values["time_extrapolation"] = bool(time_extrapolation)
    return values


def _check_threads(threads):
    return _check_int_range("threads", threads, 1, os.cpu_count() or 1)


def _check_flight(pitch, speed):
    pitch = _check_scalar("pitch", pitch, _checks.check_finite, "rad")
    if abs(pitch) > _PITCH_LIMIT:
        raise ValueError(
            f"pitch must lie in [-{_PITCH_LIMIT!r}, {_PITCH_LIMIT!r}] rad (+-45 deg, attached "
            f"flow), got {pitch!r} rad"
        )
    return pitch, _check_scalar("speed", speed, _checks.check_positive, "m/s")


# --------------------------------------------------------------------------------------------
# PteraSoftware, imported lazily


def _default_cache_dir() -> str:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return str(Path(base) / "ipmc" / "numba")


def _set_numba_cache_dir():
    """``NUMBA_CACHE_DIR`` = a user cache folder unless set (numba reads it at its import)."""
    os.environ.setdefault("NUMBA_CACHE_DIR", _default_cache_dir())


def _pterasoftware():
    """Import PteraSoftware (lazily: ~2 s, it loads pyvista, vtk, mujoco and numba).

    Before the first import, numba's JIT cache is sent to a user cache folder unless
    ``NUMBA_CACHE_DIR`` is set (numba reads it at its import); after it, PteraSoftware's logger
    is held at WARNING unless its level was set by the caller.
    """
    global _LOGGER_LEVEL_SET
    _set_numba_cache_dir()
    # lazy imports of the heavy optional stack, for the start-up time of ipmc and its CLI
    import numba
    import pterasoftware
    import pterasoftware.unsteady_ring_vortex_lattice_method  # a lazy submodule of the package

    if not _LOGGER_LEVEL_SET:
        logger = logging.getLogger("pterasoftware")
        if logger.level == logging.NOTSET:
            logger.setLevel(logging.WARNING)
        _LOGGER_LEVEL_SET = True
    _memoise_resampled_mcl(pterasoftware.geometry.airfoil.Airfoil)
    return pterasoftware, numba


_MCL_CACHE_SIZE = 64  # entries: a run meshes a few airfoils (one per cross-section), each alike


def _memoise_resampled_mcl(airfoil_class):
    """Memoise ``Airfoil.get_resampled_mcl``: PteraSoftware meshes the wings again at every time
    step, resampling each airfoil's camber line (10 % of a UVLM run's CPU, py-spy). The result
    depends on the camber line and the fractions alone: kept per their bytes, a copy returned,
    bit for bit the same (tests/unit/test_uvlm.py runs with and without the memo)."""
    original = airfoil_class.get_resampled_mcl
    if getattr(original, "_ipmc_memoised", False):
        return
    cache: dict = {}

    def get_resampled_mcl(self, mcl_fractions):
        mcl, fractions = getattr(self, "mcl_A_lp", None), np.asarray(mcl_fractions, float)
        if mcl is None:
            return original(self, mcl_fractions)
        key = (mcl.shape, mcl.tobytes(), fractions.shape, fractions.tobytes())
        if key not in cache:
            if len(cache) >= _MCL_CACHE_SIZE:
                cache.clear()
            cache[key] = original(self, mcl_fractions)
        return cache[key].copy()

    get_resampled_mcl._ipmc_memoised, get_resampled_mcl.__wrapped__ = True, original
    airfoil_class.get_resampled_mcl = get_resampled_mcl


@contextmanager
def _numba_threads(numba, threads):
    """Run with ``threads`` numba threads (at most its pool's size), then restore the count."""
    previous = numba.get_num_threads()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        yield
    finally:
        numba.set_num_threads(previous)


# --------------------------------------------------------------------------------------------
# Geometry and movement


def span_stations(span, n_spanwise):
    """The cross-section stations ``y_i`` [m] of the UVLM lattice, root to tip (``n_spanwise + 1``).

    ``n`` equal panels of width ``L / (n + 1/4)``: the lattice's tip is inset by a quarter of a
    panel width from the wing's tip [choice]. A vortex lattice whose last trailing vortex sits on
    the geometric tip overestimates the lift by ``O(1/n)``; the quarter-panel inset (Hough 1973,
    J. Aircraft 10(5), "Remarks on vortex-lattice methods") makes the error ``O(1/n^2)``.
    Measured here with PteraSoftware's steady ring solver (53 x 12 mm, 8 chordwise panels,
    6.5 deg): the lift changes by 0.44 %, 0.10 %, 0.002 % from n = 6, 12, 24 to 2n, against
    2.0 %, 1.2 %, 0.6 % without the inset, both towards the same limit. The elastic
    heave is given at these stations (the lattice moves with the beam where it lies).
    """
    span = _check_scalar("span", span, _checks.check_positive, "m")
    n_spanwise = _check_int_range("n_spanwise", n_spanwise, *_LIMITS["n_spanwise"])
    return span * np.arange(n_spanwise + 1) / (n_spanwise + 0.25)


def project_normal_force(normal_harmonic, shapes):
    """Generalized forces ``P_k = int psi_k(y) N_1(y) dy`` [N x unit of psi] of the lattice.

    ``P_k = sum_i N_i (psi_k(y_i) + psi_k(y_(i+1))) / 2`` over the spanwise strips ``i`` of
    :attr:`PairLoads.normal_harmonic` (``N_i``, positive up), with ``psi_k`` at the stations
    ``y_i`` of :func:`span_stations`. The mean of a strip's two stations is ``psi_k`` at its
    panels' centres as the lattice moves them (a panel's corners lie on the two stations'
    cross sections, which heave; the centre is the mean of the corners), so for a heave
    ``W(y_i) = sum_k psi_k(y_i) z_k`` the virtual work of the lattice's forces is
    ``sum_k P_k dz_k``, and ``-(omega/2) Im(sum_k conj(z_k) P_k)`` is the input power of that
    heave with exact velocities (model.md sec. 6.12).

    Parameters
    ----------
    normal_harmonic : array_like
        ``N_i`` [N], complex, shape ``(n_spanwise,)``.
    shapes : array_like
        ``psi_k(y_i)``, real, shape ``(n_spanwise + 1, K)`` (the stations on the first axis).

    Returns
    -------
    numpy.ndarray
        ``P_k``, complex, shape ``(K,)``.
    """
    normal = np.asarray(normal_harmonic, dtype=complex)
    shapes = np.asarray(shapes, dtype=float)
    if normal.ndim != 1 or shapes.ndim != 2 or shapes.shape[0] != normal.size + 1:
        raise ValueError(
            f"shapes must have shape (n_spanwise + 1, K) = ({normal.size + 1}, K) for "
            f"normal_harmonic of shape (n_spanwise,), got {shapes.shape} and {normal.shape}"
        )
    if not (np.all(np.isfinite(normal)) and np.all(np.isfinite(shapes))):
        raise ValueError("normal_harmonic and shapes must be finite")
    centres = 0.5 * (shapes[:-1] + shapes[1:])  # (strips, K)
    # explicit sum over the strips in a fixed order (bit for bit, whatever BLAS does)
    total = np.zeros(shapes.shape[1], dtype=complex)
    for i in range(normal.size):
        total = total + normal[i] * centres[i]
    return total


def _phase_deg(z):
    """Phase [deg] in (-180, 180] of the sine ``|z| sin(wt + phase)`` equal to ``Re[z e^{jwt}]``."""
    phase = math.degrees(math.atan2(z.imag, z.real)) + 90.0
    if phase > 180.0:
        phase -= 360.0
    return phase


def _harmonic(z, period):
    """PteraSoftware's (amplitude, period, phase) triple of the oscillation ``Re[z e^{jwt}]``;
    a zero amplitude needs zero period and phase."""
    if abs(z) == 0.0:
        return 0.0, 0.0, 0.0
    return abs(z), period, _phase_deg(z)


def _section_movements(ps, wing, heave, period):
    """One ``WingCrossSectionMovement`` per cross section: section i heaves (wing z, up) by the
    complex difference ``W_i - W_{i-1}`` relative to the previous section (the root cannot
    move)."""
    movements = []
    for i, section in enumerate(wing.wing_cross_sections):
        amp, per, phase = _harmonic(heave[i] - heave[i - 1] if i else 0.0, period)
        movements.append(
            ps.movements.wing_cross_section_movement.WingCrossSectionMovement(
                base_wing_cross_section=section,
                ampLp_Wcsp_Lpp=(0.0, 0.0, amp),
                periodLp_Wcsp_Lpp=(0.0, 0.0, per),
                phaseLp_Wcsp_Lpp=(0.0, 0.0, phase),
            )
        )
    return movements


def _airplane(ps, chord, stations, n_chordwise):
    airfoil = ps.geometry.airfoil.Airfoil(name="naca0012")  # symmetric: flat camber line
    sections = []
    for i in range(stations.size):
        tip = i == stations.size - 1
        sections.append(
            ps.geometry.wing_cross_section.WingCrossSection(
                airfoil=airfoil,
                num_spanwise_panels=None if tip else 1,
                chord=chord,
                Lp_Wcsp_Lpp=(0.0, stations[i] - stations[i - 1] if i else 0.0, 0.0),
                spanwise_spacing=None if tip else "uniform",
                control_surface_symmetry_type="symmetric",
            )
        )
    span = float(stations[-1])
    wing = ps.geometry.wing.Wing(
        wing_cross_sections=sections,
        Ler_Gs_Cgs=(0.0, max(ROOT_GAP * span, ROOT_GAP_MIN), 0.0),
        symmetric=True,
        symmetryNormal_G=(0.0, 1.0, 0.0),
        symmetryPoint_G_Cg=(0.0, 0.0, 0.0),
        num_chordwise_panels=n_chordwise,
        chordwise_spacing="uniform",  # the library's advice for unsteady runs
    )
    return ps.geometry.airplane.Airplane(
        wings=[wing], c_ref=chord, b_ref=2.0 * span, s_ref=2.0 * span * chord
    )


def _movement(ps, airplane, kin, flight, settings):
    """The PteraSoftware ``Movement`` of the pair (both halves get the same motion)."""
    period = 1.0 / flight["frequency"]
    rotation = math.degrees(kin["rotation"])
    wing_movements = []
    for wing in airplane.wings:  # the wing and its mirror image (type-5 symmetry)
        rot = (rotation, period, 90.0) if rotation else (0.0, 0.0, 0.0)  # Gamma_max cos(wt)
        plunge = _harmonic(kin["plunge"], period)
        wing_movements.append(
            ps.movements.wing_movement.WingMovement(
                base_wing=wing,
                wing_cross_section_movements=_section_movements(ps, wing, kin["heave"], period),
                ampLer_Gs_Cgs=(0.0, 0.0, plunge[0]),
                periodLer_Gs_Cgs=(0.0, 0.0, plunge[1]),
                phaseLer_Gs_Cgs=(0.0, 0.0, plunge[2]),
                ampAngles_Gs_to_Wn_ixyz=(rot[0], 0.0, 0.0),
                periodAngles_Gs_to_Wn_ixyz=(rot[1], 0.0, 0.0),
                phaseAngles_Gs_to_Wn_ixyz=(rot[2], 0.0, 0.0),
            )
        )
    operating_point = ps.operating_point.OperatingPoint(
        rho=flight["air_density"],
        vCg__E=flight["speed"],
        alpha=math.degrees(flight["pitch"]),
        beta=0.0,
        nu=KINEMATIC_VISCOSITY_CORES,
    )
    delta_time = period / settings["steps_per_cycle"]
    wake_rows = None
    if settings["wake_chords"] is not None:
        rows = settings["wake_chords"] * flight["chord"] / (flight["speed"] * delta_time)
        wake_rows = max(1, math.ceil(rows - 1e-9))
    return ps.movements.movement.Movement(
        airplane_movements=[
            ps.movements.airplane_movement.AirplaneMovement(
                base_airplane=airplane, wing_movements=wing_movements
            )
        ],
        operating_point_movement=ps.movements.operating_point_movement.OperatingPointMovement(
            base_operating_point=operating_point
        ),
        delta_time=delta_time,
        num_steps=settings["steps_per_cycle"] * settings["n_cycles"],
        max_wake_rows=wake_rows,
    )


# --------------------------------------------------------------------------------------------
# Loads of the last cycle


def _panel_centres(problem, step):
    """Centres (geometry axes) of the first wing's panels at ``step``, shape (panels, 3)."""
    panels = np.ravel(problem.steady_problems[step].airplanes[0].wings[0].panels)
    return np.array(
        [0.25 * (p.Frpp_GP1_CgP1 + p.Flpp_GP1_CgP1 + p.Blpp_GP1_CgP1 + p.Brpp_GP1_CgP1)
         for p in panels]
    )  # fmt: skip


def _step_loads(problem, step):
    """The first wing's panel forces (geometry axes, (panels, 3)) and the mean wind-axis force
    of the two mirror-image wings ((3,)) at ``step``."""
    wings = problem.steady_problems[step].airplanes[0].wings
    forces_g = np.array([p.forces_GP1 for p in np.ravel(wings[0].panels)])
    forces_w = [np.sum([p.forces_W for p in np.ravel(w.panels)], axis=0) for w in wings]
    return forces_g, 0.5 * (forces_w[0] + forces_w[1])


def _cycle_means(problem, steps_per_cycle, delta_time):
    """Lift, thrust, power, the first lift harmonic and the first harmonic of the strips' normal
    force (:attr:`PairLoads.normal_harmonic`) of one wing over the last full cycle.

    Equal weights on the last ``steps_per_cycle`` steps (the exact mean of a periodic signal
    sampled without its end point; PteraSoftware's ``finalMeanForces_W`` is a trapezoid one
    step short). The power is ``-sum F . v`` with the panel velocities ``v`` of the solver's
    own kinematics, ``(x_s - x_{s-1}) / dt`` (the velocities its loads of step ``s`` are
    computed with); with them the power's time-step error is first order like that of the
    other loads, which :func:`flapping_pair`'s extrapolation removes (exact velocities leave a
    phase error of half a step between force and velocity: their extrapolations from 16/32
    and 32/64 steps differ by 2.3 % in Garrick's plunge, against 0.2 % with these).
    """
    n_steps = problem.num_steps
    n_strips = problem.steady_problems[0].airplanes[0].wings[0].panels.shape[1]
    if problem.movement.static:  # time-independent: the last step is the most converged
        _, force = _step_loads(problem, n_steps - 1)
        return float(-force[2]), float(force[0]), 0.0, 0j, np.zeros(n_strips, dtype=complex)
    steps = range(n_steps - steps_per_cycle, n_steps)
    first = steps[0] - 1 if steps[0] > 0 else n_steps - 1  # the motion is periodic
    previous = _panel_centres(problem, first)
    lift, thrust, power = np.empty((3, steps_per_cycle))
    normal = np.empty((steps_per_cycle, n_strips))
    for i, step in enumerate(steps):
        forces_g, force = _step_loads(problem, step)
        centres = _panel_centres(problem, step)
        # wind axes in PteraSoftware 5.1: x forward, z down
        lift[i], thrust[i] = -force[2], force[0]
        power[i] = -np.sum(forces_g * (centres - previous)) / delta_time
        # geometry axes: z up, normal to the wing plane at rest; panels (chordwise, spanwise)
        normal[i] = np.sum(forces_g[:, 2].reshape(-1, n_strips), axis=0)
        previous = centres
    phase = 2.0 * math.pi * np.arange(steps_per_cycle) / steps_per_cycle
    rotor = np.exp(-1j * phase)
    harmonic = 2.0 * np.mean(lift * rotor)
    normal_harmonic = 2.0 * np.mean(normal * rotor[:, None], axis=0)
    means = float(np.mean(lift)), float(np.mean(thrust)), float(np.mean(power))
    return (*means, complex(harmonic), normal_harmonic)


# --------------------------------------------------------------------------------------------
# Public functions


def _check_pair(chord, span, frequency, pitch, speed, air_density):
    flight = {
        "chord": _check_scalar("chord", chord, _checks.check_positive, "m"),
        "frequency": _check_scalar("frequency", frequency, _checks.check_positive, "Hz"),
        "air_density": _check_scalar("air_density", air_density, _checks.check_positive, "kg/m^3"),
    }
    flight["pitch"], flight["speed"] = _check_flight(pitch, speed)
    return flight, _check_scalar("span", span, _checks.check_positive, "m")


def _check_kinematics(span, rotation_amplitude, deflection, plunge_amplitude, n_spanwise):
    rotation = _check_scalar(
        "rotation_amplitude", rotation_amplitude, _checks.check_nonnegative, "rad"
    )
    if rotation >= 0.5 * math.pi:
        raise ValueError(f"rotation_amplitude must be < pi/2 rad, got {rotation!r} rad")
    if isinstance(plunge_amplitude, bool) or not isinstance(
        plunge_amplitude, int | float | complex | np.number
    ):
        raise TypeError(
            f"plunge_amplitude must be a (complex) number [m], got {plunge_amplitude!r}"
        )
    plunge = complex(plunge_amplitude)
    if not math.isfinite(abs(plunge)):
        raise ValueError(f"plunge_amplitude must be finite, got {plunge_amplitude!r} m")
    stations = span_stations(span, n_spanwise)
    heave = np.zeros(stations.size, dtype=complex)
    if deflection is not None:
        if not callable(deflection):
            raise TypeError(f"deflection must be a callable W(y) or None, got {deflection!r}")
        heave = np.asarray(deflection(stations), dtype=complex).reshape(-1)
        if heave.shape != stations.shape or not np.all(np.isfinite(heave)):
            raise ValueError(
                f"deflection(y) must return {stations.size} finite complex values [m] for the "
                f"{stations.size} stations, got {heave!r}"
            )
        if abs(heave[0]) > 1e-9 * max(np.max(np.abs(heave)), 1e-300):
            raise ValueError(
                f"deflection must vanish at the root (the root section cannot move), got "
                f"W(0) = {heave[0]!r} m"
            )
        heave[0] = 0.0
    return {"rotation": rotation, "plunge": plunge, "heave": heave}, stations


def flapping_pair(
    *,
    chord,
    span,
    frequency,
    pitch,
    speed,
    air_density=1.225,
    rotation_amplitude=0.0,
    deflection: Callable | None = None,
    plunge_amplitude=0.0,
    n_chordwise=DEFAULTS["n_chordwise"],
    n_spanwise=DEFAULTS["n_spanwise"],
    steps_per_cycle=DEFAULTS["steps_per_cycle"],
    n_cycles=DEFAULTS["n_cycles"],
    wake_chords=DEFAULTS["wake_chords"],
    time_extrapolation=DEFAULTS["time_extrapolation"],
    threads=1,
) -> PairLoads:
    """Inviscid UVLM loads of one wing of a symmetric pair of flat rectangular plates.

    The kinematics superpose (all zero: the steady wing, run for the same steps):
    a rotation ``Gamma(t) = rotation_amplitude cos(wt)`` about the root leading edge's x axis
    (tip up at ``t = 0``), the heave ``Re[deflection(y_i) e^{jwt}]`` (up) of the cross sections
    at :func:`span_stations`, and a heave ``Re[plunge_amplitude e^{jwt}]`` of the whole wing.

    Parameters
    ----------
    chord, span : float
        Chord ``c`` and span ``L`` of one wing [m], > 0.
    frequency : float
        Flapping frequency ``f`` [Hz], > 0 (also sets the time step of a steady run).
    pitch : float
        Pitch of the chord plane and flapping axis to the free stream [rad], in [-45, 45] deg.
    speed : float
        Flight speed ``U`` [m/s], > 0.
    air_density : float
        [kg/m^3], > 0.
    rotation_amplitude : float
        ``Gamma_max`` [rad], in [0, pi/2).
    deflection : callable or None
        ``W(y)`` [m], complex, of an array of stations ``y`` [m]; ``W(0) = 0``.
    plunge_amplitude : complex
        Whole-wing heave amplitude [m].
    n_chordwise, n_spanwise : int
        Panels per wing, chordwise (uniform) in [1, 64] and spanwise (:func:`span_stations`)
        in [1, 64].
    steps_per_cycle : int
        Time steps per flapping period, in [8, 512].
    n_cycles : int
        Periods simulated, in [1, 20]; the loads are the means over the last one.
    wake_chords : float or None
        Wake length kept [chords] (older rows are dropped); None keeps the whole wake.
    time_extrapolation : bool
        Extrapolate to a vanishing time step from a second run at ``steps_per_cycle / 2``
        (module docstring); ``steps_per_cycle`` must then be even and >= 16.
    threads : int
        Numba threads for this run, in [1, cpu count] (clamped to numba's pool).

    Returns
    -------
    PairLoads
    """
    start = time.perf_counter()
    flight, span = _check_pair(chord, span, frequency, pitch, speed, air_density)
    settings = _check_discretisation(
        n_chordwise, n_spanwise, steps_per_cycle, n_cycles, wake_chords, time_extrapolation
    )
    threads = _check_threads(threads)
    kin, stations = _check_kinematics(
        span, rotation_amplitude, deflection, plunge_amplitude, settings["n_spanwise"]
    )

    ps, numba = _pterasoftware()
    timings = {"import": time.perf_counter() - start, "build": 0.0, "solve": 0.0, "loads": 0.0}
    fine, delta_time, n_steps = _solve(
        ps, numba, flight, kin, stations, settings, settings["steps_per_cycle"], threads, timings
    )
    runs = [fine]
    values = fine
    if settings["time_extrapolation"]:
        coarse, _, _ = _solve(
            ps, numba, flight, kin, stations, settings, settings["steps_per_cycle"] // 2,
            threads, timings,
        )  # fmt: skip
        runs.append(coarse)
        # first-order time stepping: value(dt) = value(0) + a dt + O(dt^2)
        values = {name: 2.0 * fine[name] - coarse[name] for name in _LOAD_NAMES}
    return PairLoads(
        lift=float(values["lift"]),
        thrust=float(values["thrust"]),
        power=float(values["power"]),
        lift_harmonic=complex(values["lift_harmonic"]),
        normal_harmonic=_readonly(values["normal_harmonic"]),
        delta_time=delta_time,
        n_steps=n_steps,
        runs=tuple(runs),
        timings=timings,
    )


def _readonly(values):
    arr = np.array(values, dtype=complex)
    arr.setflags(write=False)
    return arr


def _solve(ps, numba, flight, kin, stations, settings, steps_per_cycle, threads, timings):
    """One PteraSoftware run with ``steps_per_cycle``; the cycle means, the time step, the
    number of steps; adds its wall times to ``timings``."""
    t0 = time.perf_counter()
    airplane = _airplane(ps, flight["chord"], stations, settings["n_chordwise"])
    movement = _movement(
        ps, airplane, kin, flight, {**settings, "steps_per_cycle": steps_per_cycle}
    )
    problem = ps.problems.UnsteadyProblem(movement=movement, only_final_results=True)
    solver = ps.unsteady_ring_vortex_lattice_method.UnsteadyRingVortexLatticeMethodSolver(problem)
    t1 = time.perf_counter()
    with _numba_threads(numba, threads):
        solver.run(prescribed_wake=True, calculate_streamlines=False, show_progress=False)
    t2 = time.perf_counter()
    lift, thrust, power, harmonic, normal = _cycle_means(
        problem, steps_per_cycle, movement.delta_time
    )
    t3 = time.perf_counter()
    timings["build"] += t1 - t0
    timings["solve"] += t2 - t1
    timings["loads"] += t3 - t2
    means = {
        "steps_per_cycle": steps_per_cycle,
        "lift": lift,
        "thrust": thrust,
        "power": power,
        "lift_harmonic": harmonic,
        "normal_harmonic": normal,
    }
    return means, float(movement.delta_time), int(problem.num_steps)
