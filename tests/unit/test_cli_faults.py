"""Faults of the ``ipmc`` command, reproduced through the installed console script: inputs
outside the ranges the config schema allows (ipmc.study.domains.DOMAINS, one table for both),
the pipeline's caps, NaN in and out, JSON that is not JSON, a closed pipe."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ipmc.study.domains import DOMAINS

IPMC = str(Path(sys.executable).with_name("ipmc"))
PERFORMANCE = ["performance", "--species", "sympetrum_frequens", "--pitch", "6.5", "--speed", "4"]


def ipmc(*argv: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [IPMC, *argv], capture_output=True, text=True, timeout=timeout, check=False
    )


def strict_json(text: str):
    """RFC 8259 JSON: Python's json module also reads NaN and Infinity unless told not to."""

    def refuse(constant):
        raise ValueError(f"{constant} is not JSON")

    return json.loads(text, parse_constant=refuse)


def test_the_console_script_is_installed():
    assert Path(IPMC).is_file()
    assert ipmc("--version").stdout.startswith("ipmc ")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        # was: bare NaN in the JSON and exit status 0
        (["peak", "--species", "aeshna_multicolor", "--voltage", "1e308", "--json"], "(0, 7] V"),
        # was: an 18 m tip deflection on a 67 mm wing
        (["peak", "--species", "sympetrum_frequens", "--voltage", "1000"], "(0, 7] V"),
        (["peak", "--species", "sympetrum_frequens", "--voltage", "-1"], "(0, 7] V"),
        # was: every output NaN
        ([*PERFORMANCE[:-1], "1e308", "--json"], "(0, 100] m s-1"),
        ([*PERFORMANCE[:3], "--pitch", "400", "--speed", "4"], "[-45, 45] degree"),
        ([*PERFORMANCE, "--n-modes", "2"], "an integer in [4, 50]"),
        ([*PERFORMANCE, "--n-strips", "501", "--method", "strip"], "an integer in [1, 500]"),
    ],
)
def test_inputs_outside_the_schema_ranges_are_usage_errors(argv, message):
    proc = ipmc(*argv)
    assert proc.returncode == 2, proc.stderr
    assert proc.stdout == ""  # nothing that looks like a result
    assert f"allowed: {message}" in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize("name", ["voltage", "pitch", "speed", "n_phase", "n_strips", "n_modes"])
def test_the_cli_ranges_are_the_table_the_schema_is_checked_against(name, capsys):
    # tests/unit/test_domains.py holds the schema to DOMAINS; here the options' edges
    from ipmc.cli import main

    domain = DOMAINS[name]
    option = "--" + name.replace("_", "-")
    argv = [*PERFORMANCE, "--method", "strip", "--n-phase", "16"]
    edge = int(domain.upper) if domain.integer else domain.upper
    assert main([*argv, option, str(edge), "--json"]) == 0
    strict_json(capsys.readouterr().out)
    beyond = edge + 1 if domain.integer else domain.upper * (1 + 1e-12)
    with pytest.raises(SystemExit) as info:
        main([*argv, option, str(beyond)])
    assert info.value.code == 2
    assert f"argument {option}: {beyond} is out of range; allowed: {domain.allowed}" in (
        capsys.readouterr().err
    )


def test_the_pipeline_cap_on_phases_holds_on_the_command_line():
    # was: 9.5 GB and 37 s for --n-phase 100000000 (the pipeline caps it at 3600)
    proc = ipmc(*PERFORMANCE, "--n-phase", "100000000", timeout=30)
    assert proc.returncode == 2
    assert "argument --n-phase: 100000000 is out of range; allowed: an integer in [16, 3600]" in (
        proc.stderr
    )
    assert ipmc(*PERFORMANCE, "--n-phase", "3600", "--json").returncode == 0


def test_nan_pitch_is_reported_in_degrees():
    # was: "pitch must be finite, got nan rad" for an input given in degrees
    proc = ipmc(*PERFORMANCE[:3], "--pitch", "nan", "--speed", "4")
    assert proc.returncode == 2
    assert "argument --pitch: nan is not a finite number; allowed: [-45, 45] degree" in proc.stderr
    assert "rad" not in proc.stderr.splitlines()[-1]


NAN_LIFT = """
# test aid: the model returns a NaN lift (what --voltage 1e308 or --speed 1e308 used to give)
import dataclasses
import numpy as np
import ipmc.physics.wing as wing

_performance = wing.performance


def performance(*args, **kwargs):
    result = _performance(*args, **kwargs)
    return dataclasses.replace(result, lift=np.full_like(result.lift, np.nan))


wing.performance = performance
"""


