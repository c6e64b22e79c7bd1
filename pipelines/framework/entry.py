"""The Hydra entry of a figure: validate, run, write, draw, check, report.

A pipeline module defines ``FIGURE``, ``validate(cfg)``, ``run(cfg) -> dict[str, DataFrame]``
(a "results" table is required), ``plot(tables) -> dict[str, Figure]`` and
``claims(tables) -> list[Claim]``, and ends with::

    main = hydra_entry(__name__, config_name="<pipeline>")
    if __name__ == "__main__":
        main()

A run then goes: validate (a :class:`ConfigError` prints ``error: <message>``, exits 2 and
leaves nothing written) -> ``run`` -> every table as ``<name>.csv`` in the Hydra run folder
(next to ``.hydra/config.yaml``) and in ``<paths.outputs>/results/<FIGURE>/`` -> the figures
in ``<paths.outputs>/figures/`` -> the claims merged into ``<paths.outputs>/report/claims.csv``
-> ``<paths.outputs>/report/index.html``. A job of a Hydra multirun writes its tables only;
``python -m pipelines.aggregate`` merges the jobs and does the rest.
"""

from __future__ import annotations

import contextlib
import functools
import importlib
import logging
import shutil
import sys
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode

from pipelines.framework.claims import Claim
from pipelines.framework.config import lookup
from pipelines.framework.files import refused_writes_exit
from pipelines.framework.outputs import check_tables, publish, write_job_description, write_tables
from pipelines.framework.resources import check_jobs
from pipelines.framework.signals import interruptible
from pipelines.framework.validation import CONF_DIR, ConfigError
from pipelines.framework.workers import workers_die_with_parent
from pipelines.report import build_report, record_provenance

log = logging.getLogger(__name__)

# When this process imported the framework: the first job of a process counts its wall time from
# here (Python's imports included), a later job of the same launcher worker from its own start.
_IMPORTED = time.time()
_FIRST_JOB = [True]


def _forget_log_files_under(folder: Path) -> None:
    """Close Hydra's job log file when it lives in a folder about to be removed."""
    root = logging.getLogger()
    for handler in list(root.handlers):
        filename = getattr(handler, "baseFilename", None)
        if filename and Path(filename).resolve().is_relative_to(folder.resolve()):
            handler.close()
            root.removeHandler(handler)


# The folders above which a failed run removes nothing: the outputs folder named on the command
# line (or the default), if it existed before Hydra started, else its first existing ancestor.
_EXISTING_BEFORE_RUN: dict[Path, Path] = {}


def _remember_existing_folders(arguments: list[str]) -> None:
    values = [argument.split("=", 1)[1] for argument in arguments
              if argument.lstrip("+").startswith("paths.outputs=")]
    outputs = Path(values[-1] if values else "outputs").resolve()
    existing = outputs
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    _EXISTING_BEFORE_RUN[outputs] = existing


def _remove_empty_folders(folder: Path, stop: Path) -> None:
    while folder != stop and folder.is_relative_to(stop) and not any(folder.iterdir()):
        folder.rmdir()
        folder = folder.parent


def _remove_run_folder(run_dir: Path, outputs: Path | None) -> None:
    """Remove the run folder Hydra created for this run, and the folders it left empty, never
    one that existed before the run (``outputs`` when it did, or the working directory)."""
    outputs = (outputs or Path.cwd()).resolve()
    run_dir = run_dir.resolve()
    if not run_dir.is_relative_to(outputs) or run_dir == outputs:
        return
    _forget_log_files_under(run_dir)
    shutil.rmtree(run_dir, ignore_errors=True)
    with contextlib.suppress(OSError):  # a folder that cannot be written cannot be emptied
        _remove_empty_folders(run_dir.parent, _EXISTING_BEFORE_RUN.get(outputs, outputs))


def _outputs_or_none(cfg: Any) -> Path | None:
    value = lookup(cfg, "paths.outputs", default=None)
    return Path(value) if isinstance(value, str) and value.strip() else None


def _abort(error: ConfigError, run_dir: Path, cfg: Any) -> None:
    _remove_run_folder(run_dir, _outputs_or_none(cfg))
    print(f"error: {error}", file=sys.stderr, flush=True)
    raise SystemExit(2)


