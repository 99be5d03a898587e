"""Section 4 of the generated HTML: the surrogate's indices are marked where they are not
results, and shown with their posterior intervals where they are.

The synthetic study (tests.fixtures.synthetic_sensitivity) plants one target whose surrogate
fails the Q^2 gate and one index whose posterior interval misses the solver's. The expected
marks are read here from the study's files with xarray through the producer's names
(ipmc.stages.sensitivity_surrogate) and compared with the HTML, parsed with the standard
library's HTMLParser (no ipmc.report code reads the page).
"""

from __future__ import annotations

import json
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from ipmc.report import figures as F
from ipmc.report.build import build_report
from ipmc.study.formats import sensitivity as names
from tests.fixtures import synthetic_sensitivity as planted
from tests.fixtures import synthetic_study as synthetic

SURROGATE_COLUMNS = (
    "surrogate mean",
    "interval low",
    "interval high",
    "variance GP",
    "variance MC",
)


class _Tables(HTMLParser):
    """Every table of the page: ``{id: {"header": [...], "rows": [[cell, ...]]}}``, a cell
    being ``{"text", "classes", "source", "value"}``; and the figure captions by id."""

    def __init__(self):
        super().__init__()
        self.tables, self.captions = {}, {}
        self._table = self._cell = self._figure = self._caption = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "table":
            self._table = self.tables.setdefault(a["id"], {"header": [], "rows": []})
        elif tag == "tr" and self._table is not None:
            self._table["rows"].append([])
        elif tag in ("td", "th") and self._table is not None:
            self._cell = {
                "tag": tag,
                "text": "",
                "classes": (a.get("class") or "").split(),
                "source": json.loads(a["data-source"]) if "data-source" in a else None,
                "value": float(a["data-value"]) if "data-value" in a else None,
            }
        elif tag == "figure":
            self._figure = a["id"]
        elif tag == "figcaption":
            self._caption = ""

    def handle_data(self, data):
        if self._cell is not None:
            self._cell["text"] += data
        if self._caption is not None:
            self._caption += data

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            cell, self._cell = self._cell, None
            if cell["tag"] == "th":
                self._table["header"].append(cell["text"].strip())
            else:
                self._table["rows"][-1].append(cell)
        elif tag == "table":
            self._table["rows"] = [r for r in self._table["rows"] if r]
            self._table = None
        elif tag == "figcaption":
            self.captions[self._figure], self._caption = self._caption.strip(), None


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    import matplotlib.pyplot as plt

    png = F.encode(plt.figure(figsize=(0.1, 0.1)))  # figures are not looked at here
    keep, F.encode = F.encode, lambda fig: (plt.close(fig), png)[1]
    try:
        root = tmp_path_factory.mktemp("sens") / "results"
        inputs = synthetic.write_study(root, n_sample=16)
        report = build_report(
            inputs, synthetic.SYNTHETIC_CONFIG, root / "report" / "index.html", strict=True
        )
    finally:
        F.encode = keep
    parsed = _Tables()
    parsed.feed(report.read_text(encoding="utf-8"))
    return root, parsed


def _file(root: Path, species: str) -> xr.Dataset:
    with xr.open_dataset(root / "sensitivity" / f"{species}.nc") as ds:
        return ds.load()


def _rows(table: dict) -> dict[tuple[str, str, str], dict[str, dict]]:
    """``{(output, input, index): {header: cell}}``."""
    out = {}
    for row in table["rows"]:
        cells = dict(zip(table["header"], row, strict=True))
        out[cells["output"]["text"], cells["input"]["text"], cells["index"]["text"]] = cells
    return out


def _expected_result(ds: xr.Dataset, target: str, inp: str, index: str) -> bool:
    passed = bool(ds[names.GATE_PASSED].sel(target=target))
    return passed and bool(ds[names.AGREE].sel(target=target, input=inp, index=index))


@pytest.mark.parametrize("species", synthetic.SPECIES_NAMES)
def test_not_results_are_greyed_with_a_reason_and_results_are_not(page, species):
    root, parsed = page
    ds = _file(root, species)
    rows = _rows(parsed.tables[f"sobol-table-{species}"])
    assert len(rows) == ds.sizes["target"] * ds.sizes["input"] * 2
    for (target, inp, index), cells in rows.items():
        result = _expected_result(ds, target, inp, index)
        for col in SURROGATE_COLUMNS:
            assert ("muted" in cells[col]["classes"]) == (not result), (target, inp, index, col)
            assert cells[col]["source"] is not None  # greyed numbers still name their file
        why = cells["why not a result"]["text"].strip()
        assert (why == "") == result, (target, inp, index, why)
        # the solver's own numbers are never greyed
        assert "muted" not in cells["solver"]["classes"]


