"""Unit tests of ipmc.physics.uvlm: bad input, lazy import, caches, signs, the friction added.

The UVLM runs here use the coarsest meshes that the checked property allows (2-4 chordwise,
2-4 spanwise panels, 8-16 steps per cycle, 1-2 cycles): signs and the friction wiring do not
depend on the discretisation, and each run then takes well under a second.
"""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from ipmc.physics import uvlm, uvlm_lattice
from ipmc.physics.aero import AeroParams
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.wing import performance
from ipmc.seed import SPECIES

ANAX = SPECIES["anax_parthenope_julius"]
MATERIAL = IPMC()
PITCH = math.radians(6.5)
COARSE = {
    "n_chordwise": 2,
    "n_spanwise": 2,
    "steps_per_cycle": 8,
    "n_cycles": 1,
    "time_extrapolation": False,
}
PAIR = {"chord": 0.012, "span": 0.053, "frequency": 8.0, "speed": 3.0}


# --------------------------------------------------------------------------------------------
# bad input: raised before PteraSoftware is imported or any work starts


@pytest.mark.parametrize(
    ("changes", "error", "match"),
    [
        ({"pitch": math.radians(50.0)}, ValueError, r"pitch must lie in \[-0\.785"),
        ({"pitch": np.array([0.1, 0.2])}, ValueError, r"pitch must be a scalar"),
        ({"pitch": math.nan}, ValueError, r"pitch must be finite"),
        ({"speed": 0.0}, ValueError, r"speed must be finite and > 0"),
        ({"voltage": math.inf}, ValueError, r"voltage must be finite"),
        (
            {"kinematics": "flexible"},
            ValueError,
            r"kinematics must be one of \['elastic', 'rigid'\]",
        ),
        ({"n_chordwise": 0}, ValueError, r"n_chordwise must be an integer in \[1, 64\], got 0"),
        ({"n_spanwise": 2.0}, TypeError, r"n_spanwise must be an integer in \[1, 64\], got 2\.0"),
        ({"steps_per_cycle": 4}, ValueError, r"steps_per_cycle must be an integer in \[8, 512\]"),
        ({"n_cycles": 21}, ValueError, r"n_cycles must be an integer in \[1, 20\], got 21"),
        ({"n_cycles": True}, TypeError, r"n_cycles must be an integer"),
        ({"wake_chords": -1.0}, ValueError, r"wake_chords must be finite and > 0"),
        ({"threads": 0}, ValueError, r"threads must be an integer in \[1, "),
        ({"n_modes": 0}, ValueError, r"n_modes must be an integer >= 1"),
        ({"aero": "air"}, TypeError, r"aero must be an ipmc.physics.aero.AeroParams, got str"),
        ({"aero": AeroParams(zero_lift_angle=0.01)}, ValueError, r"zero_lift_angle must be 0"),
        ({"aero": AeroParams(air_density=np.array([1.2, 1.3]))}, ValueError, r"scalar fields"),
    ],
)
def test_bad_input_is_rejected_with_a_clear_message(changes, error, match):
    kwargs = {"pitch": PITCH, "speed": 3.0, **changes}
    with pytest.raises(error, match=match):
        uvlm.uvlm_performance(ANAX, MATERIAL, **kwargs)


def test_bad_model_objects_are_rejected():
    with pytest.raises(TypeError, match=r"wing must be an ipmc\.physics\.geometry\.Wing, got dict"):
        uvlm.uvlm_performance({}, MATERIAL, pitch=PITCH, speed=3.0)
    with pytest.raises(TypeError, match=r"material must be an ipmc\.physics\.material\.IPMC"):
        uvlm.uvlm_performance(ANAX, None, pitch=PITCH, speed=3.0)
    wings = Wing(length=np.array([0.04, 0.05]), width=0.01, thickness=3e-4)
    with pytest.raises(ValueError, match=r"wing must have scalar fields .* got shape \(2,\)"):
        uvlm.uvlm_performance(wings, MATERIAL, pitch=PITCH, speed=3.0)


