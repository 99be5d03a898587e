"""The ``ipmc`` command refuses a point outside the strip theory's validity domain
(docs/validity.md), through the installed console script: one line naming the bound, the
point's value and the fix, exit status 2, before the UVLM's seconds; the fix it prints is
itself accepted."""

from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

IPMC = str(Path(sys.executable).with_name("ipmc"))
# the issue's point: 139.8 N of lift and 1229 N of thrust from a 0.38 g wing at 1e-9 m/s
ISSUE = ["performance", "--species", "anax_parthenope_julius", "--pitch", "6.5", "--speed"]


def ipmc(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([IPMC, *argv], capture_output=True, text=True, timeout=300, check=False)


def _refused(proc) -> str:
    assert proc.returncode == 2, proc.stderr
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr  # one line, no traceback
    return lines[0]


@pytest.mark.parametrize("method", ["section75", "strip", "uvlm"])
def test_the_issues_point_is_refused_naming_the_bound_its_value_and_the_fix(method):
    start = time.perf_counter()
    line = _refused(ipmc(*ISSUE, "1e-9", "--method", method))
    bound = "0.8" if method == "strip" else "0.5"  # uvlm beside section75 (rigid kinematics)
    assert f"the theory holds for <= {bound}" in line
    assert "hd/U" in line and "--speed 1e-09 m/s" in line
    assert re.search(r"raise --speed to >= [0-9.]+ m/s", line)
    if method == "uvlm":
        # refused on the strip solve, before any UVLM run (tens of seconds on a cold cache);
        # 60 s is the loaded machine's headroom for two strip solves and the interpreter
        assert time.perf_counter() - start < 60


def test_the_printed_speed_is_accepted_and_a_slower_one_refused():
    line = _refused(ipmc(*ISSUE, "0.3"))
    fix = float(re.search(r"raise --speed to >= ([0-9.]+) m/s", line).group(1))
    assert ipmc(*ISSUE, f"{fix:g}").returncode == 0
    # 10 % slower than the printed speed: the scan's 7.5 % steps put its bound above it
    assert ipmc(*ISSUE, f"{0.9 * fix:g}").returncode == 2


def test_a_point_inside_the_domain_still_prints_its_numbers():
    proc = ipmc(*ISSUE, "5.1", "--json")
    assert proc.returncode == 0, proc.stderr
    assert '"lift_n"' in proc.stdout
