"""The report's section "Fidelity", built from synthetic fidelity cubes and audits
(tests.fixtures.synthetic_study.fidelity), and its bias phrase (ipmc.report.facts).

Independent references: the construction of the synthetic files (rho, the separated points,
the scores) and hand arithmetic of the percentages."""

from __future__ import annotations

import pytest

from ipmc.report import facts
from ipmc.report import figures as F
from ipmc.report.blocks import Figure, Section, Table
from ipmc.report.reader import load_study
from ipmc.report.sections import fidelity as section
from ipmc.report.sections import fidelity_points
from ipmc.seed import DRAGONFLIES
from ipmc.study.formats.fidelity import TARGETS
from tests.fixtures import synthetic_study as synthetic


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    root = tmp_path_factory.mktemp("study") / "results"
    inputs = synthetic.write_study(root, n_sample=16)
    keep = {k: inputs[k] for k in ("fidelity", "fidelity_points", "monte_carlo")}
    return load_study(keep, synthetic.SYNTHETIC_CONFIG, root / "report", {"command": "x"})


def _build(study) -> Section:
    sec = Section("fidelity", "Fidelity")
    section.build(study, sec)
    return sec


@pytest.fixture(scope="module")
def built(study) -> Section:
    """The section built once (its figures take seconds to draw); the tests only read it."""
    return _build(study)


def _table(sec: Section, table_id: str) -> Table:
    return next(b for b in sec.blocks if isinstance(b, Table) and b.id == table_id)


def test_the_reader_files_each_cube_and_audit_under_its_species(study):
    keyed = study.keyed("fidelity")
    assert {k for k in keyed if "/" not in k} == set(DRAGONFLIES)
    assert {k for k in keyed if "/" in k} == {f"{s}/{t}" for s in DRAGONFLIES for t in TARGETS}


def test_the_section_has_the_parity_figure_the_bias_and_the_audit(built):
    sec = built
    assert sec.note is None
    figures = [b.id for b in sec.blocks if isinstance(b, Figure)]
    assert figures == ["fig-fidelity-parity", "fig-fidelity-discrepancy"]
    bias, audit = _table(sec, "fidelity-bias"), _table(sec, "fidelity-audit")
    n = len(DRAGONFLIES) * len(TARGETS)
    assert len(bias.rows) == n and len(audit.rows) == n
    rho = bias.header.index("rho")
    assert {row[rho].value for row in bias.rows} == {synthetic.FIDELITY_RHO}
    # UVLM = 0.92 strip: the strip theory is 1 / 0.92 - 1 = 8.70 % larger in magnitude
    verdict = bias.header.index("strip theory's scale bias")
    phrase = "strip theory larger in magnitude by 8.70 %"
    assert all(row[verdict].text.startswith(phrase) for row in bias.rows)
    # every predictor's RMSE and both coverages are cells read from the audit files
    for label in ("RMSE multi-fidelity", "RMSE strip alone", "RMSE UVLM-only GP"):
        col = audit.header.index(label)
        assert all(row[col].source and row[col].value > 0 for row in audit.rows)
    col = audit.header.index("coverage 90 % multi-fidelity")
    assert {row[col].value for row in audit.rows} == {0.75}
    # the synthetic audit files raise no flag, but 0.75 lies below the 0.85-0.95 that the
    # report calls "coverage met" everywhere (ipmc.report.facts.coverage_verdict)
    flags = {row[audit.header.index("flags")].text for row in audit.rows}
    assert flags == {"90 % coverage 0.75: intervals too narrow (below 0.85)"}


def test_separated_points_are_counted_and_called_a_bound(built):
    sec = built
    intro = sec.paragraphs[0]
    n = synthetic.fidelity(DRAGONFLIES[0])[0].sizes["point"]
    n_sep = len(synthetic.FIDELITY_SEPARATED)
    for name in DRAGONFLIES:
        label = F.species_label(name)
        assert f"{label}: {n} points, {n} valid, {n_sep} with separated strip flow" in intro
    assert section.BOUND_NOTE in intro
    audit = _table(sec, "fidelity-audit")
    col = audit.header.index("separated test points: RMSE multi-fidelity / strip")
    assert all(row[col].text.startswith("1 point:") for row in audit.rows)
    assert all("bound only" in row[col].text for row in audit.rows)


def test_the_best_predictor_sentence_ranks_the_rmse(built):
    # construction: the multi-fidelity mean is 0.92 strip exactly, the GP's 2 % off it, the
    # strip alone 8.7 % off: the multi-fidelity surrogate has the smallest RMSE everywhere
    sentence = next(p for p in built.paragraphs if p.startswith("Held-out RMSE"))
    assert sentence.count("multi-fidelity has the smallest RMSE") == len(DRAGONFLIES) * len(TARGETS)


