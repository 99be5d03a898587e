"""Every figure of the report is readable at the size the report shows it.

The sections are built from the synthetic study (tests.fixtures.synthetic_study) with
``ipmc.report.figures.encode`` replaced by a recorder: each figure the report draws is drawn
with matplotlib's Agg renderer and measured before it is closed. Checks, on matplotlib's own
bounding boxes of the drawn artists (pixels of the PNG the report would embed):

- no two tick labels of one axis overlap (the parity grid's "0.000000.00250.0050");
- a legend placed on the figure (outside the panels) covers no panel's data area;
- the PNG is at most as wide as the report's text column, so the browser shows it at its
  natural width or less (tests/workflow/test_report_browser.py checks that in chromium);
- the sensitivity maps draw one cell per grid value, centred on a tick labelled with it.

The PIT histogram, the parity grid and the sensitivity maps have their own checks below.
"""

from __future__ import annotations

import itertools

import matplotlib.pyplot as plt
import numpy as np
import pytest

from ipmc.report import figures as F
from ipmc.report import sections as S
from ipmc.report.figures.common import DPI
from ipmc.report.reader import load_study
from tests.fixtures import synthetic_study as synthetic

REPORT_COLUMN_PX = 1120 - 2 * 1.2 * 16
"""The report's text column [px]: ``main`` is at most 1120 px wide with 1.2 rem (16 px) of
padding on each side (ipmc/report/templates/report.html)."""

OVERLAP_PX = 0.5
"""Two bounding boxes overlap when they share more than half a pixel (anti-aliasing margin)."""


def _tick_label_boxes(axis, renderer) -> list:
    """Bounding boxes [px] of the drawn, non-empty major tick labels of ``axis``."""
    lo, hi = sorted(axis.get_view_interval())
    pad = 1e-9 * max(abs(hi - lo), 1e-300)
    boxes = []
    for tick, loc in zip(axis.get_major_ticks(), axis.get_majorticklocs(), strict=False):
        label = tick.label1
        if lo - pad <= loc <= hi + pad and label.get_visible() and label.get_text().strip():
            boxes.append(label.get_window_extent(renderer))
    return boxes


def _overlap(a, b) -> bool:
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return w > OVERLAP_PX and h > OVERLAP_PX


