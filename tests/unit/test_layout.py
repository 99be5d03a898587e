"""The package's layout: layers, sizes and facts written once.

The layers of :mod:`ipmc`, lowest first; a module may import its own layer and the layers below,
never a layer above, and the module import graph has no cycle. Imports are read with :mod:`ast`
from the source (module-level and function-level alike, so an import hidden inside a function
counts). The sizes are the house limits: no module over 700 lines, no function over 100.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "ipmc"

LAYERS = ("physics", "seed", "study", "analysis", "stages", "report", "top")
"""Lowest first. ``top`` holds the command line (and the package root)."""

MAX_MODULE_LINES = 700
MAX_FUNCTION_LINES = 100


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _layer(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1:
        return "top"  # the package's own __init__
    if parts[1] in LAYERS:
        return parts[1]
    return "top"  # ipmc.cli


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _imports(module: str, path: Path) -> set[str]:
    """The ipmc modules ``module`` imports (resolved to modules of the package)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1])
                base = f"{base}.{node.module}" if node.module else base
            # `from a import b`: the module a.b when it is one, else a itself
            names = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base
                     for a in node.names]  # fmt: skip
        for name in names:
            if not (name == "ipmc" or name.startswith("ipmc.")):
                continue
            while name and name not in MODULES:
                name = name.rpartition(".")[0]
            if name and name != module:
                found.add(name)
    return found


GRAPH = {m: _imports(m, p) for m, p in MODULES.items()}


def _upward(module: str, imported: str) -> bool:
    if imported == "ipmc":  # the package root only holds __version__
        return False
    return LAYERS.index(_layer(imported)) > LAYERS.index(_layer(module))


def test_no_upward_import():
    bad = sorted(
        f"{m} ({_layer(m)}) imports {i} ({_layer(i)})"
        for m, imported in GRAPH.items()
        for i in imported
        if _upward(m, i)
    )
    assert not bad, "imports that go up the layers:\n" + "\n".join(bad)


def test_physics_imports_nothing_but_physics():
    bad = sorted(
        f"{m} imports {i}"
        for m, imported in GRAPH.items()
        if _layer(m) == "physics"
        for i in imported
        if _layer(i) != "physics" and i != "ipmc"
    )
    assert not bad, "\n".join(bad)


def test_no_import_cycle():
    # Tarjan-free check: depth-first search with colours; reports one cycle
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(GRAPH.get(node, ())):
            if nxt == "ipmc" or nxt not in GRAPH:
                continue
            if state.get(nxt) == 1:
                cycle = [*stack[stack.index(nxt) :], nxt]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if state.get(nxt) is None:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(GRAPH):
        if node not in state:
            visit(node)


def test_the_checker_sees_a_cycle_and_an_upward_import():
    # the checks above would pass vacuously if the graph were empty or mis-resolved
    assert "ipmc.physics.structure" in GRAPH["ipmc.physics.wing"]
    assert _upward("ipmc.physics.wing", "ipmc.study.cube")
    assert not _upward("ipmc.study.cube", "ipmc.physics.wing")


@pytest.mark.parametrize("module", sorted(MODULES))
def test_module_size(module):
    n = len(MODULES[module].read_text(encoding="utf-8").splitlines())
    assert n <= MAX_MODULE_LINES, f"{module} has {n} lines (limit {MAX_MODULE_LINES})"


def test_function_sizes():
    long = []
    for module, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long.append(f"{module}.{node.name}: {n} lines")
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines:\n" + "\n".join(long)


# -- facts written once ---------------------------------------------------------------------


def _code_literals(path: Path) -> list[tuple[str, object]]:
    """(kind, value) of the string and number literals of a module, docstrings excluded."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    docstrings = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                docstrings.add(id(body[0].value))
        # attribute docstrings: a bare string statement after an assignment
        if hasattr(node, "body") and isinstance(node.body, list):
            for stmt in node.body:
                if isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant):
                    docstrings.add(id(stmt.value))
    return [
        (type(n.value).__name__, n.value)
        for n in ast.walk(tree)
        if isinstance(n, ast.Constant) and id(n) not in docstrings
    ]


def _occurrences(predicate) -> dict[str, int]:
    counts = {}
    for module, path in MODULES.items():
        hits = sum(1 for kind, value in _code_literals(path) if predicate(kind, value))
        if hits:
            counts[module] = hits
    return counts


def test_species_names_are_written_once():
    # the species keys appear as string literals in ipmc.seed only
    from ipmc.seed import SPECIES

    for name in SPECIES:
        where = _occurrences(lambda kind, value, name=name: kind == "str" and value == name)
        assert where == {"ipmc.seed": 1} or set(where) == {"ipmc.seed"}, (name, where)


def test_seed_numbers_are_written_once():
    # A copy of the seed's table shows as the values of one quantity for all three species in
    # one module; a single coincidence (0.99 is also an R^2 threshold) is not a copy. Numbers of
    # three significant digits or more (1.12, 5.98, 12.54, ...) must not appear elsewhere at all.
    from ipmc.seed import SEED_VALUES

    by_quantity: dict[str, set[float]] = {}
    for v in SEED_VALUES:
        if v.value != round(v.value):  # integers (40, 240, 21) occur for other reasons
            by_quantity.setdefault(v.quantity, set()).add(v.value)
    floats = {
        m: {value for kind, value in _code_literals(p) if kind == "float"}
        for m, p in MODULES.items()
        if m != "ipmc.seed"
    }
    for quantity, values in by_quantity.items():
        if len(values) < 3:  # two everyday numbers (1.2, 1.8 are also line widths) prove nothing
            continue
        for module, found in floats.items():
            assert not values <= found, f"{module} repeats the seed's {quantity!r} {values}"
    distinctive = {
        x for values in by_quantity.values() for x in values
        if len(f"{x:.6g}".replace(".", "").strip("0")) >= 3
    }  # fmt: skip
    assert distinctive >= {1.12, 5.98, 12.54, 10.8, 1.16}
    for module, found in floats.items():
        assert not distinctive & found, f"{module} writes seed numbers {distinctive & found}"


def test_package_version_list_is_written_once():
    # the distribution names whose versions provenance records appear as literals once
    for dist in ("netCDF4", "xarray", "snakemake", "scikit-learn", "SALib"):
        where = _occurrences(lambda kind, value, d=dist: kind == "str" and value == d)
        assert sum(where.values()) <= 1, f"{dist!r} written in {where}"
