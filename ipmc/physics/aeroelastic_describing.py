"""The describing function of the strip normal force at one station (model.md sec. 3.8.3).

A station deflecting as ``W`` (complex, ``w = Re[W e^{j omega t}]``) sees the angle
``angle = a_0 + A cos(psi)``, ``A = |kappa W|``, ``kappa = omega^2 a_a - j omega a_v`` (the
angle per unit deflection, DeLaurier eq. 3), at the phase ``psi`` of the angle's harmonic. The
first harmonic of the strip kernel's normal force is ``N_1 = Gamma(A) W`` with the gain

    Gamma(A) = (kappa / A) H(A),     H(A) = (1/pi) int_0^{2 pi} dN(psi) e^{-j psi} dpsi,

a function of the amplitude alone (the strip theory is local and phase invariant). The balance
uses the remainder gain ``D(A) = Gamma(A) - Z`` (``Z``: the attached-flow linearisation).

The flow is attached where ``stall_min <= angle <= stall_max``. With ``f_a`` and ``f_s`` the
kernel's attached and separated normal forces on the same motion (the kernel with its stall
switch held on one side),

    dN = f_s + (1[angle <= stall_max] - 1[angle < stall_min]) (f_a - f_s),

so ``H`` is the first harmonic of the flow state at ``A -> 0`` over the whole cycle (the
*base*: ``f_a`` if ``a_0`` is attached, else ``f_s``) plus, for each finite stall angle ``t``
that the angle crosses (``A > k_t = |t - a_0|``), ``+-(1/pi) int (f_a - f_s) e^{-j psi}``
over the arc where the flow differs from the base, centred on ``psi = 0`` (``t`` above
``a_0``) or ``pi`` and of half-width ``arccos(k_t / A) < pi/2``. Each term has a smooth
integrand: the base by the series of the circulatory force (attached, ``A`` within the
context's ``series_limit``, a fraction of the series' radius) or the periodic trapezoid on
``n_phase`` phases (exponential), each arc by Gauss-Legendre on ``n_arc`` nodes
(exponential); the jumps of the load sit at the arcs' ends. Every load comes from
:func:`ipmc.physics.aero._strip_kernel`.

Beyond a crossing, ``H`` has a square-root singularity at ``A = k_t`` (the arc opens as
``sqrt(A - k_t)``) but is analytic in ``v = asinh(sqrt(A / k_t - 1))`` (the arc's half-width
``arccos(k_t / A)`` is analytic there, and the singularity at ``A = 0`` maps to the lines
``Im v = +-pi/2``), so :mod:`ipmc.physics.aeroelastic_table` interpolates ``D`` on Chebyshev
nodes in ``v`` between consecutive crossings, with geometric convergence in their number.
"""

from __future__ import annotations

import math

import numpy as np

from ipmc.physics.aero import _replace_unchecked, _strip_kernel

__all__ = ["crossings", "gain", "series_coefficients", "series_gain"]

_INF = math.inf


def series_coefficients(a_0, cos_pitch, zero_lift_angle, terms):
    """Describing-function series of the attached circulatory force (model.md sec. 3.8.3).

    DeLaurier's attached circulatory normal force of the no-torsion strip is
    ``pi rho c U^2 f(angle)`` with ``f(x) = sqrt(C^2 + x^2) (x + alpha0)``, ``C = cos(theta)``
    (``g (angle + alpha0)`` of :func:`ipmc.physics.aero._flow_speed_factor`). With
    ``angle = a_0 + A cos(psi)`` and the Taylor series ``f(a_0 + d) = sum_k f_k d^k``, the first
    harmonic of ``f`` is ``A sum_k b_k f_(2k+1) A^(2k)`` with ``b_k = binom(2k+1, k) / 4^k`` (the
    ``cos(psi)`` coefficient of ``cos^(2k+1)``). The ``k = 0`` term is the linearisation in
    ``Z``; returned are ``b_k f_(2k+1)`` for ``k = 1 .. terms`` (points, terms) and the
    series' radius ``sqrt(C^2 + a_0^2)`` (the distance to the branch points ``+-j C``).
    ``sqrt(C^2 + x^2) = sum s_k d^k`` follows from ``s^2 = (C^2 + a_0^2) + 2 a_0 d + d^2``.
    """
    degree = 2 * terms + 1
    s = np.zeros((degree + 1, *np.shape(a_0)))
    s[0] = np.sqrt(cos_pitch * cos_pitch + a_0 * a_0)
    s[1] = a_0 / s[0]
    for k in range(2, degree + 1):
        conv = sum(s[i] * s[k - i] for i in range(1, k))
        s[k] = ((1.0 if k == 2 else 0.0) - conv) / (2.0 * s[0])
    shift = a_0 + zero_lift_angle
    coefficients = []
    for k in range(1, terms + 1):
        n = 2 * k + 1
        f_n = shift * s[n] + s[n - 1]  # the d^n coefficient of (shift + d) s(d)
        coefficients.append(math.comb(n, k) / 4.0**k * f_n)
    return np.stack(coefficients, axis=-1), s[0]


