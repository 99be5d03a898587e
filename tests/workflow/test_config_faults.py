"""Config faults are refused by the real ``snakemake`` entry point before any job starts (and
before the DAG is built: ``snakemake -n`` refuses them too), each with a message that names
where the fault is and what is allowed. Each test writes its config into a temporary
directory and runs the repository's Snakefile there (``--directory``, as conftest.py does)."""

from __future__ import annotations

import math
import re

import pytest
import yaml


def _base(wf) -> dict:
    return wf.tiny_config()  # written below as one whole config, passed alone


def _refused(wf, tmp_path, text: str, *extra: str, dry_run: bool = True) -> str:
    """Run Snakemake on config ``text``; assert it stops at parse time; return its output."""
    tmp_path.mkdir(exist_ok=True)
    config = tmp_path / "config.yaml"
    config.write_text(text)
    workdir = tmp_path / "work"
    workdir.mkdir()
    args = ["-n", *extra] if dry_run else list(extra)
    proc = wf.run(workdir, *args, check=False, configfile=config, timeout=300)
    output = proc.stdout + proc.stderr
    assert proc.returncode != 0, output
    assert "ConfigError" in output and "invalid configuration" in output, output
    assert "Job stats" not in output and "localrule" not in output  # no DAG, no job
    assert not (workdir / "results").exists()
    return output


NAN_FAULTS = [
    # (where, mutation putting a NaN there): four places where a NaN once went through the
    # checks and wrote a cube of invalid_fraction 1.0; each must now be refused before any job
    ("model.material.density", lambda c: c["model"]["material"].update(density=math.nan)),
    (
        "studies.monte_carlo.parameters.thickness.cov",
        lambda c: c["studies"]["monte_carlo"]["parameters"]["thickness"].update(cov=math.nan),
    ),
    (
        "studies.frequency_response.voltage",
        lambda c: c["studies"]["frequency_response"].update(voltage=math.nan),
    ),
    (
        "studies.operating_grid.speed.values[1]",
        lambda c: c["studies"]["operating_grid"].update(speed={"values": [2.0, math.nan]}),
    ),
]


@pytest.mark.parametrize(("where", "mutate"), NAN_FAULTS, ids=[f[0] for f in NAN_FAULTS])
def test_nan_is_refused(wf, tmp_path, where, mutate):
    config = _base(wf)
    mutate(config)
    text = yaml.safe_dump(config, sort_keys=False)
    assert ".nan" in text  # the YAML the user wrote
    output = _refused(wf, tmp_path, text)
    assert f"{where}: nan (YAML .nan/.inf) is not a finite number" in output


def test_nan_is_refused_by_a_real_run_too(wf, tmp_path):
    config = _base(wf)
    config["model"]["material"]["density"] = math.nan
    output = _refused(wf, tmp_path, yaml.safe_dump(config), dry_run=False)
    assert "model.material.density: nan" in output


def test_a_second_study_of_the_same_name_is_refused(wf, tmp_path):
    # the fault: a second `operating_grid:` quietly replaced the first study
    text = wf.config_text()
    extra = "  operating_grid:\n    kind: operating_grid\n    species: [sympetrum_frequens]\n"
    text = text.replace("\nstudies:\n", "\nstudies:\n" + extra, 1)
    lines = text.splitlines()
    first = lines.index("  operating_grid:") + 1
    second = lines.index("  operating_grid:", first) + 1
    output = _refused(wf, tmp_path, text)
    assert (
        f"config.yaml, line {second}, column 3: duplicate key studies.operating_grid "
        f"(first given at line {first}, column 3)"
    ) in output


def test_a_key_given_twice_on_the_command_line_is_refused(wf, tmp_path):
    text = wf.config_text()
    output = _refused(
        wf, tmp_path, text, "--config", "execution={debug_delay_s: 0, debug_delay_s: 1}"
    )
    assert "--config execution=..., line 1, column 20: duplicate key execution.debug_delay_s" in (
        output
    )
    output = _refused(
        wf,
        tmp_path / "again",
        text,
        "--config",
        "execution={debug_delay_s: 0}",
        "execution={max_points: 5}",
    )
    assert "--config entry 2 (execution=...): key 'execution' was already given by entry 1" in (
        output
    )


