"""The fidelity stage's Sobol job (ipmc.stages.fidelity_sobol): UVLM-level indices at the
sensitivity stage's operating point through stored multi-fidelity surrogates.

No UVLM is run: the "UVLM" values of the cube are a known affine map of the strip theory,
``0.9 f_strip + 0.1 std(f_strip)`` at every design point. Independent reference: Sobol indices are
invariant under an affine map of the output, so the plug-in indices of the surrogate's mean
must be the strip theory's own indices (SALib's estimators on the strip solver at the same
Saltelli points), whatever the fit.
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from ipmc.analysis.fidelity import load
from ipmc.analysis.sensitivity import sobol_indices
from ipmc.stages import fidelity as stage
from ipmc.stages import fidelity_fit
from ipmc.stages import fidelity_sobol as job
from ipmc.stages.sensitivity import study_problem
from ipmc.study.config import ConfigError, check_config, study_spec
from ipmc.study.formats import fidelity as fidelity_format
from ipmc.study.io import load_netcdf, write_netcdf

REPO = Path(__file__).resolve().parents[2]
SPECIES_NAME = "anax_parthenope_julius"
TARGETS = ("thrust", "net_lift_pair")


def _config():
    config = yaml.safe_load((REPO / "config/config.yaml").read_text())
    config["fidelity"] = {
        "design": {"n_train": 12, "n_test": 4},
        "gp": {"n_starts": 1},
        "sobol": {"n_base": 64, "n_realizations": 4, "n_bootstrap": 10},
    }
    return check_config(config, REPO / "workflow/schemas/config.schema.yaml")


CONFIG = _config()
SETTINGS = CONFIG["fidelity"]
SOBOL = {**SETTINGS["sobol"], "attached_min": SETTINGS["attached_min"]}
SPEC = study_spec(CONFIG, "monte_carlo")


@pytest.fixture(scope="module")
def paths(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fidelity_sobol")
    design = stage.fidelity_design(SPEC, SPECIES_NAME, SETTINGS)
    records = []
    for p in range(design.sizes["point"]):
        outputs = {}
        for t in TARGETS:
            f = design[f"strip_{t}"].values
            outputs[t] = float(0.9 * f[p] + 0.1 * np.std(f))
        records.append({"reason": 0, "message": "", "outputs": outputs, "timings": {}})
    settings = {**SETTINGS, "kinematics": design.attrs["kinematics"]}
    cube = stage.fidelity_cube(design, records, settings)
    cube_path = tmp / "cube.nc"
    write_netcdf(cube, cube_path)
    out = []
    for t in TARGETS:
        out.append(tmp / f"{t}.nc")
        fidelity_fit.run_fidelity_fit(cube_path, t, SETTINGS, out[-1])
    return out


@pytest.fixture(scope="module")
def result(paths, tmp_path_factory):
    output = tmp_path_factory.mktemp("sobol") / f"{SPECIES_NAME}_sobol.nc"
    job.run_fidelity_sobol(SPEC, SPECIES_NAME, SOBOL, CONFIG["sensitivity"], paths, output)
    return load_netcdf(output)  # verifies the seal


def test_the_file_holds_indices_and_the_audit_per_target(result):
    problem, _ = study_problem(SPEC, SPECIES_NAME)
    assert list(result["target"].values) == list(TARGETS)
    assert list(result["input"].values) == problem["names"]
    assert list(result["index"].values) == ["S1", "ST"]
    for name in ("mean", "lower", "upper", "var_gp", "var_mc", "point"):
        assert result[name].dims == ("target", "input", "index")
        assert result[name].attrs["units"] == "1"
    assert np.all(result["lower"] <= result["upper"])
    for name in ("audit_coverage_90", "audit_rmse", "interval_status", "n_clipped", "rho"):
        assert result[name].dims == ("target",)
    op = CONFIG["sensitivity"]["operating_point"]
    assert result.attrs["voltage"] == op["voltage"] and result.attrs["pitch_deg"] == op["pitch"]
    assert result.attrs["speed"] == op["speed"][SPECIES_NAME]
    assert result.attrs["Conventions"] == "CF-1.8"


def test_the_interval_verdict_follows_the_coverage_threshold(result):
    cov = result["audit_coverage_90"].values
    status = result["interval_status"].values
    expected = np.where(
        cov >= SOBOL["coverage_min"], fidelity_format.AUDITED, fidelity_format.OPTIMISTIC
    )
    assert status.tolist() == expected.tolist()
    assert (
        result["intervals_optimistic"].values.tolist()
        == (expected != fidelity_format.AUDITED).tolist()
    )


def test_an_affine_map_of_the_strip_theory_has_the_strip_theory_indices(result, paths):
    problem, transform = study_problem(SPEC, SPECIES_NAME)
    op = job.operating_point(CONFIG["sensitivity"], SPECIES_NAME)
    for t, path in zip(TARGETS, paths, strict=True):
        s = load(path)
        post = job.FidelityPosterior(s, job.check_operating_point(s, op))

        def strip(inputs, s=s, post=post, t=t):
            return {t: s.regressor(post.points(inputs)[0])}

        ref = sobol_indices(
            strip, problem, SOBOL["n_base"], seed=SOBOL["seed"], transform=transform
        ).sel(target=t)
        for index in ("S1", "ST"):
            # delta is fitted to a residual that is zero up to rounding: its mean adds nothing
            # the indices can resolve at three decimals
            np.testing.assert_allclose(
                result["point"].sel(target=t, index=index).values, ref[index].values, atol=1e-3
            )


def test_an_operating_point_outside_the_fidelity_box_is_refused(paths):
    sens = copy.deepcopy(CONFIG["sensitivity"])
    sens["operating_point"]["voltage"] = 7.0
    with pytest.raises(ValueError, match=r"voltage = 7 lies outside the fidelity design's box"):
        job.run_fidelity_sobol(SPEC, SPECIES_NAME, SOBOL, sens, paths, "unused.nc")
    sens = copy.deepcopy(CONFIG["sensitivity"])
    sens["operating_point"]["pitch"] = 3.0
    with pytest.raises(ValueError, match=r"pitch = 3 differs from the pitch = 6.5"):
        job.run_fidelity_sobol(SPEC, SPECIES_NAME, SOBOL, sens, paths, "unused.nc")
    sens["operating_point"]["speed"] = {}
    with pytest.raises(ValueError, match="has no speed for 'anax_parthenope_julius'"):
        job.run_fidelity_sobol(SPEC, SPECIES_NAME, SOBOL, sens, paths, "unused.nc")


def _problems(edit) -> str:
    config = yaml.safe_load((REPO / "config/config.yaml").read_text())
    edit(config)
    with pytest.raises(ConfigError) as info:
        check_config(config, REPO / "workflow/schemas/config.schema.yaml")
    return str(info.value)


def test_the_config_check_refuses_a_point_outside_the_box_and_unfitted_targets():
    def outside(c):
        c["sensitivity"]["operating_point"]["voltage"] = 3.0

    assert "sensitivity.operating_point.voltage: [3.0] outside fidelity.inputs.voltage" in (
        _problems(outside)
    )

    def unfitted(c):
        c["fidelity"]["targets"] = ["lift", "thrust"]

    assert "fidelity.sobol.targets: ['net_lift_pair'] have no multi-fidelity surrogate" in (
        _problems(unfitted)
    )

    def no_sensitivity(c):
        c["sensitivity"]["enabled"] = False

    assert "fidelity.sobol.enabled: true - the job analyses the sensitivity stage's" in (
        _problems(no_sensitivity)
    )
