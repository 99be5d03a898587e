"""The HTML report opened in a real headless browser (Debian's chromium via playwright).

Two reports are checked: the synthetic one (tests.fixtures.synthetic_study, seconds) and the
report of the tiny study (``config/test.yaml``: the session's run of the workflow in a temporary
folder, whose rule ``all`` builds the report).
For each: no console error, every image decoded (naturalWidth > 0) and shown at its natural
width or less (never stretched), the summary table whole at a 1400 px window (its last column
not clipped), all the section headings, no request to any network address (only ``file:`` and
``data:``), and a full-page screenshot saved next to the report
(``results/report/screenshot.png`` of that run).

Chromium is Debian's ``/usr/bin/chromium`` (``apt-get install chromium``; ``.ci/run`` installs
it when missing); playwright never downloads a browser here. Without chromium the tests skip
with a message, except in CI (``CI`` set), where they fail.
"""

from __future__ import annotations

import json
import math
import os
import re
import time
from html import unescape
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from ipmc.report import sections as S
from ipmc.report.build import build_report
from tests.fixtures import report_checks
from tests.fixtures import synthetic_study as synthetic

CHROMIUM = Path(os.environ.get("IPMC_CHROMIUM", "/usr/bin/chromium"))
LAUNCH_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
LOCAL_SCHEMES = ("file:", "data:", "about:")
VIEWPORT = {"width": 1400, "height": 900}
"""The window the report is checked in: a laptop screen [px]."""

_SUMMARY_TABLE_JS = """() => {
  const t = document.querySelector('#summary-table');
  if (!t) return null;
  const box = t.parentElement.getBoundingClientRect();
  const last = t.querySelector('thead th:last-child').getBoundingClientRect();
  return {scroll: t.parentElement.scrollWidth, client: t.parentElement.clientWidth,
          lastRight: last.right, boxRight: box.right};
}"""


def _require_chromium():
    if CHROMIUM.exists():
        return
    msg = f"{CHROMIUM} not found: install Debian's chromium (apt-get install -y chromium)"
    if os.environ.get("CI"):
        pytest.fail(msg + " -- required in CI")
    pytest.skip(msg)


def open_in_browser(report: Path, screenshot: Path) -> dict:
    """Load ``report`` in headless chromium; return what the page did."""
    from playwright.sync_api import sync_playwright

    seen = {"requests": [], "blocked": [], "console": [], "pageerrors": []}
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=LAUNCH_ARGS)
        try:
            context = browser.new_context(viewport=VIEWPORT)

            def route(r):
                url = r.request.url
                seen["requests"].append(url)
                if url.startswith(LOCAL_SCHEMES):
                    r.continue_()
                else:
                    seen["blocked"].append(url)
                    r.abort()

            context.route("**/*", route)
            page = context.new_page()
            page.on("request", lambda req: seen["requests"].append(req.url))
            page.on("console", lambda m: m.type == "error" and seen["console"].append(m.text))
            page.on("pageerror", lambda e: seen["pageerrors"].append(str(e)))
            page.goto(report.resolve().as_uri(), wait_until="load")
            page.wait_for_load_state("networkidle")
            seen["images"] = page.eval_on_selector_all(
                "img",
                "els => els.map(e => [e.complete, e.naturalWidth, e.alt.slice(0, 60), e.width])",
            )
            seen["summary_table"] = page.evaluate(_SUMMARY_TABLE_JS)
            seen["headings"] = [h.strip() for h in page.locator("h2").all_inner_texts()]
            page.screenshot(path=str(screenshot), full_page=True)
        finally:
            browser.close()
    return seen


def _assert_report_ok(report: Path) -> dict:
    start = time.perf_counter()
    shot = report.parent / "screenshot.png"
    seen = open_in_browser(report, shot)
    seen["seconds"] = time.perf_counter() - start
    network = [u for u in seen["requests"] if not u.startswith(LOCAL_SCHEMES)]
    assert network == [] and seen["blocked"] == [], f"network requests: {network[:5]}"
    assert seen["console"] == [], seen["console"][:5]
    assert seen["pageerrors"] == [], seen["pageerrors"][:5]
    assert seen["images"], "no image in the report"
    undecoded = [img for img in seen["images"] if not (img[0] and img[1] > 0)]
    assert undecoded == [], f"images not decoded: {undecoded[:5]}"
    # every figure at its natural width or less (img.width: its content box, without the border;
    # 0.5 px: the layout's sub-pixel rounding)
    stretched = [img[2] for img in seen["images"] if img[3] > img[1] + 0.5]
    assert stretched == [], f"images shown wider than drawn: {stretched[:5]}"
    table = seen["summary_table"]
    assert table is not None, "no summary table"
    assert table["scroll"] <= table["client"], f"the summary table scrolls: {table}"
    assert table["lastRight"] <= table["boxRight"] + 0.5, f"its last column is clipped: {table}"
    assert seen["headings"] == list(S.SECTION_TITLES.values())
    assert shot.stat().st_size > 10_000
    return seen


