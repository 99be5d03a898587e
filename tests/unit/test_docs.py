"""The documents: their numbers come from printed benchmark lines, their links and section
citations resolve, and the README's Python runs.

House rule: no number in the docs is typed by hand; each comes from a script's printed output,
with the command beside it. docs/performance.md is written by benchmarks/make_performance_md.py
from the saved outputs under benchmarks/out/; the README quotes measured figures only on a line
that links the benchmark (``docs/performance.md#KEY``), and every such figure must be printed in
that benchmark's saved output.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import importlib.util
import io
import re
import sys
from pathlib import Path

import pytest
import yaml
from snakemake.utils import update_config

from ipmc.study.config import ConfigError, check_config, load_configs
from ipmc.study.io import write_netcdf
from tests.fixtures.synthetic_study import operating_grid

REPO = Path(__file__).resolve().parents[2]
README = REPO / "README.md"
DOCS = sorted((REPO / "docs").glob("*.md"))
CODE_DIRS = ("ipmc", "tests", "benchmarks", "config", "workflow")

# a measured quantity: a number followed by a unit of time, rate, share, memory or ratio
MEASURED = re.compile(
    r"(?<![\w.])(\d+(?:\.\d+)?(?:e[+-]?\d+)?)\s?"
    r"(s|min|minutes|seconds|h|hours|%|points/s|evaluations/s|designs/s|MiB|GiB|GB|x)(?![\w/])"
)
PERF_LINK = re.compile(r"docs/performance\.md#([a-z_]+)")


@functools.cache
def _generator():
    """benchmarks/make_performance_md.py as a module (benchmarks/ is no package)."""
    spec = importlib.util.spec_from_file_location(
        "make_performance_md", REPO / "benchmarks" / "make_performance_md.py"
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def _prose_paragraphs(text: str, *, code_spans: bool = False):
    """(first line number, text without inline code spans unless ``code_spans``) of each
    paragraph, list item or table row outside code blocks: a figure and the link to its
    benchmark may be wrapped onto different lines of one paragraph."""
    fenced, start, lines = False, 0, []
    for number, line in enumerate([*text.splitlines(), ""], 1):
        if line.lstrip().startswith("```"):
            fenced = not fenced
        new_item = line.lstrip().startswith(("- ", "|", "#")) or not line.strip()
        if (fenced or new_item or line.lstrip().startswith("```")) and lines:
            joined = " ".join(lines)
            yield start, joined if code_spans else re.sub(r"`[^`]*`", "``", joined)
            lines = []
        if not fenced and line.strip() and not line.lstrip().startswith("```"):
            if not lines:
                start = number
            lines.append(line.strip())


def _python_blocks(text: str) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.M | re.S)


def test_performance_md_is_what_the_saved_benchmark_outputs_give():
    """The generated part of docs/performance.md equals the generator's output from the saved
    outputs (a hand edit, or an output saved without regenerating, fails here)."""
    gen = _generator()
    current = gen.DOC.read_text(encoding="utf-8")
    assert gen.BEGIN in current and gen.END in current
    assert gen.document(current) == current, (
        "docs/performance.md is stale: run .venv/bin/python benchmarks/make_performance_md.py"
    )


def test_every_saved_output_has_its_header_and_the_registry_command():
    gen = _generator()
    saved = sorted(p.stem for p in gen.OUT.glob("*.txt"))
    assert saved, "no saved benchmark output under benchmarks/out/"
    for key in saved:
        assert key in gen.BY_KEY, f"benchmarks/out/{key}.txt is no benchmark of the registry"
        head, body = gen.read_saved(key)  # raises on a missing header or another command
        assert head["command"] == gen.BY_KEY[key].command
        assert re.search(r"\d", body), f"benchmarks/out/{key}.txt printed no number"


def test_readme_figures_are_printed_by_the_benchmark_the_line_links():
    """Every measured figure of the README sits on a line that links a saved benchmark of
    docs/performance.md, and is printed in that benchmark's output (numbers in code spans and
    blocks are commands and config values, not measurements)."""
    gen = _generator()
    text = README.read_text(encoding="utf-8")
    seen = 0
    for number, line in _prose_paragraphs(text):
        figures = MEASURED.findall(line)
        if not figures:
            continue
        keys = PERF_LINK.findall(line)
        assert keys, f"README.md:{number}: a measured figure without its benchmark: {line!r}"
        printed = ""
        for key in keys:
            saved = gen.read_saved(key)
            assert saved is not None, f"README.md:{number}: benchmark {key} has no saved output"
            printed += saved[1] + "\n"
        tokens = set(re.findall(r"\d+(?:\.\d+)?(?:e[+-]?\d+)?", printed))
        for value, unit in figures:
            assert value in tokens, (
                f"README.md:{number}: {value} {unit} is not printed by {', '.join(keys)}"
            )
            seen += 1
    assert seen > 0, "the README quotes no measured figure: how long do the two commands take?"


# what names a command in docs/performance.md: a tag of a command block ([g1]), a command in
# a code span, a table row whose command cell says "same" (the row above's), a cited command
COMMAND = re.compile(
    r"\[g\d\]|`(?:\.venv/bin/|bash benchmarks/|benchmarks/)[^`]*`|^\| [^|]* \| same \||Command"
    r"|command in `docs/model\.md` sec\."
)


def test_every_figure_of_performance_md_has_its_command_beside_it():
    """Outside the generated part (which prints each command above its output), every
    paragraph and table row of docs/performance.md that quotes a measured figure names the
    command that gave it."""
    gen = _generator()
    text = gen.DOC.read_text(encoding="utf-8")
    kept = text.split(gen.BEGIN)[0] + text.split(gen.END)[1]
    checked = 0
    for _, para in _prose_paragraphs(kept, code_spans=True):
        if MEASURED.search(re.sub(r"`[^`]*`", "``", para)):
            assert COMMAND.search(para), (
                f"docs/performance.md: a figure without its command: {para}"
            )
            checked += 1
    assert checked > 0


def test_readme_is_short_and_its_stale_numbers_are_gone():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) < 250
    # numbers of earlier runs that the default study's report no longer gives
    for stale in ("918 s", "63 of its 75", "0.27"):
        assert stale not in text, f"README.md still quotes {stale!r}"


def _links(path: Path):
    text = path.read_text(encoding="utf-8")
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if not re.match(r"[a-z]+:", target):
            yield target


@pytest.mark.parametrize("path", [README, *DOCS], ids=lambda p: p.name)
def test_relative_links_resolve(path):
    gen = _generator()
    anchors = {b.key for b in gen.BENCHMARKS}
    for target in _links(path):
        file, _, anchor = target.partition("#")
        resolved = (path.parent / file).resolve() if file else path
        assert resolved.exists(), f"{path.name}: link to {target} does not resolve"
        if resolved == gen.DOC and anchor:
            assert anchor in anchors, f"{path.name}: no benchmark {anchor} in performance.md"


def _section_numbers() -> set[str]:
    text = (REPO / "docs" / "model.md").read_text(encoding="utf-8")
    return set(re.findall(r"^#{2,4} (\d+(?:\.\d+)*)\.? ", text, flags=re.M))


def _code_files():
    """Source, config and script files. Not the sealed data records of ipmc/data/: they keep
    the text they were measured with (benchmarks/validity_limit.py writes the current citation
    when it next remeasures)."""
    for folder in CODE_DIRS:
        for path in sorted((REPO / folder).rglob("*")):
            if path.suffix in {".py", ".yaml", ".smk", ".sh"} and path.is_file():
                yield path


def test_cited_documents_exist_and_model_md_sections_resolve():
    """Every ``docs/NAME.md`` the code cites exists, and every ``docs/model.md sec. N`` citation
    names a section of model.md (the README's methods moved there, and large_amplitude.md
    became its sec. 9)."""
    sections = _section_numbers()
    assert {"6.2", "6.8", "9", "9.4"} <= sections
    citation = re.compile(r"model\.md`{0,2},? secs?\.? (\d+(?:\.\d+)*)")
    for path in _code_files():
        text = path.read_text(encoding="utf-8", errors="replace")
        for name in re.findall(r"docs/([a-z_]+)\.md", text):
            assert (REPO / "docs" / f"{name}.md").is_file(), f"{path}: cites docs/{name}.md"
        for number in citation.findall(text):
            number = number.rstrip(".")
            assert number in sections, f"{path}: cites docs/model.md sec. {number}"


def test_the_readme_python_runs_on_a_cube(tmp_path, monkeypatch):
    """The README's Python blocks, run as written on a cube of the operating-grid layout (the
    synthetic fixture, written through ipmc.study.io like the stage's) at
    results/cubes/operating_grid.nc."""
    cubes = tmp_path / "results" / "cubes"
    cubes.mkdir(parents=True)
    write_netcdf(operating_grid(), cubes / "operating_grid.nc")
    monkeypatch.chdir(tmp_path)
    blocks = _python_blocks(README.read_text(encoding="utf-8"))
    assert blocks, "the README has no Python block"
    for block in blocks:
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(block, "README.md", "exec"), {"__name__": "readme"})
        printed = out.getvalue()
        # the snippet prints the lift in gram-force per species
        assert "anax_parthenope_julius" in printed and re.search(r"\d\.\d", printed), printed


def test_the_readme_overlays_pass_the_config_check_over_the_default_study(tmp_path):
    """Each YAML block of the README, merged over config/config.yaml as the workflow merges
    several --configfile files (ipmc.study.config.load_configs: Snakemake's update_config and
    the `_replace: true` marker), is a valid study for the project's strict check
    (ipmc.study.config.check_config), as the README says an overlay is."""
    blocks = re.findall(r"^```yaml\n(.*?)^```", README.read_text(encoding="utf-8"), re.M | re.S)
    assert blocks, "the README has no YAML block"
    for i, block in enumerate(blocks):
        overlay = tmp_path / f"block{i}.yaml"
        overlay.write_text(block, encoding="utf-8")
        merged = load_configs(REPO / "config" / "config.yaml", overlay)
        check_config(merged, REPO / "workflow" / "schemas" / "config.schema.yaml")


def test_an_overlay_cannot_mix_the_forms_of_an_axis():
    """What the README's overlay section warns of: a `{values}` axis merged over the default's
    `{min, max, step}` keeps both forms, and the check refuses it naming the key."""
    base = yaml.safe_load((REPO / "config" / "config.yaml").read_text(encoding="utf-8"))
    assert set(base["studies"]["operating_grid"]["voltage"]) == {"min", "max", "step"}
    merged = copy.deepcopy(base)
    update_config(merged, {"studies": {"operating_grid": {"voltage": {"values": [1.0, 5.0]}}}})
    with pytest.raises(ConfigError, match=r"studies\.operating_grid\.voltage"):
        check_config(merged, REPO / "workflow" / "schemas" / "config.schema.yaml")
