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
from ipmc.seed import DRAGONFLIES
from ipmc.stages.fidelity import TARGETS
from tests.fixtures import synthetic_study as synthetic


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    root = tmp_path_factory.mktemp("study") / "results"
    inputs = synthetic.write_study(root, n_sample=16)
    keep = {k: inputs[k] for k in ("fidelity", "monte_carlo")}
    return load_study(keep, synthetic.SYNTHETIC_CONFIG, root / "report", {"command": "x"})


def _built(study) -> Section:
    sec = Section("fidelity", "Fidelity")
    section.build(study, sec)
    return sec


def _table(sec: Section, table_id: str) -> Table:
    return next(b for b in sec.blocks if isinstance(b, Table) and b.id == table_id)


def test_the_reader_files_each_cube_and_audit_under_its_species(study):
    keyed = study.keyed("fidelity")
    assert {k for k in keyed if "/" not in k} == set(DRAGONFLIES)
    assert {k for k in keyed if "/" in k} == {f"{s}/{t}" for s in DRAGONFLIES for t in TARGETS}


def test_the_section_has_the_parity_figure_the_bias_and_the_audit(study):
    sec = _built(study)
    assert sec.note is None
    assert [b.id for b in sec.blocks if isinstance(b, Figure)] == ["fig-fidelity-parity"]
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
    # the synthetic audits raise no flag
    assert {row[audit.header.index("flags")].text for row in audit.rows} == {"none"}


def test_separated_points_are_counted_and_called_a_bound(study):
    sec = _built(study)
    intro = sec.paragraphs[0]
    n = synthetic.fidelity(DRAGONFLIES[0])[0].sizes["point"]
    n_sep = len(synthetic.FIDELITY_SEPARATED)
    for name in DRAGONFLIES:
        label = F.species_label(name)
        assert f"{label}: {n} points, {n} valid, {n_sep} with separated strip flow" in intro
    assert section.BOUND_NOTE in intro
    audit = _table(sec, "fidelity-audit")
    col = audit.header.index("separated test points: RMSE multi-fidelity / strip")
    assert all(row[col].text.startswith("1 points:") for row in audit.rows)
    assert all("bound only" in row[col].text for row in audit.rows)


def test_the_best_predictor_sentence_ranks_the_rmse(study):
    # construction: the multi-fidelity mean is 0.92 strip exactly, the GP's 2 % off it, the
    # strip alone 8.7 % off: the multi-fidelity surrogate has the smallest RMSE everywhere
    sentence = _built(study).paragraphs[-1]
    assert sentence.startswith("Held-out RMSE, best predictor:")
    assert sentence.count("multi-fidelity has the smallest RMSE") == len(DRAGONFLIES) * len(TARGETS)


def test_a_disabled_stage_leaves_the_section_out(study):
    config = {**synthetic.SYNTHETIC_CONFIG, "fidelity": {"enabled": False}}
    off = load_study({}, config, study.report_dir, {})
    sec = _built(off)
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