@pytest.mark.parametrize(
    ("changes", "error", "match"),
    [
        ({"chord": -1.0}, ValueError, r"chord must be finite and > 0"),
        ({"rotation_amplitude": 2.0}, ValueError, r"rotation_amplitude must be < pi/2 rad"),
        ({"rotation_amplitude": -0.1}, ValueError, r"rotation_amplitude must be finite and >= 0"),
        ({"plunge_amplitude": "big"}, TypeError, r"plunge_amplitude must be a \(complex\) number"),
        ({"plunge_amplitude": math.inf}, ValueError, r"plunge_amplitude must be finite"),
        ({"deflection": np.zeros(3)}, TypeError, r"deflection must be a callable W\(y\) or None"),
        ({"deflection": lambda y: np.ones(2)}, ValueError, r"must return 3 finite complex values"),
        ({"deflection": lambda y: 1e-3 + y}, ValueError, r"deflection must vanish at the root"),
    ],
)
def test_flapping_pair_rejects_bad_kinematics(changes, error, match):
    kwargs = {**PAIR, "pitch": 0.0, "n_spanwise": 2, **changes}
    with pytest.raises(error, match=match):
        uvlm.flapping_pair(**kwargs)


# --------------------------------------------------------------------------------------------
# import cost, caches, logging


def _python(code, **env):
    return subprocess.run(
        [sys.executable, "-c", code],
        env={**os.environ, **env},
        capture_output=True,
        text=True,
        check=True,
    ).stdout


def test_importing_ipmc_does_not_load_pterasoftware():
    # the ~2 s import of PteraSoftware (pyvista, vtk, mujoco, numba) happens on the first run
    out = _python(
        "import sys, ipmc, ipmc.cli, ipmc.physics.uvlm, ipmc.physics.uvlm_lattice; "
        "print(sorted(m for m in ('pterasoftware', 'numba', 'pyvista', 'mujoco') "
        "if m in sys.modules))"
    )
    assert out.strip() == "[]"


def test_numba_cache_goes_to_the_user_cache_folder(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            "import logging; from ipmc.physics import uvlm_lattice as u; ps, numba = "
            "u._pterasoftware(); "
            "print(numba.config.CACHE_DIR); print(logging.getLogger('pterasoftware').level)",
        ],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert out[0] == str(tmp_path / "ipmc" / "numba")
    assert int(out[1]) == 30  # logging.WARNING: no per-step log records


def test_an_explicit_numba_cache_dir_is_kept(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    uvlm_lattice._set_numba_cache_dir()
    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path)
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    uvlm_lattice._set_numba_cache_dir()
    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path / "xdg" / "ipmc" / "numba")


def test_thread_count_is_restored_after_a_run():
    _, numba = uvlm_lattice._pterasoftware()
    before = numba.get_num_threads()
    uvlm.flapping_pair(**PAIR, pitch=PITCH, threads=1, **COARSE)
    assert numba.get_num_threads() == before


def test_the_memoised_camber_line_resampling_changes_no_bit(monkeypatch):
    """uvlm_lattice memoises PteraSoftware's Airfoil.get_resampled_mcl (called at every time
    step's re-meshing): a run with the library's own method gives the same loads, bit for bit,
    and the memo returns copies (a caller that writes into the array cannot spoil it)."""
    ps, _ = uvlm_lattice._pterasoftware()
    airfoil_class = ps.geometry.airfoil.Airfoil
    memoised = airfoil_class.get_resampled_mcl
    assert memoised._ipmc_memoised
    kwargs = {**PAIR, "pitch": PITCH, "rotation_amplitude": 0.3, **COARSE}
    with_memo = uvlm.flapping_pair(**kwargs)
    monkeypatch.setattr(airfoil_class, "get_resampled_mcl", memoised.__wrapped__)
    without = uvlm.flapping_pair(**kwargs)
    for field in ("lift", "thrust", "power", "lift_harmonic"):
        assert getattr(with_memo, field) == getattr(without, field), field
    airfoil = airfoil_class(name="naca0012")
    fractions = np.linspace(0.0, 1.0, 5)
    first = memoised(airfoil, fractions)
    first[:] = np.nan
    np.testing.assert_array_equal(
        memoised(airfoil, fractions), memoised.__wrapped__(airfoil, fractions)
    )


# --------------------------------------------------------------------------------------------
# stations and harmonics


def test_span_stations_are_equal_panels_with_a_quarter_panel_tip_inset():
    stations = uvlm_lattice.span_stations(0.05, 4)
    width = 0.05 / (4 + 0.25)  # n equal panels and a quarter panel's inset make the span
    np.testing.assert_allclose(np.diff(stations), width, rtol=1e-12)
    assert stations[0] == 0.0
    assert stations[-1] == pytest.approx(0.05 - width / 4, rel=1e-12)


