"""The IPMC wing in air with the UVLM's loads: a fixed point of the coupled modal equations.

docs/model.md sec. 6.12. The two-way coupling of :mod:`ipmc.physics.aeroelastic` balances the
beam against the strip theory's loads. Here the same modal equations carry the loads of the
UVLM (:func:`ipmc.physics.uvlm_lattice.flapping_pair`, elastic kinematics) instead, at one
design point, to a fixed point:

- Start: the coupled strip motion ``z_0`` at its phase resonance ``f_s``
  (:func:`ipmc.physics.aeroelastic.coupled_operating_point`), the UVLM tier's default motion.
- Frequency [choice]: fixed at ``f_s``. The phase resonance with the UVLM's loads would need
  the UVLM at two or more frequencies per iterate; the frequency is set by the added mass,
  mostly the apparent mass ``rho pi c^2 / 4`` that both theories share, while what differs is
  the damping. :attr:`UVLMCoupledMotion.quadrature_offset` measures how far the fixed point
  is from the UVLM's own phase resonance.
- Loads: the UVLM runs on ``W(y) = L sum_k psi_k(y/L) z_k`` (the Ritz basis of
  :mod:`ipmc.physics.ritz`); the first harmonic of the normal force on its strips, projected
  on the basis as the lattice moves them (:func:`~ipmc.physics.uvlm_lattice.project_normal_force`),
  gives the generalized forces ``Q_k = L int psi_k(y/L) N_1(y) dy`` [N m] (``N`` and ``w``
  both positive up), ``q_k = Q_k L / EI``.
- Iteration: the strip's attached linear operator as the preconditioner,

      den_k(Z) T_k(z) = m_act g_k + q_k^UVLM(z) - Omega_a^2 a_k z_k,

  with ``den_k = kappa_k - Omega^2 m_k - Omega_a^2 a_k`` and ``Omega_a^2 = Z L^4 / EI``
  (:func:`~ipmc.physics.aeroelastic_model._denominators`, the electrical feedback in ``m_act``
  by :func:`~ipmc.physics.aeroelastic_model._linear_state`), so that at ``z = T(z)`` the beam
  carries the UVLM's loads alone. ``z_(n+1) = z_n + r_n (T(z_n) - z_n)``: ``r_0 = 1`` (the plain
  update), then Aitken's secant factor (``relaxation="aitken"``, the default) or always 1
  (``"none"``), until the tip amplitude changes by less than ``tolerance``.
- Result: the state at which the UVLM ran last (so that loads, power and motion belong
  together), and the energy budget there: actuator = material dissipation + aerodynamic input
  power from the generalized forces, to the fixed point's accuracy (the budget's residual is
  reported); the lattice's own input power beside it differs from the latter by the time
  stepping's error only.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ipmc.physics import checks as _checks
from ipmc.physics.aero import AeroParams
from ipmc.physics.aeroelastic import coupled_operating_point
from ipmc.physics.aeroelastic_balance import _MATERIAL_FIELDS, _WING_FIELDS, _flat
from ipmc.physics.aeroelastic_model import (
    AeroelasticResponse,
    _Beam,
    _beam,
    _denominators,
    _impedance,
    _linear_state,
    energy_budget,
)
from ipmc.physics.modes import DEFAULT_N_MODES
from ipmc.physics.ritz import RitzBasis
from ipmc.physics.uvlm import _check_aero, _check_model
from ipmc.physics.uvlm_lattice import (
    DEFAULTS,
    _check_discretisation,
    _check_flight,
    _check_scalar,
    _check_threads,
    flapping_pair,
    project_normal_force,
    span_stations,
)

__all__ = ["RELAXATIONS", "UVLMCoupledMotion", "UVLMIteration", "uvlm_coupled_motion"]

RELAXATIONS = ("aitken", "none")
"""``aitken``: Aitken's secant factor from the second iterate on; ``none``: the plain update."""

_MAX_RELAXATION = 10.0  # |r| above this means the secant has no information: take 1


