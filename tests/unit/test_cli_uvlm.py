"""``ipmc performance --method uvlm``: one UVLM run beside its strip counterpart (ipmc.cli).

Coarse lattices (2 x 2 panels, 8 steps, 1 cycle): the wiring does not depend on them.
"""

from __future__ import annotations

import json
import math

import pytest

from ipmc import cli
from ipmc.physics import uvlm
from ipmc.physics.material import IPMC
from ipmc.physics.units import GRAM_FORCE
from ipmc.physics.wing import performance
from ipmc.seed import SPECIES
from ipmc.study.cost import uvlm_run_seconds
from ipmc.study.domains import DOMAINS

POINT = ("performance", "--species", "sympetrum_frequens", "--pitch", "6.5", "--speed", "4")
COARSE = ("--n-chordwise", "2", "--n-spanwise", "2", "--steps-per-cycle", "8", "--n-cycles", "1")
SETTINGS = {"n_chordwise": 2, "n_spanwise": 2, "steps_per_cycle": 8, "n_cycles": 1}


def _run(capsys, *argv):
    status = cli.main(list(argv))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def _strict(text):
    def refuse(token):
        raise ValueError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=refuse)


@pytest.mark.parametrize("kinematics", ["rigid", "elastic"])
def test_json_has_the_uvlm_and_strip_values_of_the_api(capsys, kinematics):
    status, out, _ = _run(
        capsys,
        *POINT,
        "--method",
        "uvlm",
        "--kinematics",
        kinematics,
        *COARSE,
        "--no-time-extrapolation",
        "--json",
    )
    assert status == 0
    data = _strict(out)
    wing = SPECIES["sympetrum_frequens"]
    api = uvlm.uvlm_performance(
        wing,
        IPMC(),
        pitch=math.radians(6.5),
        speed=4.0,
        kinematics=kinematics,
        time_extrapolation=False,
        **SETTINGS,
    )
    method = "section75" if kinematics == "rigid" else "strip"
    strip = performance(wing, IPMC(), pitch=math.radians(6.5), speed=4.0, method=method)
    # a deterministic solver at the same inputs: the same numbers
    assert data["lift_n"] == pytest.approx(api.lift, rel=1e-12)
    assert data["thrust_n"] == pytest.approx(api.thrust, rel=1e-12)
    assert data["power_w"] == pytest.approx(api.power, rel=1e-12)
    assert data["lift_inviscid_n"] == pytest.approx(api.lift_inviscid, rel=1e-12)
    assert data["net_lift_pair_gf"] == pytest.approx(api.net_lift_pair / GRAM_FORCE, rel=1e-12)
    assert data["strip"]["method"] == method
    assert data["strip"]["lift_n"] == pytest.approx(float(strip.lift), rel=1e-12)
    assert data["strip"]["attached_fraction"] == pytest.approx(float(strip.attached_fraction))
    assert data["uvlm_settings"] == {**SETTINGS, "time_extrapolation": False}
    assert data["kinematics"] == kinematics and data["method"] == "uvlm"
    assert data["run_time_s"] > 0 and 0 <= data["import_time_s"] <= data["run_time_s"]
    # the pipeline's cost model of these settings (ipmc.study.cost), the same function
    assert data["estimated_run_time_s"] == uvlm_run_seconds(**SETTINGS, time_extrapolation=False)


def test_text_shows_both_fidelities_their_ratio_and_the_run_time(capsys):
    coarse = ("--n-chordwise", "2", "--n-spanwise", "2", "--steps-per-cycle", "16")
    status, out, _ = _run(capsys, *POINT, "--method", "uvlm", *coarse, "--n-cycles", "1")
    assert status == 0
    assert "uvlm, rigid kinematics; beside strip theory (section75)" in out
    assert "2 x 2 panels per wing, 16 steps per cycle, 1 cycles, time-step extrapolation" in out
    assert "UVLM/strip" in out and "mean lift (one wing)" in out
    assert "UVLM run time" in out and "PteraSoftware's import" in out


def test_uvlm_options_are_refused_with_a_strip_method(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main([*POINT, "--n-spanwise", "4"])
    assert info.value.code == 2
    assert "--n-spanwise applies to --method uvlm only, got --method section75" in (
        capsys.readouterr().err
    )


@pytest.mark.parametrize("name", ["n_chordwise", "n_spanwise", "steps_per_cycle", "n_cycles"])
def test_discretisation_options_take_the_ranges_table(name, capsys):
    domain = DOMAINS[name]
    option = "--" + name.replace("_", "-")
    with pytest.raises(SystemExit) as info:
        cli.main([*POINT, "--method", "uvlm", option, str(int(domain.upper) + 1)])
    assert info.value.code == 2
    assert f"allowed: {domain.allowed}" in capsys.readouterr().err


def test_a_bad_extrapolation_setting_is_a_usage_error(capsys):
    # 9 steps cannot be halved: the physics' own check, reported as a usage error
    with pytest.raises(SystemExit) as info:
        cli.main([*POINT, "--method", "uvlm", "--steps-per-cycle", "9"])
    assert info.value.code == 2
    assert "steps_per_cycle must be even and >= 16 with time_extrapolation" in (
        capsys.readouterr().err
    )
