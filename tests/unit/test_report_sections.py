"""The report's sections, built from small synthetic study files (tests.fixtures.synthetic_study).

Also the "one source of truth" check: table cells carry ``data-source``/``data-value``; a sample
of them is re-read here from the files, independently of ipmc.report, and compared with both
the stored value and the displayed text.
"""

from __future__ import annotations

import json
import math
import random
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from ipmc.report import figures as F
from ipmc.report import sections as S
from ipmc.report.build import build_report, load_study
from tests.fixtures import synthetic_study as synthetic

# Independent conversion table (file units -> display units), written out here on purpose
# rather than imported from ipmc.report.figures: 1 gf = 9.80665e-3 N (CGPM 1901).
TO_DISPLAY = {
    ("N", "gf"): 1 / 9.80665e-3,
    ("N", "mN"): 1e3,
    ("m", "mm"): 1e3,
    ("rad", "deg"): 180 / math.pi,
    ("kg", "mg"): 1e6,
}


@pytest.fixture
def cheap_png(monkeypatch):
    """Skip the PNG rendering (the slow part) in tests that do not look at the figures."""
    import matplotlib.pyplot as plt

    png = F.encode(plt.figure(figsize=(0.1, 0.1)))

    def encode(fig):
        plt.close(fig)
        return png

    monkeypatch.setattr(F, "encode", encode)


@pytest.fixture(scope="module")
def study_files(tmp_path_factory):
    root = tmp_path_factory.mktemp("study") / "results"
    return root, synthetic.write_study(root, n_sample=48)


@pytest.fixture(scope="module")
def report(study_files):
    root, inputs = study_files
    out = build_report(
        inputs,
        synthetic.SYNTHETIC_CONFIG,
        root / "report" / "index.html",
        strict=True,
        figures_dir=root / "report" / "figures",
    )
    return out, out.read_text()


@pytest.fixture(scope="module")
def study(study_files):
    root, inputs = study_files
    return load_study(inputs, synthetic.SYNTHETIC_CONFIG, root / "report", {"command": "x"})


class _Cells(HTMLParser):
    """Collect (data-source, data-value, text) of every sourced table cell, and the h2s."""

    def __init__(self):
        super().__init__()
        self.cells, self.h2, self.imgs = [], [], []
        self._cur, self._h2 = None, None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "td" and "data-source" in a:
            self._cur = [a["data-source"], a["data-value"], ""]
        elif tag == "h2":
            self._h2 = ""
        elif tag == "img":
            self.imgs.append(a)

    def handle_data(self, data):
        if self._cur is not None:
            self._cur[2] += data
        if self._h2 is not None:
            self._h2 += data

    def handle_endtag(self, tag):
        if tag == "td" and self._cur is not None:
            self.cells.append(tuple(self._cur))
            self._cur = None
        elif tag == "h2" and self._h2 is not None:
            self.h2.append(self._h2.strip())
            self._h2 = None


def _parse(html: str) -> _Cells:
    p = _Cells()
    p.feed(html)
    return p


def _truth(report_dir: Path, source: dict) -> float:
    """The value a cell claims, read straight from its file (no ipmc code)."""
    path = report_dir / source["file"]
    if "json" in source:
        obj = json.loads(path.read_text())
        for k in source["json"]:
            obj = obj[k]
        return float(obj)
    with xr.open_dataset(path) as ds:
        vals = np.asarray(ds[source["var"]].isel(source["isel"]).values, dtype=float)
    red = source.get("reduce")
    if red is None:
        return float(vals)
    vals = vals[np.isfinite(vals)]
    if "quantile" in red:
        return float(np.quantile(vals, red["quantile"]))
    return float(np.mean(vals > 0))


