"""The package's layout: no import cycles, no public name that shadows its own module."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import gaitplan

ROOT = Path(gaitplan.__file__).parent


def _modules() -> dict[str, Path]:
    """Every module of the package: dotted name -> file."""
    out = {}
    for path in ROOT.rglob("*.py"):
        parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _module_level_imports(path: Path, modules: dict[str, Path]) -> set[str]:
    """The package's modules that ``path`` imports when it runs (not in functions, not under
    ``if TYPE_CHECKING``); ``from a.b import c`` counts a.b.c when c is a module."""
    found: set[str] = set()

    def visit(body):
        for node in body:
            if isinstance(node, ast.Import):
                found.update(a.name for a in node.names if a.name in modules)
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                if node.module in modules:
                    found.add(node.module)
                found.update(
                    f"{node.module}.{a.name}"
                    for a in node.names
                    if f"{node.module}.{a.name}" in modules
                )
            elif isinstance(node, ast.If) and not _is_type_checking(node):
                visit(node.body)
                visit(node.orelse)
            elif isinstance(node, ast.Try):
                visit(node.body)
                for h in node.handlers:
                    visit(h.body)
                visit(node.orelse)
                visit(node.finalbody)

    visit(ast.parse(path.read_text()).body)
    return found


def test_no_import_cycles_at_module_level():
    """The graph of module-level imports between the package's modules has no cycle (a module
    importing itself back through others would see the other half-initialised)."""
    modules = _modules()
    graph = {name: _module_level_imports(path, modules) - {name} for name, path in modules.items()}
    assert graph["gaitplan.scoring.problem"]  # the scan sees imports
    state: dict[str, int] = {}  # 1 on the current path, 2 done
    cycles = []

    def dfs(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append([*path[path.index(nxt) :], nxt])
            elif nxt not in state:
                dfs(nxt, [*path, nxt])
        state[node] = 2

    for name in sorted(graph):
        if name not in state:
            dfs(name, [name])
    assert not cycles, " | ".join(" -> ".join(c) for c in cycles)


def test_no_public_name_shadows_its_own_module():
    """In every package, each submodule's name refers to that submodule after importing them
    all: no function or class re-exported under the name of its module."""
    names = [n for n in _modules() if not n.endswith("__main__")]  # __main__ runs the CLI
    for name in names:
        importlib.import_module(name)
    bad = []
    for name in names:
        package, _, leaf = name.rpartition(".")
        if not package:
            continue
        pkg = importlib.import_module(package)
        if getattr(pkg, leaf, None) is not importlib.import_module(name):
            bad.append(f"{package}.{leaf}")
    assert not bad, bad
