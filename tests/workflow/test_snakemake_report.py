"""Snakemake's own report (`snakemake --report`) of the tiny study, with the figure captions."""

from __future__ import annotations

import re

import pytest

pytestmark = pytest.mark.slow


def test_snakemake_report_is_built_with_the_captions(tiny_study, wf):
    out = tiny_study.workdir / "results" / "report" / "snakemake.html"
    wf.run(tiny_study.workdir, "--report", str(out))
    html = out.read_text(errors="replace")
    assert out.stat().st_size > 100_000  # the figures are embedded
    # the captions of workflow/report/*.rst reach the report (Snakemake stores them as data)
    for name in ("fig-08.png", "fig-13.png", "fig-15.png", "index.html"):
        assert name in html, name
    assert re.search(r"Study report", html), "the report category of index.html is missing"


def test_every_rule_records_a_benchmark(tiny_study):
    rules = {p.name for p in (tiny_study.workdir / "results" / "benchmarks").iterdir()}
    # the report's provenance section shows per-rule timings from these files
    expected = {
        "solve_operating_grid",
        "merge_sweep",
        "solve_monte_carlo",
        "report",
        "reproduction",
    }
    assert expected <= rules, expected - rules
