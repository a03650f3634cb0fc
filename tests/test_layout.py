"""The shape of the Python packages: imports run one way and never in a circle.

docs/architecture.md: ``cosim`` uses ``estimation`` and ``satsta``,
``estimation`` uses ``satsta``, ``satsta`` uses neither; no plotting below
``cosim``. Read from the source with :mod:`ast`, imports inside functions
included, so a deferred import cannot hide a circle.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("satsta", "estimation", "cosim")
LAYER = {"satsta": 0, "estimation": 1, "cosim": 2}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _sources() -> dict[str, Path]:
    return {_module_name(p): p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))}


SOURCES = _sources()


def _imports(name: str, path: Path) -> set[str]:
    """The project modules ``name`` imports (``from a import b`` counts a.b if it is a module)."""
    tree = ast.parse(path.read_text(), str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1]
                                + ([base] if base else []))
            targets = [f"{base}.{a.name}" for a in node.names] + [base]
        else:
            continue
        for t in targets:
            while t and t not in SOURCES:
                t = t.rpartition(".")[0]
            if t and t != name:
                found.add(t)
    return found


GRAPH = {name: _imports(name, path) for name, path in SOURCES.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def _without_package_inits(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    # A package's __init__ re-exports its modules, and each module's import of a
    # sibling runs the __init__ first: that is how packages work, not a circle.
    inits = {n for n, p in SOURCES.items() if p.name == "__init__.py"}
    return {n: {t for t in ts if t not in inits} for n, ts in graph.items() if n not in inits}


def test_the_graph_sees_the_imports():
    assert "satsta.vehicle" in GRAPH["satsta.dynamics"]
    assert "satsta.conventions" in GRAPH["satsta.vehicle"]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_circle():
    assert _cycles(_without_package_inits(GRAPH)) == []


@pytest.mark.parametrize("name", sorted(GRAPH))
def test_imports_point_down_the_layers(name):
    layer = LAYER[name.split(".")[0]]
    upward = sorted(t for t in GRAPH[name] if LAYER[t.split(".")[0]] > layer)
    assert upward == [], f"{name} imports from a layer above it"


@pytest.mark.parametrize("name", sorted(n for n in SOURCES if n.split(".")[0] != "cosim"))
def test_no_plotting_below_cosim(name):
    text = SOURCES[name].read_text()
    assert "matplotlib" not in text, f"{name} uses matplotlib"
