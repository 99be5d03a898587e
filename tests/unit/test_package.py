"""The package installs, imports and exposes its console script."""

from __future__ import annotations

import shutil
import subprocess
import sys

import numpy as np
import pytest

import ipmc
from ipmc.physics import checks as _checks
from ipmc.physics import units


def test_version_is_a_string():
    assert isinstance(ipmc.__version__, str) and ipmc.__version__.count(".") == 2


def test_console_script_is_installed():
    exe = shutil.which("ipmc") or str(__import__("pathlib").Path(sys.executable).with_name("ipmc"))
    out = subprocess.run([exe, "--help"], capture_output=True, text=True, check=True)
    assert "usage" in out.stdout.lower()


def test_gram_force_is_the_standard_definition():
    # 1 gf = 9.80665e-3 N exactly (CGPM 1901 standard gravity).
    assert units.newton_to_gram_force(9.80665e-3) == pytest.approx(1.0, rel=1e-15)


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan, np.inf])
def test_check_positive_names_parameter_and_value(bad):
    with pytest.raises(ValueError, match=r"thickness must be finite and > 0, got"):
        _checks.check_positive("thickness", bad)


def test_check_positive_reports_first_bad_entry_of_array():
    with pytest.raises(ValueError, match=r"-2\.0 \(one of 1 bad entries\)"):
        _checks.check_positive("width", np.array([1.0, -2.0, 3.0]))