def _half_last_digit(shown: str) -> float:
    """Half a unit of the last digit of a number written as '12.3', '1234' or '2.50e-05'."""
    mantissa, _, exponent = shown.strip().lower().partition("e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return 0.5 * 10.0 ** (-decimals + (int(exponent) if exponent else 0))


def _displayed(source: dict, value: float) -> float:
    src, dst = source["units"], source["to"]
    if src == dst or (source.get("reduce") or {}).get("p_positive"):
        return value
    return value * TO_DISPLAY[(src, dst)]


def test_report_has_every_section_heading(report):
    _, html = report
    assert _parse(html).h2 == list(S.SECTION_TITLES.values())


def test_no_section_is_left_out_with_every_input(report):
    _, html = report
    assert "left out" not in html


def test_table_values_come_from_the_files(report):
    out, html = report
    cells = _parse(html).cells
    assert len(cells) > 100
    sample = random.Random(0).sample(cells, 60) + cells[:10]  # fixed sample + the summary table
    _check_cells(out.parent, sample)


def test_summary_without_uncertainty_files_reads_the_monte_carlo_cube(
    study_files, tmp_path, cheap_png
):
    _, inputs = study_files
    kept = {k: v for k, v in inputs.items() if k != "uncertainty"}
    out = build_report(kept, synthetic.SYNTHETIC_CONFIG, tmp_path / "index.html", strict=True)
    cells = _parse(out.read_text()).cells
    reduced = [c for c in cells if "reduce" in json.loads(c[0])]
    assert len(reduced) == 4 * len(synthetic.SPECIES)  # median, 5 %, 95 %, P(> 0)
    _check_cells(out.parent, reduced)


def _check_cells(report_dir: Path, sample) -> None:
    for source_json, value, shown in sample:
        source = json.loads(source_json)
        truth = _truth(report_dir, source)
        assert float(value) == pytest.approx(truth, rel=1e-12, abs=1e-300), source
        if shown.strip() in ("n/a", "–"):
            assert not math.isfinite(truth)
            continue
        # the text is the value rounded to its last shown digit
        expected = _displayed(source, truth)
        assert abs(float(shown) - expected) <= _half_last_digit(shown) * (1 + 1e-9), source


def test_summary_table_rows_per_species(study):
    sec = S.section_summary(study)
    table = next(b for b in sec.blocks if isinstance(b, S.Table))
    assert [r[0].text for r in table.rows] == [F.species_label(s) for s in synthetic.SPECIES]
    # the synthetic lift peaks at the seed's speed; the grid point nearest 5.1 m/s is 5.0
    anax = table.rows[1]
    assert anax[4].value == pytest.approx(5.0)
    # P(net lift > 0) lies in [0, 1] and comes from the uncertainty file
    for row in table.rows:
        assert 0.0 <= row[-1].value <= 1.0
        assert "uncertainty/" in json.loads(row[-1].source)["file"]
    assert "carries the largest payload" in sec.blocks[0].text


def test_reproduction_section_has_table_and_seed_figures(study, cheap_png):
    sec = S.section_reproduction(study)
    ids = [f.id for f in sec.figures]
    for fig in (
        "fig-04",
        "fig-07",
        "fig-08",
        "fig-10",
        "fig-11",
        "fig-12",
        "fig-13",
        "fig-14",
        "fig-15",
    ):
        assert fig in ids
    table = next(b for b in sec.blocks if isinstance(b, S.Table))
    assert table.header == ["quantity", "species", "unit", "seed", "project", "ratio", "note"]
    assert len(table.rows) == len(synthetic.reproduction_rows())


def test_other_sections_build(study, cheap_png):
    built = {}
    for func in (
        S.section_comparison,
        S.section_sensitivity,
        S.section_surrogate,
        S.section_calibration,
        S.section_provenance,
    ):
        sec = built[sec_id] = func(study) if (sec_id := func.__name__) else None
        assert sec.note is None, func.__name__
        assert sec.blocks, func.__name__
    assert any(f.id == "fig-methods" for f in built["section_comparison"].figures)
    assert any(f.id.startswith("fig-map-") for f in built["section_sensitivity"].figures)
    assert built["section_calibration"].blocks[0].text.startswith("Not consistent")


def test_disabled_study_is_left_out_with_a_note(study_files, tmp_path, cheap_png):
    _, inputs = study_files
    config = {
        **synthetic.SYNTHETIC_CONFIG,
        "monte_carlo": {"enabled": False},
        "sensitivity": {"enabled": False},
    }
    kept = {
        k: v
        for k, v in inputs.items()
        if k not in ("monte_carlo", "uncertainty", "sensitivity", "sensitivity_maps")
    }
    html = build_report(kept, config, tmp_path / "index.html", strict=True).read_text()
    assert "left out: study monte_carlo is disabled in the config" in html
    assert "left out: study sensitivity is disabled in the config" in html
    assert "no Monte-Carlo study" in html  # the summary falls back to the deterministic value
    assert _parse(html).h2 == list(S.SECTION_TITLES.values())


def test_report_builds_with_no_inputs_at_all(tmp_path, cheap_png):
    html = build_report({}, {}, tmp_path / "index.html", strict=True).read_text()
    assert _parse(html).h2 == list(S.SECTION_TITLES.values())
    assert html.count('class="note"') == 6  # every section but provenance


def test_missing_file_is_a_note_not_a_crash(study_files, tmp_path, cheap_png):
    _, inputs = study_files
    html = build_report(
        {
            **inputs,
            "calibration_joint": tmp_path / "nope.json",
            "calibration_per_species": tmp_path / "nope2.json",
        },
        {},
        tmp_path / "index.html",
        strict=True,
    ).read_text()
    assert "left out: input calibration was not produced by this run" in html


def test_main_figures_saved_for_snakemake_report(report):
    out, _ = report
    for name in ("fig-08", "fig-13", "fig-15", "fig-mc-net_lift-speed", "fig-pit"):
        png = out.parent / "figures" / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_images_are_modest_and_inline(report):
    out, html = report
    imgs = _parse(html).imgs
    assert len(imgs) >= 20
    for img in imgs:
        assert img["src"].startswith("data:image/png;base64,")
        assert int(img["width"]) <= 1400
    assert out.stat().st_size < 8e6


def test_species_colours_are_defined_once_and_stable():
    assert F.species_colour("Anax parthenope julius") == F.SPECIES_COLOURS["anax_parthenope_julius"]
    assert F.species_colour("SYMPETRUM_FREQUENS") == F.SPECIES_COLOURS["sympetrum_frequens"]
    assert F.species_colour("unknown bug") == F.species_colour("unknown_bug")
    assert len(set(F.SPECIES_COLOURS.values())) == len(F.SPECIES_COLOURS)


def test_unit_conversion():
    assert F.convert(9.80665e-3, "N", "gf") == pytest.approx(1.0, rel=1e-15)
    assert F.convert(np.pi, "rad", "deg") == pytest.approx(180.0)
    assert F.convert(1.0, "m s-1", "m/s") == 1.0
    assert F.convert(2.0, "mm", "m") == pytest.approx(2e-3)
    with pytest.raises(ValueError, match="no conversion"):
        F.convert(1.0, "N", "Hz")


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (0.0594, "0.0594"),
        (1.0, "1.00"),
        (12.345, "12.3"),
        (1234.5, "1234"),
        (2.5e-5, "2.50e-05"),
        (float("nan"), "n/a"),
        (None, "–"),
        (-0.364, "-0.364"),
    ],
)
def test_fmt(value, expected):
    assert S.fmt(value) == expected


def test_name_mapping_picks_the_first_present_name():
    ds = xr.Dataset({"net_lift": ("x", [1.0]), "mean_lift": ("x", [2.0])})
    assert S.pick(ds, "net_lift") == "net_lift"
    assert S.pick(ds, "lift") == "mean_lift"
    assert S.pick(ds, "thrust") is None
    assert S.pick(None, "lift") is None


def test_pitch_selection_honours_coordinate_units(study):
    og = study.ds("operating_grid")
    i = S._index(og, "pitch", 6.5, "deg")
    assert np.rad2deg(float(og["pitch"][i])) == pytest.approx(6.5)
