"""Structure-to-aerodynamics coupling: cycle-mean lift, thrust and power of an IPMC wing.

model.md section 3. The wing flaps at its operating point (the first-mode resonance of the
electromechanical cantilever, :func:`ipmc.physics.structure.operating_point`); the deflection at
that
frequency drives DeLaurier's strip theory (:mod:`ipmc.physics.aero`). No torsion: every strip
keeps the
pitch ``theta = theta_a`` (the seed's pitch angle) and ``theta_w = 0``. The chord is the wing
width ``b``; the aspect ratio of a pair is ``AR = (2 L_f)^2 / (2 L_f b) = 2 L_f / b``.

Two span integrations (``method``):

- ``"section75"`` (the seed's): rigid flapping ``Gamma(t) = Gamma_max cos(wt)`` with
  ``Gamma_max`` the operating flapping angle, the kinematics of the strip at ``y = 0.75 L_f``
  (``hd = y Gamma_max w sin(wt)``), its loads per unit span times ``L_f``, the lift times
  ``cos(Gamma)``;
- ``"strip"``: ``n_strips`` strips over the free length moving with the elastic shape,
  ``w(y, t) = Re[W(y) e^{jwt}]``, ``hd = -dw/dt``, ``Gamma = atan(dw/dy)``. The strips sit at
  the Gauss-Legendre nodes of the free length and are weighted by its weights [choice]: the
  span integral of the smooth elastic loads then converges exponentially with ``n_strips``
  (a midpoint rule converges as ``n_strips^-2``: 20 midpoint strips leave the power ~1.2e-3
  off; 20 Gauss strips are converged to ~1e-8 in attached flow).

Cycle means over ``n_phase`` equally spaced phases (end point excluded) of one wing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ipmc.physics import checks as _checks
from ipmc.physics import structure
from ipmc.physics.aero import (
    _NUMERIC_FIELDS,
    AeroParams,
    _angle_factors,
    _replace_unchecked,
    _strip_kernel,
    finite_span_terms,
    skin_friction_coefficient,
)
from ipmc.physics.aeroelastic import (
    COUPLINGS,
    BalanceSettings,
    coupled_operating_point,
    vacuum_budget,
)
from ipmc.physics.deficiency import _deficiency_parts
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.units import STANDARD_GRAVITY

__all__ = ["METHODS", "Performance", "performance"]

METHODS = ("section75", "strip")
SECTION_STATION = 0.75
"""Span station of the seed's representative section, as a fraction of ``L_f`` (seed sec. 4)."""

# Elements (points x [strips x] phases) evaluated at once: the kernel keeps ~10 buffers of this
# size (0.5 MiB each) alive, which stay in a 2 MiB L2 cache, while the Python overhead per chunk
# (~100 numpy calls) stays below ~10 % of the work; measured best of 2^15 .. 2^19 on this machine.
_CHUNK_ELEMENTS = 1 << 16
_BLOCK_POINTS = 1 << 14  # points whose per-point coefficients are formed at once (~0.1 MiB each)


