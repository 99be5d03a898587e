"""Config sources read strictly: a key given twice is an error, not "the last copy wins".

:func:`check_sources` reads the config files and the ``--config`` entries again, with a YAML
reader that refuses a key given twice (Snakemake's, like every YAML loader, silently keeps the
last copy); :func:`load_config` reads one file that way, :func:`duplicate_keys` finds the
duplicates of one text. Before any of that, a source is bounded (:func:`source_problems`):
a file above :data:`MAX_CONFIG_BYTES` is refused unread, a YAML whose aliases expand to more
than :data:`MAX_CONFIG_NODES` nodes (an "alias bomb": 9 references x 8 levels is 43 million
nodes from 400 bytes) is refused from its node graph without expanding it, and a YAML tag
(``!!python/tuple``, ``!!binary``, ``!custom``) is refused by name: a config is plain data.
:func:`load_configs` merges several files in their order, as the workflow merges its
``--configfile`` files: Snakemake's merge (mappings key by key, lists and values replace) plus
one marker, ``_replace: true`` (:data:`REPLACE_KEY`), by which a mapping of an overlay replaces
the mapping beneath it (the one way an overlay can leave out a key of the file beneath).
Checks of the values themselves are in :mod:`ipmc.study.config.checks`.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from ipmc.study.config.errors import ConfigError, key_path, short

__all__ = [
    "MAX_CONFIG_BYTES",
    "MAX_CONFIG_NODES",
    "REPLACE_KEY",
    "check_sources",
    "duplicate_keys",
    "load_config",
    "load_configs",
    "marker_problems",
    "source_problems",
]

# 1 MiB: 32 times config/config.yaml (32.7 kB, every key commented); a larger file is not a
# study config, and reading it (PyYAML's pure-Python composer: about 12 s per MB here) is wasted.
MAX_CONFIG_BYTES = 1 << 20
# expanded nodes (every alias counted as a full copy of its anchor): config/config.yaml has 946
# (`_expanded_nodes(yaml.compose(open("config/config.yaml").read()))`); 100 thousand leaves
# room for long value lists, not for an alias bomb (9 aliases x 9 levels: 490 million).
MAX_CONFIG_NODES = 100_000
# the tags of plain YAML data (what yaml.safe_load builds without a constructor of its own)
_PLAIN_TAGS = frozenset(
    f"tag:yaml.org,2002:{t}" for t in ("str", "int", "float", "bool", "null", "seq", "map", "merge")
)


def _expanded_nodes(root) -> int:
    """Nodes of the YAML node graph ``root`` with every alias expanded, counted without
    expanding (each distinct node's count is memoised: linear in the graph, not in its
    expansion)."""
    import yaml

    counts: dict[int, int] = {}

    def count(node) -> int:
        if id(node) in counts:
            return counts[id(node)]
        counts[id(node)] = 1  # a cycle (a recursive alias) counts once more per visit
        if isinstance(node, yaml.SequenceNode):
            total = 1 + sum(count(item) for item in node.value)
        elif isinstance(node, yaml.MappingNode):
            total = 1 + sum(count(k) + count(v) for k, v in node.value)
        else:
            total = 1
        counts[id(node)] = total
        return total

    return count(root)


def _tag_problems(text: str, source: str, loader) -> list[str]:
    """Every explicit YAML tag of ``text`` (``!!python/tuple``, ``!!binary``, ``!x``), by name
    and place; an implicit one (a plain ``1``, ``true``, ``2026-01-01``) is not a tag given."""
    import yaml

    problems = []
    for event in yaml.parse(text, Loader=loader):
        tag = getattr(event, "tag", None)
        if tag is None or tag == "!" or isinstance(event, yaml.AliasEvent):
            continue
        if tag == "tag:yaml.org,2002:merge":
            continue
        name = tag.replace("tag:yaml.org,2002:", "!!")
        problems.append(
            f"{source}, {_where(event.start_mark)}: YAML tag {name} is not allowed in a config "
            "(plain data only: numbers, strings, booleans, null, lists and mappings) - remove "
            "the tag and write the value plainly"
        )
    return problems


def source_problems(text: str, source: str, *, loader=None) -> list[str]:
    """Why the YAML ``text`` of ``source`` is refused before it is read as data: more than
    :data:`MAX_CONFIG_NODES` expanded nodes, or a YAML tag (one line each). Text that is not
    YAML gives no problem here (the loader that reads it reports the syntax error)."""
    import yaml

    loader = loader or getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml: 10x faster
    try:
        root = yaml.compose(text, Loader=loader)
    except yaml.YAMLError:
        return []
    if root is None:
        return []
    n = _expanded_nodes(root)
    if n > MAX_CONFIG_NODES:
        return [
            f"{source}: the YAML expands to {n} nodes (its aliases counted as copies), more "
            f"than the {MAX_CONFIG_NODES} a config may have - write the values out instead "
            "of nesting aliases"
        ]
    return _tag_problems(text, source, loader)


def _read_bounded(path: Path) -> tuple[str | None, list[str]]:
    """The text of a config file, or the problem of its size (checked before reading)."""
    size = path.stat().st_size
    if size > MAX_CONFIG_BYTES:
        return None, [
            f"{path}: {size} bytes, more than the {MAX_CONFIG_BYTES} a config file may have "
            "(config/config.yaml has 33 kB) - is this the right file?"
        ]
    return path.read_text(encoding="utf-8"), []


def duplicate_keys(text: str, source: str, *, loader=None, prefix=()) -> list[str]:
    """Problems of the keys given twice in one mapping of the YAML (or JSON) ``text``.

    One line each: ``<source>, line L, column C: duplicate key <key path> (first given at
    line M, column N)``; the key path starts with ``prefix``.
    ``loader`` resolves the keys' types (default ``yaml.SafeLoader``: ``1`` and ``"1"`` are
    different keys); aliases are followed once. Text that is not YAML gives no problem
    here (the loader that reads it reports the syntax error).
    """
    import yaml

    try:  # libyaml's composer when installed: 10 times faster, the same nodes and marks
        root = yaml.compose(text, Loader=loader or getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except yaml.YAMLError:
        return []
    problems: list[str] = []
    visited: set[int] = set()

    def walk(node, path):
        if node is None or id(node) in visited:
            return
        visited.add(id(node))
        if isinstance(node, yaml.SequenceNode):
            for i, item in enumerate(node.value):
                walk(item, [*path, i])
        if not isinstance(node, yaml.MappingNode):
            return
        first: dict = {}
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":  # `<<: *anchor` is not a key
                walk(value_node, path)
                continue
            key = (key_node.tag, key_node.value) if isinstance(key_node, yaml.ScalarNode) else None
            mark = key_node.start_mark
            if key is not None and key in first:
                problems.append(
                    f"{source}, {_where(mark)}: duplicate key {key_path([*path, key[1]])} "
                    f"(first given at {first[key]}); YAML would silently keep only the last "
                    "copy - merge the two or rename one"
                )
            elif key is not None:
                first[key] = _where(mark)
            walk(value_node, [*path, key_node.value])

    walk(root, list(prefix))
    return problems


def _where(mark) -> str:
    return f"line {mark.line + 1}, column {mark.column + 1}"


def _override_problems(entries) -> list[str]:
    """Duplicate keys of Snakemake's ``--config key=value`` entries (within and across)."""
    import yaml

    problems, seen = [], {}
    for i, entry in enumerate(entries or (), 1):
        key, sep, value = str(entry).partition("=")
        if not sep:
            continue  # Snakemake refuses it itself
        if key in seen:
            problems.append(
                f"--config entry {i} ({key}=...): key {key!r} was already given by entry "
                f"{seen[key]}; Snakemake merges the two, the later values silently replacing "
                "the earlier ones - give each key once"
            )
        seen.setdefault(key, i)
        # Snakemake strips quotes and reads the value with yaml's BaseLoader (all strings)
        value = value.strip("'\"")
        source = f"--config {key}=..."
        bounded = source_problems(value, source, loader=yaml.BaseLoader)
        problems += bounded or duplicate_keys(value, source, loader=yaml.BaseLoader, prefix=[key])
    return problems


