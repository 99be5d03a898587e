"""Unit tests of the species' operating points at UVLM fidelity (ipmc.stages.fidelity_points):
the grid of operating points, the nominal wing through both fidelities, the refusals.

Independent references: the physics API called directly on the species' seed wing with the
default material (ipmc.physics.wing.performance, ipmc.physics.uvlm.uvlm_performance), and the
strip model's own stall switch (a flapping angle above it separates the flow). The UVLM runs
use a coarse lattice (2 x 2 panels, 8 steps, 1 cycle): the wiring checked here does not depend
on the discretisation, and a run takes well under a second.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from ipmc.physics import uvlm
from ipmc.physics.material import IPMC
from ipmc.physics.wing import performance
from ipmc.seed import SPECIES
from ipmc.stages import fidelity_points as stage
from ipmc.study.config import ConfigError, check_config, study_spec
from ipmc.study.formats import fidelity as fidelity_format
from ipmc.study.io import load_netcdf

REPO = Path(__file__).resolve().parents[2]
SCHEMA = REPO / "workflow/schemas/config.schema.yaml"
COARSE = {
    "n_chordwise": 2,
    "n_spanwise": 2,
    "steps_per_cycle": 8,
    "n_cycles": 1,
    "time_extrapolation": False,
}


def _config(**points):
    config = yaml.safe_load((REPO / "config/config.yaml").read_text())
    config["fidelity"]["uvlm"] = COARSE
    config["fidelity"]["operating_points"].update(points)
    return config


CONFIG = check_config(_config(), SCHEMA)
SETTINGS = CONFIG["fidelity"]
SPEC = study_spec(CONFIG, "monte_carlo")


@pytest.fixture(scope="module")
def sympetrum(tmp_path_factory):
    """Sympetrum's default operating points (1 V, 6.5 deg, 3 and 5 m/s), written and read back."""
    path = tmp_path_factory.mktemp("points") / fidelity_format.POINTS_FILE
    stage.run_fidelity_points(SPEC, "sympetrum_frequens", SETTINGS, path)
    return load_netcdf(path)


def test_the_default_points_are_the_seeds_operating_points():
    got = stage.operating_points(SETTINGS, SPEC)
    # config.yaml: 1 V at 3 and 5 m/s, the study's pitch 6.5 deg (voltage fastest)
    assert got["voltage"].tolist() == [1.0, 1.0]
    assert got["speed"].tolist() == [3.0, 5.0]
    assert got["pitch"].tolist() == [6.5, 6.5]
    grid = {**SETTINGS, "operating_points": {"voltage": [1.0, 2.0], "speed": [4.0], "pitch": 3}}
    got = stage.operating_points(grid, SPEC)
    assert got["voltage"].tolist() == [1.0, 2.0] and got["pitch"].tolist() == [3.0, 3.0]


def test_the_nominal_wing_is_run_through_both_fidelities(sympetrum):
    wing, material = SPECIES["sympetrum_frequens"], IPMC()
    for i, speed in enumerate((3.0, 5.0)):
        kwargs = {"pitch": math.radians(6.5), "speed": speed, "voltage": 1.0}
        strip = performance(wing, material, method="section75", **kwargs)
        direct = uvlm.uvlm_performance(
            wing, material, kinematics="rigid", n_modes=6, **kwargs, **COARSE
        )
        # the same solvers on the same inputs, reached through the stage: equal to rounding
        assert sympetrum["strip_lift"].values[i] == pytest.approx(float(strip.lift), rel=1e-12)
        assert sympetrum["strip_thrust"].values[i] == pytest.approx(float(strip.thrust), rel=1e-12)
        assert sympetrum["uvlm_lift"].values[i] == pytest.approx(direct.lift, rel=1e-12)
        assert sympetrum["uvlm_thrust"].values[i] == pytest.approx(direct.thrust, rel=1e-12)
        assert sympetrum["uvlm_power"].values[i] == pytest.approx(direct.power, rel=1e-12)
    d = sympetrum["uvlm_thrust"].values - sympetrum["strip_thrust"].values
    np.testing.assert_array_equal(sympetrum["discrepancy_thrust"].values, d)
    ratio = sympetrum["uvlm_lift"].values / sympetrum["strip_lift"].values
    np.testing.assert_array_equal(sympetrum["lift_ratio"].values, ratio)
    assert sympetrum.attrs["format"] == fidelity_format.POINTS_FORMAT
    assert sympetrum.attrs["species"] == "sympetrum_frequens"


def test_sympetrum_flaps_with_its_motion_in_air(sympetrum):
    # In air (the two-way coupling, docs/model.md sec. 3.8) Sympetrum flaps about 1.2 deg at
    # 3 m/s and 0.8 deg at 5 m/s at 1 V (15.2 deg in vacuo), so the strip flow stays attached;
    # the UVLM is given that motion: its flapping angle is the coupled strip motion's, from an
    # independent call of the physics (rounding only)
    frac = sympetrum["strip_attached_fraction"].values
    assert np.all(frac == pytest.approx(1.0, abs=1e-9))
    air = performance(
        SPECIES["sympetrum_frequens"], IPMC(), pitch=np.radians(6.5), speed=np.array([3.0, 5.0])
    )
    np.testing.assert_allclose(
        sympetrum["uvlm_flapping_angle"].values, np.degrees(air.flapping_angle), rtol=1e-12
    )
    assert np.all(sympetrum["uvlm_flapping_angle"].values < 2.0)


def test_a_study_with_several_pitches_needs_a_pitch_of_its_own():
    spec = copy.deepcopy(SPEC)
    spec["pitch"] = {"values": [4.0, 6.5]}
    with pytest.raises(ValueError, match=r"fidelity.operating_points.pitch: null.*2 pitches"):
        stage.operating_points(SETTINGS, spec)
    config = _config()
    config["studies"]["monte_carlo"]["pitch"] = {"values": [4.0, 6.5]}
    with pytest.raises(ConfigError, match=r"fidelity.operating_points.pitch: null"):
        check_config(config, SCHEMA)
    config["fidelity"]["operating_points"]["pitch"] = 5.0  # a pitch of its own: accepted
    check_config(config, SCHEMA)


@pytest.mark.parametrize(
    ("points", "message"),
    [
        ({"voltage": [9.0]}, "operating_points.voltage"),
        ({"speed": []}, "operating_points.speed"),
        ({"pitch": 60.0}, "operating_points.pitch"),
    ],
)
def test_bad_operating_points_are_refused_by_the_config_check(points, message):
    with pytest.raises(ConfigError, match=message):
        check_config(_config(**points), SCHEMA)
