"""``ipmc peak --structure {linear,nonlinear,rod}`` (ipmc.cli)."""

from __future__ import annotations

import json
import math

import pytest

from ipmc import cli
from ipmc.physics import nonlinear, rod
from ipmc.physics.material import IPMC
from ipmc.seed import SPECIES


def _json(capsys, *argv):
    status = cli.main(["peak", *argv, "--json"])
    return status, json.loads(capsys.readouterr().out)


def test_linear_is_the_default_and_its_output_is_unchanged(capsys):
    _, default = _json(capsys, "--species", "anax_parthenope_julius")
    _, linear = _json(capsys, "--species", "anax_parthenope_julius", "--structure", "linear")
    assert default == linear and "structure" not in default


def test_nonlinear_gives_the_fast_models_resonance(capsys):
    status, data = _json(capsys, "--species", "sympetrum_frequens", "--voltage", "2",
                         "--structure", "nonlinear")  # fmt: skip
    direct = nonlinear.resonance(SPECIES["sympetrum_frequens"], IPMC(), 2.0)
    assert status == 0 and data["structure"] == "nonlinear"
    assert data["operating_frequency_hz"] == pytest.approx(float(direct.frequency), rel=1e-12)
    assert data["tip_deflection_m"] == pytest.approx(float(direct.tip_deflection), rel=1e-12)
    assert data["flapping_angle_deg"] == pytest.approx(
        math.degrees(float(direct.flapping_angle)), rel=1e-12
    )
    for key in ("tip_slope_angle_deg", "chord_angle_deg", "tip_deflection_mm", "run_time_s"):
        assert key in data


def test_rod_is_wired_to_the_rods_resonance(capsys, monkeypatch):
    """The command's plumbing (the rod itself is tested in tests/validation/test_rod_models.py)."""
    fake = rod.RodResonance(frequency=8.3, tip_deflection=0.02, flapping_angle=0.36,
                            tip_slope_angle=0.5, chord_angle=0.4, phase=-1.5, runs=())  # fmt: skip
    calls = []
    monkeypatch.setattr(rod, "rod_resonance", lambda *a, **k: calls.append(a) or fake)
    status, data = _json(capsys, "--species", "anax_parthenope_julius", "--voltage", "3",
                         "--structure", "rod")  # fmt: skip
    assert status == 0 and calls and calls[0][2] == 3.0
    assert data["structure"] == "rod" and data["operating_frequency_hz"] == 8.3
    assert data["tip_deflection_mm"] == pytest.approx(20.0)
    assert data["chord_angle_deg"] == pytest.approx(math.degrees(0.4))


def test_an_unknown_structure_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["peak", "--species", "aeshna_multicolor", "--structure", "beam"])
    assert info.value.code == 2
    assert "invalid choice: 'beam'" in capsys.readouterr().err