def _text_problems(text: str, source: str) -> list[str]:
    return source_problems(text, source) or duplicate_keys(text, source)


def _file_problems(path: Path) -> list[str]:
    text, problems = _read_bounded(path)
    return problems or _text_problems(text, str(path))


def check_sources(configfiles, overrides=()) -> None:
    """Refuse a key given twice in any config file or ``--config`` entry (ConfigError), and
    first a file too large, a YAML expanding to too many nodes or a YAML tag
    (:func:`source_problems`), before anything walks the data.

    ``configfiles`` are the files Snakemake read (``workflow.configfiles``: the ``--configfile``
    files and the Snakefile's ``configfile:``), ``overrides`` the raw ``--config`` entries
    (``workflow.config_settings.config_args``); each problem names the file (or entry), the
    line and the key path.
    """
    problems = []
    for path in dict.fromkeys(Path(p).resolve() for p in configfiles):
        if path.is_file():
            problems += _file_problems(path)
    problems += _override_problems(overrides)
    if problems:
        raise ConfigError(problems)


def load_config(path: str | Path) -> dict:
    """Read a config file (YAML or JSON), refusing what :func:`check_sources` refuses
    (ConfigError)."""
    import yaml

    text, problems = _read_bounded(Path(path))
    problems = problems or _text_problems(text, str(path))
    if problems:
        raise ConfigError(problems)
    return yaml.safe_load(text)


