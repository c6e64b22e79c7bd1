"""The library's shape: what `import rrc` loads, and one place for each concept."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_importing_rrc_loads_neither_pandas_nor_matplotlib_nor_config_tools():
    modules = ("rrc", "rrc.envs.gridworld", "rrc.envs.gridworld.planning",
               "rrc.envs.gridworld.feedback", "rrc.envs.gridworld.lava", "rrc.envs.arm",
               "rrc.meta", "rrc.misspecification", "rrc.stats")
    code = (f"import sys\nfor name in {modules!r}: __import__(name)\n"
            "print(sorted(m for m in ('pandas', 'matplotlib', 'hydra', 'omegaconf', 'pydantic', "
            "'joblib') if m in sys.modules))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True, cwd=ROOT).stdout.strip()
    assert loaded == "[]"


def test_no_isinstance_dispatch_on_beliefs_outside_the_belief_modules():
    # (a config schema may share a belief's name: pipelines/study/config.py's GridBelief)
    pattern = re.compile(r"isinstance\((?![^,)]*config)[^)]*"
                         r"\b(GridBelief|Belief|FeasibleSet|ParticleBelief)\b")
    allowed = {ROOT / "rrc" / "belief.py", ROOT / "rrc" / "particles.py"}
    offenders = [f"{path.relative_to(ROOT)}:{number}"
                 for folder in ("rrc", "pipelines") for path in (ROOT / folder).rglob("*.py")
                 if path not in allowed
                 for number, line in enumerate(path.read_text().splitlines(), 1)
                 if pattern.search(line)]
    assert offenders == []


def test_experiments_are_not_in_the_library():
    """Figure code lives with its pipeline: no module of rrc names a figure's methods or study."""
    library = {path.relative_to(ROOT / "rrc").as_posix() for path in (ROOT / "rrc").rglob("*.py")}
    assert not {name for name in library if name.startswith("plotting/")}
    assert not {"active.py", "envs/arm_study.py", "envs/arm_scenes.py", "envs/arm/study.py",
                "envs/arm/scenes.py"} & library


def test_no_module_or_top_level_name_of_the_library_is_named_for_a_figure():
    """A figure's scenes and constants live with its pipeline (Figure 5's: lava_scenes.py)."""
    figure = re.compile(r"(^|_)(fig|figure)_?\d", re.I)
    named = [f"{path.relative_to(ROOT)}" for path in (ROOT / "rrc").rglob("*.py")
             if figure.search(path.stem)]
    named += [f"{path.relative_to(ROOT)}:{node.lineno} {name}"
              for path in (ROOT / "rrc").rglob("*.py")
              for node in ast.parse(path.read_text(encoding="utf-8")).body
              for name in _defined(node) if figure.search(name)]
    assert named == []


def _defined(node: ast.stmt) -> list[str]:
    """The names a module-level statement defines."""
    if isinstance(node, ast.FunctionDef | ast.ClassDef):
        return [node.name]
    if isinstance(node, ast.Assign | ast.AnnAssign):
        targets = node.targets if isinstance(node, ast.Assign) else [node.target]
        return [target.id for target in targets if isinstance(target, ast.Name)]
    return []


def test_one_definition_of_the_config_folder():
    definitions = [f"{path.relative_to(ROOT)}" for path in (ROOT / "pipelines").rglob("*.py")
                   if re.search(r"^CONF_DIR\s*=", path.read_text(), re.M)]
    assert len(definitions) == 1, definitions