def test_synthetic_report_in_browser(tmp_path):
    _require_chromium()
    root = tmp_path / "results"
    inputs = synthetic.write_study(root, n_sample=16)
    report = build_report(
        inputs, synthetic.SYNTHETIC_CONFIG, root / "report" / "index.html", strict=True
    )
    _assert_report_ok(report)


# --------------------------------------------------------------------------------------------
# the tiny study end to end
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="session")
def tiny_study_report(request) -> Path:
    """``results/report/index.html`` of the tiny study (the session's ``tiny_study`` run of
    tests/workflow/conftest.py: config/test.yaml with -j2 in a temporary folder).

    ``IPMC_TINY_STUDY_DIR`` may name the folder of a finished tiny-study run to reuse.
    """
    reuse = os.environ.get("IPMC_TINY_STUDY_DIR")
    if reuse:
        return Path(reuse) / "results" / "report" / "index.html"
    run = request.getfixturevalue("tiny_study")
    report = run.workdir / "results" / "report" / "index.html"
    assert report.exists(), "the tiny study wrote no results/report/index.html (rule all?)"
    return report


@pytest.mark.slow
def test_tiny_study_report_in_browser(tiny_study_report):
    _require_chromium()
    html = tiny_study_report.read_text(encoding="utf-8")
    # self-contained (the full parser check is tests/unit/test_report_selfcontained.py)
    assert not re.search(r"(?i)(?:src|href)\s*=\s*['\"]?\s*(?:https?:|//|file:)", html)
    assert "<script" not in html
    seen = _assert_report_ok(tiny_study_report)
    print(f"report opened and checked in {seen['seconds']:.1f} s")  # timed by no assertion


# One source of truth, on the real files: every sourced cell of the tiny study's report is
# re-read from its file (independently of ipmc.report) and compared with its stored value and
# its displayed text. Display units are converted here with constants written out on purpose.
_TO_DISPLAY = {
    ("N", "gf"): 1 / 9.80665e-3,  # 1 gf = 9.80665e-3 N (CGPM 1901)
    ("N", "mN"): 1e3,
    ("m", "mm"): 1e3,
    ("rad", "deg"): 180 / math.pi,
    ("kg", "mg"): 1e6,
    ("m", "µm"): 1e6,
    ("W", "mW"): 1e3,
}


def _sourced_cells(html: str) -> list[tuple[dict, float, str]]:
    cells = re.findall(
        r'<td class="num(?: muted)?" data-source="([^"]*)" data-value="([^"]*)"[^>]*>([^<]*)<', html
    )
    return [(json.loads(unescape(s)), float(v), unescape(t)) for s, v, t in cells]


def _file_value(report_dir: Path, source: dict) -> float:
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
    return float(np.quantile(vals, red["quantile"]) if "quantile" in red else np.mean(vals > 0))


def test_tiny_study_report_numbers_come_from_the_files(tiny_study_report):
    html = tiny_study_report.read_text(encoding="utf-8")
    cells = _sourced_cells(html)
    assert len(cells) >= 10, "too few sourced table cells"
    for source, value, shown in cells:
        truth = _file_value(tiny_study_report.parent, source)
        assert value == pytest.approx(truth, rel=1e-12, nan_ok=True), source
        if not math.isfinite(truth):
            assert shown in ("n/a", "∞", "−∞"), source
            continue
        scale = 1.0
        if source["units"] != source["to"] and "p_positive" not in (source.get("reduce") or {}):
            scale = _TO_DISPLAY[(source["units"], source["to"])]
        mantissa, _, exponent = shown.lower().partition("e")
        decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
        half = 0.5 * 10.0 ** (-decimals + (int(exponent) if exponent else 0))
        assert abs(float(shown) - truth * scale) <= half * (1 + 1e-9), source


@pytest.mark.slow
def test_tiny_study_summary_states_no_edge_optimum_no_contradiction_and_the_thrust_sign(
    tiny_study_report,
):
    # the rules of tests/fixtures/report_checks.py, checked against the tiny study's own cube
    html = tiny_study_report.read_text(encoding="utf-8")
    cube = tiny_study_report.parents[1] / "cubes" / "operating_grid.nc"
    said = report_checks.check_summary(html, cube)
    print("\n".join(said))