@dataclass(frozen=True)
class UVLMIteration:
    """One UVLM evaluation of the fixed point.

    Attributes
    ----------
    tip_deflection : complex
        ``W(L_f)`` [m] of the motion the UVLM ran on.
    power_uvlm : float
        The lattice's input power on that motion [W] (:attr:`PairLoads.power`).
    power_aerodynamic : float
        ``-(omega/2) Im(sum_k conj(z_k) Q_k)`` [W]: the input power of the generalized forces.
    change : float
        ``|A_(n+1) - A_n| / A_(n+1)`` of the tip amplitudes ``A`` of this motion and the next
        iterate [-].
    relaxation : complex
        The factor ``r_n`` of the update from this motion.
    run_time : float
        Wall time of the evaluation [s].
    """

    tip_deflection: complex
    power_uvlm: float
    power_aerodynamic: float
    change: float
    relaxation: complex
    run_time: float

    @property
    def tip_amplitude(self) -> float:
        """``|W(L_f)|`` [m]."""
        return abs(self.tip_deflection)


@dataclass(frozen=True)
class UVLMCoupledMotion:
    """The fixed point of the modal equations with the UVLM's loads at one design point.

    Complex amplitudes ``X`` mean ``Re[X e^{j 2 pi f t}]``.

    Attributes
    ----------
    frequency : float
        Drive frequency [Hz]: the coupled strip motion's phase resonance.
    strip : AeroelasticResponse
        The coupled strip motion at that frequency (the iteration's start).
    coordinates : numpy.ndarray
        Ritz coordinates ``z_k`` [-] of the motion the UVLM ran on last (the result).
    tip_deflection, tip_slope, actuation_moment : complex
        ``W(L_f)`` [m], ``W'(L_f)`` [rad], ``M_act`` [N m] of that motion.
    generalized_forces : numpy.ndarray
        ``Q_k`` [N m], complex, of the UVLM on that motion.
    power_actuator, power_structural, power_aerodynamic : float
        Cycle means [W] of the budget (:func:`~ipmc.physics.aeroelastic_model.energy_budget`):
        the actuation moment's work, the material dissipation, the generalized forces' input.
    power_uvlm : float
        The lattice's own input power on that motion [W].
    budget_residual : float
        ``(P_act - P_struct - P_aero) / P_act`` [-]: zero at an exact fixed point.
    quadrature_offset : float
        ``arg(D EI) - pi/2`` [rad] of the first mode's dynamic stiffness with the UVLM's load,
        ``D = kappa_1 - Omega^2 - q_1 / z_1``: the real part of ``D EI`` (storage stiffness
        against the mass and the air's in-phase load) vanishes at a phase resonance, so the
        offset is 0 where the frequency is the UVLM's own phase resonance too.
    iterations : tuple of UVLMIteration
        One per UVLM evaluation.
    converged : bool
        The last change fell below the tolerance.
    uvlm_runs : int
        PteraSoftware runs (two per evaluation with the time extrapolation).
    settings : dict
        The lattice's discretisation, ``tolerance``, ``max_iterations``, ``relaxation``.
    run_time : float
        Wall time of the call [s].
    length : float
        Free length ``L_f`` [m].
    basis : RitzBasis
        The basis of :attr:`coordinates`.
    """

    frequency: float
    strip: AeroelasticResponse = field(repr=False)
    coordinates: np.ndarray = field(repr=False)
    tip_deflection: complex
    tip_slope: complex
    actuation_moment: complex
    generalized_forces: np.ndarray = field(repr=False)
    power_actuator: float
    power_structural: float
    power_aerodynamic: float
    power_uvlm: float
    budget_residual: float
    quadrature_offset: float
    iterations: tuple = field(repr=False)
    converged: bool
    uvlm_runs: int
    settings: dict
    run_time: float
    length: float = field(repr=False)
    basis: RitzBasis = field(repr=False)

    @property
    def flapping_angle(self) -> float:
        """``atan(|W(L_f)| / L_f)`` [rad]."""
        return math.atan(abs(self.tip_deflection) / self.length)

    @property
    def strip_flapping_angle(self) -> float:
        """The coupled strip motion's flapping angle [rad]."""
        return float(self.strip.flapping_angle)

    def deflection(self, xi):
        """``w(xi L_f)`` [m], complex, at ``xi = y / L_f`` (last axis) in [0, 1]."""
        return self.length * np.sum(self.basis.shape(xi) * self.coordinates, axis=-1)


# --------------------------------------------------------------------------------------------
# The fixed point on any diagonal Ritz basis


