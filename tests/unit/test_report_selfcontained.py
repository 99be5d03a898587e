"""The HTML report is one self-contained file: no external src/href/url(), no scripts.

The report of the tiny study gets the same guarantee from tests/workflow/test_report_browser.py
(a real browser that blocks and records every non-file, non-data request).
"""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path

import matplotlib.pyplot as plt
import pytest

from ipmc.report import figures as F
from ipmc.report.build import build_report
from tests.fixtures import synthetic_study as synthetic

URL_ATTRS = {"src", "href", "srcset", "action", "poster", "data", "formaction", "background"}
ALLOWED = ("data:", "#")


class _Refs(HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs: list[tuple[str, str, str]] = []
        self.tags: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        for name, value in attrs:
            if name in URL_ATTRS:
                self.refs.append((tag, name, value or ""))
            if name == "style" and value and "url(" in value:
                self.refs.append((tag, "style", value))


def external_references(html: str) -> list[str]:
    """Every reference of the document that does not stay inside it."""
    parser = _Refs()
    parser.feed(html)
    bad = []
    for tag, attr, value in parser.refs:
        v = value.strip()
        if attr == "style":
            bad += [
                u for u in re.findall(r"url\(\s*['\"]?([^'\")]+)", v) if not u.startswith(ALLOWED)
            ]
        elif not v.startswith(ALLOWED):
            bad.append(f"<{tag} {attr}={v[:80]!r}>")
    for block in re.findall(r"<style[^>]*>(.*?)</style>", html, flags=re.S | re.I):
        bad += [
            u for u in re.findall(r"url\(\s*['\"]?([^'\")]+)", block) if not u.startswith(ALLOWED)
        ]
        bad += re.findall(r"@import[^;]*", block)
    if "script" in parser.tags:
        bad.append("<script> element")
    return bad


def check_self_contained(path: Path) -> None:
    html = Path(path).read_text(encoding="utf-8")
    assert external_references(html) == []
    assert not re.search(r"(?i)\b(?:src|href)\s*=\s*['\"]?\s*(?:https?:|//|file:)", html)


@pytest.fixture(scope="module")
def report_path(tmp_path_factory):
    """The synthetic report, every figure a tiny PNG (rendering is not what is tested here)."""
    root = tmp_path_factory.mktemp("selfcontained") / "results"
    inputs = synthetic.write_study(root, n_sample=16)
    tiny = F.encode(plt.figure(figsize=(0.1, 0.1)))

    def encode(fig):
        plt.close(fig)
        return tiny

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(F, "encode", encode)
        return build_report(
            inputs, synthetic.SYNTHETIC_CONFIG, root / "report" / "index.html", strict=True
        )


def test_report_has_no_external_reference(report_path):
    check_self_contained(report_path)


def test_report_content_security_policy_forbids_the_network(report_path):
    html = report_path.read_text()
    assert "default-src 'none'" in html and "img-src data:" in html


def test_checker_catches_external_references():
    bad = (
        '<img src="https://example.org/a.png"><link rel="stylesheet" href="style.css">'
        '<a href="#ok">x</a><div style="background: url(http://x/y.png)"></div>'
        "<style>@import 'x.css'; p { background: url(data:image/png;base64,AA) }</style>"
        '<script src="x.js"></script>'
    )
    found = external_references(bad)
    assert len(found) == 6, found  # img, link, style url, script src, @import, <script>