def test_an_unknown_uncertainty_study_is_refused(wf, tmp_path):
    # the fault: it silently dropped the uncertainty stage (the same typo in `surrogates` or
    # `sensitivity` was already refused)
    config = _base(wf)
    config["uncertainty"]["study"] = "no_such_study"
    output = _refused(wf, tmp_path, yaml.safe_dump(config))
    assert "uncertainty.study: 'no_such_study' - must name a monte_carlo study" in output
    assert "or set uncertainty.enabled: false" in output


def test_a_runaway_grid_is_refused_with_its_estimate(wf, tmp_path):
    # the fault: a 1000 x 1000 x 1000 grid was accepted as hundreds of jobs
    config = _base(wf)
    config["studies"]["operating_grid"].update(
        voltage={"min": 0.007, "max": 7.0, "num": 1000},
        pitch={"min": 0.0, "max": 15.0, "num": 1000},
        speed={"min": 1.0, "max": 10.0, "num": 1000},
        chunk_size=10_000_000,
    )
    output = _refused(wf, tmp_path, yaml.safe_dump(config))
    assert (
        "studies.operating_grid: 4e+09 design points (species 2 x aero_method 2 x voltage 1000 "
        "x pitch 1000 x speed 1000) in 400 chunk jobs: about "
    ) in output
    # 221 bytes per grid point (13 float64 outputs in shard and cube, reason, status, mask:
    # tests/unit/test_cost.py derives them) x 4e9 points = 884 GB
    for text in ("core-hours", "884 GB of shards and cube", "execution.max_points = 10000000"):
        assert text in output
    assert "`execution: {max_points: 4000000000" in output


def test_a_runaway_uvlm_study_is_refused_with_its_estimate(wf, tmp_path):
    # the fault: the schema's largest fidelity design and discretisation were accepted (two
    # thousand UVLM runs of 64 x 64 panels per wing and 10240 steps: thousands of core-hours)
    config = _base(wf)
    config["fidelity"]["design"].update(n_train=1000, n_test=1000)
    config["fidelity"]["uvlm"].update(n_spanwise=64, steps_per_cycle=512, n_cycles=20)
    output = _refused(wf, tmp_path, yaml.safe_dump(config))
    assert "fidelity: 2002 UVLM runs of about " in output
    assert (
        "(species 1 x (n_train 1000 + n_test 1000 + operating_points 2); fidelity.uvlm: 2 x 64 "
        "panels"
    ) in output
    assert "allowed: at most execution.max_core_hours = 24 per stage" in output
    assert "`execution: {max_core_hours: " in output


