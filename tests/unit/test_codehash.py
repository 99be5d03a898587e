"""The code hash's module set (ipmc.study.codehash) holds every module a job can run, also
through the packages that re-export names on first use (PEP 562 ``__getattr__``)."""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import pytest

from ipmc.study.codehash import PACKAGE_ROOT, closure

LAZY_PACKAGES = ("ipmc.analysis.fidelity", "ipmc.analysis.surrogate")
REPO = Path(__file__).resolve().parents[2]


def _packages_with_lazy_exports() -> list[str]:
    found = []
    for init in sorted(PACKAGE_ROOT.rglob("__init__.py")):
        if "_EXPORTS = {" in init.read_text():
            rel = init.parent.relative_to(PACKAGE_ROOT.parent)
            found.append(".".join(rel.parts))
    return found


def test_the_lazy_packages_are_the_known_ones():
    # a new lazy package must be added to LAZY_PACKAGES, and so to the checks below
    assert _packages_with_lazy_exports() == sorted(LAZY_PACKAGES)


@pytest.mark.parametrize("package", LAZY_PACKAGES)
def test_every_lazy_name_is_defined_by_its_module_and_in_the_closure(package):
    pkg = importlib.import_module(package)
    files = set(closure(package))
    assert sorted(pkg.__all__) == sorted(pkg._EXPORTS)
    for name, module in pkg._EXPORTS.items():
        defining = importlib.import_module(f"{package}.{module}")
        assert getattr(pkg, name) is getattr(defining, name), name
        assert Path(defining.__file__).resolve() in files, (name, module)


@pytest.mark.parametrize("package", LAZY_PACKAGES)
def test_an_unknown_name_is_an_attribute_error(package):
    pkg = importlib.import_module(package)
    with pytest.raises(AttributeError, match="no_such_name"):
        pkg.no_such_name  # noqa: B018


def test_what_a_uvlm_job_loads_is_in_its_closure_and_no_gp_machinery():
    """A job of the fidelity stage's UVLM runs imports the stage module: every package module
    it loads at that import is in the closure of its script (so an edit reruns it), and the
    GP's fitting machinery (scikit-learn, scipy.optimize, scipy.stats) is not loaded, which
    is what the lazy exports are for (about 1 s of every such job's start)."""
    script = REPO / "workflow" / "scripts" / "fidelity_uvlm.py"
    code = (
        "import sys, ipmc.stages.fidelity\n"
        "print('\\n'.join(sorted(m.__file__ for n, m in list(sys.modules.items())\n"
        "    if n.split('.')[0] == 'ipmc' and getattr(m, '__file__', None))))\n"
        "print('HEAVY', *[n for n in ('sklearn', 'scipy.optimize', 'scipy.stats')\n"
        "    if n in sys.modules])\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.splitlines()
    loaded = {Path(line).resolve() for line in out[:-1]}
    assert loaded <= set(closure(script)), loaded - set(closure(script))
    assert out[-1] == "HEAVY", out[-1]