def series_gain(c, rows, amplitude, derivative=False, terms=None):
    """``D(A)`` of the series (attached, within its limit) at amplitudes (items,) of the points
    ``rows`` of ``c``, and with ``derivative`` also ``A dD/dA``: ``D = pi rho c U^2 kappa
    sum_k c_k A^(2k+2)`` (the coefficients of :func:`series_coefficients`, the first
    ``terms`` of them if given), by Horner in ``A^2``. ``c.series_columns`` holds the
    coefficients as (terms, points) (each term's gather contiguous)."""
    coefficients = np.take(c.series_columns[:terms], rows, axis=1)  # (terms, items)
    a2 = amplitude * amplitude
    total = np.zeros_like(a2)
    slope = np.zeros_like(a2) if derivative else None
    for k in range(coefficients.shape[0] - 1, -1, -1):
        total += coefficients[k]
        total *= a2
        if derivative:  # A d/dA of c_k A^(2k+2): (2k+2) c_k A^(2k+2)
            slope += (2 * k + 2) * coefficients[k]
            slope *= a2
    factor = c.circulatory[rows] * c.kappa[rows]
    return (factor * total, factor * slope) if derivative else factor * total


# --------------------------------------------------------------------------------------------
# The kernel's first harmonic on a rule


def _normal(c, point, hd, hdd, angle, override):
    """Strip normal force ``dN`` of the kernel for items (a point each, first axis) at phases
    (the other axes); ``override``: stall angles replacing the point's (the switch held)."""
    col = (slice(None),) + (None,) * (np.ndim(angle) - 1)
    values = {k: v[point][col] for k, v in c.aero_flat.items()}
    values.update(override)
    return _strip_kernel(
        speed=c.speed[point][col],
        chord=c.chord[point][col],
        f=c.f[point][col],
        g_over_k=c.g_over_k[point][col],
        plunge_velocity=hd,
        plunge_acceleration=hdd,
        cos_pitch=c.cos_pitch[point][col],
        sin_pitch=c.sin_pitch[point][col],
        pitch_minus_mean=None,
        cos_q=None,
        sin_q=None,
        pitch_rate=None,
        pitch_acceleration=None,
        mean_pitch=c.pitch[point][col],
        jones=c.jones[point][col],
        downwash=c.downwash[point][col],
        friction=c.friction[point][col],
        params=_replace_unchecked(c.aero, values),
        angle=angle,
        normal_only=True,
    )


def _motion(c, point, amplitude, cos, sin):
    """Plunge velocity, acceleration and angle of items at phases with ``cos(psi)``,
    ``sin(psi)`` (items or 1, phases): ``angle = a_0 + A cos(psi)``, ``hd = omega |W|
    sin(psi - beta)``, ``hdd = omega^2 |W| cos(psi - beta)`` with ``beta = arg(kappa)`` (the
    identity ``a_v hd + a_a hdd = A cos(psi)`` of DeLaurier eq. 3 for a harmonic plunge)."""
    col = (slice(None), None)
    cb, sb = c.cos_beta[point][col], c.sin_beta[point][col]
    magnitude = amplitude / c.kappa_abs[point]
    omega = c.omega[point]
    hd = sin * cb - cos * sb  # sin(psi - beta)
    hd *= (omega * magnitude)[col]
    hdd = cos * cb + sin * sb  # cos(psi - beta)
    hdd *= (omega * omega * magnitude)[col]
    angle = amplitude[col] * cos
    angle += c.a_0[point][col]
    return hd, hdd, angle


def _fourier(normal, cos_weights, sin_weights):
    """``(1/pi) sum_i dN_i w_i e^{-j psi_i}``; explicit sums over the phases (last axis): a
    point's result must not depend on how many points share the call."""
    cos_part = np.sum(normal * cos_weights, axis=-1)
    sin_part = np.sum(normal * sin_weights, axis=-1)
    return (cos_part - 1j * sin_part) / math.pi


def _base(c, point, amplitude, attached):
    """``H`` of the base flow state over the whole cycle on the periodic trapezoid."""
    cos, sin = c.uniform_cos, c.uniform_sin
    hd, hdd, angle = _motion(c, point, amplitude, cos, sin)
    normal = _normal(c, point, hd, hdd, angle, _ATTACHED if attached else _SEPARATED)
    weight = 2.0 * math.pi / cos.size
    return _fourier(normal, cos * weight, sin * weight)


