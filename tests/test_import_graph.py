"""Imports go one way only: no circle among the modules of a package.

Every module of the package is parsed with ``ast`` (nothing is imported), and every
``import <package>...`` and ``from <package>... import ...``, relative ones and those inside
functions included, becomes an edge to the module it names. A name imported from a package
(``from pipelines import fig2``) is an edge to that submodule when it is one, else to the
package's ``__init__``.
"""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

import pytest


def package_modules(root: Path, package: str) -> dict[str, Path]:
    """Module name -> file, for every ``.py`` file under ``root`` (the package's folder)."""
    modules = {}
    for path in sorted(root.rglob("*.py")):
        parts = [package, *path.relative_to(root).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts.pop()
        modules[".".join(parts)] = path
    return modules


def _absolute(node: ast.ImportFrom, module: str, is_package: bool) -> str:
    """The module ``from <...> import`` names, a relative one resolved against ``module``."""
    if not node.level:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _named(node: ast.AST, module: str, is_package: bool) -> list[str]:
    """The dotted names an import statement imports: each module of an ``import``, each
    ``<module>.<name>`` of a ``from <module> import <name>``."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    if isinstance(node, ast.ImportFrom):
        source = _absolute(node, module, is_package)
        return [f"{source}.{alias.name}" for alias in node.names]
    return []


def _resolved(name: str, modules: dict[str, Path]) -> str | None:
    """The deepest module of the package that ``name`` is or lies in; None outside it."""
    parts = name.split(".")
    for end in range(len(parts), 0, -1):
        candidate = ".".join(parts[:end])
        if candidate in modules:
            return candidate
    return None


def import_graph(root: Path, package: str) -> dict[str, set[str]]:
    """Module -> the modules of the same package it imports (anywhere in its source)."""
    modules = package_modules(root, package)
    graph = {}
    for module, path in modules.items():
        is_package = path.name == "__init__.py"
        targets = {_resolved(name, modules)
                   for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path)))
                   for name in _named(node, module, is_package)}
        graph[module] = {target for target in targets if target and target != module}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One circle of imports (``[a, b, ..., a]``), or None when the graph has none."""
    state: dict[str, str] = {}  # "open" while on the current path, "done" once explored
    path: list[str] = []

    def visit(module: str) -> list[str] | None:
        state[module], path[len(path):] = "open", [module]
        for target in sorted(graph.get(module, ())):
            if state.get(target) == "open":
                return path[path.index(target):] + [target]
            if target not in state and (cycle := visit(target)):
                return cycle
        state[module] = "done"
        path.pop()
        return None

    for module in sorted(graph):
        if module not in state and (cycle := visit(module)):
            return cycle
    return None


def _root(package: str) -> Path:
    spec = importlib.util.find_spec(package)
    return Path(next(iter(spec.submodule_search_locations)))


@pytest.mark.parametrize("package", ["rrc", "pipelines"])
def test_no_import_circle(package):
    graph = import_graph(_root(package), package)
    assert len(graph) > 1
    cycle = find_cycle(graph)
    assert cycle is None, f"an import circle in {package}: {' -> '.join(cycle)}"


def _write(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


def test_a_circle_through_a_function_level_and_a_relative_import_is_found(tmp_path):
    root = _write(tmp_path / "package", {
        "__init__.py": "",
        "low.py": "def f():\n    from package.high import g\n",
        "middle.py": "from . import low\n",
        "high.py": "from .middle import something\nimport os\n",
        "sub/__init__.py": "",
        "sub/leaf.py": "from .. import middle\nfrom ..sub import leaf as same\n",
    })
    graph = import_graph(root, "package")
    assert graph["package.sub.leaf"] == {"package.middle"}  # its own name is no edge
    assert graph["package.high"] == {"package.middle"}
    assert find_cycle(graph) == ["package.high", "package.middle", "package.low", "package.high"]


def test_names_imported_from_a_package_are_edges_to_the_package_or_its_submodule(tmp_path):
    root = _write(tmp_path / "package", {
        "__init__.py": "from package.core import thing\n",
        "core.py": "thing = 1\n",
        "user.py": "from package import thing, core\n",
    })
    graph = import_graph(root, "package")
    assert graph["package.user"] == {"package", "package.core"}
    assert graph["package"] == {"package.core"}
    assert find_cycle(graph) is None
