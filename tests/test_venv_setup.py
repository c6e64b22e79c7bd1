"""The set-up of `make test` and `make reproduce`: scripts/venv.sh builds, checks and repairs .venv.

Each test copies scripts/venv.sh into a small project of its own (a lock that pins one small
package, a pyproject with no dependencies) and runs it as the Makefile does,
``scripts/venv.sh PYTHON .venv``: a missing venv is built and stamped; one whose last build did
not finish, or whose lock or interpreter changed, is rebuilt from scratch; an up-to-date one is
left alone; a Python that is too old is one line naming the version needed.
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# Debian's python3 is what CI builds the real venv with; any Python >= 3.11.2 serves here
BASE_PYTHON = "/usr/bin/python3" if Path("/usr/bin/python3").exists() else sys.executable
PYPROJECT = """[build-system]
requires = ["setuptools>=68"]
build-backend = "setuptools.build_meta"

[project]
name = "tiny"
version = "0.1.0"

[tool.setuptools]
py-modules = []
"""


def project(tmp_path: Path, lock: str = "") -> Path:
    folder = tmp_path / "project"
    (folder / "scripts").mkdir(parents=True)
    shutil.copy(ROOT / "scripts" / "venv.sh", folder / "scripts" / "venv.sh")
    (folder / "pyproject.toml").write_text(PYPROJECT)
    (folder / "requirements.lock").write_text(lock)
    return folder


def setup(folder: Path, python: str = BASE_PYTHON) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", "scripts/venv.sh", python, ".venv"], cwd=folder,
                          capture_output=True, text=True, timeout=600,
                          env={**os.environ, "PIP_DISABLE_PIP_VERSION_CHECK": "1"})


def stamp(folder: Path) -> str:
    return (folder / ".venv" / ".installed").read_text()


@pytest.mark.slow
def test_the_venv_is_built_left_alone_rebuilt_when_stale_and_repaired_after_a_failure(tmp_path):
    """The README's `make test` on a fresh clone first: no PYTHON and no stamp yet, so the
    python3 on PATH builds it; then the same interpreter, named or not, as the Makefile runs it."""
    folder = project(tmp_path)
    python3 = shutil.which("python3")
    assert python3 is not None
    first = setup(folder, "")
    assert first.returncode == 0, first.stderr
    assert stamp(folder).splitlines()[-1] == "status ok"
    version = subprocess.run([python3, "-c", "import platform; print(platform.python_version())"],
                             capture_output=True, text=True, check=True).stdout.strip()
    assert stamp(folder).splitlines()[0].startswith(f"python {version} ")
    assert "requirements.lock" in stamp(folder)
    marker = folder / ".venv" / "marker"
    marker.write_text("kept")
    again = setup(folder, python3)
    assert again.returncode == 0 and again.stderr == ""
    assert marker.exists()  # up to date: nothing was rebuilt
    unnamed = setup(folder, "")  # `make test` without PYTHON: the interpreter that built it
    assert unnamed.returncode == 0 and unnamed.stderr == ""
    assert marker.exists()

    (folder / "requirements.lock").write_text("# a new lock\n")
    rebuilt = setup(folder, python3)
    assert rebuilt.returncode == 0, rebuilt.stderr
    assert "rebuilding" in rebuilt.stderr and "requirements.lock" in rebuilt.stderr
    assert not marker.exists()  # rebuilt from scratch

    # a build that fails (a package no index has) stays on record as unfinished ...
    (folder / "requirements.lock").write_text("no-such-package-of-rrc==0.0.0\n")
    failed = setup(folder, python3)
    assert failed.returncode != 0
    assert stamp(folder).splitlines()[-1] == "status building"
    # ... and the next run rebuilds it, even with the lock it had before
    (folder / "requirements.lock").write_text("# a new lock\n")
    repaired = setup(folder, python3)
    assert repaired.returncode == 0, repaired.stderr
    assert "rebuilding" in repaired.stderr
    assert stamp(folder).splitlines()[-1] == "status ok"


def fake_python(tmp_path: Path, version: str) -> str:
    """An executable that answers as a Python of ``version`` would to the script's checks."""
    path = tmp_path / f"python{version}"
    major, minor, micro = (int(part) for part in version.split("."))
    path.write_text(f"""#!{sys.executable}
import sys
sys.version_info = ({major}, {minor}, {micro}, "final", 0)
import platform
platform.python_version = lambda: "{version}"
if sys.argv[1] == "-c":
    exec(sys.argv[2])
""")
    path.chmod(path.stat().st_mode | stat.S_IEXEC)
    return str(path)


def test_a_python_that_is_too_old_is_one_line_naming_the_version_needed(tmp_path):
    folder = project(tmp_path)
    result = setup(folder, fake_python(tmp_path, "3.10.12"))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "3.10.12" in lines[0] and "3.11.2" in lines[0]
    assert not (folder / ".venv").exists()


def test_a_missing_interpreter_is_one_line(tmp_path):
    folder = project(tmp_path)
    result = setup(folder, str(tmp_path / "no-python"))
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1 and "not found" in result.stderr


def test_make_clean_keeps_the_venvs_bytecode():
    makefile = (ROOT / "Makefile").read_text()
    clean = makefile.split("\nclean:", 1)[1].split("\n\n", 1)[0]
    finds = [line for line in clean.splitlines() if "__pycache__" in line]
    assert finds and all("-path ./$(VENV) -prune" in line for line in finds)
