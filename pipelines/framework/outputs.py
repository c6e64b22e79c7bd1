"""What a finished run leaves behind, with the same names for every figure.

``<outputs>/results/<FIGURE>/<table>.csv`` (plus ``provenance.json``, written with them, and
``pipeline.json`` naming the module that made them, written last, so ``pipelines.verify`` can
re-check its claims), ``<outputs>/figures/<name>.png|pdf``,
``<outputs>/report/claims.csv`` (columns figure, claim, passed, evidence) and
``<outputs>/report/index.html``. Every file is written atomically.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import signal
import sys
import traceback
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from types import ModuleType

try:
    import fcntl
except ImportError:  # not POSIX: concurrent pipelines may then race on claims.csv
    fcntl = None

from pipelines.framework.claims import Claim
from pipelines.framework.files import (
    WRITABLE,
    read_csv,
    write_csv_atomic,
    write_refusal,
    write_text_atomic,
)
from pipelines.framework.lazymodule import lazy
from pipelines.framework.workers import die_with_parent
from pipelines.report import CLAIM_COLUMNS, PROVENANCE_FILE, build_report

pd = lazy("pandas")

log = logging.getLogger(__name__)

PIPELINE_FILE = "pipeline.json"


def module_name(module: ModuleType) -> str:
    """The importable name of a module, also when it runs as ``python -m`` (``__main__``)."""
    spec = getattr(module, "__spec__", None)
    return spec.name if spec is not None and spec.name else module.__name__


def check_tables(tables: object, module: ModuleType) -> dict[str, pd.DataFrame]:
    """``run``'s return value must be a dict of DataFrames with a "results" table."""
    if not isinstance(tables, Mapping) or "results" not in tables:
        raise TypeError(f"{module_name(module)}.run must return a dict with a 'results' table")
    for name, table in tables.items():
        if not isinstance(table, pd.DataFrame):
            raise TypeError(f"{module_name(module)}.run: table {name!r} is not a DataFrame")
    return dict(tables)


def write_tables(tables: Mapping[str, pd.DataFrame], folder: str | os.PathLike) -> list[Path]:
    """Write every table as ``<folder>/<name>.csv``."""
    return [write_csv_atomic(table, Path(folder) / f"{name}.csv") for name, table in tables.items()]


def write_results(
    tables: Mapping[str, pd.DataFrame], outputs: str | os.PathLike, module: ModuleType,
    provenance: Callable[[Path], object] | None = None,
) -> Path:
    """Write the tables into ``<outputs>/results/<FIGURE>/`` with ``pipeline.json`` beside them.

    CSVs of an earlier run that this run no longer produces are removed, so the folder always
    holds one consistent set of tables. ``provenance(folder)`` (it writes ``provenance.json``)
    runs right after the tables. ``pipeline.json`` and ``provenance.json`` are removed first
    and ``pipeline.json`` is written last: tables cut short by a failed write (a full disk) are
    never read as a complete set, and a complete set always has its provenance.
    """
    folder = Path(outputs) / "results" / module.FIGURE
    if folder.is_dir():
        (folder / PIPELINE_FILE).unlink(missing_ok=True)
        (folder / PROVENANCE_FILE).unlink(missing_ok=True)
    write_tables(tables, folder)
    for stale in folder.glob("*.csv"):
        if stale.stem not in tables:
            stale.unlink()
    if provenance is not None:
        provenance(folder)
    description = {"module": module_name(module), "figure": module.FIGURE, "tables": list(tables)}
    write_text_atomic(json.dumps(description, indent=2) + "\n", folder / PIPELINE_FILE)
    return folder


def write_job_description(folder: str | os.PathLike, module: ModuleType) -> Path:
    """``pipeline.json`` in a multirun job folder, so the aggregator knows the module."""
    description = {"module": module_name(module), "figure": module.FIGURE}
    return write_text_atomic(json.dumps(description, indent=2) + "\n", Path(folder) / PIPELINE_FILE)


def load_results(folder: str | os.PathLike) -> tuple[str, dict[str, pd.DataFrame]]:
    """Read ``<outputs>/results/<FIGURE>/``: the module name and its tables."""
    folder = Path(folder)
    description = json.loads((folder / PIPELINE_FILE).read_text(encoding="utf-8"))
    names = description.get("tables") or sorted(path.stem for path in folder.glob("*.csv"))
    return description["module"], {name: read_csv(folder / f"{name}.csv") for name in names}


