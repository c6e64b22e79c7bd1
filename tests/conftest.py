"""Shared test helpers: composing the real Hydra configs, a temporary outputs folder, and
running a pipeline as a real ``python -m`` subprocess.

Fixtures
--------
outputs_dir
    A fresh, existing ``<tmp_path>/outputs`` folder to pass as ``paths.outputs``.
compose
    ``compose(config_name, *overrides)`` returns the composed config of ``conf/<name>.yaml``
    (through Hydra's compose API, exactly as a command line would see it) with
    ``paths.outputs`` set to ``outputs_dir``, ``n_jobs=1`` and ``progress=false``; later
    overrides win, so ``compose("fig4", "experiment=fig4_smoke", "n_jobs=2")`` works. Call
    ``module.run(module.validate(cfg))`` on it: no Hydra run folder is involved.
run_module
    ``run_module("pipelines.appendix_a", "experiment=appendix_a_smoke", ...)`` runs the module
    in a subprocess from the repository root (``MPLBACKEND=Agg``) with
    ``paths.outputs=<outputs_dir>`` appended (pass ``outputs=None`` to append nothing) and
    returns the ``subprocess.CompletedProcess`` (text mode, stdout and stderr captured). For
    the plain command-line tools (``pipelines.verify --outputs DIR``) pass ``outputs=None``.

Module-level helpers (``from conftest import compose_config, files_under, run_python_module``),
usable in module-scoped fixtures: ``compose_config(config_name, overrides)`` composes without
any fixture, ``run_python_module(module, *arguments)`` is ``run_module`` without the outputs
argument, and ``files_under(folder)`` lists every file below a folder (to check that nothing
was written).
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

# The BLAS thread limits. One thread, as pipelines/__init__ sets for a run, before numpy is first
# imported: an in-process run then gives the same bits as a command-line run with workers (a
# subprocess started without them must set them itself).
BLAS_THREADS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
for _variable in BLAS_THREADS:
    os.environ.setdefault(_variable, "1")

import matplotlib  # noqa: E402
import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

# Property tests draw the same examples on every run of a commit (``derandomize``), so a run of
# ``make test`` fails or passes as the previous one did, and CI cannot fail on a draw that the
# author's run never made. ``HYPOTHESIS_PROFILE=explore make test`` searches afresh, with ten
# times the examples, to find the cases that the fixed draw misses.
settings.register_profile("default", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, max_examples=1000, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

os.environ.setdefault("MPLBACKEND", "Agg")
matplotlib.use("Agg")


def _import_anyio_now() -> None:
    """Import every lazy name of anyio here, in each test process's main thread.

    pytest rewrites the modules of its plugins' packages as they are imported, through
    ``ast.parse``, and anyio (a plugin) imports its parts lazily: a study server's first file
    response imported ``anyio._core._fileio`` in the server's thread. Debian's Python 3.11.2
    shares ``ast.parse``'s recursion counter between threads (CPython gh-106905, fixed in later
    3.11 releases), so that import failed at random with "SystemError: AST constructor
    recursion depth mismatch" and the request with it."""
    try:
        import anyio
    except ImportError:  # the study's extra is not installed
        return
    for name in dir(anyio):
        getattr(anyio, name)


_import_anyio_now()

REPO_ROOT = Path(__file__).resolve().parent.parent
CONF_DIR = REPO_ROOT / "conf"


def compose_config(config_name: str, overrides: Sequence[str] = (), *, hydra_config=False):
    """Compose ``conf/<config_name>.yaml`` with ``overrides`` through Hydra's compose API.

    ``hydra_config=True`` keeps the ``hydra`` node (``return_hydra_config``), to inspect the
    run and sweep folders.
    """
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose(config_name, overrides=list(overrides), return_hydra_config=hydra_config)


def smoke_config(config_name: str, outputs: str | os.PathLike, *overrides: str,
                 hydra_config=False):
    """``conf/<config_name>.yaml`` with its smoke preset, outputs under ``outputs``, in-process
    (``n_jobs=1``) and without progress bars; ``overrides`` come last and win."""
    return compose_config(config_name, [f"experiment={config_name}_smoke",
                                        f"paths.outputs={outputs}", "n_jobs=1", "progress=false",
                                        *overrides], hydra_config=hydra_config)


def files_under(folder: str | os.PathLike) -> list[Path]:
    """Every file below ``folder`` (recursively), sorted; empty when the folder is missing."""
    folder = Path(folder)
    return sorted(path for path in folder.rglob("*") if path.is_file()) if folder.exists() else []


@pytest.fixture
def outputs_dir(tmp_path: Path) -> Path:
    folder = tmp_path / "outputs"
    folder.mkdir()
    return folder


@pytest.fixture
def compose(outputs_dir: Path):
    def compose_with_outputs(config_name: str, *overrides: str):
        defaults = [f"paths.outputs={outputs_dir}", "n_jobs=1", "progress=false"]
        return compose_config(config_name, [*defaults, *overrides])

    return compose_with_outputs


def run_python_module(module: str, *arguments: str, timeout: float = 120,
                      unset: Sequence[str] = ()):
    """``python -m <module> <arguments>`` from the repository root with ``MPLBACKEND=Agg``,
    without the environment variables named in ``unset``."""
    environment = {key: value for key, value in os.environ.items() if key not in unset}
    environment["MPLBACKEND"] = "Agg"
    return subprocess.run(
        [sys.executable, "-m", module, *arguments], cwd=REPO_ROOT, env=environment,
        capture_output=True, text=True, timeout=timeout, check=False,
    )


@pytest.fixture
def run_module(outputs_dir: Path):
    def run(module: str, *arguments: str, outputs: Path | None = outputs_dir, timeout=120):
        extra = [] if outputs is None else [f"paths.outputs={outputs}"]
        return run_python_module(module, *arguments, *extra, timeout=timeout)

    return run
