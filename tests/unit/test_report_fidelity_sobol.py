"""The UVLM-level Sobol table of section "Fidelity" (ipmc.report.sections.fidelity_indices),
built from hand-made Sobol files in the layout of ipmc.stages.fidelity_sobol beside the synthetic
study's sensitivity files (tests.fixtures.synthetic_study).

Independent reference: the construction (the indices, coverages and operating points written
here, the synthetic sensitivity file's S1/ST)."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from ipmc.report.blocks import Paragraph, Section, Table
from ipmc.report.reader import load_study
from ipmc.report.sections import fidelity as section
from ipmc.report.sections import fidelity_indices
from ipmc.seed import DRAGONFLIES
from ipmc.study.formats import fidelity as fidelity_format
from ipmc.study.io import write_netcdf
from tests.fixtures import synthetic_study as synthetic

TARGETS = ("net_lift_pair", "thrust")
# The first lies above the stage's coverage_min (0.75), which marks it "coverage met" in the
# file, and below the audits' range 0.85-0.95: the report says "too narrow" in every table.
COVERAGE = (0.79, 0.93)
TOO_NARROW = "intervals too narrow (below 0.85)"
SAME, OTHER = DRAGONFLIES[0], DRAGONFLIES[1]


def _sobol(species: str, speed: float) -> xr.Dataset:
    n_in = len(synthetic.INPUTS)
    mean = np.linspace(0.05, 0.6, 2 * n_in * 2).reshape(2, n_in, 2)
    dims = ("target", "input", "index")
    data = {
        k: (dims, mean + d, {"units": "1", "long_name": k})
        for k, d in (("mean", 0.0), ("lower", -0.05), ("upper", 0.05), ("point", 0.0))
    }
    per = {
        "audit_coverage_90": np.array(COVERAGE),
        "audit_n_test": np.array([16, 16]),
        "n_clipped": np.array([0, 40]),
        "separated_fraction": np.array([0.0, 0.0]),
        fidelity_format.INTERVAL_STATUS: np.array(
            [fidelity_format.AUDITED, fidelity_format.AUDITED]
        ),
    }
    for k, v in per.items():
        data[k] = (
            ("target",),
            v,
            {"long_name": k, **({} if v.dtype.kind == "U" else {"units": "1"})},
        )
    ds = xr.Dataset(
        data,
        coords={"target": list(TARGETS), "input": list(synthetic.INPUTS), "index": ["S1", "ST"]},
    )
    ds.attrs = {
        "species": species,
        "voltage": 1.0,
        "pitch_deg": 6.5,
        "speed": speed,
        "n_base": 64,
        "conf_level": 0.95,
        "coverage_min": 0.75,
        "Conventions": "CF-1.8",
    }
    return ds


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    root = tmp_path_factory.mktemp("study") / "results"
    inputs = synthetic.write_study(root, n_sample=16)
    paths = []
    for species, speed in ((SAME, 4.0), (OTHER, 5.0)):  # the sensitivity files: 4.0 m/s
        paths.append(root / "fidelity" / f"{species}_sobol.nc")
        write_netcdf(_sobol(species, speed), paths[-1])
    keep = {k: inputs[k] for k in ("fidelity", "monte_carlo", "sensitivity")}
    keep["fidelity_sobol"] = [str(p) for p in paths]
    return load_study(keep, synthetic.SYNTHETIC_CONFIG, root / "report", {"command": "x"})


def _built(study) -> Section:
    sec = Section("fidelity", "Fidelity")
    section.build(study, sec)
    return sec


def test_the_table_holds_uvlm_indices_beside_the_strip_indices_at_the_same_point(study):
    sec = _built(study)
    table = next(b for b in sec.blocks if isinstance(b, Table) and b.id == "fidelity-sobol")
    assert table.header == fidelity_indices.HEADER
    assert len(table.rows) == 2 * len(TARGETS) * len(synthetic.INPUTS)
    col = {h: table.header.index(h) for h in ("UVLM ST", "strip ST", "intervals", "target")}
    sens = study.datasets[f"sensitivity/{SAME}"]
    expected = _sobol(SAME, 4.0)
    for row in table.rows[: len(TARGETS) * len(synthetic.INPUTS)]:  # SAME: its rows first
        target, inp = row[col["target"]].text, row[2].text
        want = float(expected["mean"].sel(target=target, input=inp, index="ST"))
        assert row[col["UVLM ST"]].value == pytest.approx(want)
        strip = float(sens["ST"].sel(target=target, input=inp))
        assert row[col["strip ST"]].value == pytest.approx(strip)
        status = TOO_NARROW if target == "net_lift_pair" else "coverage met"
        assert row[col["intervals"]].text == status
    # OTHER's sensitivity file is at another speed: no strip index beside its UVLM ones
    for row in table.rows[len(TARGETS) * len(synthetic.INPUTS) :]:
        assert row[col["strip ST"]].text == "–" and row[col["UVLM ST"]].value is not None


def test_the_operating_point_and_the_coverage_caveat_are_said(study):
    sec = _built(study)
    text = " ".join(b.text for b in sec.blocks if isinstance(b, Paragraph))
    assert "1.00 V, pitch 6.50 deg, 4.00 m/s" in text
    assert "5.00 m/s" in text and "its indices are not shown beside" in text
    assert fidelity_indices.CAVEAT in text
    assert "covered from 0.79 to 0.93 of the points" in text
    assert "net_lift_pair: 0.79 of 16 points, " + TOO_NARROW in text
    assert "0.85-0.95" in text and "not validated" in text


def test_one_coverage_criterion_in_the_audit_table_and_the_sobol_table(study):
    # the synthetic audits' held-out 90 % coverage is 0.75 (tests.fixtures.synthetic_study):
    # below the audits' 0.85, so the audit table says what the Sobol table says of 0.79
    sec = _built(study)
    audit = next(b for b in sec.blocks if isinstance(b, Table) and b.id == "fidelity-audit")
    cov = audit.header.index("coverage 90 % multi-fidelity")
    flags = audit.header.index("flags")
    for row in audit.rows:
        assert row[cov].value == pytest.approx(0.75)
        assert f"90 % coverage 0.75: {TOO_NARROW}" in row[flags].text
