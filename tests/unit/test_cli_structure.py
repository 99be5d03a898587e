"""The ``ipmc species`` and ``ipmc peak`` subcommands (ipmc.cli)."""

from __future__ import annotations

import json

import pytest

from ipmc import cli
from ipmc.seed import SPECIES


def _run(capsys, *argv):
    status = cli.main(list(argv))
    return status, capsys.readouterr().out


def test_species_lists_every_geometry(capsys):
    status, out = _run(capsys, "species")
    assert status == 0
    for name in SPECIES:
        assert name in out


def test_species_json(capsys):
    status, out = _run(capsys, "species", "--json")
    data = json.loads(out)["species"]
    assert status == 0 and set(data) == set(SPECIES)
    assert data["validation_beam"]["length_m"] == pytest.approx(38e-3)


def test_peak_json_keys_units_and_values(capsys):
    status, out = _run(capsys, "peak", "--species", "validation_beam", "--json")
    data = json.loads(out)
    assert status == 0
    for key in (
        "operating_frequency_hz",
        "tip_deflection_m",
        "tip_deflection_mm",
        "flapping_angle_deg",
        "tip_slope_angle_deg",
        "natural_frequencies_hz",
    ):
        assert key in data
    assert len(data["natural_frequencies_hz"]) == 6
    assert data["operating_frequency_hz"] == pytest.approx(16.0, rel=5e-3)
    assert data["tip_deflection_mm"] == pytest.approx(1e3 * data["tip_deflection_m"])


def test_peak_scales_with_voltage_and_prints_text(capsys):
    _, one = _run(capsys, "peak", "--species", "aeshna_multicolor", "--json")
    _, two = _run(capsys, "peak", "--species", "aeshna_multicolor", "--voltage", "2", "--json")
    one, two = json.loads(one), json.loads(two)
    assert two["tip_deflection_m"] == pytest.approx(2 * one["tip_deflection_m"], rel=1e-12)
    assert two["operating_frequency_hz"] == one["operating_frequency_hz"]
    status, text = _run(capsys, "peak", "--species", "aeshna_multicolor")
    assert status == 0
    assert "operating frequency" in text and " mm " in text and "deg" in text


def test_unknown_species_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["peak", "--species", "dragon"])
    assert info.value.code == 2
    assert "invalid choice" in capsys.readouterr().err


def test_invalid_voltage_reports_the_parameter(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["peak", "--species", "validation_beam", "--voltage", "nan"])
    assert info.value.code == 2
    assert "argument --voltage: nan is not a finite number; allowed: (0, 7] V" in (
        capsys.readouterr().err
    )


def test_every_subcommand_is_registered_once():
    names = [c.name for c in cli.SUBCOMMANDS]
    assert len(names) == len(set(names)) and {"species", "peak"} <= set(names)
