"""Config sources read strictly: a key given twice is an error, not "the last copy wins".

:func:`check_sources` reads the config files and the ``--config`` entries again, with a YAML
reader that refuses a key given twice (Snakemake's, like every YAML loader, silently keeps the
last copy); :func:`load_config` reads one file that way, :func:`duplicate_keys` finds the
duplicates of one text. Checks of the values themselves are in
:mod:`ipmc.study.config.checks`.
"""

from __future__ import annotations

from pathlib import Path

from ipmc.study.config.errors import ConfigError, key_path

__all__ = ["check_sources", "duplicate_keys", "load_config"]


def duplicate_keys(text: str, source: str, *, loader=None, prefix=()) -> list[str]:
    """Problems of the keys given twice in one mapping of the YAML (or JSON) ``text``.

    One line each: ``<source>, line L, column C: duplicate key <key path> (first given at
    line M, column N)``; the key path starts with ``prefix``.
    ``loader`` resolves the keys' types (default ``yaml.SafeLoader``: ``1`` and ``"1"`` are
    different keys); aliases are followed once. Text that is not YAML gives no problem
    here (the loader that reads it reports the syntax error).
    """
    import yaml

    try:
        root = yaml.compose(text, Loader=loader or yaml.SafeLoader)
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
        problems += duplicate_keys(value, source, loader=yaml.BaseLoader, prefix=[key])
    return problems


def check_sources(configfiles, overrides=()) -> None:
    """Refuse a key given twice in any config file or ``--config`` entry (ConfigError).

    ``configfiles`` are the files Snakemake read (``workflow.configfiles``: the ``--configfile``
    files and the Snakefile's ``configfile:``), ``overrides`` the raw ``--config`` entries
    (``workflow.config_settings.config_args``); each problem names the file (or entry), the
    line and the key path.
    """
    problems = []
    for path in dict.fromkeys(Path(p).resolve() for p in configfiles):
        if path.is_file():
            problems += duplicate_keys(path.read_text(encoding="utf-8"), str(path))
    problems += _override_problems(overrides)
    if problems:
        raise ConfigError(problems)


def load_config(path: str | Path) -> dict:
    """Read a config file (YAML or JSON), refusing duplicate keys (ConfigError)."""
    import yaml

    text = Path(path).read_text(encoding="utf-8")
    problems = duplicate_keys(text, str(path))
    if problems:
        raise ConfigError(problems)
    return yaml.safe_load(text)
