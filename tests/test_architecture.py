"""The shape of the code, checked statically: the layers, no import cycles, module and
function sizes in verify/validated, public names only between modules of tests.

``python tests/test_architecture.py`` prints the import graph's cycles (none) and the
layer violations (none): the command docs/design.md shows.
"""
from __future__ import annotations

import ast
import sys
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("hybrid", "verify", "reports", "models")
ALLOWED = {"hybrid": {"hybrid"}, "verify": {"hybrid", "verify"},
           "reports": {"hybrid", "verify", "reports"}, "models": {"hybrid", "models"}}
"""Which of the toolkit's packages a package may import (hybrid <- verify <- reports;
a model imports only hybrid)."""


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: Path) -> list[tuple[str, int, list[str]]]:
    """Every import of a file (top level and inside functions): (module, line, names)."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out += [(alias.name, node.lineno, []) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package
            for _ in range(max(node.level - 1, 0)):
                base = base.rpartition(".")[0]
            module = (f"{base}.{node.module}" if node.module else base) if node.level \
                else node.module
            out.append((module, node.lineno, [a.name for a in node.names]))
    return out


def import_graph() -> nx.DiGraph:
    """Modules of the toolkit's packages and the toolkit modules each imports."""
    files = [p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")]
    modules = {_module_name(p): p for p in files}
    graph = nx.DiGraph()
    for name, path in modules.items():
        graph.add_node(name)
        for target, _, names in _imports(path):
            candidates = [f"{target}.{n}" for n in names] + [target]
            for candidate in candidates:
                if candidate in modules and candidate != name:
                    graph.add_edge(name, candidate)
                    break
    return graph


def cycles(graph: nx.DiGraph) -> list[list[str]]:
    """Import cycles, ignoring a package's import of its own submodules (``__init__``
    re-exporting them, which Python resolves without a cycle)."""
    g = graph.copy()
    g.remove_edges_from([(a, b) for a, b in graph.edges if b.startswith(a + ".")])
    return [c for c in nx.simple_cycles(g)]


def layer_violations() -> list[str]:
    out = []
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            for target, line, _ in _imports(path):
                top = target.split(".")[0]
                if top in PACKAGES and top not in ALLOWED[pkg]:
                    out.append(f"{path.relative_to(ROOT)}:{line} imports {target}")
    return out


def test_the_packages_import_in_one_direction_only():
    assert layer_violations() == []


def test_no_module_imports_itself_back_through_others():
    assert cycles(import_graph()) == []


def test_validated_runs_have_small_modules_and_functions():
    for path in sorted((ROOT / "verify" / "validated").glob("*.py")):
        text = path.read_text(encoding="utf-8")
        assert text.count("\n") <= 500, path.name
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                assert length <= 60, f"{path.name}: {node.name} has {length} lines"


@pytest.mark.parametrize("folder", ["tests", "benchmarks"])
def test_tests_and_benchmarks_use_public_names_only(folder):
    found = []
    for path in sorted((ROOT / folder).glob("*.py")):
        for target, line, names in _imports(path):
            if not target or target.split(".")[0] not in PACKAGES:
                continue
            private = [n for n in names if n.startswith("_")]
            if private or any(part.startswith("_") and part != "__init__"
                              for part in target.split(".")):
                found.append(f"{path.name}:{line} {target} {private}")
    assert found == []


if __name__ == "__main__":  # python tests/test_architecture.py
    sys.path.insert(0, str(ROOT))
    print("import cycles:", cycles(import_graph()) or "none")
    print("layer violations:", layer_violations() or "none")
