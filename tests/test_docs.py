"""Docstring examples run, each package shows its entry points, the code cites docs/ only."""

from __future__ import annotations

import doctest
import importlib
import pkgutil
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("satsta", "estimation", "cosim")


def _modules() -> list[str]:
    names = []
    for package in PACKAGES:
        names.append(package)
        pkg = importlib.import_module(package)
        names += [m.name for m in pkgutil.walk_packages(pkg.__path__, f"{package}.")
                  if not m.name.rsplit(".", 1)[-1].startswith("_")]
    return sorted(names)


@pytest.mark.parametrize("name", _modules())
def test_docstring_examples_run(name):
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(module, name):
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"


@pytest.mark.parametrize("package", PACKAGES)
def test_each_package_exports_its_entry_points_with_an_example(package):
    module = importlib.import_module(package)
    assert module.__all__, f"{package}.__all__ is empty"
    missing = [n for n in module.__all__ if not hasattr(module, n)]
    assert not missing, f"{package}.__all__ names what it does not hold: {missing}"
    examples = doctest.DocTestFinder(recurse=False).find(module, package)
    assert sum(len(t.examples) for t in examples) > 0, f"{package} has no docstring example"


def _tracked(*patterns: str) -> list[Path]:
    out = subprocess.run(["git", "ls-files", *patterns], cwd=ROOT, capture_output=True,
                         text=True, check=True).stdout.split()
    return [ROOT / p for p in out]


def test_the_project_cites_its_own_docs_only():
    outside = re.compile(r"NOTES\.md|ARCHITECTURE\.md|NOTES §|NOTES:")
    offenders = [str(p.relative_to(ROOT)) for p in _tracked()
                 if not p.is_relative_to(ROOT / "docs") and p.name != Path(__file__).name
                 and p.is_file() and outside.search(p.read_text(errors="replace"))]
    assert offenders == []


def test_every_docs_link_resolves():
    link = re.compile(r"\]\(([^)#]+\.md)(#[^)]*)?\)")
    for page in (ROOT / "docs").glob("*.md"):
        for target, _ in link.findall(page.read_text()):
            assert (page.parent / target).is_file(), f"{page.name} links to missing {target}"


def test_docs_paths_cited_by_the_code_exist():
    cited = re.compile(r"docs/([a-z_]+\.md)")
    for path in _tracked("*.py", "*.c", "*.h", "*.toml"):
        for name in cited.findall(path.read_text(errors="replace")):
            assert (ROOT / "docs" / name).is_file(), f"{path.relative_to(ROOT)} cites docs/{name}"
