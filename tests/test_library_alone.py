"""rrc on numpy and scipy alone: every module of the library imports in a venv without extras.

A fresh virtual environment, without pip, sees only requirements.lock's numpy and scipy (this
environment's copies, linked into a folder of their own) and the project's root: every module
under rrc/ then imports, and none of pandas, matplotlib, Hydra, pydantic, joblib or tqdm is
importable there, nor loaded by ``import rrc``. (That `pip install -e .` builds the project is
the set-up's test, tests/test_venv_setup.py, and every `make` target's.)
"""

from __future__ import annotations

import importlib.metadata
import re
import subprocess
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXTRAS = ("pandas", "matplotlib", "hydra", "omegaconf", "pydantic", "joblib", "tqdm")


def locked(name: str) -> str:
    match = re.search(rf"^{name}==(\S+)$", (ROOT / "requirements.lock").read_text(), re.M)
    assert match, f"{name} is not pinned in requirements.lock"
    return f"{name}=={match.group(1)}"


def test_the_library_declares_numpy_and_scipy_alone():
    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = {re.match(r"[A-Za-z0-9_.-]+", requirement).group(0).lower()
             for requirement in project["dependencies"]}
    assert names == {"numpy", "scipy"}
    assert {"pipelines", "study", "docs", "dev", "slurm"} <= set(project["optional-dependencies"])


def _alone(folder: Path) -> Path:
    """``folder`` holding links to this environment's numpy and scipy (packages, bundled
    libraries, metadata) and nothing else; each at its locked version."""
    import numpy

    site = Path(numpy.__file__).resolve().parents[1]
    folder.mkdir()
    for name in ("numpy", "scipy"):
        assert f"{name}=={importlib.metadata.version(name)}" == locked(name)
        [metadata] = site.glob(f"{name}-*.dist-info")
        for path in (site / name, site / f"{name}.libs", metadata):
            if path.exists():
                (folder / path.name).symlink_to(path)
    return folder


def test_every_rrc_module_imports_in_a_venv_with_only_numpy_and_scipy(tmp_path):
    folder = tmp_path / "venv"
    venv.create(folder, with_pip=False)
    python = str(folder / "bin" / "python")
    purelib = subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_paths()"
                              "['purelib'])"], capture_output=True, text=True, check=True,
                             timeout=60).stdout.strip()
    # numpy, scipy and the project (not installed: its root on the path, without its extras)
    (Path(purelib) / "alone.pth").write_text(f"{_alone(tmp_path / 'site')}\n{ROOT}\n")
    probe = f"""
import importlib, pkgutil, sys
import rrc
loaded_by_rrc = sorted(n for n in {EXTRAS!r} if n in sys.modules)
names = [m.name for m in pkgutil.walk_packages(rrc.__path__, "rrc.")]
for name in names:
    importlib.import_module(name)
missing = []
for extra in {EXTRAS!r}:
    try:
        importlib.import_module(extra)
    except ImportError:
        missing.append(extra)
print(len(names), loaded_by_rrc, sorted(missing))
"""
    result = subprocess.run([python, "-c", probe], capture_output=True, text=True, cwd=tmp_path,
                            timeout=300)
    assert result.returncode == 0, result.stderr
    count, loaded, missing = result.stdout.strip().split(" ", 2)
    assert int(count) >= 20  # every module of rrc (it has about 30)
    assert loaded == "[]"
    assert missing == repr(sorted(EXTRAS))  # none of the extras is installed there