def execute(module: ModuleType, cfg: Any) -> list[Claim] | None:
    """One Hydra job of a pipeline ``module`` (called by the entry ``hydra_entry`` returns).

    A write the file system refuses (read-only, no permission, disk full) ends the job with one
    line and exit code 2, its run folder removed.
    """
    started = _IMPORTED if _FIRST_JOB[0] else time.time()
    _FIRST_JOB[0] = False
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    with refused_writes_exit(lambda: _remove_run_folder(run_dir, _outputs_or_none(cfg))):
        return _job(module, cfg, run_dir, started)


def _job(module: ModuleType, cfg: Any, run_dir: Path, started: float) -> list[Claim] | None:
    try:
        config = module.validate(cfg)  # the validated model: what the pipeline works on
        # a pipeline may find a bad value only once it builds its objects
        tables = check_tables(module.run(config), module)
    except ConfigError as error:
        _abort(error, run_dir, cfg)
    write_tables(tables, run_dir)
    log.info("tables: %s", ", ".join(str(run_dir / f"{name}.csv") for name in tables))
    config = run_dir / ".hydra" / "config.yaml"
    if HydraConfig.get().mode == RunMode.MULTIRUN:
        write_job_description(run_dir, module)
        record_provenance(run_dir, [config], started)
        return None
    claims = publish(module, tables, cfg.paths.outputs,
                     provenance=lambda folder: record_provenance(folder, [config], started))
    record_provenance(Path(cfg.paths.outputs) / "results" / module.FIGURE, [config], started)
    build_report(cfg.paths.outputs)  # again, now with this run's provenance
    return claims


def _importable_name(name: str) -> str:
    """``"__main__"`` under ``python -m pipelines.x`` becomes ``"pipelines.x"``: a launcher
    running jobs in other processes (joblib, submitit) must import the module by that name."""
    if name == "__main__":
        spec = getattr(sys.modules.get("__main__"), "__spec__", None)
        if spec is not None and spec.name:
            return spec.name
    return name


def _pipeline_module(name: str) -> ModuleType:
    """The pipeline module by its importable name, even when it is running as ``__main__``:
    its task functions then reach joblib workers by reference (``pipelines.x.fn``), not by
    value, so module-level caches and imports work in the workers as in the parent."""
    return importlib.import_module(name)


def hydra_entry(pipeline: str, config_name: str) -> Callable[[], Any]:
    """The ``main`` of a pipeline: a ``@hydra.main`` function on ``conf/<config_name>.yaml``.

    ``pipeline`` is the pipeline module's ``__name__`` (``"__main__"`` under ``python -m``
    works too); the module is looked up when the job starts, after it has been fully defined,
    by its importable name, so jobs launched in other processes find it.
    """
    name = _importable_name(pipeline)

    @hydra.main(config_path=str(CONF_DIR), config_name=config_name, version_base="1.3")
    def hydra_main(cfg) -> list[Claim] | None:
        return execute(_pipeline_module(name), cfg)

    @functools.wraps(hydra_main)
    def main(*arguments, **keywords):
        # SIGTERM (kill, timeout, scancel) ends the run as Ctrl-C does, workers included
        with interruptible():
            return _validated_then_run(hydra_main, name, config_name, arguments, keywords)

    return main


def _validated_then_run(hydra_main, name: str, config_name: str, arguments, keywords):
    # Hydra creates the outputs folder before the config can be validated: note what already
    # exists, so a run stopped by a bad config removes exactly what it created.
    _remember_existing_folders(sys.argv[1:])
    try:
        # every job of a multirun is checked before the first one starts, so a bad value in
        # the sweep leaves no sweep folder and no half-finished sweep behind
        check_jobs(CONF_DIR, config_name, sys.argv[1:], lambda: _pipeline_module(name))
    except ConfigError as error:
        print(f"error: {error}", file=sys.stderr, flush=True)
        raise SystemExit(2) from None
    # every joblib pool of the run (run_tasks, a pipeline's own Parallel, Hydra's joblib
    # launcher) has workers that die with this process, even when it is SIGKILLed; set up only
    # for a valid config, so that a refused one never imports joblib
    with workers_die_with_parent():
        return hydra_main(*arguments, **keywords)
