"""Merge the job folders of a Hydra multirun into one table per name, overrides as columns.

``python -m pipelines.aggregate <sweep_dir> [--pipeline pipelines.fig6] [--outputs DIR]`` reads
every job folder (``<sweep_dir>/<job number>/`` with ``.hydra/overrides.yaml``), concatenates
each table name over the jobs with a ``job`` column and one column per override (``beta_0=2.5``
becomes a column ``beta_0`` holding 2.5), writes the merged tables to ``<sweep_dir>/<name>.csv``
and ``<outputs>/results/<FIGURE>/``, then draws the figures and checks the claims exactly like a
single run. The pipeline module is read from the jobs' ``pipeline.json`` unless given.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import logging
import os
import sys
import time
from pathlib import Path
from typing import Any

import pandas as pd
import yaml
from hydra.core.override_parser.overrides_parser import OverridesParser

import pipelines
from pipelines.framework import read_csv
from pipelines.framework.files import refused_writes_exit
from pipelines.framework.outputs import PIPELINE_FILE, publish, write_tables
from pipelines.report import PROVENANCE_FILE, build_report, record_provenance

log = logging.getLogger(__name__)


def job_folders(sweep_dir: str | os.PathLike) -> list[Path]:
    """The job folders of a multirun (those holding ``.hydra/overrides.yaml``), in job order."""
    folders = [
        path for path in Path(sweep_dir).iterdir()
        if path.is_dir() and (path / ".hydra" / "overrides.yaml").exists()
    ]
    return sorted(folders, key=lambda path: (not path.name.isdigit(), _job_number(path), path.name))


def _job_number(path: Path) -> int:
    return int(path.name) if path.name.isdigit() else -1


def _column_value(value: Any) -> Any:
    return value if value is None or isinstance(value, str | int | float | bool) else str(value)


def job_overrides(job_dir: str | os.PathLike) -> dict[str, Any]:
    """A job's command-line overrides as ``{key: value}`` (``+key`` and ``key`` alike; values
    parsed as Hydra parses them, lists and dicts as their text)."""
    path = Path(job_dir) / ".hydra" / "overrides.yaml"
    lines = yaml.safe_load(path.read_text(encoding="utf-8")) or []
    overrides = OverridesParser.create().parse_overrides(lines)
    return {
        override.key_or_group: _column_value(override.value())
        for override in overrides
        if not override.is_delete()
    }


def _with_overrides(table: pd.DataFrame, job: str, overrides: dict[str, Any]) -> pd.DataFrame:
    table = table.copy()
    columns = {"job": job, **overrides}
    # A column the table already has (a task key that is also swept) is kept: it is the value
    # the job actually used.
    new = [(key, value) for key, value in columns.items() if key not in table.columns]
    for position, (key, value) in enumerate(new):
        table.insert(position, key, value)
    return table


def aggregate_multirun(sweep_dir: str | os.PathLike) -> dict[str, pd.DataFrame]:
    """Merge every job's ``<name>.csv`` into one table per name, with ``job`` and override
    columns in front. Jobs without a table (a failed job) are skipped for that table."""
    folders = job_folders(sweep_dir)
    if not folders:
        raise FileNotFoundError(f"{sweep_dir}: no job folders with .hydra/overrides.yaml")
    parts: dict[str, list[pd.DataFrame]] = {}
    for folder in folders:
        overrides = job_overrides(folder)
        for path in sorted(folder.glob("*.csv")):
            table = _with_overrides(read_csv(path), folder.name, overrides)
            parts.setdefault(path.stem, []).append(table)
    return {name: pd.concat(tables, ignore_index=True) for name, tables in parts.items()}


def sweep_provenance(sweep_dir: str | os.PathLike, folder: str | os.PathLike) -> Path:
    """``record_provenance`` for a merged multirun: every job's config, the first job's commit,
    the wall time from the earliest job's start to now."""
    configs, starts, commits = [], [], []
    for job in job_folders(sweep_dir):
        configs.append(job / ".hydra" / "config.yaml")
        record_path = job / PROVENANCE_FILE
        if record_path.exists():
            record = json.loads(record_path.read_text(encoding="utf-8"))
            starts.append(float(record["started_epoch"]))
            commits.append(record["commit"])
    return record_provenance(folder, configs, min(starts, default=time.time()),
                             commit=commits[0] if commits else None)