@dataclass(frozen=True)
class _Problem:
    """The modal equations of one point: beam constants (one point), basis, ``den_k(Z)`` and
    the strip's linear air load ``Omega_a^2 a_k`` (both shape (1, K))."""

    beam: _Beam
    basis: RitzBasis
    den: np.ndarray
    air: np.ndarray


class _Loads(NamedTuple):
    """The aerodynamics' answer on a motion: ``q_k = Q_k L / EI`` (K,), the aerodynamics' own
    input power [W] and the solver runs it took."""

    q: np.ndarray
    power: float
    runs: int


def _problem(beam: _Beam, basis: RitzBasis, z_aero) -> _Problem:
    omega_a2 = z_aero * beam.length**4 / beam.bending
    return _Problem(
        beam, basis, _denominators(beam, basis, z_aero), omega_a2[:, None] * basis.air_mass
    )


def _update(problem: _Problem, z, q):
    """``T(z)``: the preconditioned modal equations' solution with the loads ``q`` of ``z``."""
    target, _ = _linear_state(
        problem.beam, problem.basis, problem.den, (q - problem.air[0] * z)[None]
    )
    return target[0]


def _tip(problem: _Problem, z):
    return problem.beam.length[0] * np.sum(problem.basis.tip_value * z)


def _relaxation(previous, residual, relaxation):
    """Aitken's secant factor ``r_n = -r_(n-1) |d_(n-1)|^2 / <d_(n-1), d_n - d_(n-1)>`` of the
    residuals ``d = T(z) - z`` (exactly ``1 / (1 - a)`` for a map ``T(z) = a z + b``; the
    complex inner product ``<u, v> = sum conj(u) v``), or 1 without a previous step."""
    if previous is None:
        return 1.0 + 0j
    r_prev, d_prev = previous
    dot = np.sum(np.conj(d_prev) * (residual - d_prev))
    if dot == 0:
        return 1.0 + 0j
    r = -r_prev * np.sum(np.abs(d_prev) ** 2) / dot
    return complex(r) if np.isfinite(r) and abs(r) <= _MAX_RELAXATION else 1.0 + 0j


def fixed_point(problem: _Problem, z0, evaluate: Callable, tolerance, max_iterations, relaxation):
    """The fixed point ``z = T(z)`` from ``z0`` (model.md sec. 6.12).

    ``evaluate(z) -> _Loads``: the aerodynamics on the motion ``z``. Returns the state at
    which the loads were evaluated last, those loads, the records (one dict per evaluation),
    whether the last change fell below ``tolerance`` and the solver runs.
    """
    z = np.asarray(z0, dtype=complex)
    records, previous, runs = [], None, 0
    for _ in range(max_iterations):
        start = time.perf_counter()
        loads = evaluate(z)
        runs += loads.runs
        residual = _update(problem, z, loads.q) - z
        r = _relaxation(previous, residual, relaxation) if relaxation == "aitken" else 1.0 + 0j
        new = z + r * residual
        tip, new_tip = abs(_tip(problem, z)), abs(_tip(problem, new))
        change = abs(new_tip - tip) / new_tip if new_tip > 0 else 0.0
        records.append(
            {"z": z, "loads": loads, "change": change, "relaxation": r,
             "run_time": time.perf_counter() - start}
        )  # fmt: skip
        if change <= tolerance:
            return z, loads, records, True, runs
        previous, z = (r, residual), new
    return records[-1]["z"], records[-1]["loads"], records, False, runs


def _budget(problem: _Problem, z, q):
    """``(P_act, P_struct, P_aero)`` [W], ``m_act`` and ``Theta`` of the state ``z`` with the
    loads ``q``."""
    beam, basis = problem.beam, problem.basis
    theta = np.sum(basis.tip_slope * z)
    m_act = beam.static_slope + beam.feedback * theta  # m_act = m_v + e Theta
    power = energy_budget(beam, basis, z[None], m_act, q[None])
    return tuple(float(p[0]) for p in power), complex(m_act[0]), complex(theta)


# --------------------------------------------------------------------------------------------
# The IPMC wing with the UVLM