def save_figures(figures: Mapping, outputs: str | os.PathLike) -> list[Path]:
    """Save each ``name -> Figure`` as ``<outputs>/figures/<name>.png`` and ``.pdf``."""
    from pipelines.plots.style import save_figure

    written = []
    for name, fig in figures.items():
        written += save_figure(fig, Path(outputs) / "figures" / name)
    return written


class BackgroundFigures:
    """Figures drawn and saved by a forked child process while this one goes on
    (:func:`figures_in_background`): drawing a figure takes one core, and the next figure's
    computation can use the other.

    At most one child runs at a time: :meth:`start` first waits for the one before. A child
    that fails (its plot raises, or a write is refused) prints its error and exits non-zero;
    :meth:`failure` then names it. The figures, PNG and PDF, are the bytes the process itself
    would write, drawn from the same tables.
    """

    def __init__(self) -> None:
        self._child: tuple[int, str] | None = None  # (pid, what it draws)
        self._failures: list[tuple[str, int]] = []
        self.outputs: set[Path] = set()

    def start(self, module: ModuleType, tables: Mapping[str, pd.DataFrame],
              outputs: str | os.PathLike) -> None:
        """Draw ``module.plot(tables)`` into ``<outputs>/figures/`` in a child process."""
        self.wait()
        what = f"the figures of {module.FIGURE}"
        parent = os.getpid()
        pid = os.fork()
        if pid == 0:  # the child: draw, save, and leave without running the parent's exit code
            code, message = 1, ""
            try:
                die_with_parent(parent)  # a SIGKILLed run leaves no child drawing behind
                saved = save_figures(module.plot(tables), outputs)
                log.info("figures: %s", ", ".join(str(path) for path in saved))
                code = 0
            except OSError as error:
                problem = write_refusal(error)
                code, message = (2, f"{problem}; allowed: {WRITABLE}") if problem else (
                    1, f"{what}: {error}")
            except KeyboardInterrupt:  # stopped with the run (SIGINT, or SIGTERM by stop())
                code = 130
            except BaseException as error:  # noqa: BLE001 - reported by the exit code
                message = f"{what}: {type(error).__name__}: {error}"
            finally:
                with contextlib.suppress(BaseException):
                    sys.stdout.flush()
                    sys.stderr.flush()
                    if message:  # on the process's own stderr, whatever sys.stderr is
                        os.write(2, f"error: {message}\n".encode())
                os._exit(code)
        self._child = (pid, what)
        self.outputs.add(Path(outputs))

    def wait(self) -> None:
        """Wait for the running child, if any, and note its failure."""
        if self._child is None:
            return
        pid, what = self._child
        self._child = None
        _, status = os.waitpid(pid, 0)
        code = os.waitstatus_to_exitcode(status)
        if code != 0:
            self._failures.append((what, code if code > 0 else 1))

    def stop(self) -> None:
        """End the running child, if any, now (SIGTERM: it takes Ctrl-C's way out, its
        temporary files removed) and wait for it."""
        if self._child is not None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(self._child[0], signal.SIGTERM)
            self.wait()

    def failure(self) -> tuple[str, int] | None:
        """``(what, exit code)`` of the first child that failed, or None."""
        return self._failures[0] if self._failures else None

    def finish(self) -> None:
        """Wait for the running child and rebuild each report its figures belong in (a report
        built while a figure was still being drawn lacks it)."""
        self.wait()
        for outputs in sorted(self.outputs):
            with _exclusive_lock(outputs / "report" / ".claims.lock"):
                build_report(outputs)
        self.outputs.clear()


_BACKGROUND: list[BackgroundFigures] = []


@contextlib.contextmanager
def figures_in_background():
    """Within this context, :func:`publish` draws and saves the figures in a forked child
    process (:class:`BackgroundFigures`, yielded) and goes on with the claims; on leaving it,
    the last child is waited for and the reports rebuilt (left by an exception, an interrupt,
    the child is stopped instead). Without ``os.fork`` the figures are drawn in this process,
    as outside the context."""
    background = BackgroundFigures()
    if hasattr(os, "fork"):
        _BACKGROUND.append(background)
    try:
        yield background
    except BaseException:
        background.stop()
        raise
    finally:
        if background in _BACKGROUND:
            _BACKGROUND.remove(background)
    background.finish()


