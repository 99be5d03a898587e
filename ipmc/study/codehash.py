"""The content hash of the package code a pipeline job runs: its rerun trigger for code.

Snakemake reruns a ``script:`` rule when its script changes, not when the library it calls
does (an edit of ``ipmc/physics/aero.py`` left "Nothing to be done"). Each rule therefore
takes ``params: code=code_of("<script>")`` (``workflow/rules/common.smk``): the SHA-256 of

- the *module set* the script runs: the import closure of its script inside the ``ipmc``
  package, found statically (every ``import ipmc...`` and ``from ipmc... import`` line of
  every module in the closure, function-level imports included, with the ``__init__`` of
  every package on the way, which runs on import; a package that re-exports names on first
  use (a PEP 562 ``__getattr__`` over its ``_EXPORTS`` table of ``"name": "submodule"``, as
  ``ipmc.analysis.fidelity`` does) counts as importing every submodule of that table);
- each module's bytes, keyed by its path inside the package (a comment counts too: a content
  hash, not a semantic one);
- the package's data files (the report's template, ``data/*.json``) whose name a module of
  the closure mentions.

Why the module set, not the layer: the closure is what the job executes, so a physics edit
changes every closure (every stage imports the physics) and reruns the solver jobs and all
downstream, an edit of ``ipmc/report/`` changes only the report's closure, and an edit of one
stage reruns that stage's jobs alone. The hash is of content with relative paths, so a
moved or copied checkout (or a fresh install of the same code) reruns nothing.

Light and fast on purpose: the Snakefile computes it at every parse (``ast`` and
``hashlib`` and ``re`` only; each file is read once per process).
"""

from __future__ import annotations

import functools
import hashlib
import re
from pathlib import Path

__all__ = ["PACKAGE_ROOT", "closure", "code_sha256", "lazy_exports", "script_code_sha256"]

PACKAGE_ROOT = Path(__file__).resolve().parents[1]
"""The ``ipmc`` package that runs (the installed one: what a job imports)."""


# `import ipmc.x.y` and `from ipmc.x import a, b` (also parenthesised over several lines); a
# match inside a docstring only widens the closure (conservative: a spurious rerun, never a
# missed one)
_IMPORT = re.compile(r"^[ \t]*import[ \t]+(ipmc[\w.]*)", re.MULTILINE)
_FROM = re.compile(
    r"^[ \t]*from[ \t]+(ipmc[\w.]*)[ \t]+import[ \t]+(\([^)]*\)|[^\n]*)", re.MULTILINE
)
# an entry `"name": "submodule",` of a package's `_EXPORTS` table (its lazy re-exports)
_LAZY = re.compile(r'^[ \t]*"\w+":[ \t]*"(\w+)",', re.MULTILINE)


@functools.cache
def _parsed(path: Path) -> tuple[bytes, frozenset[str]]:
    """The bytes of a Python file and the package names it imports (a regular-expression scan:
    ``ast.parse`` of the package's 140 modules took 4.5 s on a loaded machine, too slow for
    every Snakefile parse)."""
    data = path.read_bytes()
    text = data.decode("utf-8")
    names = set(_IMPORT.findall(text))
    for base, imported in _FROM.findall(text):
        names.add(base)
        for item in imported.strip("()").split(","):
            item = item.split("#")[0].split(" as ")[0].strip()
            if item.isidentifier():
                names.add(f"{base}.{item}")
    if path.name == "__init__.py" and "_EXPORTS = {" in text:
        package = _module_name(path)
        names.update(f"{package}.{sub}" for sub in _LAZY.findall(text.split("_EXPORTS = {")[1]))
    return data, frozenset(names)


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE_ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


@functools.cache
def _file_of(name: str) -> Path | None:
    """The file of module ``name`` of the package (None: not the package's, or a name)."""
    parts = name.split(".")
    if parts[0] != PACKAGE_ROOT.name:
        return None
    base = PACKAGE_ROOT.parent.joinpath(*parts)
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


@functools.cache
def _with_parents(name: str) -> tuple[Path, ...]:
    parts = name.split(".")
    files = [_file_of(".".join(parts[:i])) for i in range(1, len(parts) + 1)]
    return tuple(f for f in files if f is not None)


def closure(entry: Path | str) -> list[Path]:
    """Every package file a Python file (or module name) imports, directly or not, sorted."""
    start = Path(entry) if Path(entry).suffix == ".py" else _file_of(str(entry))
    if start is None:
        raise ValueError(f"{entry}: not a Python file nor a module of {PACKAGE_ROOT.name}")
    seen: set[Path] = set()
    todo = [start]
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for name in _parsed(path)[1]:
            todo.extend(f for f in _with_parents(name) if f not in seen)
    return sorted(p for p in seen if p.is_relative_to(PACKAGE_ROOT))


@functools.cache
def _data_files() -> tuple[Path, ...]:
    return tuple(
        sorted(
            p
            for p in PACKAGE_ROOT.rglob("*")
            if p.is_file() and p.suffix not in (".py", ".pyc") and "__pycache__" not in p.parts
        )
    )


@functools.cache
def _file_digest(path: Path) -> tuple[str, str]:
    """(relative path, SHA-256 of the bytes) of one package file."""
    return path.relative_to(PACKAGE_ROOT).as_posix(), hashlib.sha256(_parsed(path)[0]).hexdigest()


def code_sha256(files: list[Path]) -> str:
    """SHA-256 of the modules ``files`` and of the package data files they name."""
    h = hashlib.sha256()
    for path in files:
        h.update("{}\0{}\0".format(*_file_digest(path)).encode())
    text = b"\n".join(_parsed(path)[0] for path in files)
    for data in _data_files():
        if data.name.encode() in text:
            rel = data.relative_to(PACKAGE_ROOT).as_posix()
            h.update(f"{rel}\0{hashlib.sha256(data.read_bytes()).hexdigest()}\0".encode())
    return h.hexdigest()


@functools.cache
def script_code_sha256(script: str | Path) -> str:
    """:func:`code_sha256` of the :func:`closure` of a workflow script (its ``params: code``)."""
    return code_sha256(closure(Path(script)))


def lazy_exports(package: str, namespace: dict, exports: dict[str, str]):
    """``(__getattr__, __dir__)`` for a package that re-exports ``exports`` (``"name":
    "submodule"``) on first use (PEP 562): ``from package import name`` imports only the
    submodule that defines ``name``. The package's table must be a literal named ``_EXPORTS``
    (one ``"name": "submodule",`` per line), which :func:`closure` reads as imports of those
    submodules, so that an edit of one still reruns the jobs that use it."""
    import importlib

    def __getattr__(name: str):
        try:
            module = exports[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        value = getattr(importlib.import_module(f"{package}.{module}"), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(exports))

    return __getattr__, __dir__