def _pipeline_module_name(sweep_dir: Path) -> str:
    for folder in job_folders(sweep_dir):
        description = folder / PIPELINE_FILE
        if description.exists():
            name = json.loads(description.read_text(encoding="utf-8"))["module"]
            # a saved file names code to import: only a pipeline module, unless --pipeline says
            if not name.startswith("pipelines."):
                raise FileNotFoundError(f"{description}: names {name!r}; pass --pipeline")
            return name
    raise FileNotFoundError(f"{sweep_dir}: no job wrote {PIPELINE_FILE}; pass --pipeline")


def _check_jobs_made_by(sweep_dir: Path, module) -> None:
    """A ``--pipeline`` other than the one the jobs ran would plot and check foreign tables."""
    for folder in job_folders(sweep_dir):
        description = folder / PIPELINE_FILE
        if description.exists():
            made_by = json.loads(description.read_text(encoding="utf-8"))["module"]
            if made_by != module.__name__:
                raise FileNotFoundError(f"--pipeline: got {module.__name__!r}, but job "
                                        f"{folder.name} ran {made_by!r}; allowed: {made_by}")


def _outputs_of(sweep_dir: Path) -> str:
    for folder in job_folders(sweep_dir):
        config = yaml.safe_load((folder / ".hydra" / "config.yaml").read_text(encoding="utf-8"))
        outputs = (config or {}).get("paths", {}).get("outputs")
        if outputs:
            return str(outputs)
    return "outputs"


def _pipeline_names() -> list[str]:
    """The pipelines: the modules and packages of ``pipelines`` that define ``FIGURE``."""
    root = Path(next(iter(pipelines.__path__)))
    candidates = [path for path in root.iterdir() if not path.name.startswith("_") and (
        path.suffix == ".py" or (path / "__init__.py").exists())]
    return sorted(path.stem for path in candidates
                  if "\nFIGURE = " in (path if path.suffix == ".py" else path / "__init__.py")
                  .read_text(encoding="utf-8"))
_SWEEP_HINT = "a multirun folder (hydra.sweep.dir, e.g. outputs/multiruns/<pipeline>/<time>)"


def _import_pipeline(name: str):
    """``pipelines.fig6``, a short ``fig6`` meaning ``pipelines.fig6``, or any module."""
    if "." not in name and importlib.util.find_spec(f"pipelines.{name}") is not None:
        name = f"pipelines.{name}"
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as error:
        if error.name is None or not name.startswith(error.name):
            raise  # the module exists but one of its imports is missing
        raise FileNotFoundError(f"--pipeline: no module {name!r}; allowed: one of "
                                f"{', '.join(_pipeline_names())}, or an importable module"
                                ) from None


def _check_sweep_dir(sweep_dir: Path) -> None:
    if not sweep_dir.is_dir():
        raise FileNotFoundError(f"{sweep_dir}: no such folder; allowed: {_SWEEP_HINT}")
    if not (sweep_dir / "multirun.yaml").exists():
        raise FileNotFoundError(
            f"{sweep_dir}: not a multirun folder (no multirun.yaml); allowed: {_SWEEP_HINT}")


@refused_writes_exit()  # a read-only or full outputs folder: one line, exit 2
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep_dir", type=Path, help="the multirun folder (hydra.sweep.dir)")
    parser.add_argument("--pipeline", help="pipeline module, e.g. pipelines.fig6 or fig6")
    parser.add_argument("--outputs", help="outputs folder (default: the jobs' paths.outputs)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        _check_sweep_dir(args.sweep_dir)
        tables = aggregate_multirun(args.sweep_dir)
        module = _import_pipeline(args.pipeline or _pipeline_module_name(args.sweep_dir))
        _check_jobs_made_by(args.sweep_dir, module)
    except FileNotFoundError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    write_tables(tables, args.sweep_dir)
    log.info("merged %d jobs into %s", len(job_folders(args.sweep_dir)), args.sweep_dir)
    # Like a single run, failed claims do not fail the command: `pipelines.verify` does.
    outputs = args.outputs or _outputs_of(args.sweep_dir)
    publish(module, tables, outputs,
            provenance=lambda folder: sweep_provenance(args.sweep_dir, folder))
    sweep_provenance(args.sweep_dir, Path(outputs) / "results" / module.FIGURE)
    build_report(outputs)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