def collect_claims(module: ModuleType, tables: Mapping[str, pd.DataFrame]) -> list[Claim]:
    """The module's claims; if ``claims`` itself raises, one failed claim carrying the error."""
    try:
        claims = list(module.claims(tables))
    except Exception as error:  # noqa: BLE001 - a broken claims function is reported, not lost
        detail = traceback.format_exception_only(type(error), error)[-1].strip()
        return [Claim(module.FIGURE, "the claims could be checked", False, detail)]
    return [
        claim
        if isinstance(claim, Claim)
        else Claim(module.FIGURE, str(claim), False, "claims() returned a non-Claim")
        for claim in claims
    ]


def merge_claims(
    claims: Iterable[Claim],
    outputs: str | os.PathLike,
    replace: Iterable[str],
    *,
    rebuild_report: bool = False,
) -> pd.DataFrame:
    """Merge ``claims`` into ``<outputs>/report/claims.csv``, replacing the rows of the
    figures named in ``replace``. Returns the merged table.

    The read-modify-write holds an exclusive lock, so pipelines finishing at the same time
    (``make -j``, or a multirun's aggregation while other figures run) do not drop each
    other's rows. With ``rebuild_report`` the report is rebuilt under the same lock, so a
    report built from an older claims.csv never overwrites a newer one.
    """
    path = Path(outputs) / "report" / "claims.csv"
    new = pd.DataFrame([vars(claim) for claim in claims], columns=CLAIM_COLUMNS)
    with _exclusive_lock(path.with_name(".claims.lock")):
        existing = read_csv(path) if path.exists() else pd.DataFrame(columns=CLAIM_COLUMNS)
        existing = existing[~existing["figure"].astype(str).isin(set(replace))]
        merged = new if existing.empty else pd.concat([existing, new], ignore_index=True)
        merged = merged.astype({"passed": bool})
        write_csv_atomic(merged, path)
        if rebuild_report:
            build_report(outputs)
    return merged


@contextlib.contextmanager
def _exclusive_lock(path: Path):
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as handle:
        if fcntl is not None:
            fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            if fcntl is not None:
                fcntl.flock(handle, fcntl.LOCK_UN)


def publish(
    module: ModuleType,
    tables: Mapping[str, pd.DataFrame],
    outputs: str | os.PathLike,
    provenance: Callable[[Path], object] | None = None,
) -> list[Claim]:
    """Results, figures, claims and report for a finished run (single run or aggregate).

    ``provenance(folder)`` writes the results' ``provenance.json`` with the tables, before
    anything else (:func:`write_results`). A ``plot`` that raises does not lose the claims:
    they are checked and saved, the report rebuilt, and then the error is raised again.
    """
    write_results(tables, outputs, module, provenance)
    plot_error, saved = None, None
    if _BACKGROUND:  # the figures are drawn by a child process, which logs them when saved
        _BACKGROUND[-1].start(module, tables, outputs)
    else:
        try:
            saved = save_figures(module.plot(tables), outputs)
        except Exception as error:  # noqa: BLE001 - re-raised once the claims are saved
            plot_error, saved = error, []
            log.error("plot failed: %s", error)
    claims = collect_claims(module, tables)
    replaced = {claim.figure for claim in claims} | {module.FIGURE}
    merge_claims(claims, outputs, replaced, rebuild_report=True)
    report = Path(outputs) / "report" / "index.html"
    passed = sum(claim.passed for claim in claims)
    log.info("results: %s", Path(outputs) / "results" / module.FIGURE)
    if saved is not None:
        log.info("figures: %s", ", ".join(str(path) for path in saved))
    log.info("claims: %d passed, %d failed; report: %s", passed, len(claims) - passed, report)
    for claim in claims:
        log.info("  [%s] %s: %s", "pass" if claim.passed else "FAIL", claim.claim, claim.evidence)
    if plot_error is not None:
        raise plot_error
    return claims