def test_the_gated_out_target_is_marked_with_the_gate_s_reason(page):
    root, parsed = page
    ((species, target),) = planted.GATED_OUT.items()
    ds = _file(root, species)
    assert not bool(ds[names.GATE_PASSED].sel(target=target))  # the plant took
    rows = _rows(parsed.tables[f"sobol-table-{species}"])
    mine = [cells for (t, _, _), cells in rows.items() if t == target]
    assert mine and all("fails the Q² gate" in c["why not a result"]["text"] for c in mine)
    assert all(f"Q² {planted.Q2_FAILING:g} < {planted.Q2_MIN:g}" in c["why not a result"]["text"]
               for c in mine)  # fmt: skip
    verdict = _rows_by_output(parsed.tables["surrogate-verdict"], species)[target]
    assert verdict["gate"]["text"] == "fails"
    assert verdict["shown as results"]["text"] == f"0 of {len(mine)}"
    assert verdict["verdict"]["text"].startswith("not usable: the global surrogate fails")
    # its bars are all hatched grey (the figure shows this species' primary output)
    assert (
        f"0 of {len(mine)} surrogate indices are results" in parsed.captions[f"fig-sobol-{species}"]
    )


def test_the_disagreeing_index_is_marked_with_an_explanation(page):
    root, parsed = page
    ((species, (target, inp, index)),) = planted.DISAGREEING.items()
    ds = _file(root, species)
    code = str(ds[names.AGREEMENT].sel(target=target, input=inp, index=index).values)
    assert bool(ds[names.GATE_PASSED].sel(target=target)) and code not in ("inside", "overlap")
    cells = _rows(parsed.tables[f"sobol-table-{species}"])[target, inp, index]
    assert cells["agreement"]["text"].startswith("disagrees")
    why = cells["why not a result"]["text"]
    assert why.startswith("disagrees: ") and f"{index} of {inp}" in why
    assert "near the stall kink (21 % of the check points" in why  # planted STALLED
    verdict = _rows_by_output(parsed.tables["surrogate-verdict"], species)[target]
    n = ds.sizes["input"] * 2
    assert verdict["gate"]["text"] == "passes"
    assert verdict["shown as results"]["text"] == f"{n - 1} of {n}"
    assert f"but for {index} of {inp}" in verdict["verdict"]["text"]


def _rows_by_output(table: dict, species: str) -> dict[str, dict[str, dict]]:
    label = F.species_label(species)
    out = {}
    for row in table["rows"]:
        cells = dict(zip(table["header"], row, strict=True))
        if cells["species"]["text"] == label:
            out[cells["output"]["text"]] = cells
    return out


def test_a_usable_target_shows_its_posterior_intervals(page):
    root, parsed = page
    species = next(s for s in synthetic.SPECIES_NAMES if s not in planted.GATED_OUT)
    ds = _file(root, species)
    target = next(
        str(t) for t in ds["target"].values
        if bool(ds[names.GATE_PASSED].sel(target=t)) and bool(ds[names.AGREE].sel(target=t).all())
    )  # fmt: skip
    verdict = _rows_by_output(parsed.tables["surrogate-verdict"], species)[target]
    assert verdict["verdict"]["text"].startswith("results: ")
    rows = _rows(parsed.tables[f"sobol-table-{species}"])
    post = names.POSTERIOR_VARIABLES
    for (t, inp, index), cells in rows.items():
        if t != target:
            continue
        at = {"target": t, "input": inp, "index": index}
        for col, key in (("surrogate mean", "mean"), ("interval low", "lower"),
                         ("interval high", "upper")):  # fmt: skip
            cell = cells[col]
            assert "muted" not in cell["classes"]
            assert cell["source"]["var"] == post[key]
            assert cell["value"] == float(ds[post[key]].sel(at))
            assert cell["text"] not in ("–", "n/a")
        mean, low, high = (cells[c]["value"] for c in SURROGATE_COLUMNS[:3])
        assert np.isfinite([low, mean, high]).all() and low <= mean <= high
        assert cells["agreement"]["text"].startswith("agrees")