def _arc(c, point, amplitude, centre, half):
    """``(1/pi) int (f_a - f_s) e^{-j psi} dpsi`` over ``[centre - half, centre + half]``
    (items; ``centre`` 0 or pi) by Gauss-Legendre: one kernel call on (items, 2, n_arc), the
    switch held attached (``[:, 0]``) and separated (``[:, 1]``) on the same phases."""
    col = (slice(None), None)
    flip = np.where(centre > 0.5 * math.pi, -1.0, 1.0)[col]  # cos, sin (pi + x) = -cos, -sin x
    cos, sin = _arc_trig(half[col], c.arc_nodes)
    cos *= flip
    sin *= flip
    hd, hdd, angle = _motion(c, point, amplitude, cos, sin)
    normal = _normal(c, point, hd[:, None], hdd[:, None], angle[:, None], _HELD)
    weights = half[col] * c.arc_weights
    difference = normal[:, 0] - normal[:, 1]
    return _fourier(difference, cos * weights, sin * weights)


def _arc_trig(half, nodes):
    """``cos`` and ``sin`` of ``half * nodes`` (items, nodes). Gauss-Legendre nodes are
    antisymmetric (numpy symmetrises them): the right half is evaluated and mirrored
    (``cos(-x) = cos(x)``, ``sin(-x) = -sin(x)``, exact in floating point), which halves the
    cost of the scalar libm calls."""
    m = nodes.size // 2
    if not np.array_equal(nodes[:m], -nodes[::-1][:m]):
        theta = half * nodes
        return np.cos(theta), np.sin(theta)
    theta = half * nodes[m:]
    cos_r, sin_r = np.cos(theta), np.sin(theta)
    cos = np.concatenate([cos_r[:, ::-1][:, :m], cos_r], axis=1)
    sin = np.concatenate([-sin_r[:, ::-1][:, :m], sin_r], axis=1)
    return cos, sin


_ATTACHED = {"stall_angle_max": _INF, "stall_angle_min": -_INF}
_SEPARATED = {"stall_angle_max": -_INF, "stall_angle_min": -_INF}
_HELD = {"stall_angle_max": np.array([_INF, -_INF])[:, None], "stall_angle_min": -_INF}


def crossings(c, point):
    """The stall angles of the points as ``(k, centre, sign)`` per threshold (upper, lower):
    the amplitude ``k = |t - a_0|`` beyond which the angle crosses ``t`` (inf if ``t`` is
    infinite), the centre of the arc where the flow differs from the base (0 or pi) and the
    sign of its correction; and whether the base (the flow at ``A -> 0``) is attached."""
    a_0 = c.a_0[point]
    upper, lower = c.stall_max[point], c.stall_min[point]
    below_upper = a_0 <= upper
    above_lower = a_0 >= lower
    with np.errstate(invalid="ignore"):
        k_upper = np.where(np.isfinite(upper), np.abs(upper - a_0), _INF)
        k_lower = np.where(np.isfinite(lower), np.abs(a_0 - lower), _INF)
    return (
        (k_upper, np.where(below_upper, 0.0, math.pi), np.where(below_upper, -1.0, 1.0)),
        (k_lower, np.where(above_lower, math.pi, 0.0), np.where(above_lower, -1.0, 1.0)),
    ), below_upper & above_lower


def gain(c, point, amplitude):
    """``D(A)`` at items (a point and an amplitude > 0 each) on the decomposed rule."""
    (upper, lower), attached = crossings(c, point)
    h = np.zeros(point.size, dtype=complex)
    series = attached & (amplitude <= c.series_limit[point])
    result = np.zeros(point.size, dtype=complex)
    if series.any():
        result[series] = series_gain(c, point[series], amplitude[series])
    rest = ~series
    if rest.any():
        for state in (True, False):
            mask = rest & (attached == state)
            if mask.any():
                h[mask] = _base(c, point[mask], amplitude[mask], state)
    for k, centre, sign in (upper, lower):
        cross = amplitude > k
        if cross.any():
            with np.errstate(invalid="ignore", divide="ignore"):
                half = np.arccos(np.minimum(k[cross] / amplitude[cross], 1.0))
            h[cross] += sign[cross] * _arc(c, point[cross], amplitude[cross], centre[cross], half)
    gamma = c.kappa[point] * h / amplitude
    result[rest] = gamma[rest] - c.z_aero[point[rest]]
    result[series] += gamma[series]  # the corrections of series items beyond a crossing
    return result