def _uvlm_evaluator(problem: _Problem, flight: dict, lattice: dict, threads: int):
    """``evaluate(z)``: the UVLM on the elastic motion ``z`` and its loads ``q = Q L / EI``."""
    length = float(problem.beam.length[0])
    basis = problem.basis
    stations = span_stations(length, lattice["n_spanwise"])
    shapes = basis.shape(stations / length)  # (stations, K)
    scale = length * length / complex(problem.beam.bending[0])  # q = L^2 P / EI, Q = L P
    runs = 2 if lattice["time_extrapolation"] else 1

    def evaluate(z):
        def deflection(y):
            return length * np.sum(basis.shape(np.asarray(y) / length) * z, axis=-1)

        loads = flapping_pair(**flight, deflection=deflection, **lattice, threads=threads)
        q = scale * project_normal_force(loads.normal_harmonic, shapes)
        return _Loads(q=q, power=float(loads.power), runs=runs)

    return evaluate


def _strip_problem(wing, material, strip, speed, pitch, voltage, aero):
    """The :class:`_Problem` of the point at the strip motion's frequency (the preconditioner:
    the strip's attached impedance ``Z``, the electrical feedback on)."""
    fields = {name: _flat(getattr(wing, name), (1,)) for name in _WING_FIELDS}
    fields.update({name: _flat(getattr(material, name), (1,)) for name in _MATERIAL_FIELDS})
    frequency = _flat(strip.frequency, (1,))
    beam = _beam(fields, frequency, _flat(voltage, (1,)), True)
    chord, length = fields["width"], fields["length"]
    z_aero, _ = _impedance(
        frequency, _flat(speed, (1,)), chord, 2.0 * length / chord, _flat(pitch, (1,)), aero
    )
    return _problem(beam, strip.basis, z_aero)


def _check_iteration(tolerance, max_iterations, relaxation):
    tolerance = float(_checks.check_in_range("tolerance", tolerance, 1e-6, 0.5))
    max_iterations = _checks.check_int_at_least("max_iterations", max_iterations, 1)
    _checks.check_choice("relaxation", relaxation, set(RELAXATIONS))
    return tolerance, max_iterations


def uvlm_coupled_motion(
    wing,
    material,
    *,
    pitch,
    speed,
    voltage=1.0,
    aero: AeroParams = AeroParams(),  # noqa: B008 -- frozen, immutable default
    n_modes=DEFAULT_N_MODES,
    n_chordwise=DEFAULTS["n_chordwise"],
    n_spanwise=DEFAULTS["n_spanwise"],
    steps_per_cycle=DEFAULTS["steps_per_cycle"],
    n_cycles=DEFAULTS["n_cycles"],
    wake_chords=DEFAULTS["wake_chords"],
    time_extrapolation=DEFAULTS["time_extrapolation"],
    threads=1,
    tolerance=0.01,
    max_iterations=8,
    relaxation="aitken",
) -> UVLMCoupledMotion:
    """The IPMC wing's motion in air with the UVLM's loads (model.md sec. 6.12).

    The fixed point of the modal equations of :mod:`ipmc.physics.aeroelastic` with the
    UVLM's generalized forces, from the coupled strip motion, at its phase resonance (module
    docstring). One design point (scalars only).

    Parameters
    ----------
    wing, material : Wing, IPMC
        Scalar fields.
    pitch : float
        Pitch of the wing [rad], in [-45, 45] deg.
    speed : float
        Flight speed [m/s], > 0.
    voltage : float
        Voltage amplitude [V], finite and not 0.
    aero : AeroParams
        Scalar fields, ``zero_lift_angle = 0``; the strip motion (start and preconditioner)
        uses all of it, the UVLM ``air_density``.
    n_modes : int
        Clamped-free modes of the basis (with the residual static shape), >= 1.
    n_chordwise, n_spanwise, steps_per_cycle, n_cycles, wake_chords, time_extrapolation, threads
        The UVLM's discretisation and threads (:func:`ipmc.physics.uvlm_lattice.flapping_pair`).
    tolerance : float
        Relative change of the tip amplitude below which the iteration stops, in [1e-6, 0.5].
    max_iterations : int
        UVLM evaluations at most, >= 1.
    relaxation : {"aitken", "none"}
        Aitken's secant factor from the second update on, or the plain update.

    Returns
    -------
    UVLMCoupledMotion
    """
    start = time.perf_counter()
    _check_model(wing, material)
    pitch, speed = _check_flight(pitch, speed)
    voltage = _check_scalar("voltage", voltage, _checks.check_finite, "V")
    if voltage == 0.0:
        raise ValueError("voltage must not be 0: the fixed point needs a motion, got 0.0 V")
    _check_aero(aero)
    n_modes = _checks.check_int_at_least("n_modes", n_modes, 1)
    lattice = _check_discretisation(
        n_chordwise, n_spanwise, steps_per_cycle, n_cycles, wake_chords, time_extrapolation
    )
    threads = _check_threads(threads)
    tolerance, max_iterations = _check_iteration(tolerance, max_iterations, relaxation)

    strip, found = coupled_operating_point(
        wing, material, speed=speed, pitch=pitch, voltage=voltage, aero=aero, n_modes=n_modes
    )
    if not (bool(found) and bool(strip.converged)):
        raise ValueError(
            "the coupled strip motion of this point did not converge (resonance found: "
            f"{bool(found)}, relative change {float(strip.change):.3g}): it is the fixed "
            "point's start and frequency; choose another operating point"
        )
    problem = _strip_problem(wing, material, strip, speed, pitch, voltage, aero)
    flight = {
        "chord": float(wing.width),
        "span": float(wing.length),
        "frequency": float(strip.frequency),
        "pitch": pitch,
        "speed": speed,
        "air_density": float(aero.air_density),
    }
    evaluate = _uvlm_evaluator(problem, flight, lattice, threads)
    z0 = np.reshape(strip.coordinates, -1)
    z, loads, records, converged, runs = fixed_point(
        problem, z0, evaluate, tolerance, max_iterations, relaxation
    )
    settings = {
        **lattice,
        "tolerance": tolerance,
        "max_iterations": max_iterations,
        "relaxation": relaxation,
    }
    return _result(problem, strip, z, loads, records, converged, runs, settings, start)


