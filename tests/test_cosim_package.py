"""The cosim package's surface, and what its modules load when imported.

Its example and the modules' import graph are checked with the other packages'
(tests/test_docs.py, tests/test_layout.py). Here: names load on first use, and
running and tabulating do not depend on the presentation code. That is read
from the source: ``satsta`` itself loads python-control, and python-control
loads matplotlib, so ``sys.modules`` cannot tell what cosim's own code needs.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import cosim

COSIM = Path(cosim.__file__).resolve().parent


def _module_path(name: str) -> Path | None:
    base = COSIM.parent.joinpath(*name.split("."))
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def _loaded_on_import(name: str) -> set[str]:
    """Every module that importing cosim module ``name`` imports, through cosim's own
    top-level imports (those inside functions or under TYPE_CHECKING wait for their use)."""
    seen: set[str] = set()
    todo = [name]
    while todo:
        current = todo.pop()
        if current in seen:
            continue
        seen.add(current)
        path = _module_path(current)
        if path is None:
            continue
        if path.name == "__init__.py" or "." not in current:
            parents = []
        else:
            parents = [current.rpartition(".")[0]]
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                targets = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            else:
                continue
            todo += [t for t in targets + parents if t.startswith("cosim")]
            seen.update(t for t in targets if not t.startswith("cosim"))
    return seen


def test_public_names_load_on_first_use_and_unknown_ones_fail():
    from cosim import runner, stepper  # submodules import as usual

    assert cosim.run_law is runner.run_law and stepper.ABI_VERSION > 0
    assert set(cosim.__all__) <= set(dir(cosim))
    with pytest.raises(AttributeError, match="no attribute 'nosuch'"):
        cosim.nosuch  # noqa: B018


def test_the_import_closure_is_read_right():
    closure = _loaded_on_import("cosim.report.linear_figures")
    assert "cosim.linear_compare.steps" in closure and "cosim.report.paper" in closure


@pytest.mark.parametrize("module", ["cosim", "cosim.runner", "cosim.results", "cosim.master",
                                    "cosim.report"])
def test_running_and_tabulating_load_no_plotting_code(module):
    closure = _loaded_on_import(module)
    plotting = sorted(m for m in closure if m.startswith("matplotlib"))
    assert plotting == [], f"importing {module} imports {plotting}"
    if module != "cosim.report":
        presentation = sorted(m for m in closure if m.startswith(("cosim.report", "cosim.cli")))
        assert presentation == [], f"importing {module} imports {presentation}"


def test_python_m_runs_a_module_once():
    proc = subprocess.run([sys.executable, "-W", "error", "-m", "cosim.fmu_params", "--help"],
                          capture_output=True, text=True)
    assert proc.returncode == 0 and "RuntimeWarning" not in proc.stderr