def problems(fig) -> list[str]:
    """What makes ``fig`` hard to read (empty when nothing)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    out = []
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        name = ax.get_title() or ax.get_label() or ax.get_xlabel() or ax.get_ylabel()
        for which, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            boxes = _tick_label_boxes(axis, renderer)
            for a, b in itertools.combinations(boxes, 2):
                if _overlap(a, b):
                    out.append(f"{name!r}: {which} tick labels overlap")
                    break
    panels = [
        ax.get_window_extent(renderer)
        for ax in fig.axes
        if ax.get_visible() and ax.get_label() != "<colorbar>"
    ]
    for legend in fig.legends:
        box = legend.get_window_extent(renderer)
        if any(_overlap(box, p) for p in panels):
            out.append("a figure legend covers a panel")
    width = fig.get_figwidth() * DPI
    if width > REPORT_COLUMN_PX:
        out.append(f"{width:.0f} px wide, wider than the report's {REPORT_COLUMN_PX:.0f} px")
    return out


@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    """``{figure title or first axis label: problems}`` of every figure the report draws."""
    root = tmp_path_factory.mktemp("figures") / "results"
    inputs = synthetic.write_study(root, n_sample=16)
    study = load_study(inputs, synthetic.SYNTHETIC_CONFIG, root / "report", {})
    tiny = F.encode(plt.figure(figsize=(0.1, 0.1)))
    seen, figures = [], []
    original = F.encode

    def record(fig):
        seen.append(problems(fig))
        figures.append(fig)
        return tiny

    F.encode = record
    try:
        S.build_sections(study, strict=True)
    finally:
        F.encode = original
        for fig in figures:
            plt.close(fig)
    return seen


def test_every_figure_is_readable_at_the_reports_size(drawn):
    assert len(drawn) >= 20, "too few figures drawn"
    bad = [p for p in drawn if p]
    assert not bad, bad


def test_the_check_finds_tick_labels_that_run_together():
    # the parity grid's old x axis: 7 ticks of 1e-3-sized numbers on a 2.9 in panel
    fig, axes = F.common.new_figure(ncols=3, width=9.1, height=2.6)
    for ax in axes.flat:
        ax.plot([0.0, 0.0065], [0.0, 0.0065])
        ax.set_xticks(np.linspace(0.0, 0.0065, 14))
    assert any("x tick labels overlap" in p for p in problems(fig))
    plt.close(fig)


def test_the_pit_histogram_has_one_line_per_species_and_panel_and_its_legend_below():
    rng = np.random.default_rng(0)
    pit = {
        f"{s}:{t}": rng.uniform(size=40)
        for s in synthetic.SPECIES_NAMES
        for t in ("lift", "thrust", "power", "net_lift_pair", "frequency", "angle", "tip")
    }
    fig = F.pit_histograms(pit)
    assert fig.get_figwidth() * DPI <= REPORT_COLUMN_PX
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert len(panels) == 7  # one per target
    for ax in panels:
        colours = [p.get_edgecolor() for p in ax.patches]
        assert len(colours) == len(synthetic.SPECIES_NAMES)  # one step histogram per species
        assert len({tuple(np.round(c, 6)) for c in colours}) == len(colours)
        assert ax.get_legend() is None
    assert len(fig.legends) == 1
    assert problems(fig) == []
    plt.close(fig)


def test_the_sensitivity_map_draws_one_cell_per_grid_value():
    volts, speeds = np.array([1.0, 3.0, 5.0, 7.0]), np.array([2.0, 4.0, 6.0])
    fig = F.heatmaps(
        {"loss_factor": np.arange(12.0).reshape(4, 3) / 12},
        speeds,
        volts,
        xlabel=("flight speed", "m/s"),
        ylabel=("voltage", "V"),
        title="t",
        cbar_label="ST [-]",
    )
    ax = fig.axes[0]
    mesh = ax.collections[0]
    assert mesh.get_array().size == 12  # 4 voltages x 3 speeds: one cell each
    assert ax.get_ylim() == pytest.approx((-0.5, 3.5))  # four cells, not 0-8 V
    assert [t.get_text() for t in ax.get_yticklabels()] == ["1", "3", "5", "7"]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["2", "4", "6"]
    plt.close(fig)


def test_the_verified_front_draws_the_runs_with_their_intervals_over_the_screening():
    """The squares are the direct runs, the bars end at the surrogate's bounds, the circles are
    the strip front; with nothing verified, one cross at the closest design instead."""
    verified = {
        "x": np.array([1.0, 2.0]),
        "y": np.array([0.5, 0.8]),
        "x_lower": np.array([0.8, 1.7]),
        "x_upper": np.array([1.3, 2.1]),
        "y_lower": np.array([0.4, 0.5]),
        "y_upper": np.array([0.9, 1.0]),
    }
    screening = (np.array([0.5, 1.5, 2.5]), np.array([0.9, 1.4, 1.9]))
    fig = F.verified_front(screening, verified, None, xlabel=("p", "mW"), ylabel=("l", "gf"))
    ax = fig.axes[0]
    (bars,) = ax.containers
    np.testing.assert_array_equal(bars.lines[0].get_xdata(), verified["x"])
    np.testing.assert_array_equal(bars.lines[0].get_ydata(), verified["y"])
    ends = [seg for coll in bars.lines[2] for seg in coll.get_segments()]
    xs = sorted(tuple(np.round(s[:, 0], 12)) for s in ends if s[0, 1] == s[1, 1])
    ys = sorted(tuple(np.round(s[:, 1], 12)) for s in ends if s[0, 0] == s[1, 0])
    assert xs == sorted(zip(verified["x_lower"], verified["x_upper"], strict=True))
    assert ys == sorted(zip(verified["y_lower"], verified["y_upper"], strict=True))
    circles = [line for line in ax.lines if line.get_marker() == "o"]
    np.testing.assert_array_equal(circles[0].get_xdata(), screening[0])
    plt.close(fig)

    empty = {k: np.array([]) for k in verified}
    fig = F.verified_front(screening, empty, (1.2, -0.3), xlabel=("p", "mW"), ylabel=("l", "gf"))
    crosses = [line for line in fig.axes[0].lines if line.get_marker() == "x"]
    assert len(crosses) == 1 and crosses[0].get_xydata().tolist() == [[1.2, -0.3]]
    assert not fig.axes[0].containers
    plt.close(fig)