def _iteration(problem: _Problem, record) -> UVLMIteration:
    z, loads = record["z"], record["loads"]
    _, _, aerodynamic = _budget(problem, z, loads.q)[0]
    return UVLMIteration(
        tip_deflection=complex(_tip(problem, z)),
        power_uvlm=loads.power,
        power_aerodynamic=aerodynamic,
        change=float(record["change"]),
        relaxation=complex(record["relaxation"]),
        run_time=float(record["run_time"]),
    )


def _quadrature_offset(problem: _Problem, z, q):
    """``arg(D EI) - pi/2`` of the first mode's row (:attr:`UVLMCoupledMotion.quadrature_offset`):
    ``D EI = kappa_1 EI - omega^2 rho b h L^4 - (q_1/z_1) EI`` has a vanishing real part at the
    phase resonance (the storage stiffness against the mass and the air's in-phase load)."""
    k = 1 if problem.basis.residual else 0
    beam, basis = problem.beam, problem.basis
    d = basis.stiffness[k] - beam.omega2[0] * basis.structural_mass[k] - q[k] / z[k]
    return float(np.angle(d * beam.bending[0]) - 0.5 * math.pi)


def _result(problem, strip, z, loads, records, converged, runs, settings, start):
    (actuator, structural, aerodynamic), m_act, theta = _budget(problem, z, loads.q)
    beam = problem.beam
    scale = complex(beam.bending[0] / beam.length[0])  # EI / L [N m]
    coordinates = np.array(z, dtype=complex)
    coordinates.setflags(write=False)
    forces = np.array(loads.q * scale, dtype=complex)  # Q = q EI / L
    forces.setflags(write=False)
    return UVLMCoupledMotion(
        frequency=float(strip.frequency),
        strip=strip,
        coordinates=coordinates,
        tip_deflection=complex(_tip(problem, z)),
        tip_slope=theta,
        actuation_moment=m_act * scale,
        generalized_forces=forces,
        power_actuator=actuator,
        power_structural=structural,
        power_aerodynamic=aerodynamic,
        power_uvlm=loads.power,
        budget_residual=(actuator - structural - aerodynamic) / actuator,
        quadrature_offset=_quadrature_offset(problem, z, loads.q),
        iterations=tuple(_iteration(problem, r) for r in records),
        converged=bool(converged),
        uvlm_runs=int(runs),
        settings=settings,
        run_time=time.perf_counter() - start,
        length=float(beam.length[0]),
        basis=problem.basis,
    )
