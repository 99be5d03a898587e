"""The ``ipmc performance`` and ``ipmc reproduce`` subcommands (ipmc.cli)."""

from __future__ import annotations

import json
import math

import pytest

from ipmc import cli
from ipmc.physics.material import IPMC
from ipmc.physics.units import GRAM_FORCE
from ipmc.physics.wing import performance
from ipmc.seed import SPECIES

KEYS = (
    "operating_frequency_hz",
    "flapping_angle_deg",
    "lift_n",
    "lift_gf",
    "thrust_n",
    "power_w",
    "efficiency",
    "wing_mass_kg",
    "net_lift_pair_gf",
)


def _run(capsys, *argv):
    status = cli.main(list(argv))
    return status, capsys.readouterr().out


@pytest.mark.parametrize("method", ["section75", "strip"])
def test_performance_json_matches_the_api_in_radians(capsys, method):
    status, out = _run(
        capsys,
        "performance",
        "--species",
        "anax_parthenope_julius",
        "--voltage",
        "2",
        "--pitch",
        "6.5",
        "--speed",
        "4",
        "--method",
        method,
        "--json",
    )
    assert status == 0
    data = json.loads(out)
    for key in KEYS:
        assert key in data
    api = performance(
        SPECIES["anax_parthenope_julius"],
        IPMC(),
        pitch=math.radians(6.5),
        speed=4.0,
        voltage=2.0,
        method=method,
    )
    assert data["lift_n"] == pytest.approx(float(api.lift), rel=1e-14)
    assert data["lift_gf"] == pytest.approx(float(api.lift) / GRAM_FORCE, rel=1e-14)
    assert data["thrust_n"] == pytest.approx(float(api.thrust), rel=1e-14)
    assert data["power_w"] == pytest.approx(float(api.power), rel=1e-14)
    assert data["flapping_angle_deg"] == pytest.approx(math.degrees(api.flapping_angle), rel=1e-14)
    assert data["net_lift_pair_gf"] == pytest.approx(float(api.net_lift_pair) / GRAM_FORCE)
    assert data["wing_mass_kg"] == pytest.approx(float(api.wing_mass))


def test_performance_efficiency_is_null_without_thrust(capsys):
    _, out = _run(
        capsys, "performance", "--species", "aeshna_multicolor", "--pitch", "6.5", "--speed", "3"
    )
    assert "efficiency              n/a" in out
    _, out = _run(
        capsys,
        *("performance", "--species", "aeshna_multicolor", "--pitch", "6.5", "--speed", "3"),
        "--json",
    )
    data = json.loads(out)
    assert data["thrust_n"] < 0 and data["efficiency"] is None


def test_performance_text(capsys):
    status, out = _run(
        capsys, "performance", "--species", "sympetrum_frequens", "--pitch", "4", "--speed", "5"
    )
    assert status == 0
    for label in ("operating frequency", "mean lift", "mean thrust", "net lift of a pair"):
        assert label in out


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (("--speed", "0", "--pitch", "5"), "argument --speed: 0 is out of range; allowed: (0,"),
        (("--speed", "3", "--pitch", "nan"), "argument --pitch: nan is not a finite number"),
        (("--speed", "3", "--pitch", "5", "--n-phase", "8"), "allowed: an integer in [16, 3600]"),
        (("--speed", "3", "--pitch", "5", "--n-strips", "0"), "allowed: an integer in [1, 500]"),
    ],
)
def test_performance_bad_input_exits_2(capsys, argv, fragment):
    with pytest.raises(SystemExit) as info:
        cli.main(["performance", "--species", "aeshna_multicolor", *argv])
    assert info.value.code == 2
    assert fragment in capsys.readouterr().err


def test_performance_unknown_method_is_rejected(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(
            [
                *("performance", "--species", "aeshna_multicolor"),
                *("--pitch", "5", "--speed", "3", "--method", "rigid"),
            ]
        )
    assert info.value.code == 2
    assert "section75" in capsys.readouterr().err


def test_reproduce_text_lists_every_row_with_notes(capsys):
    status, out = _run(capsys, "reproduce")
    assert status == 0
    assert "frequency of the peak" in out and "validation_beam" in out
    assert "note: peak frequency differs" in out


def test_reproduce_json(capsys):
    status, out = _run(capsys, "reproduce", "--json")
    data = json.loads(out)
    assert status == 0
    assert data["note_threshold"] == 0.1
    assert data["sweeps"]["pitch_step_deg"] == 0.05
    assert {"quantity", "species", "seed", "project", "ratio", "note"} <= set(data["rows"][0])


@pytest.mark.parametrize("coupling", ["aeroelastic", "none"])
def test_performance_prints_the_energy_budget_of_its_motion(capsys, coupling):
    # the CLI prints the energy budget under the API's keys, and it closes: with --method strip
    # in attached flow the air's share is the strip theory's own power (model.md sec. 3.8.5;
    # 1e-9, the balance's tolerance); in vacuo the air does no work on the beam
    argv = ["performance", "--species", "sympetrum_frequens", "--voltage", "2", "--pitch"]
    argv += ["6.5", "--speed", "4", "--method", "strip", "--coupling", coupling, "--json"]
    status, out = _run(capsys, *argv)
    assert status == 0
    data = json.loads(out)
    assert data["coupling"] == coupling
    api = performance(
        SPECIES["sympetrum_frequens"], IPMC(), pitch=math.radians(6.5), speed=4.0,
        voltage=2.0, method="strip", coupling=coupling,
    )  # fmt: skip
    for key, field in (("tip_deflection_m", "tip_deflection"), ("power_w", "power"),
                       ("power_actuator_w", "power_actuator"),
                       ("power_structural_w", "power_structural")):  # fmt: skip
        assert data[key] == pytest.approx(float(getattr(api, field)), rel=1e-14)
    if coupling == "aeroelastic":
        assert data["attached_fraction"] > 1 - 1e-12
        closure = data["power_actuator_w"] - data["power_structural_w"] - data["power_w"]
        assert abs(closure) < 1e-9 * data["power_actuator_w"]
    else:
        assert data["power_aeroelastic_w"] == 0.0
        assert data["power_actuator_w"] == pytest.approx(data["power_structural_w"], rel=1e-12)


def test_performance_refuses_a_coupled_solve_that_did_not_converge(capsys, monkeypatch):
    # a point whose balance fails is refused in one line, naming the cause and the way out:
    # one iteration of the balance at a point that separates over part of the cycle
    import ipmc.physics.wing as wing_module
    from ipmc.physics.aeroelastic import BalanceSettings

    original = wing_module.performance

    def one_iteration(*args, **kwargs):
        return original(*args, balance=BalanceSettings(max_iterations=1), **kwargs)

    monkeypatch.setattr(wing_module, "performance", one_iteration)
    argv = ["performance", "--species", "sympetrum_frequens", "--voltage", "7", "--pitch", "6.5"]
    with pytest.raises(SystemExit) as stop:
        cli.main([*argv, "--speed", "1.5"])
    err = capsys.readouterr().err
    assert stop.value.code == 2
    assert "did not converge in 1 iterations" in err and "--coupling none" in err
    assert len(err.strip().splitlines()) == 1