REPLACE_KEY = "_replace"
"""The overlay marker: ``_replace: true`` in a mapping of a config file after the first makes
that mapping replace the one the files before it give, instead of merging into it key by key
(:func:`load_configs`). The merge removes it; anywhere else it is refused."""


def _copy(value, path: list, source: str, problems: list[str]):
    """A copy of ``value`` (a copy per occurrence: YAML aliases are not shared), refusing
    :data:`REPLACE_KEY` anywhere inside it (nothing there to replace)."""
    if isinstance(value, Mapping):
        if REPLACE_KEY in value:
            where = key_path([*path, REPLACE_KEY])
            problems.append(
                f"{source}: {where}: {REPLACE_KEY} is meaningful only in a mapping that an "
                "overlay (a config file after the first) writes over a mapping of the files "
                "before it, and not inside a mapping that already replaces or a list (lists "
                "replace anyway) - remove it"
            )
        return {
            k: _copy(v, [*path, k], source, problems) for k, v in value.items() if k != REPLACE_KEY
        }
    if isinstance(value, list):
        return [_copy(v, [*path, i], source, problems) for i, v in enumerate(value)]
    return value


def _overlay(base, over: Mapping, path: list, source: str, problems: list[str]) -> dict:
    """``over`` merged over ``base`` (Snakemake's ``update_config`` rule: mappings key by key,
    a base that is no mapping replaced, lists and values replaced), honouring
    :data:`REPLACE_KEY`; ``base`` is updated in place when it is a mapping."""
    merged = base if isinstance(base, dict) else {}
    for key, value in over.items():
        where = [*path, key]
        if not isinstance(value, Mapping):
            merged[key] = _copy(value, where, source, problems)
        elif REPLACE_KEY not in value:
            merged[key] = _overlay(merged.get(key), value, where, source, problems)
        else:
            marker = value[REPLACE_KEY]
            name = key_path([*where, REPLACE_KEY])
            if marker is not True:
                problems.append(
                    f"{source}: {name}: {short(marker)} - the marker takes only `true` (this "
                    "mapping replaces the one beneath); to merge key by key, remove it"
                )
            elif not isinstance(merged.get(key), Mapping):
                problems.append(
                    f"{source}: {name}: nothing beneath to replace (the files before this "
                    f"one give no mapping {key_path(where)}) - remove the marker"
                )
            merged[key] = _copy(
                {k: v for k, v in value.items() if k != REPLACE_KEY}, where, source, problems
            )
    return merged


def load_configs(*paths: str | Path) -> dict:
    """The config of the files ``paths`` merged in their order, as the workflow merges its
    ``--configfile`` files (the ``Snakefile``): each read by :func:`load_config`; mappings
    merged key by key, lists and values replaced (Snakemake's ``update_config``), except that a
    mapping of a later file holding ``_replace: true`` (:data:`REPLACE_KEY`) replaces the one
    beneath it whole. One path is that file, read alone (a marker in it is refused).

    Raises
    ------
    ConfigError
        A file refused by :func:`load_config`, one that is not a mapping of keys, or a marker
        that is not meaningful (in the first file, at a file's top level, inside a list or a
        replacing mapping, over no mapping, or a value other than ``true``), each named with
        its file and key path.
    """
    if not paths:
        raise ValueError("load_configs: no config file given; allowed: one path or more")
    merged: dict = {}
    problems: list[str] = []
    for path in paths:
        data = load_config(path)
        if not isinstance(data, Mapping):
            raise ConfigError([f"{path}: {short(data)} - a config file is a mapping of keys"])
        if REPLACE_KEY in data:
            problems.append(
                f"{path}: {REPLACE_KEY} at the top level would replace the whole config - give "
                "this file alone as the one --configfile instead, and remove the marker"
            )
        data = {k: v for k, v in data.items() if k != REPLACE_KEY}
        merged = _overlay(merged, data, [], str(path), problems)
    if problems:
        raise ConfigError(problems)
    return merged


def marker_problems(config, path=()) -> list[str]:
    """One problem per :data:`REPLACE_KEY` left in a merged ``config`` (only
    :func:`load_configs` reads the marker: one given by a ``--config`` entry, or in a config
    not read through it, would be taken for a key of the study)."""
    problems: list[str] = []
    if isinstance(config, Mapping):
        if REPLACE_KEY in config:
            problems.append(
                f"{key_path([*path, REPLACE_KEY])}: {short(config[REPLACE_KEY])} - the overlay "
                f"marker {REPLACE_KEY} is read only in a --configfile after the first (its "
                "mapping replaces the one beneath); not in a --config entry or a single file - "
                "remove it"
            )
        for k, v in config.items():
            problems += marker_problems(v, [*path, k])
    elif isinstance(config, list):
        for i, v in enumerate(config):
            problems += marker_problems(v, [*path, i])
    return problems
