"""``ipmc performance`` for a designer's wing (ipmc.cli_wing), through the installed command.

Independent reference: the library's ``performance`` called on the same Wing, written out
here; the front file is made here with known values. Every refusal is one line on stderr
with exit status 2, before any work.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.wing import performance
from ipmc.seed import SPECIES

IPMC_COMMAND = Path(sys.executable).parent / "ipmc"
"""The console script the package installs (pyproject.toml [project.scripts])."""

ANAX = SPECIES["anax_parthenope_julius"]


def run(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(IPMC_COMMAND), "performance", *argv], capture_output=True, text=True, timeout=300
    )


def _json(*argv: str) -> dict:
    done = run(*argv, "--json")
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def _api(wing: Wing, *, voltage: float, pitch_deg: float, speed: float):
    return performance(wing, IPMC(), pitch=math.radians(pitch_deg), speed=speed, voltage=voltage)


def _front(path: Path, **change) -> Path:
    """A front file in the design stage's layout: three designs, the second on the main front."""
    values = {
        "length": [0.030, 0.045, 0.060],
        "width": [0.006, 0.008, 0.010],
        "thickness": [2.0e-4, 2.5e-4, 3.0e-4],
        "clamp_length": [1.0e-3, 2.0e-3, 0.0],
        "voltage": [1.0, 2.5, 3.0],
        "pitch": [5.0, 7.5, 9.0],
        "speed": [3.0, 4.5, 6.0],
        **change,
    }
    units = {"voltage": "V", "pitch": "degree", "speed": "m s-1"}
    data = {
        k: ("design", np.asarray(v, float), {"units": units.get(k, "m")}) for k, v in values.items()
    }
    data["design_front"] = ("design", np.array([1, 0, 1], dtype="i1"))
    ds = xr.Dataset(data, coords={"front_name": ("front", np.array([b"self_propelled", b"towed"]))})
    ds.to_netcdf(path)
    return path


def test_the_species_geometry_with_one_dimension_overridden():
    got = _json("--species", "anax_parthenope_julius", "--length", "0.06", "--pitch", "6.5",
                "--speed", "4", "--voltage", "2")  # fmt: skip
    wing = Wing(0.06, ANAX.width, ANAX.thickness, ANAX.clamp_length)
    api = _api(wing, voltage=2.0, pitch_deg=6.5, speed=4.0)
    assert got["lift_n"] == pytest.approx(float(api.lift), rel=1e-14)
    assert got["thrust_n"] == pytest.approx(float(api.thrust), rel=1e-14)
    assert got["geometry_m"]["length"] == 0.06
    assert got["geometry_source"] == {
        "length": "--length",
        "width": "species anax_parthenope_julius",
        "thickness": "species anax_parthenope_julius",
        "clamp_length": "species anax_parthenope_julius",
    }
    # a different wing from the species' own: the override was used
    own = _api(ANAX, voltage=2.0, pitch_deg=6.5, speed=4.0)
    assert abs(got["lift_n"] - float(own.lift)) > 1e-3 * abs(float(own.lift))


def test_any_geometry_without_a_species_says_the_defaults_it_used():
    done = run("--length", "0.04", "--width", "0.01", "--thickness", "2e-4", "--pitch", "5",
               "--speed", "3")  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "clamp length: the default 0" in done.stdout
    assert "default material and aerodynamics (ipmc.physics.material.IPMC()" in done.stdout
    got = _json("--length", "0.04", "--width", "0.01", "--thickness", "2e-4", "--pitch", "5",
                "--speed", "3")  # fmt: skip
    api = _api(Wing(0.04, 0.01, 2e-4), voltage=1.0, pitch_deg=5.0, speed=3.0)
    assert got["lift_n"] == pytest.approx(float(api.lift), rel=1e-14)
    assert got["species"] is None and got["geometry_source"]["clamp_length"] == "default 0"


def test_a_design_of_the_front_at_its_own_operating_point(tmp_path):
    path = _front(tmp_path / "front.nc")
    got = _json("--design", f"{path}:1")
    wing = Wing(0.045, 0.008, 2.5e-4, 2.0e-3)
    api = _api(wing, voltage=2.5, pitch_deg=7.5, speed=4.5)
    assert (got["voltage_v"], got["pitch_deg"], got["speed_m_s"]) == (2.5, 7.5, 4.5)
    assert got["lift_n"] == pytest.approx(float(api.lift), rel=1e-14)
    assert got["design"] == {"file": str(path), "index": 1, "front": "self-propelled"}
    # an option given beside --design replaces the design's condition
    again = _json("--design", f"{path}:1", "--speed", "6")
    assert again["speed_m_s"] == 6.0 and again["pitch_deg"] == 7.5
    text = run("--design", f"{path}:2").stdout
    assert f"design 2 of {path} (towed front)" in text


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (("--design", "{dir}/missing.nc:0"), "no file {dir}/missing.nc"),
        (("--design", "{front}:3"), "INDEX 3 is out of range; allowed: 0..2"),
        (("--design", "{front}:-1"), "INDEX -1 is out of range; allowed: 0..2"),
        (("--design", "{front}:one"), "INDEX 'one' is not an integer"),
        (("--design", "{front}"), "give FILE:INDEX"),
        (("--design", "{bad}:0"), "thickness = -0.0001 is out of range"),
        (("--design", "{front}:0", "--species", "aeshna_multicolor"), "drop --species"),
        (("--design", "{front}:0", "--width", "0.01"), "drop --width"),
        (("--length", "0.04", "--width", "0.01", "--pitch", "5", "--speed", "3"),
         "(missing: --thickness)"),
        (("--species", "aeshna_multicolor", "--speed", "3"), "--pitch is required"),
        (("--species", "aeshna_multicolor", "--pitch", "5", "--speed", "3", "--clamp-length",
          "-1"), "argument --clamp-length: -1 is out of range; allowed: [0, inf) m"),
    ],
)  # fmt: skip
def test_a_bad_wing_is_refused_in_one_line(tmp_path, argv, fragment):
    front = _front(tmp_path / "front.nc")
    bad = _front(tmp_path / "bad.nc", thickness=[-1e-4, 2e-4, 2e-4])
    names = {"dir": str(tmp_path), "front": str(front), "bad": str(bad)}
    done = run(*(a.format(**names) for a in argv))
    assert done.returncode == 2
    assert fragment.format(**names) in done.stderr, done.stderr
    assert done.stdout == ""
    assert len(done.stderr.strip().splitlines()) == 1 or "usage:" in done.stderr
