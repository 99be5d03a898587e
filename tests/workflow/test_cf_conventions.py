"""Every netCDF file of the tiny study passes the CF-1.8 conventions: zero errors of the CF
checker (cfchecker on PyPI, the NCAS CF checker: the independent reference).

Two rules the checker does not test (64-bit integers, a _FillValue on a coordinate: what the
cubes had) are checked beside it with netCDF4.
The checker reads the CF standard-name, area-type and region tables, normally downloaded; here
it gets empty offline tables (tests/workflow/cf_tables/): ipmc's files use no standard_name,
area_type or region, and any they did use would be reported as unknown (an error), so the
empty tables can only make the check stricter. The checker needs the UDUNITS-2 C library
(Debian's libudunits2-0; .ci/run installs it when missing).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

pytestmark = pytest.mark.slow
TABLES = Path(__file__).with_name("cf_tables")
STUDIES = ("frequency_response", "operating_grid", "material_sweeps", "monte_carlo")


def _cf_rules(path: Path) -> list[str]:
    """Two CF-1.8 rules the checker (4.1.0) does not test, read with netCDF4: the data types of
    CF-1.8 sec. 2.2 (no 64-bit integers) and no ``_FillValue`` on a coordinate variable (sec.
    2.5.1: no missing data in coordinates; dimension and auxiliary coordinates)."""
    import netCDF4

    problems = []
    with netCDF4.Dataset(path) as nc:
        coords = {n for n in nc.variables if n in nc.dimensions}
        for var in nc.variables.values():
            if "coordinates" in var.ncattrs():
                coords |= set(str(var.getncattr("coordinates")).split())
        for name, var in nc.variables.items():
            if var.dtype in (np.int64, np.uint64):
                problems.append(f"{name}: (2.2) type {var.dtype} is not a CF-1.8 data type")
            if name in coords and "_FillValue" in var.ncattrs():
                problems.append(f"{name}: (2.5.1) a coordinate variable with a _FillValue")
    return problems


@pytest.fixture(scope="module")
def check():
    """``check(path) -> (errors, warnings)``, each a list of ``"variable: message"``: the CF
    checker's errors, plus :func:`_cf_rules`."""
    try:
        from cfchecker.cfchecks import CFChecker  # loads libudunits2 through cfunits
    except (ImportError, OSError) as exc:
        if os.environ.get("CI"):
            raise
        pytest.skip(f"the CF checker cannot load ({exc}); install libudunits2-0 (.ci/run does)")

    def run(path: Path):
        checker = CFChecker(
            cfStandardNamesXML=str(TABLES / "cf-standard-name-table.xml"),
            cfAreaTypesXML=str(TABLES / "area-type-table.xml"),
            cfRegionNamesXML=str(TABLES / "standardized-region-list.xml"),
            version="1.8",
            silent=True,
        )
        results = checker.checker(str(path))
        found = {"ERROR": [], "WARN": []}
        scopes = [("global", results["global"]), *results["variables"].items()]
        for scope, messages in scopes:
            for category in ("FATAL", "ERROR"):
                found["ERROR"] += [f"{scope}: {m}" for m in messages[category]]
            found["WARN"] += [f"{scope}: {m}" for m in messages["WARN"]]
        return found["ERROR"] + _cf_rules(path), found["WARN"]

    return run


def test_the_checker_finds_what_cubes_used_to_have(check, tmp_path):
    """Control: xarray's default encoding (int64 coordinate, _FillValue on a float
    coordinate, a variable-length string) fails the check, as the four cubes did."""
    path = tmp_path / "old.nc"
    xr.Dataset(
        {"lift": (("sample", "speed"), np.ones((2, 3)), {"units": "N", "long_name": "lift"})},
        coords={
            "sample": ("sample", np.arange(2), {"long_name": "sample", "units": "1"}),
            "speed": ("speed", [1.0, 2.0, 3.0], {"long_name": "speed", "units": "m s-1"}),
            "species": ((), "anax", {"long_name": "species"}),
        },
        attrs={"Conventions": "CF-1.8"},
    ).to_netcdf(path)
    errors, _ = check(path)
    assert any(e.startswith("species: (2.2): Invalid variable type") for e in errors), errors
    assert "sample: (2.2) type int64 is not a CF-1.8 data type" in errors
    assert "speed: (2.5.1) a coordinate variable with a _FillValue" in errors


@pytest.mark.parametrize("name", STUDIES)
def test_every_cube_passes_cf_1_8(check, tiny_study, name):
    errors, warnings = check(tiny_study.cube(name))
    assert errors == []
    # the one warning left: a string-valued coordinate (species, aero_method) is a character
    # array named like its dimension, which the checker may not recognise as a coordinate
    assert all("coordinate variable" in w for w in warnings), warnings


def test_every_other_netcdf_file_of_the_pipeline_passes_cf_1_8(check, tiny_study):
    files = sorted(
        p for p in (tiny_study.workdir / "results").rglob("*.nc") if "cubes" not in p.parts
    )
    kinds = {p.relative_to(tiny_study.workdir / "results").parts[0] for p in files}
    assert kinds == {
        "shards",
        "reproduction",
        "uncertainty",
        "sensitivity",
        "surrogates",
        "design",
        "fidelity",
    }
    report = {}
    for path in files:
        errors, warnings = check(path)
        report[str(path.relative_to(tiny_study.workdir))] = (len(errors), len(warnings), errors)
    print({k: v[:2] for k, v in report.items()})
    assert {k: v[2] for k, v in report.items() if v[2]} == {}
