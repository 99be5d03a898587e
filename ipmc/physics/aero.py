"""DeLaurier (1993) modified strip theory for a harmonically flapping, pitching wing section.

The section forces of the seed (its eqs 28-36) with the definitions the seed leaves out, as laid
down in ``docs/model.md`` section 2: Scherer's rational lift-deficiency function with Jones'
finite-span correction (or the exact Theodorsen function), the attached-flow normal and chordwise
forces, the dynamic-stall switch to separated (cross-flow drag) flow, and the input power.

Sign conventions (DeLaurier 1993, Fig. 2): the plunge velocity ``hd`` is positive *down*, the
pitch ``theta`` positive nose up about the leading edge, the normal force ``dN`` positive up
(towards the suction side), the chordwise force ``dFx`` positive forward (towards the leading
edge). Lift is positive up, thrust positive forward, input power positive when the wing does work
on the air. Every quantity is per unit span [N/m, W/m]; angles are in radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ipmc.physics import checks as _checks
from ipmc.physics.deficiency import _deficiency_parts, lift_deficiency

__all__ = ["AeroParams", "SectionLoads", "lift_deficiency", "section_loads"]

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class AeroParams:
    """Aerodynamic parameters of the strip theory (model.md section 2, all [choice]).

    Every numeric field may be a scalar or a numpy array; the arrays broadcast with each other
    and with the other inputs of :func:`section_loads` and :func:`ipmc.physics.wing.performance` (a
    Monte-Carlo sample of aerodynamic parameters is one call). Scalars are stored as ``float``,
    arrays as read-only float arrays (copies of the input); ``shape`` is their broadcast shape.
    The booleans ``exact_theodorsen`` and ``finite_span`` are scalars.

    Parameters
    ----------
    air_density : float
        Air density [kg/m^3].
    zero_lift_angle : float
        Angle of the section's zero-lift line ``alpha0`` [rad]; 0 for the flat IPMC plate.
    suction_efficiency : float
        Leading-edge suction efficiency ``eta_s`` [-], in [0, 1].
    friction : "laminar" or float or array_like
        Skin-friction drag coefficient ``(Cd)_f`` [-]: ``"laminar"`` for the two-sided Blasius
        flat plate ``2 * 1.328 / sqrt(U c / nu)``, or a constant >= 0 (or an array of them).
    kinematic_viscosity : float
        Kinematic viscosity of air ``nu`` [m^2/s] (used by ``friction="laminar"``).
    moment_coefficient : float
        Section moment coefficient about the aerodynamic centre ``Cmac`` [-].
    stall_angle_max, stall_angle_min : float
        The flow is attached while ``stall_angle_min <= alpha_LE <= stall_angle_max`` [rad];
        either may be infinite (``inf``/``-inf`` switch the stall model off on that side).
    crossflow_drag : float
        Cross-flow drag coefficient of the separated flat plate ``(Cd)_cf`` [-].
    exact_theodorsen : bool
        Use the exact Theodorsen function instead of Scherer's rational form.
    finite_span : bool
        Apply Jones' factor ``AR/(2+AR)`` and the downwash ``w0``; ``False`` gives the 2-D section.
    """

    air_density: float = 1.225
    zero_lift_angle: float = 0.0
    suction_efficiency: float = 0.98
    friction: str | float = "laminar"
    kinematic_viscosity: float = 1.5e-5
    moment_coefficient: float = 0.0
    stall_angle_max: float = math.radians(13.0)
    stall_angle_min: float = -math.inf
    crossflow_drag: float = 1.98
    exact_theodorsen: bool = False
    finite_span: bool = True

    def __post_init__(self):
        checked = {
            "air_density": _checks.check_positive("air_density", self.air_density, "kg/m^3"),
            "zero_lift_angle": _checks.check_finite("zero_lift_angle", self.zero_lift_angle, "rad"),
            "suction_efficiency": _checks.check_in_range(
                "suction_efficiency", self.suction_efficiency, 0.0, 1.0
            ),
        }
        if isinstance(self.friction, str):
            _checks.check_choice("friction", self.friction, {"laminar"})
        else:
            checked["friction"] = _checks.check_nonnegative("friction", _friction(self.friction))
        checked["kinematic_viscosity"] = _checks.check_positive(
            "kinematic_viscosity", self.kinematic_viscosity, "m^2/s"
        )
        checked["moment_coefficient"] = _checks.check_finite(
            "moment_coefficient", self.moment_coefficient
        )
        for name in ("stall_angle_max", "stall_angle_min"):
            checked[name] = _stall_angle(name, getattr(self, name))
        checked["crossflow_drag"] = _checks.check_nonnegative("crossflow_drag", self.crossflow_drag)
        _checks.check_broadcastable(
            {f"AeroParams.{name}": np.shape(v) for name, v in checked.items()}
        )
        low, high = np.broadcast_arrays(checked["stall_angle_min"], checked["stall_angle_max"])
        bad = ~(low < high)
        if bad.any():
            extra = f" (one of {int(np.count_nonzero(bad))} bad entries)" if bad.ndim else ""
            raise ValueError(
                f"stall_angle_min must be < stall_angle_max, got stall_angle_min="
                f"{float(low[bad].ravel()[0])!r} rad and stall_angle_max="
                f"{float(high[bad].ravel()[0])!r} rad{extra}"
            )
        for name in ("exact_theodorsen", "finite_span"):
            if not isinstance(getattr(self, name), bool | np.bool_):
                raise ValueError(f"{name} must be True or False, got {getattr(self, name)!r}")
        for name, value in checked.items():
            object.__setattr__(self, name, _checks.frozen_value(value))

    @property
    def shape(self) -> tuple[int, ...]:
        """Broadcast shape of the numeric fields (``()`` when all are scalars)."""
        return np.broadcast_shapes(*(np.shape(getattr(self, name)) for name in _NUMERIC_FIELDS))


_NUMERIC_FIELDS = (
    "air_density",
    "zero_lift_angle",
    "suction_efficiency",
    "friction",
    "kinematic_viscosity",
    "moment_coefficient",
    "stall_angle_max",
    "stall_angle_min",
    "crossflow_drag",
)
"""The fields of :class:`AeroParams` that may be arrays (``friction`` unless ``"laminar"``)."""


def _friction(value):
    """A number or an array of numbers (not booleans, not strings) as a float array."""
    arr = None
    if not isinstance(value, bool | str | bytes | np.bool_):
        try:
            arr = np.asarray(value)
        except (TypeError, ValueError):
            arr = None
    if arr is None or arr.dtype.kind not in "iuf":
        raise ValueError(
            f"friction must be 'laminar' or a number >= 0 (a constant skin-friction drag "
            f"coefficient) or an array of such numbers, got {value!r}"
        )
    return arr.astype(float)


def _stall_angle(name, value):
    """A real angle [rad] or +-inf (or an array of them); NaN is rejected."""
    arr = None
    if not isinstance(value, str | bytes):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            arr = None
    if arr is None:
        raise ValueError(f"{name} must be a real angle [rad] or +-inf, got {value!r}")
    bad = np.isnan(arr)
    if bad.any():
        raise ValueError(
            f"{name} must be a real angle [rad] or +-inf, got {_checks._describe(arr, bad)}"
        )
    return arr


def _replace_unchecked(params: AeroParams, values) -> AeroParams:
    """A copy of ``params`` with the numeric fields ``values`` replaced, without validation.

    Internal: ``values`` must be slices or reshapes of ``params``' own (validated) arrays, e.g.
    the per-point columns of one chunk in :mod:`ipmc.physics.wing`.
    """
    new = object.__new__(AeroParams)
    for name in (f.name for f in fields(AeroParams)):
        object.__setattr__(new, name, values.get(name, getattr(params, name)))
    return new


@dataclass(frozen=True)
class SectionLoads:
    """Instantaneous section loads per unit span (arrays of the broadcast input shape).

    Attributes
    ----------
    lift : ndarray
        ``dL = dN cos(theta) + dFx sin(theta)`` [N/m], positive up (seed eq. 35).
    thrust : ndarray
        ``dT = dFx cos(theta) - dN sin(theta)`` [N/m], positive forward (seed eq. 36).
    power : ndarray
        Input power ``dP`` [W/m], positive when the wing does work on the air.
    normal : ndarray
        Normal force ``dN`` [N/m], attached or separated.
    chordwise : ndarray
        Chordwise force ``dFx`` [N/m] (0 where separated).
    attached : ndarray of bool
        Whether the flow is attached (the dynamic-stall test on ``alpha_LE``).
    normal_apparent : ndarray
        The apparent-mass part of ``normal`` [N/m]: ``dNa`` attached, ``dNa/2`` separated.
    relative_angle : ndarray
        ``alpha'``, the flow's relative angle of attack at the 3/4-chord point [rad].
    """

    lift: np.ndarray
    thrust: np.ndarray
    power: np.ndarray
    normal: np.ndarray
    chordwise: np.ndarray
    attached: np.ndarray
    normal_apparent: np.ndarray
    relative_angle: np.ndarray


# --------------------------------------------------------------------------------------------
# Section loads
# --------------------------------------------------------------------------------------------


def skin_friction_coefficient(speed, chord, params: AeroParams):
    """Skin-friction drag coefficient ``(Cd)_f`` [-] of ``params.friction`` (model.md sec. 2)."""
    if isinstance(params.friction, str):  # two-sided laminar (Blasius) flat plate
        reynolds = np.asarray(speed) * np.asarray(chord) / params.kinematic_viscosity
        return 2.0 * 1.328 / np.sqrt(reynolds)
    friction = params.friction
    return np.float64(friction) if np.ndim(friction) == 0 else np.asarray(friction)


def _angle_factors(*, speed, chord, f, g_over_k, jones, downwash, mean_pitch):
    """Factors of ``alpha' + theta_bar = a_v (U alpha) + a_a (U alpha_dot) + a_0``.

    DeLaurier eq. (3): ``alpha' = AR/(2+AR) [F alpha + (c/2U)(G/k) alpha_dot] - w0/U``.
    """
    inv_u = 1.0 / speed
    a_v = jones * f * inv_u
    a_a = jones * (0.5 * chord) * g_over_k * inv_u * inv_u
    return a_v, a_a, mean_pitch - downwash


def _mean_product(x, y, axis):
    """``mean(x * y, axis, keepdims=True)`` without the product array when the axes are the
    trailing ones of two equal-shape arrays (one matrix product per leading index)."""
    x, y = np.asarray(x), np.asarray(y)
    axes = tuple(sorted(a % x.ndim for a in np.atleast_1d(axis))) if x.ndim else ()
    trailing = axes == tuple(range(x.ndim - len(axes), x.ndim))
    if x.shape != y.shape or not axes or not trailing:
        return np.mean(x * y, axis=axis, keepdims=True)
    lead = x.shape[: x.ndim - len(axes)]
    count = math.prod(x.shape[x.ndim - len(axes) :])
    dot = np.reshape(x, (*lead, 1, count)) @ np.reshape(y, (*lead, count, 1))
    return np.reshape(dot, (*lead, *([1] * len(axes)))) / count


@dataclass(frozen=True)
class _Strips:
    """The inputs of one kernel call (broadcastable arrays or ``None``) and its full shape."""

    u: object
    c: object
    hd: object
    hdd: object
    thd: object
    thdd: object
    cos_pitch: object
    sin_pitch: object
    pitch_minus_mean: object
    cos_q: object
    sin_q: object
    params: AeroParams
    shape: tuple

    def new(self) -> np.ndarray:
        # Fresh full-shape buffer. The large temporaries of the kernel are updated in place:
        # besides saving memory traffic, this avoids the page faults that glibc's heap trimming
        # causes when numpy allocates and frees large temporaries in every chunk.
        return np.empty(self.shape)


def _broadcast_shape(inputs):
    """``numpy.broadcast_shapes`` of the inputs that are not ``None``, without its cost when
    every non-scalar input has the same shape (the common case of the kernel's calls)."""
    shapes = set()
    for a in inputs:
        if a is not None:
            shape = getattr(a, "shape", None)
            shape = np.shape(a) if shape is None else shape
            if shape:
                shapes.add(shape)
    if len(shapes) <= 1:
        return shapes.pop() if shapes else ()
    return np.broadcast_shapes(*shapes)


def _normal_velocities(s: _Strips):
    """``hd cos q``, ``U alpha`` and ``U alpha_dot`` (DeLaurier eqs 1-2)."""
    u, c, hd, thd, thdd = s.u, s.c, s.hd, s.thd, s.thdd
    # Plunge velocity normal to the flapping axis (q = theta - theta_a).
    hd_n = hd if s.cos_q is None else hd * s.cos_q
    # U alpha, DeLaurier eq. (1): normal velocity at the 3/4-chord point (quasi-steady)
    u_alpha = hd_n
    if thd is not None:
        u_alpha = u_alpha + (0.75 * c) * thd
    if s.pitch_minus_mean is not None:
        u_alpha = u_alpha + u * s.pitch_minus_mean
    # U alpha_dot, its time derivative (theta_a constant, so dq/dt = thd)
    u_alpha_dot = s.hdd if s.cos_q is None else s.hdd * s.cos_q
    if thd is not None:
        if s.sin_q is not None:
            u_alpha_dot = u_alpha_dot - hd * thd * s.sin_q
        u_alpha_dot = u_alpha_dot + u * thd
    if thdd is not None:
        u_alpha_dot = u_alpha_dot + (0.75 * c) * thdd
    return hd_n, u_alpha, u_alpha_dot


def _flow_speed_factor(s: _Strips, angle, angle2):
    """``vx`` and ``g = 2 pi (rho U V / 2) c`` (DeLaurier eq. 7: flow speed at the 1/4 chord),
    the circulatory normal force per unit ``Cn / (2 pi)``."""
    u, c, rho = s.u, s.c, s.params.air_density
    vx = u * s.cos_pitch if s.sin_q is None else u * s.cos_pitch - s.hd * s.sin_q
    if s.thd is None and s.sin_q is None:  # V = U sqrt(cos^2(theta) + angle^2)
        g = np.add(angle2, s.cos_pitch * s.cos_pitch, out=s.new())
        np.sqrt(g, out=g)
        g *= math.pi * rho * c * u * u
    else:
        vz = u * angle if s.thd is None else u * angle - (0.5 * c) * s.thd
        g = np.add(vz * vz, vx * vx, out=s.new())
        np.sqrt(g, out=g)
        g *= math.pi * rho * c * u
    return vx, g


def _attached_forces(s: _Strips, angle, angle2, g, vx, u_alpha_dot, friction, normal_only=False):
    """Attached flow, DeLaurier eqs (8)-(12) (seed eqs 28-34): ``dNc``, ``dNa``, ``dFx``.

    ``angle2`` (a buffer holding ``angle^2``) becomes ``dFx`` (``None`` with ``normal_only``)."""
    c, thd, p = s.c, s.thd, s.params
    rho, alpha0 = p.air_density, p.zero_lift_angle
    no_camber = np.ndim(alpha0) == 0 and alpha0 == 0.0  # scalar fast path
    n_circ = np.multiply(g, angle if no_camber else angle + alpha0, out=s.new())
    v2_dot = u_alpha_dot if s.thdd is None else u_alpha_dot - (0.25 * c) * s.thdd
    n_app = np.multiply(0.25 * rho * math.pi * c * c, v2_dot, out=s.new())
    if normal_only:
        return n_circ, n_app, None
    if thd is None:
        chord_force = angle2  # buffer reuse: dTs / (g/2 pi) = eta_s 2 pi angle^2
    else:
        suction_angle = angle - (0.25 * c) * thd * (1.0 / s.u)
        np.multiply(suction_angle, suction_angle, out=angle2)
        chord_force = angle2
    chord_force *= p.suction_efficiency
    if not no_camber:
        chord_force += alpha0 * angle  # - dD_camber
    chord_force *= g
    chord_force -= (0.5 * rho * c) * friction * (vx * vx)  # - dD_f
    return n_circ, n_app, chord_force


def _attached_mask(s: _Strips, angle):
    """Stall test, DeLaurier eq. (16): attached while ``alpha_min <= alpha_LE <= alpha_max``."""
    p = s.params
    alpha_le = angle if s.thd is None else angle - (0.75 * s.c) * s.thd * (1.0 / s.u)
    attached = np.less_equal(alpha_le, p.stall_angle_max, out=np.empty(s.shape, dtype=bool))
    stall_min = p.stall_angle_min
    if not (np.ndim(stall_min) == 0 and stall_min == -math.inf):
        attached &= alpha_le >= stall_min
    return attached


def _attached_power(s: _Strips, n_circ, n_app, chord_force, g, hd_n, vn_mid):
    """``dN`` and the attached input power, DeLaurier eq. (21); ``None`` for the power when it
    is ``dN hd`` in both flow states (no pitch rate, ``q = 0``: eq. 22 too), formed later, or
    when the normal force alone is asked for (``chord_force`` is ``None``)."""
    c, u, thd, thdd, p = s.c, s.u, s.thd, s.thdd, s.params
    if chord_force is None:  # dN = dNc + dNa, as in every branch below
        n_circ += n_app
        return n_circ, None
    rho = p.air_density
    if thd is None:
        normal = n_circ
        normal += n_app
        power = None if s.sin_q is None else np.multiply(normal, hd_n, out=g)
    else:
        power = np.multiply(n_app, vn_mid, out=s.new())
        power += n_circ * (hd_n + (0.25 * c) * thd)
        m_ac = p.moment_coefficient * (0.5 / math.pi) * g * c
        m_app = -(rho * math.pi * c**3 / 16.0) * u * thd
        if thdd is not None:
            m_app = m_app - (rho * math.pi * c**4 / 128.0) * thdd
        power -= (m_ac + m_app) * thd
        normal = n_circ
        normal += n_app
    if s.sin_q is not None:
        power += chord_force * s.hd * s.sin_q
    return normal, power


def _separate(s: _Strips, attached, normal, chord_force, power, n_app, vx, vn_mid):
    """Separated flow, DeLaurier eqs (17)-(20), (22), in place where the flow separates;
    returns the flat indices of the separated entries."""
    shape, p = s.shape, s.params
    flat = np.flatnonzero(~attached)
    where = None
    inner = math.prod(shape[1:])

    def pick(a):
        # the entries of a (broadcast to `shape`) where the flow separates; length-1 axes
        # are indexed with 0 so that per-point arrays gather without broadcasting
        nonlocal where
        a = np.asarray(a)
        if a.shape == shape and a.flags.c_contiguous:
            return a.reshape(-1)[flat]
        a = a.reshape((1,) * (len(shape) - a.ndim) + a.shape)
        if a.size == 1:
            return a.reshape(())
        if shape and a.shape[0] == shape[0] and a.size == shape[0]:  # per point (first axis)
            return a.reshape(-1)[flat // inner]
        if where is None:
            where = np.unravel_index(flat, shape) if shape else ()
        return a[tuple(0 if n == 1 else i for i, n in zip(where, a.shape, strict=True))]

    vn_s = pick(vn_mid) + pick(s.u * s.sin_pitch)
    vx_s = pick(vx)
    v_hat = np.sqrt(vx_s * vx_s + vn_s * vn_s)
    n_app_s = 0.5 * n_app.reshape(-1)[flat]
    n_sep = pick((0.5 * p.air_density * p.crossflow_drag) * s.c) * v_hat * vn_s + n_app_s
    normal.reshape(-1)[flat] = n_sep
    if chord_force is None:  # the normal force alone
        return flat
    chord_force.reshape(-1)[flat] = 0.0
    if power is not None:
        power.reshape(-1)[flat] = n_sep * pick(vn_mid)
    n_app.reshape(-1)[flat] = n_app_s
    return flat


def _attached_mean(attached, separated, mean_axis):
    """``mean(attached, mean_axis, keepdims=True)``; over the last axis from the flat indices
    of the separated entries (``None``: none), a count per row instead of a pass over the
    booleans (the same numbers: integer counts over the row length)."""
    shape = attached.shape
    if not shape or np.ndim(mean_axis) or mean_axis not in (-1, len(shape) - 1):
        return np.mean(attached, axis=mean_axis, keepdims=True)
    if separated is None:
        return np.ones((*shape[:-1], 1))
    rows = math.prod(shape[:-1])
    count = shape[-1] - np.bincount(separated // shape[-1], minlength=rows)
    return (count / shape[-1]).reshape(*shape[:-1], 1)


def _cycle_means(s: _Strips, normal, chord_force, power, attached, hd_n, mean_axis, lift_weight):
    """Seed eqs 35-37 on the means over ``mean_axis`` (the rotation is linear in dN, dFx);
    ``attached`` is the pair (mask, flat indices of the separated entries or ``None``)."""
    n_m, c_m = (np.mean(a, axis=mean_axis, keepdims=True) for a in (normal, chord_force))
    a_m = _attached_mean(*attached, mean_axis)
    if power is None:
        p_m = _mean_product(normal, hd_n, mean_axis)
    else:
        p_m = np.mean(power, axis=mean_axis, keepdims=True)
    if lift_weight is None:
        n_w, c_w = n_m, c_m
    else:
        n_w = _mean_product(normal, lift_weight, mean_axis)
        c_w = _mean_product(chord_force, lift_weight, mean_axis)
    cos_p, sin_p = s.cos_pitch, s.sin_pitch
    return n_w * cos_p + c_w * sin_p, c_m * cos_p - n_m * sin_p, p_m, a_m


def _strip_kernel(
    *,
    speed,
    chord,
    f,
    g_over_k,
    plunge_velocity,
    plunge_acceleration,
    cos_pitch,
    sin_pitch,
    pitch_minus_mean,
    cos_q,
    sin_q,
    pitch_rate,
    pitch_acceleration,
    mean_pitch,
    jones,
    downwash,
    friction,
    params: AeroParams,
    angle=None,
    loads_only=False,
    mean_axis=None,
    lift_weight=None,
    normal_only=False,
):
    """DeLaurier's section loads, the one place where the formulas live.

    Every argument broadcasts. ``pitch_rate``/``pitch_acceleration`` may be ``None`` (zero),
    ``cos_q``/``sin_q`` may be ``None`` (``q = theta - theta_a = 0``) and ``pitch_minus_mean``
    may be ``None`` (``theta = theta_bar``); the terms they multiply are then skipped, which is
    what makes the no-torsion wing of :mod:`ipmc.physics.wing` cheap without a second copy of
    the physics. ``downwash`` is ``w0/U``, ``jones`` the finite-span factor, ``friction``
    ``(Cd)_f``. ``angle`` (``alpha' + theta_bar``) may be given when the caller has it cheaper
    (the wing forms it from harmonic coefficients with :func:`_angle_factors`, the same
    formula). Per-point factors are formed on the small (per-point) arrays first so that each
    term costs one pass over the large (per-phase) arrays. With ``loads_only`` the result is
    the tuple ``(lift, thrust, power, attached)``. With ``mean_axis`` (requires a pitch that is
    constant along those axes, i.e. no torsion) it is the tuple of their means over
    ``mean_axis`` (kept as length-1 axes), the lift weighted by ``lift_weight`` (``cos Gamma``,
    seed eq. 37): eqs 35-36 are linear in ``dN`` and ``dFx``, so the rotation is applied to
    the means. With ``normal_only`` it is the normal force ``dN`` alone (the load of the
    flapping beam, :mod:`ipmc.physics.aeroelastic_balance`).
    """
    thd = pitch_rate
    inputs = (
        speed, chord, f, g_over_k, plunge_velocity, plunge_acceleration, cos_pitch, sin_pitch,
        pitch_minus_mean, cos_q, sin_q, thd, pitch_acceleration, mean_pitch, jones, downwash,
        friction, angle, lift_weight, params.air_density, params.zero_lift_angle,
        params.suction_efficiency, params.stall_angle_max, params.stall_angle_min,
        params.crossflow_drag, None if thd is None else params.moment_coefficient,
    )  # fmt: skip
    shape = _broadcast_shape(inputs)
    s = _Strips(
        speed, chord, plunge_velocity, plunge_acceleration, thd, pitch_acceleration, cos_pitch,
        sin_pitch, pitch_minus_mean, cos_q, sin_q, params, shape,
    )  # fmt: skip
    hd_n, u_alpha, u_alpha_dot = _normal_velocities(s)
    if angle is None:  # DeLaurier eq. (3)
        a_v, a_a, a_0 = _angle_factors(
            speed=speed, chord=chord, f=f, g_over_k=g_over_k, jones=jones, downwash=downwash,
            mean_pitch=mean_pitch,
        )  # fmt: skip
        angle = np.multiply(a_v, u_alpha, out=s.new())
        angle += a_a * u_alpha_dot
        angle += a_0
    angle2 = np.multiply(angle, angle, out=s.new())
    vx, g = _flow_speed_factor(s, angle, angle2)
    n_circ, n_app, chord_force = _attached_forces(
        s, angle, angle2, g, vx, u_alpha_dot, friction, normal_only
    )
    attached = _attached_mask(s, angle)
    # normal velocity of the 1/2-chord point (power of dNa, separated flow)
    vn_mid = hd_n if thd is None else hd_n + (0.5 * chord) * thd
    normal, power = _attached_power(s, n_circ, n_app, chord_force, g, hd_n, vn_mid)
    separated = None
    if not attached.all():
        separated = _separate(s, attached, normal, chord_force, power, n_app, vx, vn_mid)
    if normal_only:
        return normal
    if mean_axis is not None:
        flags = (attached, separated)
        return _cycle_means(s, normal, chord_force, power, flags, hd_n, mean_axis, lift_weight)
    if power is None:
        power = np.multiply(normal, hd_n, out=g)  # g is not needed any more
    # seed eqs 35-36
    lift = normal * cos_pitch + chord_force * sin_pitch
    thrust = chord_force * cos_pitch - normal * sin_pitch
    if loads_only:
        return lift, thrust, power, attached
    return SectionLoads(
        lift=lift,
        thrust=thrust,
        power=power,
        normal=normal,
        chordwise=chord_force,
        attached=attached,
        normal_apparent=n_app,
        relative_angle=angle - mean_pitch,
    )


def finite_span_terms(aspect_ratio, mean_pitch, params: AeroParams):
    """Jones' factor ``AR/(2+AR)`` and the downwash ``w0/U = 2(alpha0+theta_bar)/(2+AR)``
    (DeLaurier eqs 2-3); ``(1, 0)`` for the 2-D section (``finite_span=False``)."""
    if not params.finite_span:
        return np.float64(1.0), np.float64(0.0)
    ar = np.asarray(aspect_ratio, dtype=float)
    with np.errstate(invalid="ignore"):
        jones = np.where(np.isinf(ar), 1.0, ar / (2.0 + ar))
        downwash = np.where(
            np.isinf(ar), 0.0, 2.0 * (params.zero_lift_angle + np.asarray(mean_pitch)) / (2 + ar)
        )
    return jones, downwash


def section_loads(
    speed,
    chord,
    frequency,
    plunge_velocity,
    plunge_acceleration,
    pitch,
    pitch_rate,
    pitch_acceleration,
    mean_pitch,
    axis_pitch,
    aspect_ratio,
    params: AeroParams = AeroParams(),
) -> SectionLoads:
    """Instantaneous DeLaurier loads on a wing section, per unit span (model.md section 2).

    Parameters
    ----------
    speed : array_like
        Flight speed ``U`` [m/s], > 0.
    chord : array_like
        Section chord ``c`` [m], > 0.
    frequency : array_like
        Flapping frequency ``f`` [Hz], > 0; sets the reduced frequency ``k = pi f c / U``.
    plunge_velocity : array_like
        Leading-edge plunge velocity ``hd`` [m/s], positive down.
    plunge_acceleration : array_like
        Its time derivative ``hdd`` [m/s^2].
    pitch : array_like
        Chord pitch ``theta`` [rad] relative to the free stream, nose up.
    pitch_rate : array_like
        ``d theta/dt`` [rad/s].
    pitch_acceleration : array_like
        ``d^2 theta/dt^2`` [rad/s^2].
    mean_pitch : array_like
        Mean pitch ``theta_bar = theta_a + theta_w`` [rad].
    axis_pitch : array_like
        Pitch of the flapping axis ``theta_a`` [rad] (the seed's pitch angle).
    aspect_ratio : array_like
        Wing aspect ratio ``AR`` [-], > 0 (``inf`` allowed; ignored when ``finite_span=False``).
    params : AeroParams
        Aerodynamic parameters.

    Returns
    -------
    SectionLoads
        ``lift``, ``thrust``, ``power``, ``normal``, ``chordwise`` [N/m, W/m], ``attached``.
    """
    speed = _checks.check_positive("speed", speed, "m/s")
    chord = _checks.check_positive("chord", chord, "m")
    frequency = _checks.check_positive("frequency", frequency, "Hz")
    hd = _checks.check_finite("plunge_velocity", plunge_velocity, "m/s")
    hdd = _checks.check_finite("plunge_acceleration", plunge_acceleration, "m/s^2")
    theta = _checks.check_finite("pitch", pitch, "rad")
    thd = _checks.check_finite("pitch_rate", pitch_rate, "rad/s")
    thdd = _checks.check_finite("pitch_acceleration", pitch_acceleration, "rad/s^2")
    theta_bar = _checks.check_finite("mean_pitch", mean_pitch, "rad")
    theta_a = _checks.check_finite("axis_pitch", axis_pitch, "rad")
    aspect_ratio = _checks.check_lower_bound("aspect_ratio", aspect_ratio, strict=True)
    if not isinstance(params, AeroParams):
        raise TypeError(f"params must be an ipmc.physics.aero.AeroParams, got {params!r}")

    k = math.pi * frequency * chord / speed
    f, g_over_k = _deficiency_parts(k, aspect_ratio, params.exact_theodorsen)
    jones, downwash = finite_span_terms(aspect_ratio, theta_bar, params)
    q = theta - theta_a
    return _strip_kernel(
        speed=speed,
        chord=chord,
        f=f,
        g_over_k=g_over_k,
        plunge_velocity=hd,
        plunge_acceleration=hdd,
        cos_pitch=np.cos(theta),
        sin_pitch=np.sin(theta),
        pitch_minus_mean=theta - theta_bar,
        cos_q=np.cos(q),
        sin_q=np.sin(q),
        pitch_rate=thd,
        pitch_acceleration=thdd,
        mean_pitch=theta_bar,
        jones=jones,
        downwash=downwash,
        friction=skin_friction_coefficient(speed, chord, params),
        params=params,
    )