def test_a_non_finite_result_is_an_error_not_output(tmp_path):
    # inside the ranges the model has no known NaN, so a sitecustomize module (imported by
    # the console script's interpreter at start) makes it return one
    (tmp_path / "sitecustomize.py").write_text(NAN_LIFT)
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    for extra in ([], ["--json"]):
        proc = subprocess.run(
            [IPMC, *PERFORMANCE, *extra], capture_output=True, text=True, env=env, timeout=120
        )
        assert proc.returncode == 1, proc.stdout
        assert proc.stdout == ""
        assert "error: non-finite result lift_n = nan, lift_gf = nan" in proc.stderr
        assert "nothing printed" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize(
    "argv",
    [
        ["species", "--json"],
        ["peak", "--species", "validation_beam", "--voltage", "7", "--json"],
        [*PERFORMANCE, "--method", "strip", "--json"],
        [*PERFORMANCE[:3], "--pitch", "15", "--speed", "10", "--json"],  # efficiency: null
        ["reproduce", "--json"],
    ],
)
def test_json_output_is_always_valid_json(argv):
    proc = ipmc(*argv)
    assert proc.returncode == 0, proc.stderr
    strict_json(proc.stdout)


def test_undefined_efficiency_is_null_in_json():
    data = strict_json(ipmc(*PERFORMANCE[:3], "--pitch", "15", "--speed", "10", "--json").stdout)
    assert data["thrust_n"] < 0 and data["efficiency"] is None


def test_a_closed_pipe_ends_quietly():
    # was: `ipmc reproduce --json | head -3` ended in a BrokenPipeError traceback. The reader
    # is gone before the command writes a byte (`head` done early), so every write fails:
    # deterministic, unlike a real `| head`, where the pipe buffer may take the whole output.
    proc = subprocess.Popen(
        [IPMC, "reproduce", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    proc.stdout.close()
    stderr = proc.stderr.read()
    proc.stderr.close()
    assert proc.wait(timeout=120) == 1
    assert "Traceback" not in stderr and "BrokenPipeError" not in stderr, stderr
    assert stderr == ""


def test_emit_refuses_a_non_finite_payload(capsys):
    from ipmc.cli import NonFiniteResult, emit

    with pytest.raises(NonFiniteResult, match=r"a.b\[1\] = inf"):
        emit({"a": {"b": [1.0, float("inf")]}}, ["text"], True)
    emit({"a": None, "b": 1.0}, ["text"], True)  # null is JSON
    assert strict_json(capsys.readouterr().out) == {"a": None, "b": 1.0}


# -- loose ends of issue 20 ----------------------------------------------------------------------


def test_a_digit_separator_is_refused_not_read_as_ten_volts():
    proc = ipmc(*PERFORMANCE, "--voltage", "1_0")
    assert proc.returncode == 2 and proc.stdout == ""
    assert "argument --voltage: '1_0' is not a number; allowed: (0, 7] V" in proc.stderr


@pytest.mark.parametrize(
    "where",
    ["--species", "--pitch", "trailing", "command"],
)
def test_a_100_kB_argument_is_not_echoed_in_full(where):
    huge = "7" * 50_000 + "a" * 50_000
    argv = {
        "--species": ["performance", "--species", huge, "--pitch", "1", "--speed", "1"],
        "--pitch": [*PERFORMANCE[:3], "--pitch", huge, "--speed", "1"],
        "trailing": [*PERFORMANCE, huge],
        "command": [huge],
    }[where]
    proc = ipmc(*argv)
    assert proc.returncode == 2 and proc.stdout == ""
    assert "(100000 characters)" in proc.stderr, proc.stderr[-500:]
    assert len(proc.stderr) < 3000  # the usage lines and one error line


def test_performance_help_names_both_methods():
    out = " ".join(ipmc("performance", "--help").stdout.split())  # argparse wraps lines
    assert "(DeLaurier strip theory)" not in out
    assert "DeLaurier strip theory, or PteraSoftware's UVLM beside it (--method uvlm)" in out
    assert "--force" in out


def test_a_uvlm_run_above_the_cost_cap_is_refused_with_its_estimate_before_any_work():
    from ipmc.study.cost import uvlm_run_seconds

    expected = uvlm_run_seconds(64, 64, 512, 20, True)  # the pipeline's cost model
    argv = [*PERFORMANCE, "--method", "uvlm", "--n-chordwise", "64", "--n-spanwise", "64"]
    argv += ["--steps-per-cycle", "512", "--n-cycles", "20"]
    proc = ipmc(*argv, timeout=60)  # refused before the strip or UVLM run starts
    assert proc.returncode == 2 and proc.stdout == ""
    assert f"this UVLM run is estimated at {expected:.3g} CPU seconds" in proc.stderr
    assert "above the cap of 600 s" in proc.stderr and "or add --force" in proc.stderr


def test_force_applies_to_the_uvlm_only():
    proc = ipmc(*PERFORMANCE, "--force")
    assert proc.returncode == 2 and "--force applies to --method uvlm only" in proc.stderr
