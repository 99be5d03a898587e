"""Every netCDF file of the tiny study passes the CF-1.8 conventions: zero errors of the CF
checker (cfchecker on PyPI, the NCAS CF checker: the independent reference).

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


@pytest.fixture(scope="module")
def check():
    """``check(path) -> (errors, warnings)``, each a list of ``"variable: message"``."""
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
        return found["ERROR"], found["WARN"]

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
    assert any(e.startswith("sample:") for e in errors), errors  # int64
    assert any(e.startswith("speed:") for e in errors), errors  # _FillValue on a coordinate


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
    assert kinds == {"shards", "uncertainty", "sensitivity", "surrogates"}
    report = {}
    for path in files:
        errors, warnings = check(path)
        report[str(path.relative_to(tiny_study.workdir))] = (len(errors), len(warnings), errors)
    print({k: v[:2] for k, v in report.items()})
    assert {k: v[2] for k, v in report.items() if v[2]} == {}
