"""The summary's sentences on small synthetic studies with a known answer.

Each scenario of tests.fixtures.synthetic_study is built so that its answer is known: lift
maxima inside the speed sweep at the seed's speeds (INTERIOR), lift still rising at the sweep's
end for every species (EDGE, which is also a tie at the edge), every maximum at 5 m/s (TIE), and
thrust negative at every speed while the pairs lift more than their weight (DRAG). The summary
builder is fed each one and its sentences are checked; tests.fixtures.report_checks checks the
generated HTML against the cube with plain numpy.
"""

from __future__ import annotations

import re

import matplotlib.pyplot as plt
import pytest

from ipmc.report import figures as F
from ipmc.report import sections as S
from ipmc.report.blocks import Section
from ipmc.report.build import build_report
from ipmc.report.reader import load_study
from ipmc.seed import SPECIES_LABELS
from tests.fixtures import report_checks
from tests.fixtures import synthetic_study as synthetic

LABELS = [SPECIES_LABELS[s] for s in synthetic.SPECIES_NAMES]


def _summary(tmp_path_factory, scenario) -> str:
    root = tmp_path_factory.mktemp("scenario") / "results"
    inputs = synthetic.write_study(root, n_sample=16, scenario=scenario, analyses=False)
    study = load_study(inputs, synthetic.SYNTHETIC_CONFIG, root / "report", {})
    sec = Section("summary", "1. Summary")
    S.summary.build(study, sec)
    return " ".join(sec.paragraphs)


@pytest.fixture(scope="module")
def summaries(tmp_path_factory) -> dict[str, str]:
    names = ("INTERIOR", "EDGE", "TIE", "DRAG")
    return {n: _summary(tmp_path_factory, getattr(synthetic, n)) for n in names}


def test_interior_optimum_is_an_optimum_and_ranked(summaries):
    text = summaries["INTERIOR"]
    # the seed's speeds 7.1, 5.1, 4.0 m/s on the 0.5 m/s grid: 7.00, 5.00 and 4.00 m/s
    for label, speed in zip(LABELS, ("7.00", "5.00", "4.00"), strict=True):
        assert f"{label} is largest at {speed} m/s" in text
    assert "still rising" not in text
    assert (
        f"Of the lift maxima inside the sweep, the one of {LABELS[0]} lies at the highest speed "
        f"(7.00 m/s) and that of {LABELS[2]} lies at the lowest (4.00 m/s)." in text
    )


def test_edge_maximum_is_never_an_optimum_and_the_tie_is_no_ranking(summaries):
    text = summaries["EDGE"]
    for label in LABELS:
        assert f"{label} is still rising at the upper end of the sweep" in text
        assert f"{label} is largest at" not in text
    assert "a wider speed sweep would locate them" in text
    assert "No species has a lift maximum inside the speed sweep" in text
    assert "highest speed" not in text and "lowest" not in text


def test_tie_is_reported_as_a_tie(summaries):
    text = summaries["TIE"]
    assert f"{', '.join(LABELS[:2])} and {LABELS[2]} tie at 5.00 m/s (within 1 %)" in text
    assert "highest speed" not in text and "lowest" not in text


def test_negative_thrust_is_drag_beside_lifting_the_weight(summaries):
    text = summaries["DRAG"]
    # every pair lifts more than its weight with thrust < 0: one verdict for the three, said once
    assert (
        f"each of the {', '.join(LABELS[:2])} and {LABELS[2]} pairs lifts more than its weight "
        "but makes drag (thrust < 0): towed, not self-propelled" in text
    )
    assert "self-propelled;" not in text.replace("not self-propelled;", "")
    assert "thrust is negative (drag) at every swept speed for " + ", ".join(LABELS[:2]) in text


def test_positive_thrust_is_said_too(summaries):
    assert "with positive thrust" in summaries["EDGE"]
    assert "thrust is positive at every swept speed" in summaries["EDGE"]


def test_statistics_name_their_operating_point_and_probabilities_their_interval(summaries):
    text = summaries["INTERIOR"]
    # the Monte-Carlo study is sampled at 2, 4, 6, 8 m/s: Aeshna's lift peaks at 7.00 m/s on the
    # grid, and its probability is said at the Monte-Carlo study's own 6.00 m/s
    assert "each at its sampled point nearest the grid's" in text
    assert f"{LABELS[0]} at 1.00 V, pitch 6.50 deg, 6.00 m/s: P(net lift > 0) = 0 (" in text
    assert f"{LABELS[2]} at 1.00 V, pitch 6.50 deg, 4.00 m/s: P(net lift > 0) = 1.00 (" in text
    probabilities = re.findall(r"P\(net lift > 0\) = [^ ]+ \(95 % Wilson interval [^)]+\)", text)
    assert len(probabilities) == len(LABELS)


@pytest.mark.parametrize("scenario", ["INTERIOR", "EDGE", "TIE", "DRAG"])
def test_at_most_ten_sentences_leading_with_the_design_answer(summaries, scenario):
    said = report_checks.sentences([summaries[scenario]])
    assert 1 <= len(said) <= S.summary.MAX_SENTENCES, said
    # no design file in these scenarios: the first sentence says so, the rest are the species'
    assert said[0].startswith("No design search was run")


def test_the_seed_needed_5_volts_for_aeshna_and_the_project_says_what_1_volt_does(summaries):
    drag = summaries["DRAG"]  # every pair lifts more than its weight at 1 V, with drag
    assert f"The seed needed about 5.00 V for {LABELS[0]} to lift itself (its Fig. 15)" in drag
    assert "here its pair lifts itself at 1.00 V (" in drag and "with drag)" in drag
    interior = summaries["INTERIOR"]  # Aeshna's net lift at 1 V is negative there
    assert "here its pair does not lift itself at 1.00 V (" in interior


@pytest.mark.parametrize("scenario", ["INTERIOR", "EDGE", "TIE", "DRAG"])
def test_generated_html_follows_the_rules(tmp_path, monkeypatch, scenario):
    tiny = F.encode(plt.figure(figsize=(0.1, 0.1)))

    def encode(fig):
        plt.close(fig)
        return tiny

    monkeypatch.setattr(F, "encode", encode)
    root = tmp_path / "results"
    inputs = synthetic.write_study(root, n_sample=16, scenario=getattr(synthetic, scenario))
    out = build_report(
        inputs, synthetic.SYNTHETIC_CONFIG, root / "report" / "index.html", strict=True
    )
    report_checks.check_summary(out.read_text(), inputs["operating_grid"])
