"""Config sources read strictly (ipmc.study.config.check_sources, load_config): a key given
twice is an error naming the file, the line and the key path, not "the last copy wins"."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from ipmc.study.config import ConfigError, check_sources, duplicate_keys, load_config
from ipmc.study.config.reading import MAX_CONFIG_BYTES, MAX_CONFIG_NODES

REPO = Path(__file__).resolve().parents[2]

TWO_STUDIES = """\
studies:
  operating_grid:
    kind: operating_grid
    species: [sympetrum_frequens]
  monte_carlo:
    kind: monte_carlo
  operating_grid:
    kind: operating_grid
"""


def test_plain_yaml_keeps_the_last_copy_silently():
    # the fault: PyYAML (and Snakemake's reader on top of it) drops the first study
    assert yaml.safe_load(TWO_STUDIES)["studies"]["operating_grid"] == {"kind": "operating_grid"}


def test_a_second_study_of_the_same_name_is_refused_with_file_line_and_key(tmp_path):
    path = tmp_path / "config.yaml"
    path.write_text(TWO_STUDIES)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    (problem,) = info.value.problems
    assert problem.startswith(f"{path}, line 7, column 3: duplicate key studies.operating_grid")
    assert "(first given at line 2, column 3)" in problem


def test_every_duplicate_is_reported_with_its_path():
    text = "a: 1\nb:\n  c: [1, {d: 1, d: 2}]\n  c: 3\na: 2\n"
    problems = duplicate_keys(text, "x.yaml")
    assert [p.split(": duplicate key ")[1].split(" ")[0] for p in problems] == [
        "b.c[1].d",
        "b.c",
        "a",
    ]
    assert problems[0].startswith("x.yaml, line 3, column 17")


def test_anchors_merges_and_distinct_types_are_not_duplicates():
    text = (
        "base: &base {x: 1}\n"
        "one: {<<: *base, y: 2}\n"  # a merge key is not a key given twice
        "two: *base\n"  # an alias is walked once
        "three: {1: a, '1': b}\n"  # the int 1 and the string '1' are different keys
    )
    assert duplicate_keys(text, "x.yaml") == []
    assert duplicate_keys("a: [unclosed", "x.yaml") == []  # the YAML reader reports that


def test_the_shipped_configs_have_no_duplicate_keys():
    for name in ("config.yaml", "test.yaml"):
        assert load_config(REPO / "config" / name) == yaml.safe_load(
            (REPO / "config" / name).read_text()
        )


def test_config_overrides_are_read_like_snakemake_and_refused_twice():
    with pytest.raises(ConfigError) as info:
        check_sources(
            [],
            [
                "execution={debug_delay_s: 0, debug_delay_s: 1}",  # within one entry
                "execution={max_points: 4}",  # again, across entries
                "model={n_phase: 32}",
            ],
        )
    first, second = info.value.problems
    assert first.startswith("--config execution=..., line 1, column 20: duplicate key ")
    assert "execution.debug_delay_s (first given at line 1, column 2)" in first
    assert second.startswith("--config entry 2 (execution=...): key 'execution' was already")
    # Snakemake reads a --config value with yaml's BaseLoader: 1 and '1' are the same key
    with pytest.raises(ConfigError, match=r"duplicate key studies\.1 "):
        check_sources([], ["studies={1: a, '1': b}"])
    check_sources([], ["model={n_phase: 32}", "execution={debug_delay_s: 1}"])


def test_check_sources_reads_each_file_once_and_skips_missing_ones(tmp_path):
    good, bad = tmp_path / "good.yaml", tmp_path / "bad.yaml"
    good.write_text("a: 1\n")
    bad.write_text("a: 1\na: 2\n")
    check_sources([good, str(good), tmp_path / "absent.yaml"])
    with pytest.raises(ConfigError) as info:
        check_sources([good, bad, bad])
    assert len(info.value.problems) == 1 and str(bad) in info.value.problems[0]


# -- resource bounds and tags, checked before anything walks the data (issue 20) ----------------


def _alias_bomb(levels: int) -> str:
    """``studies.operating_grid.species`` as nested lists of 9 aliases per level (387 bytes
    at 8 levels in the issue: 9**9 strings once expanded)."""
    lines = ["bomb:", "  - &a0 [x, x, x, x, x, x, x, x, x]"]
    for i in range(1, levels + 1):
        lines.append(f"  - &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    lines += ["studies:", "  operating_grid:", f"    species: *a{levels}"]
    return "\n".join(lines) + "\n"


def test_an_alias_bomb_is_refused_from_its_node_graph_without_expanding_it(tmp_path):
    path = tmp_path / "bomb.yaml"
    path.write_text(_alias_bomb(8))
    with pytest.raises(ConfigError) as info:
        check_sources([path])
    (problem,) = info.value.problems
    # 1 + 9 + 81 + ... : the nodes of the 9 levels once every alias is a copy, plus the rest
    assert problem.startswith(f"{path}: the YAML expands to ")
    assert f"more than the {MAX_CONFIG_NODES} a config may have" in problem
    with pytest.raises(ConfigError):
        load_config(path)


def test_a_config_within_the_node_bound_with_aliases_is_read(tmp_path):
    path = tmp_path / "ok.yaml"
    path.write_text(_alias_bomb(2))  # 9**3 strings: far below the bound
    check_sources([path])
    assert len(load_config(path)["studies"]["operating_grid"]["species"]) == 9


def test_a_file_above_the_size_bound_is_refused_unread(tmp_path, monkeypatch):
    path = tmp_path / "big.yaml"
    path.write_bytes(b"a: [" + b"1, " * (MAX_CONFIG_BYTES // 3) + b"1]\n")

    def no_read(*args, **kwargs):
        raise AssertionError("the file was read")

    monkeypatch.setattr(Path, "read_text", no_read)
    with pytest.raises(ConfigError) as info:
        check_sources([path])
    (problem,) = info.value.problems
    assert problem.startswith(f"{path}: {path.stat().st_size} bytes, more than the")


@pytest.mark.parametrize(
    "value, name",
    [
        ("!!python/tuple [1, 2]", "!!python/tuple"),
        ("!!python/object/apply:os.getcwd []", "!!python/object/apply:os.getcwd"),
        ("!!binary aGVsbG8=", "!!binary"),
        ("!mine 3", "!mine"),
        ("!!str 3", "!!str"),
    ],
)
def test_a_yaml_tag_is_refused_by_name_with_its_line(tmp_path, value, name):
    path = tmp_path / "tag.yaml"
    path.write_text(f"model:\n  n_modes: {value}\n")
    with pytest.raises(ConfigError) as info:
        check_sources([path])
    (problem,) = info.value.problems
    assert problem.startswith(f"{path}, line 2, column 12: YAML tag {name} is not allowed")


def test_implicit_types_and_merge_keys_are_not_tags(tmp_path):
    path = tmp_path / "plain.yaml"
    path.write_text("base: &b {x: 1}\nday: 2026-01-01\nflag: true\nn: null\nm:\n  <<: *b\n  y: 2\n")
    check_sources([path])


def test_a_tag_in_a_config_entry_is_refused_too():
    with pytest.raises(ConfigError, match=r"--config model=\.\.\., .*YAML tag !!python/tuple"):
        check_sources([], ["model={n_modes: !!python/tuple [1]}"])
