"""The cosim package as a whole: its public surface, its example, and how its modules depend."""

from __future__ import annotations

import ast
import doctest
import subprocess
import sys
from pathlib import Path

import pytest

import cosim

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("satsta", "estimation", "cosim")  # each may import only those before it


def test_the_package_example_runs():
    result = doctest.testmod(cosim)
    assert result.attempted > 0 and result.failed == 0


def test_every_public_name_resolves_and_no_other():
    for name in cosim.__all__:
        assert getattr(cosim, name) is not None
    assert set(cosim.__all__) <= set(dir(cosim))
    with pytest.raises(AttributeError, match="no attribute 'nosuch'"):
        cosim.nosuch  # noqa: B018


@pytest.mark.parametrize("module", ["cosim", "cosim.runner", "cosim.results", "cosim.report"])
def test_running_and_tabulating_do_not_import_matplotlib(module):
    code = f"import sys, {module}; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "False"


def _module_imports() -> dict[str, set[str]]:
    """Every module of the three packages and the modules of theirs it imports, anywhere."""
    files = {}
    for path in ROOT.glob("*/**/*.py"):
        rel = path.relative_to(ROOT)
        if rel.parts[0] in LAYERS:
            name = ".".join(rel.with_suffix("").parts).removesuffix(".__init__")
            files[name] = path
    graph = {}
    for name, path in files.items():
        deps = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                deps |= {f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in files
                         else node.module for a in node.names}
            elif isinstance(node, ast.Import):
                deps |= {a.name for a in node.names}
        graph[name] = {d for d in deps if d in files and d != name}
    return graph


def test_modules_import_one_way():
    graph = _module_imports()
    for name, deps in graph.items():
        layer = LAYERS.index(name.split(".")[0])
        upward = sorted(d for d in deps if LAYERS.index(d.split(".")[0]) > layer)
        assert not upward, f"{name} imports {upward}"
    done: set[str] = set()

    def visit(name: str, path: list[str]) -> None:
        if name in path:
            pytest.fail("import circle: " + " -> ".join([*path[path.index(name):], name]))
        if name in done:
            return
        for dep in sorted(graph[name]):
            visit(dep, [*path, name])
        done.add(name)

    for name in sorted(graph):
        visit(name, [])
