"""config/test.yaml end to end: every cube, its dimensions, units, mask and provenance."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from ipmc.physics.material import IPMC
from ipmc.physics.wing import performance
from ipmc.seed import SPECIES
from ipmc.study.config import check_config, result_spec, sha256_of, study_spec
from ipmc.study.cube import REASONS
from ipmc.study.experiments import n_chunks
from tests.fixtures.tiny_config import tiny_config

pytestmark = pytest.mark.slow
REPO = Path(__file__).resolve().parents[2]
STUDIES = ("frequency_response", "operating_grid", "material_sweeps", "monte_carlo")
CONFIG = check_config(
    tiny_config(),
    REPO / "workflow/schemas/config.schema.yaml",
)
DIMS = {
    "frequency_response": ("species", "frequency"),
    "operating_grid": ("species", "aero_method", "voltage", "pitch", "speed"),
    "material_sweeps": ("species", "aero_method", "case"),
    "monte_carlo": ("species", "aero_method", "sample", "voltage", "pitch", "speed"),
}


def _jobs(dry_run_output: str) -> int:
    """The ``total`` of the job table that Snakemake prints before it runs (or dry-runs)."""
    totals = re.findall(r"^total\s+(\d+)\s*$", dry_run_output, re.M)
    assert totals, f"no job table in Snakemake's output:\n{dry_run_output[-2000:]}"
    return int(totals[0])


def test_tiny_study_runs_every_job_of_its_dag(tiny_study, wf, tmp_path):
    # Speed is measured by benchmarks/bench_pipeline.sh, not asserted here (a timed test fails
    # on a loaded machine without saying anything about the code); the time is printed.
    print(f"tiny study: {tiny_study.seconds:.1f} s")
    # The run's own log (the first in its folder: later tests run Snakemake there too) ends with
    # "N of N steps (100%) done", and N is the whole DAG of the config: the jobs a dry run in an
    # empty folder plans. A run that skipped or lost jobs, or stopped early, fails here.
    logs = sorted((tiny_study.workdir / ".snakemake" / "log").glob("*.snakemake.log"))
    steps = re.findall(r"^(\d+) of (\d+) steps \((\d+)%\) done$", logs[0].read_text(), re.M)
    assert steps, f"no progress line in {logs[0]}"
    done, total, percent = map(int, steps[-1])
    dry = wf.run(tmp_path, "-n")
    planned = _jobs(dry.stdout + dry.stderr)
    assert (done, total, percent) == (planned, planned, 100)


def test_every_job_has_its_log_and_nothing_lands_in_the_repository(tiny_study):
    logs = tiny_study.workdir / "results" / "logs"
    for name in STUDIES:
        kind = CONFIG["studies"][name]["kind"]
        for chunk in range(n_chunks(study_spec(CONFIG, name))):
            log = logs / f"solve_{kind}" / f"{name}_{chunk}.log"
            assert "solved in" in log.read_text()
        assert list(logs.glob(f"merge_*/{name}.log"))
    after = sorted(str(p.relative_to(REPO)) for p in (REPO / "results").rglob("*"))
    assert after == tiny_study.repo_results_before


@pytest.mark.parametrize("name", STUDIES)
def test_cube_is_labelled_masked_and_traceable(tiny_study, name):
    with xr.open_dataset(tiny_study.cube(name)) as cube:  # one call opens the whole cube
        assert cube.attrs["design_dims"].split() == list(DIMS[name])
        for var in cube.variables.values():
            assert var.attrs.get("long_name"), var.name
            if var.dtype.kind in "fiu":
                assert var.attrs.get("units"), var.name
        assert cube["valid"].dtype == bool and cube["valid"].dims == DIMS[name]
        assert bool(cube["valid"].all()) and cube.attrs["n_invalid"] == 0
        reason = cube["invalid_reason"]
        assert reason.attrs["flag_meanings"].split() == list(REASONS.values())
        attrs = cube.attrs
        assert attrs["Conventions"] == "CF-1.8"
        assert attrs["title"].startswith("IPMC flapping wing")
        assert attrs["source"].startswith("ipmc 0.1.0 (git ")
        assert attrs["config_sha256"] == sha256_of(result_spec(study_spec(CONFIG, name)))
        assert yaml.safe_load(attrs["config"])["kind"] == CONFIG["studies"][name]["kind"]
        assert "snakemake" in attrs["history"] and "test.yaml" in attrs["history"]
        for package in ("numpy", "scipy", "xarray", "netCDF4", "snakemake"):
            assert f"{package}=" in attrs["package_versions"]
        expected_seed = 12345 if name == "monte_carlo" else "none (deterministic grid)"
        assert attrs["seed"] == expected_seed


def test_frequency_response_stores_complex_values_portably(wf, tiny_study):
    cube = wf.load_cube(tiny_study.cube("frequency_response"))
    re_, im = cube["tip_deflection_real"], cube["tip_deflection_imag"]
    np.testing.assert_allclose(cube["tip_deflection_amplitude"], np.hypot(re_, im), rtol=1e-12)
    np.testing.assert_allclose(
        cube["tip_deflection_phase"], np.degrees(np.arctan2(im, re_)), atol=1e-9
    )
    assert cube["tip_deflection_phase"].attrs["units"] == "degree"


def test_operating_grid_cube_matches_the_physics(wf, tiny_study):
    cube = wf.load_cube(tiny_study.cube("operating_grid"))
    direct = performance(
        SPECIES["anax_parthenope_julius"],
        IPMC(),
        pitch=math.radians(12.0),
        speed=2.0,
        voltage=1.0,
        method="section75",
        n_phase=32,
        n_strips=4,
    )
    # dict form: `method` is also a keyword of Dataset.sel (the interpolation method)
    point = cube.sel(
        {
            "species": "anax_parthenope_julius",
            "aero_method": "section75",
            "voltage": 1.0,
            "pitch": 12.0,
            "speed": 2.0,
        }
    )
    assert float(point["thrust"]) == pytest.approx(float(direct.thrust), rel=1e-12)
    assert float(point["net_lift_pair"]) == pytest.approx(float(direct.net_lift_pair), rel=1e-12)