def test_the_discrepancy_is_drawn_against_speed_and_voltage_for_each_species(study):
    cubes = {k: v for k, v in study.keyed("fidelity").items() if "/" not in k}
    entries = section._discrepancy(study, cubes, 1.0)
    assert set(entries) == {(t, c) for t in section.DISPLAY_UNITS for c in ("speed", "voltage")}
    cube, _ = synthetic.fidelity(DRAGONFLIES[0])
    x, d, attached = entries[("lift", "speed")][DRAGONFLIES[0]]
    # construction: UVLM = 0.92 strip (1 + 1 % noise); lift is shown in mN (x 1e3)
    want = (cube["uvlm_lift"] - cube["strip_lift"]).values * 1e3
    assert x.tolist() == cube["speed"].values.tolist()
    assert d == pytest.approx(want, rel=1e-12)  # a unit conversion only
    assert (~attached).sum() == len(synthetic.FIDELITY_SEPARATED)


def _points_table(sec: Section) -> Table:
    return _table(sec, "fidelity-operating-points")


def test_the_species_operating_points_stand_beside_the_strip_values(built):
    table = _points_table(built)
    n = len(synthetic.FIDELITY_POINT_SPEEDS)
    assert len(table.rows) == len(DRAGONFLIES) * n
    col = {h: table.header.index(h) for h in table.header}
    # construction: UVLM = 0.92 strip at every point
    assert {row[col["lift UVLM / strip"]].value for row in table.rows} == {synthetic.FIDELITY_RHO}
    for row in table.rows:
        strip, uvlm = row[col["lift, strip [gf]"]], row[col["lift, UVLM [gf]"]]
        assert uvlm.value == pytest.approx(synthetic.FIDELITY_RHO * strip.value, rel=1e-12)
        # every number is a cell read from its file, with its operating point in the row
        assert all(c.source for c in row[1:-1]), row
    speeds = [row[col["speed [m/s]"]].value for row in table.rows]
    assert speeds == list(synthetic.FIDELITY_POINT_SPEEDS) * len(DRAGONFLIES)


def test_a_separated_operating_point_is_called_a_bound(built):
    sec = built
    table = _points_table(sec)
    flow = [row[-1].text for row in table.rows]
    sep = {
        (name, i) for name, points in synthetic.FIDELITY_POINTS_SEPARATED.items() for i in points
    }
    n = len(synthetic.FIDELITY_POINT_SPEEDS)
    want = [
        fidelity_points.BOUND if (name, i) in sep else "attached"
        for name in DRAGONFLIES
        for i in range(n)
    ]
    assert flow == want
    summary = next(p for p in sec.paragraphs if p.startswith("UVLM lift over strip"))
    # Aeshna and Anax attached at both speeds: ratio 0.920 at both; Sympetrum only at 5 m/s
    assert "Aeshna multicolor 0.920 (1.00 V, pitch 6.50 deg, 3.00 m/s and 1.00 V" in summary
    assert "Sympetrum frequens 0.920 (1.00 V, pitch 6.50 deg, 5.00 m/s)" in summary
    assert "separates at Sympetrum frequens at 1.00 V, pitch 6.50 deg, 3.00 m/s" in summary
    assert "attached-flow bound" in summary


def test_a_disabled_stage_leaves_the_section_out(study):
    config = {**synthetic.SYNTHETIC_CONFIG, "fidelity": {"enabled": False}}
    off = load_study({}, config, study.report_dir, {})
    sec = _build(off)
    assert sec.note == "left out: study fidelity is disabled in the config" and not sec.blocks


@pytest.mark.parametrize(
    ("rho", "se", "expected"),
    [
        (0.92, 0.004, "strip theory larger in magnitude by 8.70 % (rho = 0.920 ± 0.0040)"),
        (1.1, 0.01, "strip theory smaller in magnitude by 9.09 % (rho = 1.10 ± 0.010)"),
        (1.006, 0.004, "no scale bias of the strip theory measurable (rho = 1.01 ± 0.0040, "),
        (None, 0.01, "no scale of the strip theory against the UVLM available"),
    ],
)
def test_scale_bias_phrase(rho, se, expected):
    # 1 / 0.92 - 1 = 0.08696; 1 - 1 / 1.1 = 0.09091; |1.006 - 1| = 0.006 <= 2 x 0.004
    got = facts.scale_bias_phrase(rho, se, model="strip theory", reference="UVLM")
    assert got.startswith(expected)