@pytest.mark.parametrize("z", [1.0, -1.0, 1j, -1j, 0.3 - 0.4j])
def test_phase_convention_reproduces_the_complex_amplitude(z):
    # PteraSoftware's oscillation is amp sin(wt + phase); Re[z e^{jwt}] must come out
    amp, _, phase = uvlm_lattice._harmonic(z, 1.0)
    assert -180.0 < phase <= 180.0
    wt = np.linspace(0.0, 2.0 * np.pi, 17)
    np.testing.assert_allclose(
        amp * np.sin(wt + math.radians(phase)), (z * np.exp(1j * wt)).real, atol=1e-15
    )
    assert uvlm_lattice._harmonic(0j, 1.0) == (0.0, 0.0, 0.0)


# --------------------------------------------------------------------------------------------
# sign conventions (those of ipmc.physics.wing.performance)


def test_lift_is_positive_at_positive_pitch_and_reverses_with_it():
    up = uvlm.flapping_pair(**PAIR, pitch=math.radians(5.0), **COARSE)
    down = uvlm.flapping_pair(**PAIR, pitch=math.radians(-5.0), **COARSE)
    assert up.lift > 0.0
    # flat plate: the loads are odd in the pitch (rounding of the mesh only)
    assert down.lift == pytest.approx(-up.lift, rel=1e-9)
    # induced drag: negative thrust either way (the steady wing does no work)
    assert up.thrust < 0.0 and down.thrust == pytest.approx(up.thrust, rel=1e-9)
    assert up.power == 0.0 and up.lift_harmonic == 0j


def test_plunging_plate_at_high_reduced_frequency_makes_thrust_and_takes_power():
    # Knoller-Betz: a plate plunging at k = pi f c / U = 1 in attached flow propels itself
    # (Garrick's C_T > 0), and the plate works on the air (C_P > 0).
    speed = PAIR["chord"] * math.pi * PAIR["frequency"]  # k = 1
    loads = uvlm.flapping_pair(
        **{**PAIR, "speed": speed},
        pitch=0.0,
        plunge_amplitude=0.05 * PAIR["chord"],
        n_chordwise=4,
        n_spanwise=3,
        steps_per_cycle=16,
        n_cycles=2,
    )
    assert loads.thrust > 0.0
    assert loads.power > 0.0
    # zero mean lift at zero pitch, up to the trace of the start-up wake (the run starts at
    # the top of the stroke, which breaks the up-down symmetry; 0.5 % after two cycles)
    assert abs(loads.lift) < 0.02 * abs(loads.lift_harmonic)


def test_rigid_flapping_lift_follows_the_downstroke():
    # Quasi-steady at k ~ 0.1: the lift rises with the downward plunge velocity
    # hd = y Gamma_max w sin(wt) (model.md sec. 3), i.e. lift(t) ~ sin(wt) = Re[-j e^{jwt}]:
    # the first harmonic's phase is -90 deg, less the circulatory lag (C(k) has a negative
    # phase) and plus the apparent-mass lead; both are small here (k = 0.1). The in-vacuo
    # motion (7.6 deg) makes the harmonic large against the mean lift.
    r = uvlm.uvlm_performance(
        ANAX, MATERIAL, pitch=PITCH, speed=3.0, kinematics="rigid", coupling="none",
        n_chordwise=3, n_spanwise=3, steps_per_cycle=16, n_cycles=2,
    )  # fmt: skip
    assert -120.0 < math.degrees(r.lift_phase) < -60.0
    assert r.power_inviscid > 0.0 and r.lift_amplitude > 0.1 * r.lift


# --------------------------------------------------------------------------------------------
# like for like: the friction added is the strip model's


