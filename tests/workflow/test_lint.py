"""Static checks of the workflow: snakemake --lint, snakefmt --check, dry runs."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from ipmc.study.config import check_config, study_spec
from ipmc.study.config.design_search import design_chunks, design_spec
from ipmc.study.experiments import n_chunks

pytestmark = pytest.mark.slow


def test_snakemake_lint_reports_only_the_allowed_lint(wf):
    proc = subprocess.run(
        [sys.executable, "-m", "tests.workflow.lint_check"],
        cwd=wf.REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_snakefmt_check(wf):
    snakefmt = str(Path(sys.executable).with_name("snakefmt"))
    proc = subprocess.run(
        [snakefmt, "--check", "Snakefile", "workflow/rules"],
        cwd=wf.REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_dry_run_of_the_default_study_has_one_job_per_chunk(wf, tmp_path):
    config = wf.REPO / "config" / "config.yaml"
    proc = wf.run(tmp_path, "-n", configfile=config)
    checked = check_config(
        yaml.safe_load(config.read_text()), wf.REPO / "workflow/schemas/config.schema.yaml"
    )
    counts = dict(re.findall(r"^(\w+)\s+(\d+)$", proc.stdout, re.MULTILINE))
    for name, study in checked["studies"].items():
        chunks = n_chunks(study_spec(checked, name))
        assert int(counts[f"solve_{study['kind']}"]) == chunks
        assert 1 <= chunks <= 40  # seconds-long jobs, never one job per point
    design = design_chunks(design_spec(checked))
    assert int(counts["design_chunk"]) == design and 1 <= design <= 40
    assert int(counts["design_polish"]) == 2  # one job per front
    # the multi-fidelity search's jobs (design.mf): its round-0 UVLM jobs (initial and held-out
    # runs) and one batch per round, points_per_job runs to a job; a round job per acquisition
    # round; its points, its audit and the verified front once each
    mf = checked["design"]["mf"]
    per_job = mf["points_per_job"]
    mf_uvlm = math.ceil((mf["n_initial"] + mf["n_holdout"]) / per_job) + mf["rounds"] * math.ceil(
        mf["batch_size"] / per_job
    )
    assert int(counts["design_mf_uvlm"]) == mf_uvlm and per_job > 1
    assert int(counts["design_mf_round"]) == mf["rounds"]
    once = ("design_mf_points", "design_mf_audit", "design_front_verified")
    assert all(int(counts[k]) == 1 for k in once), counts
    mf_jobs = mf_uvlm + mf["rounds"] + len(once)
    # the strip search's jobs: its chunks, merges, fronts and one UVLM job per pick (5)
    design_jobs = sum(int(v) for k, v in counts.items() if k.startswith("design_"))
    assert int(counts["design_uvlm"]) == 5 and design_jobs - mf_jobs <= design + 15
    # the fidelity stage's UVLM runs take seconds each: points_per_job of them to a job
    fid = checked["fidelity"]
    n_species = len(fid["species"] or checked["studies"][fid["study"]]["species"])
    n_points = fid["design"]["n_train"] + fid["design"]["n_test"]
    uvlm_jobs = n_species * math.ceil(n_points / fid["points_per_job"])
    assert int(counts["fidelity_uvlm"]) == uvlm_jobs and fid["points_per_job"] > 1
    assert int(counts["total"]) - uvlm_jobs - design_jobs < 100  # the other stages' jobs
    assert not (tmp_path / "results").exists()


def test_bad_config_stops_the_run_before_any_job(wf, tmp_path):
    config = wf.tiny_config()
    config["studies"]["operating_grid"]["voltage"] = {"min": 1.0, "max": 9.0, "step": 0.5}
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(config))
    proc = wf.run(tmp_path, check=False, configfile=bad)
    assert proc.returncode != 0
    output = proc.stdout + proc.stderr
    assert "studies.operating_grid.voltage.max: 9.0 is greater than the maximum of 7" in output
    assert not (tmp_path / "results").exists()
