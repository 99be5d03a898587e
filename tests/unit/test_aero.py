"""Unit tests of ipmc.physics.aero: parameters, bad input, broadcasting, the separated-flow
branch."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest

from ipmc.physics.aero import AeroParams, SectionLoads, lift_deficiency, section_loads

RHO = 1.225

BASE = dict(
    speed=3.0,
    chord=0.01,
    frequency=20.0,
    plunge_velocity=0.1,
    plunge_acceleration=5.0,
    pitch=0.1,
    pitch_rate=0.0,
    pitch_acceleration=0.0,
    mean_pitch=0.1,
    axis_pitch=0.1,
    aspect_ratio=8.0,
)


def loads(**changes):
    kwargs = {**BASE, **changes}
    params = kwargs.pop("params", AeroParams())
    return section_loads(**kwargs, params=params)


def test_defaults_and_frozen():
    p = AeroParams()
    assert p.air_density == 1.225
    assert p.zero_lift_angle == 0.0
    assert p.suction_efficiency == 0.98
    assert p.friction == "laminar"
    assert p.kinematic_viscosity == 1.5e-5
    assert p.moment_coefficient == 0.0
    assert p.stall_angle_max == pytest.approx(math.radians(13))
    assert p.stall_angle_min == -math.inf
    assert p.crossflow_drag == 1.98
    assert p.exact_theodorsen is False
    assert p.finite_span is True
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.air_density = 1.0


@pytest.mark.parametrize(
    ("field", "value", "fragment"),
    [
        ("friction", "turbulent", "friction"),
        ("friction", -0.01, "friction"),
        ("friction", None, "friction"),
        ("air_density", 0.0, "air_density"),
        ("suction_efficiency", 1.5, "suction_efficiency"),
        ("kinematic_viscosity", -1.0, "kinematic_viscosity"),
        ("stall_angle_min", 0.3, "stall_angle_min must be < stall_angle_max"),
        ("stall_angle_max", math.nan, "stall_angle_max"),
        ("crossflow_drag", -1.0, "crossflow_drag"),
        ("zero_lift_angle", math.inf, "zero_lift_angle"),
    ],
)
def test_params_bad_input(field, value, fragment):
    with pytest.raises(ValueError, match=fragment):
        AeroParams(**{field: value})


@pytest.mark.parametrize(
    ("name", "value", "allowed"),
    [
        ("speed", 0.0, r"\(0, inf\)"),
        ("speed", -3.0, r"\(0, inf\)"),
        ("chord", 0.0, r"\(0, inf\)"),
        ("frequency", 0.0, r"\(0, inf\)"),
        ("frequency", math.nan, r"\(0, inf\)"),
        ("pitch", math.nan, "finite"),
        ("pitch", math.inf, "finite"),
        ("mean_pitch", math.inf, "finite"),
        ("axis_pitch", math.nan, "finite"),
        ("pitch_rate", math.nan, "finite"),
        ("pitch_acceleration", math.inf, "finite"),
        ("plunge_velocity", math.nan, "finite"),
        ("plunge_acceleration", math.nan, "finite"),
        ("aspect_ratio", 0.0, r"\(0, inf\]"),
    ],
)
def test_section_loads_bad_input(name, value, allowed):
    with pytest.raises(ValueError) as info:
        loads(**{name: value})
    message = str(info.value)
    assert message.startswith(name)
    assert repr(float(value)) in message
    assert re.search(allowed, message)


def test_bad_array_entry_is_reported():
    with pytest.raises(ValueError, match=r"speed .*-1\.0 \(one of 1 bad entries\)"):
        loads(speed=np.array([1.0, -1.0, 2.0]))


def test_lift_deficiency_bad_input():
    with pytest.raises(ValueError, match="k must be >= 0"):
        lift_deficiency(-0.1)
    with pytest.raises(ValueError, match="aspect_ratio must be > 0"):
        lift_deficiency(0.1, aspect_ratio=0.0)


def test_broadcasting_and_types():
    speed = np.array([2.0, 3.0, 4.0])[:, None]
    phase = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    result = loads(speed=speed, plunge_velocity=0.2 * np.sin(phase), plunge_acceleration=0.0)
    assert isinstance(result, SectionLoads)
    for field in dataclasses.fields(SectionLoads):
        assert getattr(result, field.name).shape == (3, 8), field.name
    assert result.attached.dtype == bool
    scalar = loads()
    assert scalar.lift.shape == ()
    # broadcasting gives the same numbers as one call per point
    single = loads(speed=3.0, plunge_velocity=0.2 * np.sin(phase[3]), plunge_acceleration=0.0)
    assert result.lift[1, 3] == pytest.approx(float(single.lift), rel=1e-14)


def test_lift_deficiency_shapes():
    assert np.shape(lift_deficiency(np.ones((2, 3)), aspect_ratio=np.ones(3) * 8)) == (2, 3)
    assert isinstance(lift_deficiency(0.2), np.complexfloating)


def test_force_resolution():
    # seed eqs 35-36: lift and thrust are the normal/chordwise forces rotated by theta
    r = loads()
    theta = BASE["pitch"]
    assert float(r.lift) == pytest.approx(
        float(r.normal) * math.cos(theta) + float(r.chordwise) * math.sin(theta), rel=1e-14
    )
    assert float(r.thrust) == pytest.approx(
        float(r.chordwise) * math.cos(theta) - float(r.normal) * math.sin(theta), rel=1e-14
    )


def test_laminar_friction_of_a_plate_at_zero_incidence():
    # No motion, theta = 0, no camber: the only force is the two-sided Blasius friction drag
    # (Cd)_f = 2 * 1.328 / sqrt(Re) on q c, Re = U c / nu.
    speed, chord = 3.0, 0.01
    r = loads(
        speed=speed,
        chord=chord,
        plunge_velocity=0.0,
        plunge_acceleration=0.0,
        pitch=0.0,
        mean_pitch=0.0,
        axis_pitch=0.0,
    )
    cdf = 2 * 1.328 / math.sqrt(speed * chord / 1.5e-5)
    assert float(r.thrust) == pytest.approx(-cdf * 0.5 * RHO * speed**2 * chord, rel=1e-14)
    assert float(r.lift) == 0.0
    assert float(r.power) == 0.0
    constant = loads(
        plunge_velocity=0.0,
        plunge_acceleration=0.0,
        pitch=0.0,
        mean_pitch=0.0,
        axis_pitch=0.0,
        params=AeroParams(friction=0.02),
    )
    assert float(constant.thrust) == pytest.approx(-0.02 * 0.5 * RHO * 3.0**2 * 0.01, rel=1e-14)


def test_separated_flow_branch():
    # A plate held at 30 deg, no motion: alpha_LE > 13 deg, so the flow is separated and
    # dN = Cdcf (rho/2) V_hat V_n c with V_n = U sin(theta), V_hat = U (DeLaurier eq. 17-18),
    # no chordwise force, lift = dN cos(theta), thrust = -dN sin(theta), no power.
    theta = math.radians(30.0)
    speed, chord = 3.0, 0.01
    r = loads(
        speed=speed,
        chord=chord,
        plunge_velocity=0.0,
        plunge_acceleration=0.0,
        pitch=theta,
        mean_pitch=theta,
        axis_pitch=theta,
    )
    assert not r.attached
    normal = 1.98 * 0.5 * RHO * speed * speed * math.sin(theta) * chord
    assert float(r.normal) == pytest.approx(normal, rel=1e-14)
    assert float(r.chordwise) == 0.0
    assert float(r.lift) == pytest.approx(normal * math.cos(theta), rel=1e-14)
    assert float(r.thrust) == pytest.approx(-normal * math.sin(theta), rel=1e-14)
    assert float(r.power) == 0.0
    # switching stall off gives the attached branch instead
    r_att = loads(
        plunge_velocity=0.0,
        plunge_acceleration=0.0,
        pitch=theta,
        mean_pitch=theta,
        axis_pitch=theta,
        params=AeroParams(stall_angle_max=math.inf),
    )
    assert r_att.attached
    assert float(r_att.normal) > float(r.normal)


def test_separated_apparent_mass_is_halved():
    theta = math.radians(30.0)
    common = dict(pitch=theta, mean_pitch=theta, axis_pitch=theta, plunge_velocity=0.0)
    a = loads(plunge_acceleration=10.0, **common)
    b = loads(plunge_acceleration=0.0, **common)
    c = loads(plunge_acceleration=10.0, params=AeroParams(stall_angle_max=math.inf), **common)
    assert not a.attached
    assert float(a.normal) - float(b.normal) == pytest.approx(
        0.5 * float(c.normal_apparent), rel=1e-12
    )


def test_stall_min_bound():
    down = dict(pitch=-0.4, mean_pitch=-0.4, axis_pitch=-0.4)
    r = loads(**down, params=AeroParams(stall_angle_min=math.radians(-13)))
    assert not r.attached
    assert loads(**down).attached  # default stall_angle_min = -inf


def test_pure_plunge_mean_lift_vanishes():
    # symmetric plunge of a plate at theta = 0: alpha'(t + T/2) = -alpha'(t), so the mean lift
    # is zero to rounding and the mean thrust is positive (Knoller-Betz effect).
    phase = np.arange(64) * 2 * np.pi / 64
    omega = 2 * np.pi * 20
    r = loads(
        plunge_velocity=0.02 * omega * np.sin(phase),
        plunge_acceleration=0.02 * omega**2 * np.cos(phase),
        pitch=0.0,
        mean_pitch=0.0,
        axis_pitch=0.0,
        params=AeroParams(friction=0.0, stall_angle_max=math.inf),
    )
    assert abs(r.lift.mean()) < 1e-12 * np.abs(r.lift).max()
    assert r.thrust.mean() > 0


def test_torsion_terms_enter():
    # pitch rate and the moment coefficient only change the result when torsion is present
    base = loads()
    with_rate = loads(pitch_rate=2.0, pitch_acceleration=30.0)
    assert float(with_rate.lift) != float(base.lift)
    cm = loads(pitch_rate=2.0, params=AeroParams(moment_coefficient=-0.05))
    no_cm = loads(pitch_rate=2.0)
    # dP gains -dMac * thd = -Cmac (rho U V/2) c^2 thd: positive for Cmac < 0, thd > 0
    assert float(cm.power) > float(no_cm.power)
    assert float(cm.lift) == float(no_cm.lift)
    assert loads(params=AeroParams(moment_coefficient=-0.05)).power == base.power


def test_pitch_about_axis_changes_velocity_components():
    # theta != theta_a (q != 0): the chordwise component of the plunge, hd sin q, enters Vx
    a = loads(pitch=0.12, mean_pitch=0.1, axis_pitch=0.1)
    b = loads(pitch=0.12, mean_pitch=0.1, axis_pitch=0.0)
    assert float(a.lift) != float(b.lift)


def test_camber_adds_lift():
    flat = loads()
    cambered = loads(params=AeroParams(zero_lift_angle=math.radians(2)))
    assert float(cambered.lift) > float(flat.lift)


def test_exact_and_scherer_close():
    a = loads()
    b = loads(params=AeroParams(exact_theodorsen=True))
    # 5 %: Scherer's form differs from the exact C(k) by up to 0.065 in F and G (measured
    # envelope, tests/validation/test_theodorsen.py); the lift, dominated by its steady part,
    # differs by less
    assert float(a.lift) == pytest.approx(float(b.lift), rel=0.05)


def _reference_loads(u, c, f, hd, hdd, th, thd, thdd, thb, tha, ar, p):
    """model.md section 2 transcribed line by line, scalar maths (an independent reference)."""
    rho = p.air_density
    k = c * 2 * math.pi * f / (2 * u)
    c1, c2 = 0.5 * ar / (2.32 + ar), 0.181 + 0.772 / ar
    big_f = 1 - c1 * k * k / (k * k + c2 * c2)
    g_over_k = -c1 * c2 / (k * k + c2 * c2)
    q = th - tha
    a0 = p.zero_lift_angle
    alpha = (hd * math.cos(q) + 0.75 * c * thd + u * (th - thb)) / u
    alpha_dot = (hdd * math.cos(q) - hd * thd * math.sin(q) + 0.75 * c * thdd + u * thd) / u
    w0 = 2 * (a0 + thb) / (2 + ar)
    alpha_r = ar / (2 + ar) * (big_f * alpha + c / (2 * u) * g_over_k * alpha_dot) - w0
    vx = u * math.cos(th) - hd * math.sin(q)
    v = math.sqrt(vx**2 + (u * (alpha_r + thb) - 0.5 * c * thd) ** 2)
    n_c = rho * u * v / 2 * 2 * math.pi * (alpha_r + a0 + thb) * c
    n_a = rho * math.pi * c * c / 4 * (u * alpha_dot - 0.25 * c * thdd)
    t_s = p.suction_efficiency * 2 * math.pi * (alpha_r + thb - c * thd / (4 * u)) ** 2
    t_s *= rho * u * v / 2 * c
    d_camber = -2 * math.pi * a0 * (alpha_r + thb) * rho * u * v / 2 * c
    cdf = 2 * 1.328 / math.sqrt(u * c / p.kinematic_viscosity)
    f_x = t_s - d_camber - cdf * rho * vx**2 / 2 * c
    n = n_c + n_a
    m_ac = p.moment_coefficient * rho * u * v / 2 * c * c
    m_a = -(rho * math.pi * c**3 * u * thd / 16 + rho * math.pi * c**4 * thdd / 128)
    power = (
        f_x * hd * math.sin(q)
        + n_c * (hd * math.cos(q) + 0.25 * c * thd)
        + n_a * (hd * math.cos(q) + 0.5 * c * thd)
        - (m_ac + m_a) * thd
    )
    alpha_le = alpha_r + thb - 0.75 * c * thd / u
    attached = p.stall_angle_min <= alpha_le <= p.stall_angle_max
    if not attached:
        vn = hd * math.cos(q) + 0.5 * c * thd + u * math.sin(th)
        n = p.crossflow_drag * rho * math.sqrt(vx**2 + vn**2) * vn / 2 * c + 0.5 * n_a
        f_x = 0.0
        power = n * (hd * math.cos(q) + 0.5 * c * thd)
    lift = n * math.cos(th) + f_x * math.sin(th)
    thrust = f_x * math.cos(th) - n * math.sin(th)
    return lift, thrust, power, attached


def test_against_line_by_line_transcription_of_model_md():
    # random states including torsion, camber, a moment coefficient and both stall bounds;
    # all evaluated in ONE broadcast call (exercises the separated-flow subset path)
    rng = np.random.default_rng(7)
    n = 400
    args = [
        rng.uniform(1, 10, n),  # speed
        rng.uniform(0.005, 0.02, n),  # chord
        rng.uniform(1, 30, n),  # frequency
        rng.normal(0, 0.5, n),  # plunge velocity
        rng.normal(0, 50, n),  # plunge acceleration
        rng.normal(0.1, 0.15, n),  # pitch
        rng.normal(0, 5, n),  # pitch rate
        rng.normal(0, 300, n),  # pitch acceleration
        rng.normal(0.1, 0.1, n),  # mean pitch
        rng.normal(0.1, 0.1, n),  # axis pitch
        rng.uniform(2, 15, n),  # aspect ratio
    ]
    params = AeroParams(zero_lift_angle=0.02, moment_coefficient=-0.03, stall_angle_min=-0.2)
    result = section_loads(*args, params=params)
    expected = np.array([_reference_loads(*a, params) for a in zip(*args, strict=True)])
    assert 0 < np.count_nonzero(expected[:, 3]) < n  # both branches present
    np.testing.assert_array_equal(result.attached, expected[:, 3].astype(bool))
    for i, field in enumerate(("lift", "thrust", "power")):
        np.testing.assert_allclose(getattr(result, field), expected[:, i], rtol=1e-11, atol=1e-15)


# --------------------------------------------------------------------------------------------
# Array-valued parameters (a Monte-Carlo sample of AeroParams is one call)
# --------------------------------------------------------------------------------------------

N_SAMPLE = 7
_RNG = np.random.default_rng(11)
SAMPLE = dict(
    suction_efficiency=_RNG.uniform(0.5, 1.0, N_SAMPLE),
    zero_lift_angle=_RNG.uniform(-0.03, 0.03, N_SAMPLE),
    air_density=_RNG.uniform(1.0, 1.3, N_SAMPLE),
    friction=_RNG.uniform(0.0, 0.02, N_SAMPLE),
    stall_angle_max=_RNG.uniform(0.1, 0.3, N_SAMPLE),
    stall_angle_min=_RNG.uniform(-0.3, -0.1, N_SAMPLE),
    moment_coefficient=_RNG.uniform(-0.05, 0.0, N_SAMPLE),
    crossflow_drag=_RNG.uniform(1.5, 2.0, N_SAMPLE),
)


def test_array_params_are_stored_read_only_and_scalars_as_floats():
    values = np.array([0.6, 0.7, 0.8])
    p = AeroParams(suction_efficiency=values, friction=[0.01, 0.02, 0.0], air_density=1)
    assert p.shape == (3,)
    assert AeroParams().shape == ()
    assert AeroParams(stall_angle_max=np.ones((2, 1)), air_density=np.ones(4)).shape == (2, 4)
    assert type(p.air_density) is float and type(p.zero_lift_angle) is float
    assert p.friction.dtype == float and not p.friction.flags.writeable
    assert not p.suction_efficiency.flags.writeable
    values[0] = 0.1  # the caller's array is copied
    assert p.suction_efficiency[0] == 0.6
    assert AeroParams(air_density=1, friction=0.02) == AeroParams(air_density=1.0, friction=0.02)
    assert repr(AeroParams(friction=0.02)) == repr(AeroParams(friction=np.float64(0.02)))
    assert AeroParams(stall_angle_min=np.array(-math.inf)).stall_angle_min == -math.inf


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("air_density", [1.2, 0.0, -1.0], r"^air_density must be finite and > 0, got 0\.0 "
         r"\(one of 2 bad entries\) kg/m\^3; allowed range: \(0, inf\)$"),
        ("suction_efficiency", [0.5, 1.5], r"^suction_efficiency must lie in \[0\.0, 1\.0\], "
         r"got 1\.5 \(one of 1 bad entries\)$"),
        ("zero_lift_angle", [0.0, math.nan], r"^zero_lift_angle must be finite, got nan"),
        ("friction", [0.01, -0.02], r"^friction must be finite and >= 0, got -0\.02 "
         r"\(one of 1 bad entries\)"),
        ("friction", [True, False], r"^friction must be 'laminar' or a number"),
        ("friction", ["laminar"], r"^friction must be 'laminar' or a number"),
        ("kinematic_viscosity", [1e-5, math.inf], r"^kinematic_viscosity must be finite and > 0, "
         r"got inf \(one of 1 bad entries\)"),
        ("moment_coefficient", [math.inf], r"^moment_coefficient must be finite, got inf"),
        ("stall_angle_max", [0.2, math.nan], r"^stall_angle_max must be a real angle \[rad\] or "
         r"\+-inf, got nan \(one of 1 bad entries\)"),
        ("stall_angle_max", [0.2, -0.5, 0.1], r"^stall_angle_min must be < stall_angle_max, got "
         r"stall_angle_min=-0\.4 rad and stall_angle_max=-0\.5 rad \(one of 1 bad entries\)$"),
        ("crossflow_drag", [2.0, -1.0], r"^crossflow_drag must be finite and >= 0, got -1\.0"),
        ("air_density", [1.0, 1.1, 1.2], r"must broadcast together.*AeroParams\.air_density "
         r"\(3,\).*AeroParams\.crossflow_drag \(2,\)"),
    ],
)  # fmt: skip
def test_array_params_bad_entries(field, value, message):
    others = {"stall_angle_min": -0.4}
    if field == "air_density" and len(value) == 3 and min(value) > 0:
        others["crossflow_drag"] = np.ones(2)  # (3,) against (2,): no broadcast
    with pytest.raises(ValueError, match=message):
        AeroParams(**{field: np.asarray(value)}, **others)


def _torsion_args(phase):
    return dict(
        speed=3.0,
        chord=0.012,
        frequency=20.0,
        plunge_velocity=0.5 * np.sin(phase),
        plunge_acceleration=60.0 * np.cos(phase),
        pitch=0.1 + 0.2 * np.sin(phase),
        pitch_rate=2.0 * np.cos(phase),
        pitch_acceleration=30.0 * np.sin(phase),
        mean_pitch=0.1,
        axis_pitch=0.05,
        aspect_ratio=8.0,
    )


@pytest.mark.parametrize("friction", ["constant", "laminar"])
def test_array_params_equal_the_loop_of_scalar_calls(friction):
    # Bit-identical: the parameters enter only through element-wise +, *, sqrt and comparisons
    # with the same operands in the same order, whether a parameter is a float or a column of
    # an array (no reduction or transcendental function acts on a parameter).
    sample = dict(SAMPLE)
    if friction == "laminar":
        sample.pop("friction")
        sample["kinematic_viscosity"] = _RNG.uniform(1e-5, 2e-5, N_SAMPLE)
    phase = np.arange(32) * 2 * np.pi / 32
    args = _torsion_args(phase)
    result = section_loads(**args, params=AeroParams(**{k: v[:, None] for k, v in sample.items()}))
    assert result.lift.shape == (N_SAMPLE, 32)
    assert 0 < result.attached.mean() < 1  # both flow states present
    for i in range(N_SAMPLE):
        one = section_loads(**args, params=AeroParams(**{k: v[i] for k, v in sample.items()}))
        for field in dataclasses.fields(SectionLoads):
            np.testing.assert_array_equal(
                getattr(result, field.name)[i], getattr(one, field.name), err_msg=field.name
            )


def test_array_params_broadcast_with_the_other_arguments():
    eta = np.array([0.6, 0.8, 1.0])[:, None]
    speed = np.array([2.0, 3.0, 4.0, 5.0])
    result = loads(speed=speed, params=AeroParams(suction_efficiency=eta))
    assert result.lift.shape == (3, 4)
    assert loads(params=AeroParams(zero_lift_angle=np.zeros(5))).lift.shape == (5,)
    single = loads(speed=4.0, params=AeroParams(suction_efficiency=0.8))
    assert result.thrust[1, 2] == float(single.thrust)