@pytest.mark.parametrize(("kinematics", "method"), [("rigid", "section75"), ("elastic", "strip")])
def test_friction_added_equals_the_strip_models_friction(kinematics, method):
    # Reference: ipmc.physics.wing.performance with and without its laminar friction, at the
    # same point (Anax at 3 m/s: attached flow over the whole cycle, where the strip kernel
    # applies the friction at every phase). Same formula, phases and strips: rounding only.
    aero = AeroParams()
    r = uvlm.uvlm_performance(
        ANAX, MATERIAL, pitch=PITCH, speed=3.0, kinematics=kinematics, aero=aero, **COARSE
    )
    full = performance(ANAX, MATERIAL, pitch=PITCH, speed=3.0, method=method, aero=aero)
    no_friction = performance(
        ANAX, MATERIAL, pitch=PITCH, speed=3.0, method=method,
        aero=dataclasses.replace(aero, friction=0.0),
    )  # fmt: skip
    assert float(full.attached_fraction) == pytest.approx(1.0, abs=1e-12)  # Gauss weights
    assert r.thrust_friction == pytest.approx(float(full.thrust - no_friction.thrust), rel=1e-9)
    assert r.lift_friction == pytest.approx(float(full.lift - no_friction.lift), rel=1e-9)
    assert r.thrust == r.thrust_inviscid + r.thrust_friction
    assert r.lift == r.lift_inviscid + r.lift_friction
    assert r.power == r.power_inviscid
    assert r.thrust_friction < 0.0  # a drag


def test_result_fields_and_the_strip_counterpart():
    r = uvlm.uvlm_performance(ANAX, MATERIAL, pitch=PITCH, speed=3.0, **COARSE)
    strip = uvlm.strip_inviscid(ANAX, MATERIAL, pitch=PITCH, speed=3.0)
    reference = performance(
        ANAX, MATERIAL, pitch=PITCH, speed=3.0,
        aero=AeroParams(friction=0.0, suction_efficiency=1.0),
    )  # fmt: skip
    assert float(strip.lift) == float(reference.lift)
    assert float(strip.thrust) == float(reference.thrust)
    assert r.frequency == pytest.approx(float(reference.frequency), rel=1e-15)
    assert r.flapping_angle == pytest.approx(float(reference.flapping_angle), rel=1e-15)
    assert r.wing_mass == pytest.approx(float(reference.wing_mass), rel=1e-15)
    assert r.kinematics == "rigid" and r.settings == {**COARSE, "wake_chords": None}
    assert uvlm.DEFAULTS["time_extrapolation"] is True
    assert set(r.timings) == {"import", "build", "solve", "loads"}
    assert r.run_time >= sum(r.timings.values()) - 1e-9
    assert math.isnan(r.efficiency)  # net thrust < 0 with friction at 3 m/s
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.lift = 0.0


# --------------------------------------------------------------------------------------------
# a motion given by another structural model (the fast large-amplitude one)


def test_a_given_motion_flaps_the_wing_at_that_frequency_and_amplitude():
    """Given the assumed-modes beam's own motion, the run is the default run (the same lattice
    inputs: bit for bit); given twice the tip deflection, the flapping angle is atan(2 W / L)
    and the frequency the one given."""
    own = uvlm.uvlm_performance(ANAX, MATERIAL, pitch=PITCH, speed=3.0, **COARSE)
    given = uvlm.uvlm_performance(
        ANAX, MATERIAL, pitch=PITCH, speed=3.0, motion=(own.frequency, own.tip_deflection),
        **COARSE,
    )  # fmt: skip
    for name in ("lift", "thrust", "power", "flapping_angle", "frequency", "net_lift_pair"):
        assert getattr(given, name) == getattr(own, name), name
    wider = uvlm.uvlm_performance(
        ANAX, MATERIAL, pitch=PITCH, speed=3.0, motion=(1.1 * own.frequency,
        2.0 * own.tip_deflection), **COARSE,
    )  # fmt: skip
    assert wider.frequency == 1.1 * own.frequency
    assert wider.flapping_angle == pytest.approx(
        math.atan(2.0 * own.tip_deflection / float(ANAX.length)), rel=1e-12
    )  # float rounding of the same closed form


@pytest.mark.parametrize(
    ("motion", "kinematics", "match"),
    [
        ((10.0, 1e-3), "elastic", r"motion: given with kinematics 'elastic'"),
        ((0.0, 1e-3), "rigid", r"motion frequency must be finite and > 0"),
        ((10.0, -1e-3), "rigid", r"motion tip deflection: -0\.001 m; allowed"),
        ((10.0,), "rigid", r"motion: \(10\.0,\); allowed: \(frequency \[Hz\], tip \[m\]\)"),
    ],
)
def test_a_bad_motion_is_refused_naming_it(motion, kinematics, match):
    with pytest.raises(ValueError, match=match):
        uvlm.uvlm_performance(
            ANAX, MATERIAL, pitch=PITCH, speed=3.0, kinematics=kinematics, motion=motion,
            **COARSE,
        )  # fmt: skip