def test_the_tiny_config_still_passes_a_dry_run(wf, tmp_path):
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(_base(wf)))
    proc = wf.run(tmp_path, "-n", check=False, configfile=path, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def _planned(proc) -> dict[str, int]:
    return {k: int(v) for k, v in re.findall(r"^(\w+)\s+(\d+)$", proc.stdout, re.MULTILINE)}


def test_the_overlay_plans_the_tiny_study(wf, tmp_path):
    """config/test.yaml over config/config.yaml (the Snakefile's merge, `_replace: true`
    honoured) plans the jobs of the tiny study written whole and passed alone."""
    overlay = _planned(wf.run(tmp_path, "-n", timeout=300))  # --configfile: both files
    whole = wf.write_config(tmp_path / "whole.yaml")
    assert _planned(wf.run(tmp_path, "-n", configfile=whole, timeout=300)) == overlay
    # test.yaml's 3 surrogate targets of one species replace config.yaml's 7 targets; its 3
    # sweep parameters config.yaml's 9 (2 chunks of 20 of 34 points)
    assert overlay["surrogate_fit"] == 3 and overlay["solve_material_sweeps"] == 2, overlay


def test_the_overlay_alone_is_refused(wf, tmp_path):
    # one --configfile is a whole study: the overlay alone has nothing beneath its markers
    output = _refused(wf, tmp_path, wf.TEST_CONFIGS[1].read_text())
    assert "studies.material_sweeps.speed._replace: nothing beneath to replace" in output


def test_an_overlay_marker_in_a_config_entry_is_refused(wf, tmp_path):
    entry = "surrogates={targets: {_replace: true, lift: auto}}"
    output = _refused(wf, tmp_path, wf.config_text(), "--config", entry)
    assert (
        "surrogates.targets._replace: 'true' - the overlay marker _replace is read only in a "
        "--configfile after the first"
    ) in output


# -- resource exhaustion and tags (issue 20): refused before anything walks the data -------------


def _timed_refusal(wf, tmp_path, text: str) -> tuple[str, float]:
    import time

    start = time.perf_counter()
    output = _refused(wf, tmp_path, text)
    return output, time.perf_counter() - start


def test_an_alias_bomb_is_refused_before_it_is_expanded(wf, tmp_path):
    """The fault: 387 bytes of nested aliases under studies.operating_grid.species (8 levels x
    9) ran 180 s and reached 5.8 GB before a limit killed it. Now the node graph is counted
    without expanding it; the refusal takes Snakemake's start-up time (its own YAML reader
    shares the aliases, it does not copy them)."""
    text = wf.config_text()
    levels = ["  - &a0 [x, x, x, x, x, x, x, x, x]"] + [
        f"  - &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 9)
    ]
    line = "    species: [anax_parthenope_julius, sympetrum_frequens]"
    grid = text.index("  operating_grid:")
    at = text.index(line, grid)
    text = (
        "anchors:\n"
        + "\n".join(levels)
        + "\n"
        + (text[:at] + "    species: *a8" + text[at + len(line) :])
    )
    output = _refused(wf, tmp_path, text)
    assert "the YAML expands to" in output and "more than the 100000 a config may have" in output


def test_a_yaml_tag_is_refused_by_name(wf, tmp_path):
    """The fault: a tag got Snakemake's "mix whitespace and tab indentation" message. A tag
    Snakemake's reader builds (!!python/tuple, !!binary, ...) reaches the workflow's check and
    is named there; Snakemake refuses the others (!!python/object...) itself, before the
    Snakefile runs, with its own message."""
    text = wf.config_text().replace("  n_modes: 6\n", "  n_modes: !!python/tuple [6]\n", 1)
    assert "!!python/tuple" in text
    line = text[: text.index("!!python/tuple")].count("\n") + 1
    output = _refused(wf, tmp_path, text)
    assert f"line {line}, column 12: YAML tag !!python/tuple is not allowed in a config" in output


@pytest.mark.parametrize(
    ("thickness", "mass"),
    [
        # the faults (issue 20): a cube 100 % invalid with exit 0, then a traceback in
        # surrogate_fit; and 20 of 64 samples invalid, dropped silently by the uncertainty stage
        ({"distribution": "normal", "mean": -1.0, "cov": 0.05}, "puts 1 of its probability"),
        ({"distribution": "normal", "mean": 1.0, "cov": 2.0}, "puts 0.309 of its probability"),
    ],
)
def test_a_distribution_reaching_outside_the_domain_is_refused(wf, tmp_path, thickness, mass):
    config = _base(wf)
    config["studies"]["monte_carlo"]["parameters"]["thickness"] = thickness
    output = _refused(wf, tmp_path, yaml.safe_dump(config))
    # Phi(-0.5) = 0.309 of a normal of mean 1 and cov 2 lies below zero
    assert f"studies.monte_carlo.parameters.thickness: this normal marginal {mass}" in output
    assert "use a lognormal (always > 0) or a truncnorm" in output
