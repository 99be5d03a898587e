"""ipmc.report.facts: the rules behind every conclusion of the report.

The references are sweeps whose extremum, ties and sign changes are known by construction
(parabolas with a stated vertex, monotone powers, constant lines), not outputs of the code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ipmc.report import facts

X = np.linspace(1.0, 10.0, 10)  # 1, 2, ..., 10


@pytest.mark.parametrize(
    ("y", "kind", "position", "x_at"),
    [
        (-((X - 4.0) ** 2), "maximum", "interior", 4.0),  # vertex at 4, inside 1..10
        (X**2, "maximum", "upper end", 10.0),  # grows like U^2 to the end
        (-X, "maximum", "lower end", 1.0),
        ((X - 7.0) ** 2, "minimum", "interior", 7.0),
        (-(X**2), "minimum", "upper end", 10.0),
        (X**3, "minimum", "lower end", 1.0),
        (np.full(10, 2.5), "maximum", "flat", 1.0),
    ],
)
def test_extremum_position(y, kind, position, x_at):
    e = facts.extremum(X, y, kind)
    assert (e.position, e.x) == (position, x_at)
    assert e.is_optimum == (position == "interior")
    assert e.x_range == (1.0, 10.0)
    assert X[e.index] == x_at


def test_extremum_ignores_non_finite_points_and_unsorted_x():
    # the finite sweep is 2..6 (the points at 1 and 7-10 failed); the maximum at 6 is its end
    y = X.copy()
    y[[0, 6, 7, 8, 9]] = np.nan
    order = np.array([5, 1, 9, 3, 0, 2, 8, 4, 7, 6])
    e = facts.extremum(X[order], y[order])
    assert (e.position, e.x, e.x_range) == ("upper end", 6.0, (2.0, 6.0))
    assert X[order][e.index] == 6.0
    assert facts.extremum(X, np.full(10, np.nan)) is None
    assert facts.extremum([3.0], [1.0]).position == "only point"


def test_extremum_bad_input():
    with pytest.raises(ValueError, match="kind"):
        facts.extremum(X, X, "peak")
    with pytest.raises(ValueError, match="1-D of one length"):
        facts.extremum(X, X[:3])


def test_extremum_phrases_never_call_an_edge_an_optimum():
    at, value = "10.0 m/s", "2.29 gf"
    up = facts.extremum_phrase(facts.extremum(X, X**2), value=value, at=at)
    assert up == "is still rising at the upper end of the sweep, 2.29 gf at 10.0 m/s"
    low = facts.extremum_phrase(facts.extremum(X, -X), value=value, at=at)
    assert low == "is still falling at the lower end of the sweep, 2.29 gf at 10.0 m/s"
    min_up = facts.extremum_phrase(facts.extremum(X, -X, "minimum"), value=value, at=at)
    assert min_up.startswith("is still falling at the upper end")
    min_low = facts.extremum_phrase(facts.extremum(X, X, "minimum"), value=value, at=at)
    assert min_low.startswith("is still rising at the lower end")
    inside = facts.extremum_phrase(facts.extremum(X, -((X - 4) ** 2)), value=value, at=at)
    assert inside == "is largest at 10.0 m/s, 2.29 gf"
    for phrase in (up, low, min_up, min_low):
        assert "largest" not in phrase and "optimum" not in phrase and "best" not in phrase


def test_ties_use_the_relative_tolerance():
    assert facts.TIE_RTOL == 1 / 100 and facts.TIE_PERCENT == 1
    assert facts.ties(10.0, 10.09) and not facts.ties(10.0, 10.2)
    assert facts.ties(-3.0, -3.0) and facts.ties(0.0, 0.0)
    assert not facts.ties(0.0, 1e-12)  # relative: zero ties only with zero
    assert not facts.ties(1.0, -1.0)


def test_rank_keeps_ties_together():
    r = facts.rank({"a": 10.0, "b": 10.0, "c": 10.0})
    assert r.all_tie and set(r.leaders) == {"a", "b", "c"}
    r = facts.rank({"a": 5.0, "b": 7.0, "c": 7.04, "d": 1.0})
    assert r.order[-1] == "d" and set(r.leaders) == {"b", "c"} and r.trailers == ("d",)
    r = facts.rank({"a": 5.0, "b": 7.0}, largest=False)
    assert r.leaders == ("a",) and r.trailers == ("b",)
    assert facts.rank({"a": math.nan, "b": None}) is None
    assert facts.rank({"a": math.nan, "b": 2.0}).order == ("b",)


def test_join():
    assert facts.join([]) == "" and facts.join(["a"]) == "a"
    assert facts.join(["a", "b"]) == "a and b"
    assert facts.join(["a", "b", "c"]) == "a, b and c"


def test_sign_runs_and_phrases():
    negative = facts.sign_runs(X, -X)
    assert negative.all_negative and not negative.positive
    assert facts.sign_phrase(negative) == "thrust is negative (drag) at every swept speed"
    positive = facts.sign_runs(X, X)
    assert positive.all_positive
    assert facts.sign_phrase(positive) == "thrust is positive at every swept speed"
    # positive at 1-2 m/s and at 9-10 m/s only (a parabola with roots at 2.5 and 8.5)
    mixed = facts.sign_runs(X, (X - 2.5) * (X - 8.5))
    assert mixed.positive == ((1.0, 2.0), (9.0, 10.0))
    assert mixed.n_positive == 4 and mixed.n_negative == 6
    assert facts.sign_phrase(mixed) == (
        "thrust is positive only at 1.00–2.00 m/s and 9.00–10.0 m/s and negative (drag) at the "
        "other swept speeds"
    )
    single = facts.sign_runs(X, np.where(X == 1.0, 1.0, -1.0))
    assert "positive only at 1.00 m/s and" in facts.sign_phrase(single)


def test_probability_always_carries_its_interval():
    text = facts.probability_phrase(
        "net lift > 0", 1.0, 0.99906302, 1.0, conf_level=0.95, method="wilson"
    )
    assert text == "P(net lift > 0) = 1.00 (95 % Wilson interval 0.999–1.00)"
    cp = facts.probability_phrase("x > 0", 0.5, 0.4, 0.6, conf_level=0.9, method="clopper_pearson")
    assert "90 % Clopper-Pearson interval 0.400–0.600" in cp
    missing = facts.probability_phrase("x > 0", 0.5, None, 0.6, conf_level=0.95)
    assert missing == "P(x > 0) is not available (no interval)"


def test_point_label_and_taken_at():
    label = facts.point_label(method="section75", voltage=1.0, pitch=6.5, speed=10.0)
    assert label == "section75, 1.00 V, pitch 6.50 deg, 10.0 m/s"
    assert facts.point_label(voltage=5.0) == "5.00 V"
    assert facts.taken_at("speed", 10.0, 8.0, "m/s") == ", the sampled speed nearest 10.0 m/s"
    assert facts.taken_at("speed", 8.0, 8.0, "m/s") == ""


def test_plural_agrees_with_the_count():
    assert facts.plural(1, "cycle") == "1 cycle"
    assert facts.plural(2, "cycle") == "2 cycles"
    assert facts.plural(0, "point") == "0 points"
    assert facts.plural(1200, "design") == "1,200 designs"
    assert (
        facts.plural(1, "axis", "axes") == "1 axis" and facts.plural(3, "axis", "axes") == "3 axes"
    )


def test_the_largest_probability_is_never_at_most_zero():
    said = facts.largest_probability_phrase("success", [0.0, 0.0, np.nan], "the front")
    assert "at most" not in said and "is 0 at every design of the front" in said
    said = facts.largest_probability_phrase("success", [0.0, 0.002], "the front")
    assert said == "P(success) is at most 0.00200 over the front"
    assert "not available" in facts.largest_probability_phrase("success", [np.nan], "the front")


@pytest.mark.parametrize(
    ("coverage", "n_test", "verdict"),
    [
        (0.75, 4, "intervals too narrow (below 0.85)"),  # the audit's and the Sobol table's
        (0.79, 19, "intervals too narrow (below 0.85)"),  # cases that used to disagree
        (0.85, 20, "coverage met"),  # the range's ends are inside it
        (0.95, 20, "coverage met"),
        (0.96, 25, "intervals too wide (above 0.95)"),
        (0.9, 0, "not scored"),
        (float("nan"), 10, "not scored"),
        (None, None, "not scored"),
    ],
)
def test_one_coverage_criterion(coverage, n_test, verdict):
    assert facts.coverage_verdict(coverage, n_test) == verdict


def test_design_answer_says_when_nothing_flies_and_names_the_closest():
    from ipmc.report.facts import design_answer_phrase

    out = design_answer_phrase(
        ran=True,
        n_runs=72,
        limit_deg=20.0,
        verified=[],
        closest={"thrust": -0.0412, "net_lift": 0.5, "power": 3.0},
        binding="thrust >= 0",
        where="30 mm x 5 mm",
    )
    assert out.startswith("No design verified by direct UVLM runs flies on its own thrust")
    assert "20.0 deg flapping-angle limit" in out and "72 UVLM runs" in out
    assert "thrust is negative (drag, -0.0412 mN): towed" in out
    assert "the binding constraint is thrust >= 0" in out


def test_design_answer_never_counts_a_design_with_negative_verified_thrust():
    from ipmc.report.facts import design_answer_phrase

    towed = {"thrust": -1e-6, "net_lift": 2.0, "power": 1.0}
    out = design_answer_phrase(
        ran=True, n_runs=10, limit_deg=20.0, verified=[towed], closest=None, binding=""
    )
    assert out.startswith("No design verified")
    flies = {"thrust": 0.01, "net_lift": 1.5, "power": 2.0}
    out = design_answer_phrase(
        ran=True, n_runs=10, limit_deg=20.0, verified=[towed, flies], closest=None, binding=""
    )
    assert out.startswith("1 design verified by direct UVLM runs flies on its own thrust")
    assert "lifts 1.50 gf (pair) for 2.00 mW with a thrust of 0.0100 mN" in out
    out = design_answer_phrase(
        ran=False, n_runs=0, limit_deg=20.0, verified=[], closest=None, binding=""
    )
    assert "No UVLM-level design search was run" in out
