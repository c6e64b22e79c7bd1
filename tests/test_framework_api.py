"""The figures use the framework through its public names only.

Every figure module (``pipelines/*.py`` and the modules of the figure packages
``pipelines/*/``, the framework itself aside) is parsed with ``ast``; none may import a private
module (``pipelines._x``, ``pipelines.framework._x``) or a private name (``from ... import _x``)
of the pipelines. ``pipelines.framework`` lists its public API in its ``__init__``, and each name
there resolves to the object of the module it names.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

import pipelines
import pipelines.framework as framework

ROOT = Path(next(iter(pipelines.__path__)))


def figure_modules() -> list[Path]:
    """Every module of ``pipelines/`` but the framework's."""
    return sorted(path for path in ROOT.rglob("*.py")
                  if path.relative_to(ROOT).parts[0] != "framework")


def private_imports(path: Path) -> list[str]:
    """``module`` or ``module.name`` for every private module or name of the pipelines that
    ``path`` imports (anywhere in its source)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            modules = [(alias.name, None) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            modules = [(node.module, alias.name) for alias in node.names]
        else:
            continue
        for module, name in modules:
            if module.split(".")[0] != "pipelines":
                continue
            parts = module.split(".") + ([name] if name else [])
            private = [part for part in parts if part.startswith("_") and not part.endswith("__")]
            if private:
                found.append(".".join(parts))
    return found


def test_the_scan_covers_the_figures():
    names = {path.relative_to(ROOT).as_posix() for path in figure_modules()}
    assert {"fig3.py", "fig4/__init__.py", "fig2/__init__.py", "linear_domain/__init__.py",
            "report.py"} <= names
    assert not any(name.startswith("framework/") for name in names)


@pytest.mark.parametrize("path", figure_modules(),
                         ids=lambda path: path.relative_to(ROOT).as_posix())
def test_no_figure_imports_a_private_name(path):
    assert private_imports(path) == []


def test_the_scan_finds_private_imports(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("from pipelines._tasks import run_tasks\nimport pipelines._validation\n"
                     "from pipelines.framework._hidden import x\n"
                     "from pipelines.framework.resources import _paths_only\n"
                     "from pipelines.framework import run_tasks\n"
                     "from pipelines._lava import Lava\nimport pipelines.fig4.__main__\n")
    assert private_imports(probe) == ["pipelines._tasks.run_tasks", "pipelines._validation",
                                      "pipelines.framework._hidden.x",
                                      "pipelines.framework.resources._paths_only",
                                      "pipelines._lava.Lava"]


def test_every_public_name_of_the_framework_is_its_module_s():
    assert framework.__all__ and set(framework.__all__) <= set(dir(framework))
    for name in framework.__all__:
        module = importlib.import_module(f"pipelines.framework.{framework._HOME[name]}")
        assert getattr(framework, name) is getattr(module, name), name
    with pytest.raises(AttributeError, match="no_such_name"):
        framework.no_such_name  # noqa: B018


def test_the_library_imports_nothing_of_the_pipelines():
    import rrc

    library = Path(next(iter(rrc.__path__)))
    for path in sorted(library.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            names = ([alias.name for alias in node.names] if isinstance(node, ast.Import) else
                     [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            assert not any(name.split(".")[0] == "pipelines" for name in names), path