@dataclass(frozen=True)
class Performance:
    """Cycle means of one wing (arrays of the broadcast design shape), SI units.

    Attributes
    ----------
    frequency : ndarray
        Flapping (operating) frequency [Hz].
    flapping_angle : ndarray
        Flapping amplitude ``atan(|W(L_f)| / L_f)`` at the voltage [rad].
    tip_deflection : ndarray
        Tip deflection amplitude ``|W(L_f)|`` at the voltage [m].
    lift : ndarray
        Mean lift of one wing [N].
    thrust : ndarray
        Mean thrust of one wing [N].
    power : ndarray
        Mean aerodynamic input power of one wing [W].
    efficiency : ndarray
        Propulsive efficiency ``thrust * speed / power`` [-]; NaN where thrust or power <= 0.
    wing_mass : ndarray
        Mass of one wing ``rho b h L_t`` [kg].
    net_lift_pair : ndarray
        Net lift of a pair of wings ``2 (lift - wing_mass g)`` [N].
    attached_fraction : ndarray
        Fraction of the cycle (and of the strips) with attached flow [-].
    power_actuator : ndarray
        Mean power of the actuation moment on the beam (electrical to mechanical) [W].
    power_structural : ndarray
        Mean material (hysteretic) dissipation of the beam [W].
    power_aeroelastic : ndarray
        Mean aerodynamic input power in the beam's energy budget [W]: the work the coupled
        solve's strip loads take from the beam (``power_actuator = power_structural +
        power_aeroelastic``); equal to ``power`` for ``method="strip"`` in attached flow; 0 in
        vacuo (``coupling="none"``), where the air does no work on the beam.
    coupling_iterations : ndarray
        Harmonic-balance iterations of the coupled solve (0 in vacuo).
    coupling_converged : ndarray
        Boolean: the coupled solve converged (True in vacuo).
    resonance_found : ndarray
        Boolean: the operating frequency is a resonance (the in-vacuo peak of ``|W(f)|``, or
        the coupled first mode's phase resonance).
    """

    frequency: np.ndarray
    flapping_angle: np.ndarray
    tip_deflection: np.ndarray
    lift: np.ndarray
    thrust: np.ndarray
    power: np.ndarray
    efficiency: np.ndarray
    wing_mass: np.ndarray
    net_lift_pair: np.ndarray
    attached_fraction: np.ndarray
    power_actuator: np.ndarray
    power_structural: np.ndarray
    power_aeroelastic: np.ndarray
    coupling_iterations: np.ndarray
    coupling_converged: np.ndarray
    resonance_found: np.ndarray


