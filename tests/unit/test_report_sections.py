"""The report's sections, built from small synthetic study files (tests.fixtures.synthetic_study).

Also the "one source of truth" check: table cells carry ``data-source``/``data-value``; a sample
of them is re-read here from the files, independently of ipmc.report, and compared with both
the stored value and the displayed text.
"""

from __future__ import annotations

import json
import math
import random
import re
from html import unescape
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from ipmc.report import figures as F
from ipmc.report import reader as R
from ipmc.report import sections as S
from ipmc.report.blocks import Paragraph, Section, Table, fmt
from ipmc.report.build import build_report
from ipmc.report.reader import load_study
from ipmc.report.units import convert
from ipmc.seed import SPECIES
from tests.fixtures import synthetic_study as synthetic

SPECIES_WITH_FILES = synthetic.SPECIES_NAMES

# Independent conversion table (file units -> display units), written out here on purpose
# rather than imported from ipmc.report: 1 gf = 9.80665e-3 N (CGPM 1901).
TO_DISPLAY = {
    ("N", "gf"): 1 / 9.80665e-3,
    ("N", "mN"): 1e3,
    ("m", "mm"): 1e3,
    ("rad", "deg"): 180 / math.pi,
    ("kg", "mg"): 1e6,
    ("m", "µm"): 1e6,
    ("W", "mW"): 1e3,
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


def _build(module, study) -> Section:
    sec = Section(module.__name__.rsplit(".", 1)[-1], "title")
    module.build(study, sec)
    return sec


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
    return float(np.quantile(vals, red["quantile"]))


def _half_last_digit(shown: str) -> float:
    """Half a unit of the last digit of a number written as '12.3', '1234' or '2.50e-05'."""
    mantissa, _, exponent = shown.strip().lower().partition("e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return 0.5 * 10.0 ** (-decimals + (int(exponent) if exponent else 0))


def _displayed(source: dict, value: float) -> float:
    src, dst = source["units"], source["to"]
    return value if src == dst else value * TO_DISPLAY[(src, dst)]


def _check_cells(report_dir: Path, sample) -> None:
    for source_json, value, shown in sample:
        source = json.loads(source_json)
        truth = _truth(report_dir, source)
        assert float(value) == pytest.approx(truth, rel=1e-12, abs=1e-300, nan_ok=True), source
        if shown.strip() in ("n/a", "–"):
            assert not math.isfinite(truth)
            continue
        # the text is the value rounded to its last shown digit
        expected = _displayed(source, truth)
        assert abs(float(shown) - expected) <= _half_last_digit(shown) * (1 + 1e-9), source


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
    sample = random.Random(0).sample(cells, 60) + cells[:30]  # fixed sample + the summary table
    _check_cells(out.parent, sample)


def test_summary_without_uncertainty_files_reads_the_monte_carlo_cube(
    study_files, tmp_path, cheap_png
):
    _, inputs = study_files
    kept = {k: v for k, v in inputs.items() if k != "uncertainty"}
    out = build_report(kept, synthetic.SYNTHETIC_CONFIG, tmp_path / "index.html", strict=True)
    html = out.read_text()
    reduced = [c for c in _parse(html).cells if "reduce" in json.loads(c[0])]
    assert len(reduced) == 3 * len(synthetic.SPECIES_NAMES)  # median, 5 %, 95 %
    _check_cells(out.parent, reduced)
    # a probability is never shown without its interval: the cube alone gives none
    assert "P(net lift &gt; 0) needs the uncertainty stage" in html


def test_summary_table_rows_per_species_and_study(study):
    sec = _build(S.summary, study)
    table = next(b for b in sec.blocks if isinstance(b, Table))
    labels = [F.species_label(s) for s in synthetic.SPECIES_NAMES]
    assert [r[0].text for r in table.rows] == [x for x in labels for _ in range(2)]
    assert [r[1].text for r in table.rows] == ["operating grid", "Monte Carlo"] * len(labels)
    header = table.header
    grid, mc = (dict(zip(header, r, strict=True)) for r in table.rows[2:4])  # Anax
    # the synthetic lift peaks at the seed's 5.1 m/s; the grid point nearest it is 5.0
    assert grid["operating point"].text.endswith("5.00 m/s (speed of largest lift)")
    # the Monte-Carlo study is sampled at 2, 4, 6, 8 m/s: its row is at its own 4.00 m/s
    assert mc["operating point"].text.endswith("4.00 m/s (its sampled speed nearest 5.00 m/s)")
    for grid_row, mc_row in zip(table.rows[::2], table.rows[1::2], strict=True):
        cells = dict(zip(header, mc_row, strict=True))
        p, lo, hi = (cells[k] for k in ("P(net lift > 0)", "lower", "upper"))
        assert 0.0 <= lo.value <= p.value <= hi.value <= 1.0
        assert json.loads(hi.source)["var"] == "net_lift_pair_p_positive_upper"
        # no row mixes operating points: every sourced cell of a row is read from one file
        # at one point (the grid's at one speed index; the Monte-Carlo row's from its study)
        grid_sources = [json.loads(c.source) for c in grid_row if c.source]
        assert {s["file"] for s in grid_sources} == {"../cubes/operating_grid.nc"}
        assert len({s["isel"].get("speed") for s in grid_sources}) == 1
        mc_sources = [json.loads(c.source) for c in mc_row if c.source]
        assert len({s["file"] for s in mc_sources}) == 1
        assert "uncertainty/" in mc_sources[0]["file"]


def test_summary_leads_with_the_design_answer_in_at_most_ten_sentences(study):
    from tests.fixtures import report_checks

    sec = _build(S.summary, study)
    said = report_checks.sentences(sec.paragraphs)
    assert len(said) <= S.summary.MAX_SENTENCES, said
    # the synthetic front: 8 self-propelled designs, all 5 picks towed by the UVLM, the best at
    # the voltage bound and the validity limit, P(success) 0.002 (tests.fixtures.synthetic_design)
    # the synthetic front carries no UVLM-level search: the lead says so, then the screening
    assert said[0].startswith("No UVLM-level design search was run")
    strip = said[1]
    assert strip.startswith("Of 2,097,152 designs screened by the strip model with the wing's")
    assert "motion in air" in strip and "8 designs on the self-propelled front" in strip
    assert "the UVLM rechecked 5 picks of its front and finds drag at every one" in strip
    assert "none is UVLM-verified" in strip
    best = said[2]
    assert best.startswith("The best by strip screening: a pair with 0.816 gf of net lift")
    assert "not an optimum" in best and "at the bound (the upper bound of voltage)" in best
    assert "by the UVLM its net lift is 0.612 gf and its thrust is negative (drag" in best
    assert "not robust: P(success) = 0.00200 (95 % Wilson interval" in best
    # the seed's claims: the synthetic reproduction rows are 3 peak frequencies at 0.70 in vacuo
    # and 0.72 in air (tests.fixtures.synthetic_study.reproduction_rows)
    seed = next(s for s in said if s.startswith("Of the seed's"))
    assert (
        "3 numbers" in seed
        and "0 lie within 10 %" in seed
        and "0 of 3 with the motion in air" in seed
    )


def test_reproduction_section_has_table_and_seed_figures(study, cheap_png):
    sec = _build(S.reproduction, study)
    ids = [f.id for f in sec.figures]
    for fig in ("fig-04", "fig-07", "fig-08", "fig-10", "fig-11", "fig-12", "fig-13", "fig-14"):
        assert fig in ids
    assert "fig-15" in ids
    table = next(b for b in sec.blocks if isinstance(b, Table))
    assert table.header == [
        "quantity", "species", "unit", "seed", "in vacuo", "ratio", "in air", "ratio in air",
        "note",
    ]  # fmt: skip
    assert len(table.rows) == len(synthetic.reproduction_rows())
    # the in-air cells are the file's own (the validation beam has none: a dash)
    in_air = [row[6] for row in table.rows]
    assert in_air[0].text == "–"
    assert [c.value for c in in_air[1:]] == [r["in_air"] for r in synthetic.reproduction_rows()[1:]]


def test_mode_shapes_come_from_the_stage_file_not_the_solver(study, cheap_png, monkeypatch):
    # the report may not compute mode shapes: break the physics and draw Fig. 7 anyway
    import ipmc.physics.modes
    import ipmc.physics.structure

    def boom(*args, **kwargs):
        raise AssertionError("the report called the physics")

    monkeypatch.setattr(ipmc.physics.structure, "natural_frequencies", boom)
    monkeypatch.setattr(ipmc.physics.modes, "cantilever_modes", boom)
    sec = _build(S.reproduction, study)
    fig = next(f for f in sec.figures if f.id == "fig-07")
    assert "mode_shapes.nc" in fig.caption


def test_other_sections_build(study, cheap_png):
    built = {}
    for module in (S.comparison, S.sensitivity, S.surrogate, S.calibration, S.provenance):
        sec = built[module.__name__] = _build(module, study)
        assert sec.note is None, module.__name__
        assert sec.blocks, module.__name__
    assert any(f.id == "fig-methods" for f in built[S.comparison.__name__].figures)
    assert any(f.id.startswith("fig-map-") for f in built[S.sensitivity.__name__].figures)
    assert built[S.calibration.__name__].blocks[0].text.startswith("Not consistent")


def test_sensitivity_tables_columns_are_the_registry(study, cheap_png):
    sec = _build(S.sensitivity, study)
    tables = {b.id: b for b in sec.blocks if isinstance(b, Table)}
    assert set(tables) == {"surrogate-verdict", *(f"sobol-table-{s}" for s in SPECIES_WITH_FILES)}
    for name in SPECIES_WITH_FILES:
        table = tables[f"sobol-table-{name}"]
        assert table.header == [
            *S.sensitivity.LEAD_HEADER,
            *(c.header for c in S.sensitivity.COLUMNS),
        ]
        assert "surrogate mean" in table.header and "interval low" in table.header
        assert F.species_label(name) in table.caption and "4.00 m/s" in table.caption
    assert tables["surrogate-verdict"].header == S.sensitivity.VERDICT_HEADER
    assert sec.paragraphs[0].startswith("A surrogate's Sobol index is shown as a result only")


def test_sensitivity_without_the_surrogate_part_shows_the_solver_only(study, cheap_png):
    from ipmc.report.sensitivity_facts import has_surrogate

    plain = dict(study.datasets)
    for key in study.keyed("sensitivity").values():
        ds = study.datasets[key]
        plain[key] = ds[["S1", "S1_conf", "ST", "ST_conf"]].assign_attrs(ds.attrs)
        assert not has_surrogate(plain[key])
    bare = R.Study(study.config, study.report_dir, plain, study.documents, study.paths)
    sec = _build(S.sensitivity, bare)
    tables = [b for b in sec.blocks if isinstance(b, Table)]
    assert [t.id for t in tables] == [f"sobol-table-{s}" for s in SPECIES_WITH_FILES]
    assert not sec.paragraphs  # no rule to state without a surrogate
    row = tables[0].rows[0]
    assert row[3].source is not None and all(c.text == "–" for c in row[5:])


def test_registry_numbers_titles_and_takes_a_new_section(study):
    def build(study, sec):
        sec.blocks.append(Paragraph("new"))

    specs = (*S.SECTIONS[:1], S.SectionSpec("example", "Example", build), *S.SECTIONS[1:])
    titles = S.numbered_titles(specs)
    assert titles["summary"] == "1. Summary" and titles["example"] == "2. Example"
    assert titles["provenance"] == f"{len(specs)}. Provenance"
    built = S.build_sections(study, specs=(specs[1],), strict=True)
    assert built[0].title == "1. Example" and built[0].paragraphs == ["new"]


def test_disabled_study_is_left_out_with_a_note(study_files, tmp_path, cheap_png):
    _, inputs = study_files
    config = {
        **synthetic.SYNTHETIC_CONFIG,
        "studies": {**synthetic.SYNTHETIC_CONFIG["studies"], "monte_carlo": {"enabled": False}},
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
    assert "no Monte-Carlo study" in html  # the summary keeps the deterministic values
    assert _parse(html).h2 == list(S.SECTION_TITLES.values())


def test_report_builds_with_no_inputs_at_all(tmp_path, cheap_png):
    html = build_report({}, {}, tmp_path / "index.html", strict=True).read_text()
    assert _parse(html).h2 == list(S.SECTION_TITLES.values())
    # every section but provenance and the models' validity (package data, always there)
    assert html.count('class="note"') == len(S.SECTIONS) - 2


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


def test_unknown_input_key_is_refused(tmp_path):
    with pytest.raises(ValueError, match=r"unknown report inputs.*'reproduction_csv'"):
        load_study({"reproduction_csv": tmp_path / "x.csv"}, {}, tmp_path, {})


def test_per_species_files_are_keyed_by_the_species_they_hold(study):
    # the species comes from the file (uncertainty: its species coordinate; sensitivity and
    # maps: the stage's attribute; surrogates: the JSON's meta), not from the file name
    for prefix in ("uncertainty", "sensitivity", "sensitivity_maps"):
        assert list(study.keyed(prefix)) == sorted(synthetic.SPECIES_NAMES), prefix
    names = {k.split("/")[0] for k in study.keyed("surrogates")}
    assert names == set(synthetic.SPECIES_NAMES)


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


def test_species_colours_follow_the_seed_order_and_are_distinct():
    assert list(F.SPECIES_COLOURS) == list(SPECIES)
    assert (
        F.species_colour("anax_parthenope_julius")
        == F.PALETTE[list(SPECIES).index("anax_parthenope_julius")]
    )
    assert F.species_colour("unknown bug") == F.species_colour("unknown bug")
    assert len(set(F.SPECIES_COLOURS.values())) == len(F.SPECIES_COLOURS)
    assert F.species_label("sympetrum_frequens") == "Sympetrum frequens"


def test_unit_conversion():
    assert convert(9.80665e-3, "N", "gf") == pytest.approx(1.0, rel=1e-15)
    assert convert(np.pi, "rad", "deg") == pytest.approx(180.0)
    assert convert(1.0, "m s-1", "m/s") == 1.0
    assert convert(2.0, "mm", "m") == pytest.approx(2e-3)
    assert convert(6.5, "degree", "deg") == 6.5
    with pytest.raises(ValueError, match="no conversion"):
        convert(1.0, "N", "Hz")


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
        (0.99999999, "1.00"),  # the rounding carries into the next decade: three digits
        (9.9996, "10.0"),
    ],
)
def test_fmt(value, expected):
    assert fmt(value) == expected


def test_pitch_selection_in_degrees_as_the_cubes_store_it(study):
    og = study.ds("operating_grid")
    assert og[R.PITCH].attrs["units"] == "degree"
    i = R.index_of(og, R.PITCH, 6.5)
    assert float(og[R.PITCH][i]) == 6.5
    assert R.seed_selection(og, R.LIFT)[R.PITCH] == i


def test_a_name_the_producer_no_longer_writes_fails_loudly():
    with pytest.raises(
        ImportError, match=r"'mean_lift' from ipmc\.study\.cube\.PERFORMANCE_OUTPUTS"
    ):
        R._produced("mean_lift", {"lift": 1}, "ipmc.study.cube.PERFORMANCE_OUTPUTS")


def test_the_energy_budget_figure_and_the_coupling_sentence(study, cheap_png):
    # the figure reads the operating grid's budget variables (strip integration); the sentence
    # the comparison rows' in-vacuo and in-air flapping angles (the synthetic rows have none:
    # no sentence rather than an unchecked one)
    sec = _build(S.reproduction, study)
    fig = next(f for f in sec.figures if f.id == "fig-energy-budget")
    assert "strip integration" in fig.caption and "1.00 V" in fig.caption
    assert not any("flapping angle at 1 V falls" in getattr(b, "text", "") for b in sec.blocks)


# One set of units for a reader: forces in mN (lift also in gf), angles in deg, power in mW.
# The scan below reads the generated HTML as a reader sees it (tags stripped, images left out)
# and looks for a quantity in N, W or rad in any of the forms a table or a sentence could take.
_NUMBER = r"[-+−]?(?:\d[\d,]*\.?\d*|\.\d+)(?:e[-+]?\d+)?"
_FORBIDDEN = ("N", "W", "rad")
_FORBIDDEN_PATTERNS = {
    "a bracketed unit": re.compile(r"\[(?:N|W|rad)\]"),
    "a number with its unit": re.compile(rf"(?<![\w.]){_NUMBER} (?:N|W|rad)(?![\w/²³])"),
    "a unit in parentheses": re.compile(r"\((?:N|W|rad)\)"),
}


def _visible_text(html: str) -> tuple[str, list[str]]:
    """The page's text (no style, no image data) and the text of every table cell."""
    body = re.sub(r"(?s)<style.*?</style>", " ", html)
    cells = [
        unescape(re.sub(r"<[^>]+>", "", c)).strip()
        for c in re.findall(r"(?s)<t[dh][^>]*>(.*?)</t[dh]>", body)
    ]
    return unescape(re.sub(r"<[^>]+>", " ", body)), cells


def test_no_quantity_in_newton_watt_or_radian_anywhere_in_the_report(report):
    _, html = report
    text_, cells = _visible_text(html)
    for what, pattern in _FORBIDDEN_PATTERNS.items():
        found = [text_[max(m.start() - 60, 0) : m.end() + 20] for m in pattern.finditer(text_)]
        assert not found, f"{what} in N/W/rad: {found[:3]}"
    assert not [c for c in cells if c in _FORBIDDEN], "a unit column shows N, W or rad"
    shown = {json.loads(c[0])["to"] for c in _parse(html).cells}
    assert not shown & set(_FORBIDDEN), shown
    # the scan can fail: it finds each form in a sentence written to break the rule
    bad = "thrust 0.00762 N at 7.00 m/s; power [W]; angle (rad); 1.2e-03 W"
    assert all(p.search(bad) for p in _FORBIDDEN_PATTERNS.values())
    assert not any(
        p.search("elastic shape, N strips; 7.00 V; W(f)") for p in _FORBIDDEN_PATTERNS.values()
    )


def test_axis_labels_refuse_newton_watt_and_radian():
    from ipmc.report.figures.common import axis_label

    for unit in ("N", "newton", "W", "rad", "radian"):
        with pytest.raises(ValueError, match="mN, power in mW and angles in deg"):
            axis_label("thrust", unit)
    assert axis_label("thrust", "mN") == "thrust [mN]"


def test_summary_says_when_a_probability_is_over_fewer_samples_than_drawn(study_files):
    # P(net lift > 0) over the valid samples only must say how many were left out
    root, inputs = study_files
    study = load_study(inputs, synthetic.SYNTHETIC_CONFIG, root / "report", {"command": "x"})
    key = next(iter(study.keyed("uncertainty").values()))
    ds = study.datasets[key]
    drawn = int(ds.attrs["n_samples"])
    assert f"over {drawn - 3} of {drawn} samples" not in " ".join(
        b.text for b in _build(S.summary, study).blocks if isinstance(b, Paragraph)
    )  # every draw valid: nothing said
    ds["net_lift_pair_n_valid"] = ds["net_lift_pair_n_valid"] - 3  # 3 invalid draws everywhere
    text = " ".join(b.text for b in _build(S.summary, study).blocks if isinstance(b, Paragraph))
    assert f"(over {drawn - 3} of {drawn} samples: 3 invalid draws left out)" in text


def test_surrogate_section_names_the_invalid_points_left_out_of_a_fit(study):
    # a statistic over fewer samples than drawn says so (the audit's counts)

    def paragraphs():
        sec = _build(S.surrogate, study)
        return " ".join(b.text for b in sec.blocks if isinstance(b, Paragraph))

    assert "Invalid solver points left out" not in paragraphs()  # the synthetic fits: none
    key = next(iter(study.keyed("surrogates").values()))
    audit = study.documents[key][S.surrogate.AUDIT_KEY]
    audit["n_train_invalid"], audit["n_test_invalid"] = 3, 1
    assert "3 training and 1 test points." in paragraphs()
