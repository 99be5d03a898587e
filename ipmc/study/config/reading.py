"""Config sources read strictly: a key given twice is an error, not "the last copy wins".

:func:`check_sources` reads the config files and the ``--config`` entries again, with a YAML
reader that refuses a key given twice (Snakemake's, like every YAML loader, silently keeps the
last copy); :func:`load_config` reads one file that way, :func:`duplicate_keys` finds the
duplicates of one text. Before any of that, a source is bounded (:func:`source_problems`):
a file above :data:`MAX_CONFIG_BYTES` is refused unread, a YAML whose aliases expand to more
than :data:`MAX_CONFIG_NODES` nodes (an "alias bomb": 9 references x 8 levels is 43 million
nodes from 400 bytes) is refused from its node graph without expanding it, and a YAML tag
(``!!python/tuple``, ``!!binary``, ``!custom``) is refused by name: a config is plain data.
Checks of the values themselves are in :mod:`ipmc.study.config.checks`.
"""

from __future__ import annotations

from pathlib import Path

from ipmc.study.config.errors import ConfigError, key_path

__all__ = [
    "MAX_CONFIG_BYTES",
    "MAX_CONFIG_NODES",
    "check_sources",
    "duplicate_keys",
    "load_config",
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