def performance(
    wing,
    material,
    *,
    pitch,
    speed,
    voltage=1.0,
    method="section75",
    aero: AeroParams = AeroParams(),  # noqa: B008 -- frozen, immutable default
    n_phase=180,
    n_strips=20,
    n_modes=6,
    coupling="aeroelastic",
    balance: BalanceSettings = BalanceSettings(),  # noqa: B008 -- frozen, immutable default
) -> Performance:
    """Cycle-mean lift, thrust and power of an IPMC wing flapping at its operating point.

    Every array input broadcasts (numpy rules) with the wing's, the material's and the aero
    parameters' fields: a grid (species x voltage x pitch x speed) or a Monte-Carlo sample of
    materials, geometries and aerodynamic parameters is one call.

    Parameters
    ----------
    wing : ipmc.physics.geometry.Wing
        Wing geometry (length ``L_f``, width = chord ``b``, thickness, clamp length) [m].
    material : ipmc.physics.material.IPMC
        IPMC material.
    pitch : array_like
        Pitch angle of the flapping axis ``theta_a`` (= chord pitch, no torsion) [rad], finite.
    speed : array_like
        Flight speed ``U`` [m/s], > 0.
    voltage : array_like
        Amplitude of the harmonic drive voltage [V], finite; the response is linear in it.
    method : {"section75", "strip"}
        Span integration (module docstring).
    aero : ipmc.physics.aero.AeroParams
        Aerodynamic parameters; array-valued fields broadcast with the design like ``pitch``
        (e.g. a Monte-Carlo sample of ``suction_efficiency`` together with a material sample).
    n_phase : int
        Phases per cycle, >= 16.
    n_strips : int
        Strips over the free length for ``method="strip"``, >= 1.
    n_modes : int
        Assumed modes of the structure.
    coupling : {"aeroelastic", "none"}
        ``"aeroelastic"`` (default): the flapping motion of the beam in air, two-way coupled
        to the strip loads at the phase resonance of the coupled first mode
        (:mod:`ipmc.physics.aeroelastic`, model.md sec. 3.8); ``"none"``: the seed's one-way
        procedure, the in-vacuo motion at the first-mode peak of ``|W(f)|``.
    balance : ipmc.physics.aeroelastic.BalanceSettings
        Numerical settings of the coupled solve's harmonic balance.

    Returns
    -------
    Performance
        Cycle means per wing (and the pair's net lift), each of the broadcast shape.
    """
    checked = _check_inputs(wing, material, pitch, speed, voltage, method, aero)
    pitch, speed, voltage, base_shape, shape = checked
    n_phase = _checks.check_int_at_least("n_phase", n_phase, 16)
    n_strips = _checks.check_int_at_least("n_strips", n_strips, 1)
    n_modes = _checks.check_int_at_least("n_modes", n_modes, 1)
    _checks.check_choice("coupling", coupling, set(COUPLINGS))
    if not isinstance(balance, BalanceSettings):
        raise TypeError(f"balance must be an aeroelastic.BalanceSettings, got {balance!r}")
    stations = n_strips if method == "strip" else 0
    if coupling == "none":
        # structure, once per wing/material (the response is linear in the voltage)
        response = _unit_voltage_response(wing, material, n_modes, stations)
        scale = voltage
    else:
        response = _coupled_motion(
            wing, material, pitch, speed, voltage, aero, n_modes, stations, balance, shape
        )
        base_shape, scale = shape, np.ones(())
    lift, thrust, power, attached = _cycle_means(
        response, base_shape, shape, pitch, speed, scale, aero, method, n_phase, n_strips
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        efficiency = np.where((thrust > 0) & (power > 0), thrust * speed / power, np.nan)
    mass = np.broadcast_to(response["wing_mass"], shape)
    tip = np.abs(scale) * np.broadcast_to(response["tip_deflection"], shape)
    # the powers of the in-vacuo response are per 1 V, quadratic in the voltage
    budget = {name: np.broadcast_to(response[name], shape) for name in _BUDGET}
    for name in _BUDGET[:3]:
        budget[name] = budget[name] * (scale * scale)
    return Performance(
        frequency=np.broadcast_to(response["frequency"], shape).copy(),
        flapping_angle=np.arctan(tip / np.broadcast_to(response["length"], shape)),
        tip_deflection=tip,
        lift=lift,
        thrust=thrust,
        power=power,
        efficiency=efficiency,
        wing_mass=mass.copy(),
        net_lift_pair=2.0 * (lift - mass * STANDARD_GRAVITY),
        attached_fraction=attached,
        **{name: value.copy() for name, value in budget.items()},
    )


_BUDGET = (
    "power_actuator",
    "power_structural",
    "power_aeroelastic",
    "coupling_iterations",
    "coupling_converged",
    "resonance_found",
)
"""The energy budget (quadratic in the voltage in vacuo) and the coupled solve's flags."""


def _check_inputs(wing, material, pitch, speed, voltage, method, aero):
    """Validate :func:`performance`'s inputs; return the checked arrays and the two shapes."""
    if not isinstance(wing, Wing):
        raise TypeError(f"wing must be an ipmc.physics.geometry.Wing, got {type(wing).__name__}")
    if not isinstance(material, IPMC):
        raise TypeError(
            f"material must be an ipmc.physics.material.IPMC, got {type(material).__name__}"
        )
    if not isinstance(aero, AeroParams):
        raise TypeError(f"aero must be an ipmc.physics.aero.AeroParams, got {aero!r}")
    _checks.check_choice("method", method, set(METHODS))
    pitch = _checks.check_finite("pitch", pitch, "rad")
    speed = _checks.check_positive("speed", speed, "m/s")
    voltage = _checks.check_finite("voltage", voltage, "V")
    base_shape = _checks.check_broadcastable({"wing": wing.shape, "material": material.shape})
    shape = _checks.check_broadcastable(
        {
            "wing/material": base_shape,
            "pitch": pitch.shape,
            "speed": speed.shape,
            "voltage": voltage.shape,
            "aero": aero.shape,
        }
    )
    return pitch, speed, voltage, base_shape, shape


def _cycle_means(
    response, base_shape, shape, pitch, speed, voltage, aero, method, n_phase, n_strips
):
    """Lift, thrust, power and attached fraction of every point, in cache-sized chunks."""
    n_base = max(1, math.prod(base_shape))
    index = np.broadcast_to(np.arange(n_base).reshape(base_shape), shape).ravel()
    flat = {
        name: np.broadcast_to(value, shape).ravel()
        for name, value in (("pitch", pitch), ("speed", speed), ("voltage", voltage))
    }
    # array-valued aero parameters, flattened like pitch/speed/voltage (none when all are
    # scalars: the kernels then get ``aero`` itself)
    aero_flat = {
        name: np.broadcast_to(getattr(aero, name), shape).ravel()
        for name in _NUMERIC_FIELDS
        if np.ndim(getattr(aero, name))
    }
    n = index.size
    outputs = [np.empty(n) for _ in range(4)]  # lift, thrust, power, attached
    phase = np.arange(n_phase) * (2.0 * math.pi / n_phase)
    basis = _harmonic_basis(np.sin(phase), np.cos(phase))
    per_point = n_phase * (n_strips if method == "strip" else 1)
    step = max(1, _CHUNK_ELEMENTS // per_point)
    kernel = _section75_chunk if method == "section75" else _strip_chunk
    block = step * max(1, _BLOCK_POINTS // step)
    for begin in range(0, n, block):
        # the per-point coefficients of a block of chunks at once (numpy calls per chunk
        # saved; elementwise, so the same numbers)
        bl = slice(begin, min(n, begin + block))
        point = _point_coefficients(response, index[bl], flat, bl, aero, aero_flat)
        for start in range(begin, bl.stop, step):
            sl = slice(start, min(n, start + step))
            local = slice(start - begin, sl.stop - begin)
            chunk_aero = aero
            if aero_flat:  # per-point values of this chunk, shape (points,)
                chunk_aero = _replace_unchecked(aero, {k: v[sl] for k, v in aero_flat.items()})
            out = kernel(
                response,
                index[sl],
                flat["pitch"][sl],
                flat["speed"][sl],
                flat["voltage"][sl],
                basis,
                chunk_aero,
                {name: value[local] for name, value in point.items()},
            )
            for array, value in zip(outputs, out, strict=True):
                array[sl] = value
    return tuple(array.reshape(shape) for array in outputs)


def _point_coefficients(response, index, flat, sl, aero, aero_flat):
    """:func:`_aero_coefficients` of the points ``index`` (the slice ``sl`` of the flat
    inputs), each broadcast to the points, with the angle factors ``a_v``, ``a_a``, ``a_0``."""
    if aero_flat:
        aero = _replace_unchecked(aero, {k: v[sl] for k, v in aero_flat.items()})
    length, chord = response["flat"]["length"][index], response["flat"]["chord"][index]
    frequency = response["flat"]["frequency"][index]
    coeffs, factors = _aero_coefficients(
        flat["speed"][sl], chord, frequency, 2.0 * length / chord, flat["pitch"][sl], aero
    )
    coeffs.update(zip(("a_v", "a_a", "a_0"), factors, strict=True))
    return {name: np.broadcast_to(value, index.shape) for name, value in coeffs.items()}


# --------------------------------------------------------------------------------------------
# Structure at unit voltage
# --------------------------------------------------------------------------------------------


def _unit_voltage_response(wing, material, n_modes, n_strips):
    """Operating point at 1 V on the wing/material broadcast shape, as flat arrays.

    Returns a dict with ``frequency``, ``length``, ``chord``, ``tip_deflection`` (|W(L_f)| at
    1 V), ``wing_mass`` (all of the base shape) and, when ``n_strips`` > 0, the flat
    ``shape``/``slope`` arrays (n_base, n_strips) of the complex deflection ``W(y)`` and
    ``dW/dy`` at the strip (Gauss-Legendre) stations at 1 V.
    """
    op = structure.operating_point(wing, material, voltage=1.0, n_modes=n_modes)
    base = np.broadcast_shapes(np.shape(op.frequency), wing.shape, material.shape)
    actuator, structural = vacuum_budget(op.response)
    out = {
        "frequency": np.broadcast_to(op.frequency, base),
        "length": np.broadcast_to(wing.length, base),
        "chord": np.broadcast_to(wing.width, base),
        "tip_deflection": np.broadcast_to(op.tip_deflection, base),
        "wing_mass": np.broadcast_to(structure.wing_mass(wing, material), base),
        "power_actuator": np.broadcast_to(actuator, base),
        "power_structural": np.broadcast_to(structural, base),
        "power_aeroelastic": np.zeros(base),
        "coupling_iterations": np.zeros(base, dtype=np.int64),
        "coupling_converged": np.ones(base, dtype=bool),
        "resonance_found": np.broadcast_to(op.peak_found, base),
    }
    if n_strips:
        nodes, weights = np.polynomial.legendre.leggauss(n_strips)
        # Gauss-Legendre on [0, L_f]: y_i = L_f (1 + x_i) / 2, weights w_i / 2 (sum 1)
        out["strip_weights"] = 0.5 * weights
        y = 0.5 * (1.0 + nodes) * np.asarray(wing.length)[..., None]
        shape_y, slope_y = _shape_and_slope(op, y)
        out["shape"] = np.broadcast_to(shape_y, (*base, n_strips)).reshape(-1, n_strips)
        out["slope"] = np.broadcast_to(slope_y, (*base, n_strips)).reshape(-1, n_strips)
    out["flat"] = {
        name: np.asarray(out[name]).reshape(-1)
        for name in ("frequency", "length", "chord", "tip_deflection")
    }
    return out


def _coupled_motion(wing, material, pitch, speed, voltage, aero, n_modes, n_strips, balance, shape):
    """The coupled operating point of every point at its voltage, as flat arrays of the points
    (the keys of :func:`_unit_voltage_response`, at the voltage instead of 1 V)."""
    response, found = coupled_operating_point(
        wing,
        material,
        speed=speed,
        pitch=pitch,
        voltage=voltage,
        aero=aero,
        n_modes=n_modes,
        settings=balance,
    )

    def full(value):
        return np.broadcast_to(value, shape)

    out = {
        "frequency": full(response.frequency),
        "length": full(wing.length),
        "chord": full(wing.width),
        "tip_deflection": full(np.abs(response.tip_deflection)),
        "wing_mass": full(structure.wing_mass(wing, material)),
        "power_actuator": full(response.power_actuator),
        "power_structural": full(response.power_structural),
        "power_aeroelastic": full(response.power_aerodynamic),
        "coupling_iterations": full(response.iterations),
        "coupling_converged": full(response.converged),
        "resonance_found": full(found),
    }
    if n_strips:
        nodes, weights = np.polynomial.legendre.leggauss(n_strips)
        out["strip_weights"] = 0.5 * weights
        xi = 0.5 * (1.0 + nodes)  # Gauss-Legendre stations of the strips, y = xi L_f
        for name, value in (("shape", response.deflection(xi)), ("slope", response.slope(xi))):
            out[name] = np.broadcast_to(value, (*shape, n_strips)).reshape(-1, n_strips)
    out["flat"] = {
        name: np.asarray(out[name]).reshape(-1)
        for name in ("frequency", "length", "chord", "tip_deflection")
    }
    return out


def _shape_and_slope(op, y):
    """Complex ``W(y)`` and ``dW/dy`` of the operating point at stations ``y`` [m] (last axis)."""
    return op.response.deflection(y), op.response.slope(y)


# --------------------------------------------------------------------------------------------
# Chunk kernels: the loads of ipmc.physics.aero on (points, [strips,] phases) arrays
# --------------------------------------------------------------------------------------------


def _aero_coefficients(speed, chord, frequency, aspect_ratio, pitch, aero):
    """Per-point quantities of the strip theory that do not depend on the phase."""
    k = math.pi * frequency * chord / speed
    f, g_over_k = _deficiency_parts(k, aspect_ratio, aero.exact_theodorsen)
    jones, downwash = finite_span_terms(aspect_ratio, pitch, aero)
    factors = _angle_factors(
        speed=speed,
        chord=chord,
        f=f,
        g_over_k=g_over_k,
        jones=jones,
        downwash=downwash,
        mean_pitch=pitch,
    )
    coeffs = {
        "f": f,
        "g_over_k": g_over_k,
        "jones": jones,
        "downwash": downwash,
        "friction": skin_friction_coefficient(speed, chord, aero),
        "cos_pitch": np.cos(pitch),
        "sin_pitch": np.sin(pitch),
    }
    return coeffs, factors


def _aero_columns(aero, axes):
    """``aero`` with its array fields (per point, shape (points,)) as columns (points, 1...)
    that broadcast against the phase (and strip) axes; ``aero`` itself when all are scalars."""
    arrays = {name: getattr(aero, name) for name in _NUMERIC_FIELDS}
    arrays = {k: v.reshape(-1, *(1,) * axes) for k, v in arrays.items() if np.ndim(v)}
    return _replace_unchecked(aero, arrays) if arrays else aero


def _mean_loads(speed, chord, pitch, hd, hdd, angle, coeffs, aero, lift_weight, mean_axis):
    """Means over ``mean_axis`` of lift (weighted by ``cos Gamma``), thrust, power and
    attachment, from ipmc.physics.aero's kernel for the no-torsion wing (theta = theta_bar =
    theta_a,
    no pitch rate)."""
    return _strip_kernel(
        speed=speed,
        chord=chord,
        plunge_velocity=hd,
        plunge_acceleration=hdd,
        pitch_minus_mean=None,  # theta = theta_bar (no torsion)
        cos_q=None,  # q = theta - theta_a = 0
        sin_q=None,
        pitch_rate=None,
        pitch_acceleration=None,
        mean_pitch=pitch,
        params=aero,
        angle=angle,
        mean_axis=mean_axis,
        lift_weight=lift_weight,
        **coeffs,
    )


def _harmonic_basis(sin_phase, cos_phase):
    """Rows ``1, sin(wt), cos(wt)``: harmonic signals are coefficient triples times this."""
    return np.stack([np.ones_like(sin_phase), sin_phase, cos_phase])


@lru_cache(maxsize=8)
def _cos_symmetry(n_phase):
    """For the phases ``2 pi k / n_phase``: the index ``m(k)`` of a phase with the same
    ``|cos|`` among the first ones (``cos(2 pi - x) = cos(x)``; for an even count also
    ``cos(pi - x) = -cos(x)``: ``m <= n_phase / 4``), and the largest ``m``."""
    k = np.arange(n_phase)
    m = np.minimum(k, n_phase - k)
    if n_phase % 2 == 0:
        m = np.minimum(m, n_phase // 2 - m)
    return m, int(m.max())


def _section75_chunk(response, index, pitch, speed, voltage, basis, aero, point):
    flat = response["flat"]
    length = flat["length"][index]
    chord = flat["chord"][index]
    frequency = flat["frequency"][index]
    omega = 2.0 * math.pi * frequency
    gamma_max = np.arctan(np.abs(voltage) * flat["tip_deflection"][index] / length)
    coeffs = dict(point)
    a_v, a_a, a_0 = (coeffs.pop(name) for name in ("a_v", "a_a", "a_0"))
    # hd = y Gamma_max w sin(wt) at y = 0.75 L_f, hdd = y Gamma_max w^2 cos(wt),
    # Gamma = Gamma_max cos(wt); angle = a_v hd + a_a hdd + a_0 (DeLaurier eq. 3)
    amplitude = SECTION_STATION * length * gamma_max * omega
    col = (slice(None), None)
    # elementwise products, not a BLAS product (points, 3) @ (3, phases): a BLAS kernel's
    # rounding may depend on how many points share the call
    sin_phase, cos_phase = basis[1], basis[2]
    hd = amplitude[col] * sin_phase
    hdd = (amplitude * omega)[col] * cos_phase
    angle = (a_v * amplitude)[col] * sin_phase
    angle += (a_a * amplitude * omega)[col] * cos_phase
    angle += np.asarray(a_0)[..., None]
    coeffs = {name: np.asarray(value)[..., None] for name, value in coeffs.items()}
    # seed eq. 37: the lift counts with cos(Gamma), Gamma = Gamma_max cos(wt), an even function
    # of cos(wt): evaluated on the phases of distinct |cos(wt)| only (a quarter of them)
    same, last = _cos_symmetry(basis.shape[1])
    cos_gamma = np.cos(gamma_max[col] * np.abs(cos_phase[: last + 1])).take(same, axis=1)
    lift, thrust, power, attached = _mean_loads(
        speed[col],
        chord[col],
        pitch[col],
        hd,
        hdd,
        angle,
        coeffs,
        _aero_columns(aero, 1),
        cos_gamma,
        -1,
    )
    return length * lift[:, 0], length * thrust[:, 0], length * power[:, 0], attached[:, 0]


def _strip_chunk(response, index, pitch, speed, voltage, basis, aero, point):
    flat = response["flat"]
    length = flat["length"][index]
    chord = flat["chord"][index]
    omega = 2.0 * math.pi * flat["frequency"][index]
    coeffs = dict(point)
    factors = [coeffs.pop(name) for name in ("a_v", "a_a", "a_0")]
    col = (slice(None), None)
    a_v, a_a, a_0 = (np.asarray(a)[..., None] for a in factors)
    w = response["shape"][index] * voltage[col]  # (points, strips), complex, at the voltage
    dw = response["slope"][index] * voltage[col]
    om = omega[col]
    # w(y,t) = Re[W e^{jwt}]: hd = -dw/dt = w (Wr sin + Wi cos), hdd = w^2 (Wr cos - Wi sin),
    # dw/dy = W'r cos - W'i sin; angle = a_v hd + a_a hdd + a_0 (DeLaurier eq. 3)
    hd_s, hd_c = om * w.real, om * w.imag
    hdd_s, hdd_c = -om * om * w.imag, om * om * w.real
    zero = np.zeros_like(hd_s)
    coefficients = np.stack(
        [
            np.stack([zero, hd_s, hd_c], axis=-1),
            np.stack([zero, hdd_s, hdd_c], axis=-1),
            np.stack(
                [
                    np.broadcast_to(a_0, zero.shape),
                    a_v * hd_s + a_a * hdd_s,
                    a_v * hd_c + a_a * hdd_c,
                ],
                axis=-1,
            ),
            np.stack([zero, -dw.imag, dw.real], axis=-1),
        ]
    )  # (4, points, strips, 3)
    n_points, n_strips = zero.shape
    # one matrix product per signal: (points * strips, 3) @ (3, phases)
    harmonics = (coefficients.reshape(4, n_points * n_strips, 3) @ basis).reshape(
        4, n_points, n_strips, -1
    )
    hd, hdd, angle, slope = harmonics
    col3 = (slice(None), None, None)
    coeffs = {name: np.asarray(value)[..., None, None] for name, value in coeffs.items()}
    # cos(Gamma) = cos(atan(dw/dy)) = 1 / sqrt(1 + (dw/dy)^2), seed eq. 37, in place
    cos_gamma = np.multiply(slope, slope, out=slope)
    cos_gamma += 1.0
    np.sqrt(cos_gamma, out=cos_gamma)
    np.divide(1.0, cos_gamma, out=cos_gamma)
    lift, thrust, power, attached = _mean_loads(
        speed[col3],
        chord[col3],
        pitch[col3],
        hd,
        hdd,
        angle,
        coeffs,
        _aero_columns(aero, 2),
        cos_gamma,
        -1,
    )
    # Gauss-Legendre over the free length: integral = L_f * sum_i (w_i / 2) f(y_i)
    # (an explicit row sum, not a BLAS product: its order must not depend on the chunk size)
    weights = response["strip_weights"]
    return (
        length * np.sum(lift[:, :, 0] * weights, axis=-1),
        length * np.sum(thrust[:, :, 0] * weights, axis=-1),
        length * np.sum(power[:, :, 0] * weights, axis=-1),
        np.sum(attached[:, :, 0] * weights, axis=-1),
    )
