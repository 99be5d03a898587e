"""The HTML report opened in a real headless browser (Debian's chromium via playwright).

Two reports are checked: the synthetic one (ipmc.report.synthetic, seconds) and the report of
the tiny study (``config/test.yaml``, run by Snakemake in a temporary copy of the workflow).
For each: no console error, every image decoded (naturalWidth > 0), all seven section
headings, no request to any network address (only ``file:`` and ``data:``), and a full-page
screenshot saved next to the report (``results/report/screenshot.png`` of that run).

Chromium is Debian's ``/usr/bin/chromium`` (``apt-get install chromium``; ``.ci/run`` installs
it when missing); playwright never downloads a browser here. Without chromium the tests skip
with a message, except in CI (``CI`` set), where they fail.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ipmc.report import sections as S
from ipmc.report import synthetic
from ipmc.report.build import build_report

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
            context = browser.new_context(viewport={"width": 1200, "height": 900})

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
                "img", "els => els.map(e => [e.complete, e.naturalWidth, e.id || e.alt])"
            )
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
    assert seen["headings"] == list(S.SECTION_TITLES.values())
    assert shot.stat().st_size > 10_000
    return seen


def test_synthetic_report_in_browser(tmp_path):
    _require_chromium()
    root = tmp_path / "results"
    inputs = synthetic.write_study(root, n_sample=16)
    report = build_report(inputs, synthetic.SYNTHETIC_CONFIG, root / "report" / "index.html",
                          strict=True)  # fmt: skip
    _assert_report_ok(report)


# --------------------------------------------------------------------------------------------
# the tiny study end to end
# --------------------------------------------------------------------------------------------


def _has_report_rule(repo: Path) -> bool:
    rules = repo / "workflow" / "rules" / "report.smk"
    snakefile = repo / "Snakefile"
    return (rules.exists() and snakefile.exists()
            and "report.smk" in snakefile.read_text())  # fmt: skip


@pytest.fixture(scope="session")
def tiny_study_report(repo_root, tmp_path_factory) -> Path:
    """``results/report/index.html`` of the tiny study, run in a temporary copy.

    ``IPMC_TINY_STUDY_DIR`` may name the folder of a finished tiny-study run to reuse.
    """
    reuse = os.environ.get("IPMC_TINY_STUDY_DIR")
    if reuse:
        return Path(reuse) / "results" / "report" / "index.html"
    if not _has_report_rule(repo_root):
        if os.environ.get("CI"):
            pytest.fail("the Snakefile does not include workflow/rules/report.smk")
        pytest.skip("the pipeline's report rule is not wired into the Snakefile yet")
    work = tmp_path_factory.mktemp("tiny_study")
    shutil.copy2(repo_root / "Snakefile", work / "Snakefile")
    for d in ("config", "workflow"):
        shutil.copytree(repo_root / d, work / d)
    cmd = [sys.executable, "-m", "snakemake", "-j2", "--configfile", "config/test.yaml",
           "--directory", str(work), "-s", str(work / "Snakefile"), "results/report/index.html"]  # fmt: skip
    proc = subprocess.run(cmd, cwd=work, capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, proc.stderr[-4000:]
    return work / "results" / "report" / "index.html"


@pytest.mark.slow
def test_tiny_study_report_in_browser(tiny_study_report):
    _require_chromium()
    html = tiny_study_report.read_text(encoding="utf-8")
    # self-contained (the full parser check is tests/unit/test_report_selfcontained.py)
    assert not re.search(r"(?i)(?:src|href)\s*=\s*['\"]?\s*(?:https?:|//|file:)", html)
    assert "<script" not in html
    seen = _assert_report_ok(tiny_study_report)
    assert seen["seconds"] < 120
