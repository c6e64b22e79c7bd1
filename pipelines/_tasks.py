"""Parallel, seeded, resumable tasks.

A pipeline splits its work into tasks (one per ground-truth reward, seed or sweep point), each a
plain dict, and hands them to :func:`run_tasks` with a module-level function
``fn(task, rng, context) -> pandas.DataFrame``. Seeds come from
``np.random.SeedSequence(cfg.seed).spawn(len(tasks))``, so task ``i`` always sees the same
random stream whatever ``n_jobs`` is. Every finished task is cached as a CSV under
``<paths.outputs>/cache/tasks/<FIGURE>/<sha256>.csv``; a rerun reads the finished tasks back
instead of recomputing them, and, because both paths return the frame as read back from CSV, an
interrupted-then-resumed run gives the identical final table.

Every cache entry is verified on read: its first line is a marker written with it, holding the
key of the task it belongs to (its file name's hash), the code version (the task function's
and the library's source digests, as in the key), the content hash (sha256) of the CSV below
it, its row count and its columns. An entry that cannot be read (a directory in its place, no
permission, an I/O error), has no marker, belongs to another task (copied from another entry's
file) or to other code, does not hash to its marker's, or whose table does not have the
marker's rows and columns (corrupt, truncated, empty, wrong schema) is logged as one line naming
the file, discarded and recomputed. Only a regular file of at most :data:`MAX_ENTRY_BYTES` is
read (a FIFO, a device or a symlink in an entry's place is discarded unread), the content hash
covers the task key as well as the table, and the columns the task added to its frame (its
scalar items) must hold the task's values: an entry copied from another task and given this
task's key in its marker is still told apart by its content.
"""

from __future__ import annotations

import contextlib
import errno
import functools
import hashlib
import inspect
import io
import json
import logging
import numbers
import os
import re
import shutil
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, ListConfig, OmegaConf
from pydantic import BaseModel

from pipelines._lazy import lazy
from pipelines._validation import ConfigError
from rrc.io import atomic_path, not_a_regular_file, refused_write

joblib = lazy("joblib")
pd = lazy("pandas")
reusable_executor = lazy("joblib.externals.loky.reusable_executor")

TaskFunction = Callable[[dict, np.random.Generator, Any], "pd.DataFrame"]

log = logging.getLogger(__name__)

_MARKER_PREFIX = b"# rrc task cache "  # the first line of every cache entry, then its JSON
_MARKER_FORMAT = 3  # bump when the marker's content changes
MAX_ENTRY_BYTES = 2**30
"""The largest cache entry read (1 GiB): a larger file in an entry's place is discarded."""

# These keys change where or how fast a run goes, never what it computes.
_KEYS_OUTSIDE_HASH = ("n_jobs", "paths", "progress", "hydra", "allow_large",
                      "allow_negative_beta")

FLOAT_FORMAT = "%.17g"


def write_csv_atomic(frame: pd.DataFrame, path: str | os.PathLike) -> Path:
    """Write ``frame`` to ``path`` through a temporary file and a rename, floats round-tripping.

    A reader never sees a partial file: either the old file or the complete new one.
    """
    path = Path(path)
    with atomic_path(path) as temporary:
        frame.to_csv(temporary, index=False, float_format=FLOAT_FORMAT)
    return path


def write_text_atomic(text: str, path: str | os.PathLike) -> Path:
    """Write ``text`` to ``path`` through a temporary file and a rename."""
    path = Path(path)
    with atomic_path(path) as temporary:
        temporary.write_text(text, encoding="utf-8")
    return path


def read_csv(path: str | os.PathLike) -> pd.DataFrame:
    """Read a CSV written by :func:`write_csv_atomic`, floats exactly as written."""
    # pandas >= 3 parses floats exactly by default (and deprecates the option); older ones need it.
    round_trip = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    return pd.read_csv(path, **round_trip)


def _content_hash(data: bytes, task: str = "") -> str:
    """sha256 of an entry's table, bound to its ``task`` key (an entry's hash differs from the
    same table's under another task)."""
    return hashlib.sha256(task.encode() + b"\n" + data if task else data).hexdigest()


def _task_scalars(task: Mapping) -> list[tuple[str, Any]]:
    """The task's items that become columns of its frame (:func:`_with_task_columns`)."""
    return [(key, value) for key, value in task.items() if _is_scalar(value)]


def write_cache_entry(frame: pd.DataFrame, path: str | os.PathLike, code: str = "",
                      task_columns: Sequence[str] = ()) -> Path:
    """Cache ``frame`` at ``path``: a marker line (task key, code version, content hash, rows,
    columns, the columns the task added), then the CSV.

    The task key is the file name's stem (the task hash), ``code`` the version of the code that
    computed it, ``task_columns`` the columns holding the task's own values. Written atomically
    (a temporary file and a rename); :func:`read_cache_entry` checks the marker and the content,
    so a file cut short, altered or copied from another task is never trusted.
    """
    path = Path(path)
    body = frame.to_csv(index=False, float_format=FLOAT_FORMAT).encode("utf-8")
    marker = {"format": _MARKER_FORMAT, "task": path.stem, "code": code,
              "sha256": _content_hash(body, path.stem), "rows": len(frame),
              "columns": [str(column) for column in frame.columns],
              "task_columns": [str(column) for column in task_columns]}
    with atomic_path(path) as temporary:
        temporary.write_bytes(_MARKER_PREFIX + json.dumps(marker).encode() + b"\n" + body)
    return path


def _wrong_task_values(frame: pd.DataFrame, columns: Sequence[str],
                       task: Mapping | None) -> str:
    """The first of the task's ``columns`` whose values in ``frame`` are not the task's, as
    ``"<column> holds <value>, the task's is <value>"``; "" when all are (or no task given)."""
    if task is None:
        return ""
    expected = dict(_task_scalars(task))
    missing = [key for key in expected if key not in frame.columns]
    foreign = [column for column in columns if column not in expected]
    if missing or foreign:
        return (f"no column {missing[0]} of the task" if missing else
                f"a task column {foreign[0]} this task does not have")
    if not columns:
        return ""
    # the task's values as a one-row table read back from CSV: the types a read entry has
    values = read_csv(io.StringIO(pd.DataFrame([{c: expected[c] for c in columns}]).to_csv(
        index=False, float_format=FLOAT_FORMAT)))
    for column in columns:
        want = values[column].iloc[0]
        held = frame[column]
        same = held.isna() if pd.isna(want) else held.astype(str).eq(str(want))
        if not bool(same.all()):
            return f"column {column} holds {held[~same].iloc[0]!r}, the task's is {want!r}"
    return ""


def _verified(data: bytes, task: str, code: str,
              task_items: Mapping | None = None) -> tuple[pd.DataFrame | None, str]:
    """The entry's frame and "" when its content matches its marker, the marker names
    ``task`` (and ``code``, unless empty) and the task columns hold ``task_items``' values
    (when given), else None and why not."""
    first_line, _, body = data.partition(b"\n")
    if not first_line.startswith(_MARKER_PREFIX):
        kind = "empty" if not data else "no marker line: truncated, or not written by this code"
        return None, kind
    try:
        marker = json.loads(first_line[len(_MARKER_PREFIX):])
    except ValueError as error:
        return None, f"unreadable marker ({error})"
    if isinstance(marker, dict) and marker.get("format") != _MARKER_FORMAT:
        return None, (f"a marker of format {marker.get('format')} (older code; this code "
                      f"writes {_MARKER_FORMAT})")
    if not (isinstance(marker, dict)
            and isinstance(marker.get("sha256"), str) and isinstance(marker.get("rows"), int)
            and isinstance(marker.get("columns"), list) and isinstance(marker.get("task"), str)
            and isinstance(marker.get("code"), str)
            and isinstance(marker.get("task_columns"), list)
            and all(isinstance(column, str) for column in marker["task_columns"])):
        return None, "a marker of the wrong schema"
    if marker["task"] != task:
        return None, f"the entry of another task ({marker['task']}): copied or moved here"
    if code and marker["code"] != code:
        return None, f"written by other code ({marker['code']}; this code is {code})"
    if _content_hash(body, task) != marker["sha256"]:
        return None, (f"content hash mismatch ({len(data)} bytes: corrupt, truncated, or "
                      "another task's content)")
    try:
        frame = read_csv(io.BytesIO(body))
    except ValueError as error:  # pandas' EmptyDataError and ParserError are ValueErrors
        return None, f"unparsable table ({error})"
    columns = [str(column) for column in frame.columns]
    if len(frame) != marker["rows"] or columns != marker["columns"]:
        return None, (f"wrong schema: {len(frame)} rows, columns {columns}; its marker says "
                      f"{marker['rows']} rows, columns {marker['columns']}")
    if not set(marker["task_columns"]) <= set(columns):
        return None, f"task columns {marker['task_columns']} missing from its table"
    if wrong := _wrong_task_values(frame, marker["task_columns"], task_items):
        return None, f"the content of another task ({wrong})"
    return frame, ""


def _not_a_regular_file(path: Path) -> str:
    """Why ``path`` is not read as a cache entry (not a regular file, too large); "" when it
    is read. Raises FileNotFoundError when there is nothing at ``path``."""
    return not_a_regular_file(path, MAX_ENTRY_BYTES, "an entry")


def read_cache_entry(path: str | os.PathLike, code: str = "",
                     task: Mapping | None = None) -> pd.DataFrame | None:
    """The cached frame at ``path``, verified against its marker; None when there is none.

    An entry that is not a regular file (a directory, a FIFO, a device, a symlink) or is larger
    than :data:`MAX_ENTRY_BYTES` is not read. One that cannot be read (no permission, any
    OSError), of another task (its marker names another key than the file name's, or the
    columns from ``task``, when given, hold other values), of other ``code`` (when given), or
    corrupt, truncated, empty or of the wrong schema is logged (one line naming the file) and
    removed, and None is returned so that the task is computed again.
    """
    path = Path(path)
    try:
        reason = _not_a_regular_file(path)
        data = b"" if reason else path.read_bytes()
    except FileNotFoundError:
        return None
    except OSError as error:
        frame, reason = None, f"unreadable ({type(error).__name__}: {error.strerror or error})"
    else:
        frame, reason = (None, reason) if reason else _verified(data, path.stem, code, task)
    if frame is None:
        log.warning("discarding cache entry %s: %s; recomputing it", path, reason)
        discard_entry(path)
    return frame


def discard_entry(path: Path) -> None:
    """Remove a bad cache entry, also a directory standing in its place, so that the entry
    written next can be renamed onto ``path``."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


_MISSING = object()


def lookup(cfg: Any, key: str, default: Any = _MISSING, *, plain: bool = True) -> Any:
    """The value at a dotted ``key`` (``"a.b"``, ``"a[0].b"``), a plain container unless
    ``plain=False``; ConfigError naming the key when it is missing and no ``default`` given."""
    node = cfg
    for name, index in re.findall(r"([^.\[\]]+)|\[(\d+)\]", key):
        if isinstance(node, ListConfig | list) and index and int(index) < len(node):
            node = node[int(index)]
        elif isinstance(node, DictConfig | dict) and name and name in node:
            node = node[name]
        elif default is not _MISSING:
            return default
        else:
            raise ConfigError(f"{key}: missing; allowed: a value must be given")
    return plain_config(node) if plain else node


def plain_config(cfg: Any) -> Any:
    """The config as plain Python containers: a validated config model's content (its group
    options with their ``_target_``), or a composed config with its interpolations resolved."""
    if isinstance(cfg, BaseModel):
        return cfg.model_dump(mode="json", by_alias=True)
    if isinstance(cfg, DictConfig | ListConfig):
        return OmegaConf.to_container(cfg, resolve=True)
    return cfg


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


def task_hash(cfg: Any, task: Mapping, index: int, function_name: str = "") -> str:
    """The cache key of a task: sha256 over the resolved config (without n_jobs, paths,
    progress), the task dict, its index and ``function_name`` (the task function's qualified
    name and source digest)."""
    config = plain_config(cfg)
    if isinstance(config, dict):
        config = {key: value for key, value in config.items() if key not in _KEYS_OUTSIDE_HASH}
    payload = {
        "config": config,
        "task": dict(task),
        "index": int(index),
        "function": function_name,
    }
    text = json.dumps(payload, sort_keys=True, default=_json_default)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _is_scalar(value: Any) -> bool:
    return value is None or isinstance(value, str | bool | numbers.Number | np.generic)


def _with_task_columns(frame: pd.DataFrame, task: Mapping) -> tuple[pd.DataFrame, list[str]]:
    """The frame with the task's scalar items as columns where it lacks them, and the names
    of the columns added."""
    frame, added = frame.copy(), []
    for position, (key, value) in enumerate(_task_scalars(task)):
        if key not in frame.columns:
            frame.insert(min(position, len(frame.columns)), key, value)
            added.append(key)
    return frame, added


def _run_one(
    fn: TaskFunction,
    task: dict,
    seed: np.random.SeedSequence,
    context: Any,
    cache_path: Path,
    code: str = "",
) -> pd.DataFrame:
    """Compute one task, cache it atomically (``code``: the version of the code, recorded in
    the entry), and return it as read back (and verified) from the cache, exactly as a rerun
    reads it."""
    frame = fn(task, np.random.default_rng(seed), context)
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(
            f"task function {fn.__qualname__} returned {type(frame).__name__}; "
            "allowed: a pandas DataFrame"
        )
    frame, added = _with_task_columns(frame, task)
    if frame.columns.empty:
        raise ValueError(f"task function {fn.__qualname__} returned a frame without columns")
    write_cache_entry(frame, cache_path, code, added)
    cached = read_cache_entry(cache_path, code, task)
    if cached is None:
        raise OSError(f"the cache entry {cache_path} just written does not read back")
    return cached


def _figure_of(fn: Callable) -> str:
    module = sys.modules.get(fn.__module__)
    figure = getattr(module, "FIGURE", None)
    if isinstance(figure, str) and figure:
        return figure
    return fn.__module__.rsplit(".", 1)[-1]


@functools.cache
def library_digest() -> str:
    """A digest of the library's source (every ``rrc/**/*.py``): part of every cache key, so a
    change to the code a task calls invalidates its cached result."""
    import rrc

    digest = hashlib.sha256()
    root = Path(next(iter(rrc.__path__))).resolve()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _function_name(fn: Callable) -> str:
    """The task function's qualified name, a digest of its module's source and of the library's:
    editing the pipeline or the library invalidates the cached tasks."""
    module = sys.modules.get(fn.__module__)
    spec = getattr(module, "__spec__", None)
    module_name = spec.name if spec is not None else fn.__module__
    try:
        source = Path(inspect.getsourcefile(fn) or "").read_bytes()
    except (OSError, TypeError):
        source = b""
    source_digest = hashlib.sha256(source).hexdigest()[:16]
    return f"{module_name}.{fn.__qualname__}:{source_digest}:{library_digest()}"


def _show_progress(cfg: Any) -> bool:
    wanted = cfg.get("progress", True) if hasattr(cfg, "get") else True
    return bool(wanted) and sys.stderr.isatty()


def run_tasks(
    fn: TaskFunction,
    tasks: Sequence[Mapping],
    *,
    cfg: Any,
    context: Any = None,
    desc: str = "tasks",
    figure: str | None = None,
) -> pd.DataFrame:
    """Run ``fn(task, rng, context)`` for every task, in parallel, seeded, cached and resumable.

    Parameters
    ----------
    fn : callable
        A module-level function ``fn(task: dict, rng: np.random.Generator, context)`` returning
        a tidy ``pandas.DataFrame``. It must be picklable (module level) for ``n_jobs > 1``.
    tasks : sequence of dict
        One dict of plain values per task. Its scalar items are added as columns to the task's
        frame when the frame lacks them.
    cfg : the validated config (a pydantic model), a DictConfig or a mapping
        The run's config: ``seed``, ``n_jobs`` (1 runs in-process), ``paths.outputs`` and
        optionally ``progress``. Its resolved content (without ``n_jobs``, ``paths``,
        ``progress``) is part of every task's cache key.
    context : object, optional
        Shared read-only inputs (large arrays) passed to every call; not part of the cache key,
        so it must be derived from the config alone.
    desc : str
        The progress bar's label.
    figure : str, optional
        The cache folder name; defaults to the ``FIGURE`` of ``fn``'s module.

    Returns
    -------
    pandas.DataFrame
        The task frames concatenated in task order, each exactly as read back from its cache CSV
        (so a resumed run gives the identical table).
    """
    tasks = [dict(task) for task in tasks]
    cfg = plain_config(cfg)
    n_jobs = int(cfg.get("n_jobs", 1))
    if n_jobs == 0 or n_jobs < -1:
        raise ConfigError(f"n_jobs: got {n_jobs}; allowed: an integer >= 1, or -1")
    seeds = np.random.SeedSequence(int(cfg["seed"])).spawn(len(tasks))
    cache_dir = Path(str(cfg["paths"]["outputs"])) / "cache" / "tasks" / (figure or _figure_of(fn))
    name = _function_name(fn)
    paths = [cache_dir / f"{task_hash(cfg, task, i, name)}.csv" for i, task in enumerate(tasks)]

    cached = {i: read_cache_entry(p, name, tasks[i]) for i, p in enumerate(paths)}
    frames: dict[int, pd.DataFrame] = {i: f for i, f in cached.items() if f is not None}
    pending = [i for i in range(len(tasks)) if i not in frames]
    from tqdm.auto import tqdm

    bar = tqdm(total=len(tasks), initial=len(frames), desc=desc, disable=not _show_progress(cfg))
    try:
        for index, frame in _compute(fn, tasks, seeds, context, paths, pending, n_jobs, name):
            frames[index] = frame
            bar.update(1)
    finally:
        bar.close()
    if not tasks:
        return pd.DataFrame()
    return pd.concat([frames[i] for i in range(len(tasks))], ignore_index=True)


def _compute(fn, tasks, seeds, context, paths, pending, n_jobs, code):
    """Yield ``(index, frame)`` for the pending tasks as they finish."""
    if n_jobs == 1 or len(pending) <= 1:
        for i in pending:
            yield i, _run_one(fn, tasks[i], seeds[i], context, paths[i], code)
        return
    # One BLAS thread per worker: the parallelism is across tasks, and oversubscribing the
    # cores with nested BLAS threads makes every task slower.
    with joblib.parallel_config(**worker_pool(), inner_max_num_threads=1):
        parallel = joblib.Parallel(n_jobs=n_jobs, return_as="generator_unordered")
        jobs = (
            joblib.delayed(_indexed_run)(i, fn, tasks[i], seeds[i], context, paths[i], code)
            for i in pending
        )
        yield from parallel(jobs)


def _indexed_run(index, fn, task, seed, context, cache_path, code):
    return index, _run_one(fn, task, seed, context, cache_path, code)


# --- writes the file system refuses ---------------------------------------------------------------

WRITABLE = "an outputs folder (paths.outputs, hydra.run.dir) that can be written, with free space"


def write_refusal(error: OSError) -> str:
    """``"<path>: <what is wrong>"`` for a write the file system refused
    (:func:`rrc.io.refused_write`) or one onto a folder standing where a file should be
    (EISDIR; EEXIST and ENOTEMPTY of a rename onto a folder); "" for any other error."""
    if error.errno in (errno.EISDIR, errno.EEXIST, errno.ENOTEMPTY) and error.filename:
        return f"{error.filename}: a folder stands where a file should be"
    return refused_write(error)


@contextlib.contextmanager
def refused_writes_exit(cleanup: Callable[[], None] | None = None) -> Iterator[None]:
    """End the process with one line and exit code 2 when the file system refuses a write.

    ``error: <path>: <what is wrong>; allowed: ...`` for a read-only file system, a missing
    permission, a full disk, a file where a folder should be or a folder where a file should
    be (:func:`write_refusal`);
    ``cleanup`` runs first (the run removes its half-written run folder). Any other error
    passes through.
    """
    try:
        yield
    except OSError as error:
        problem = write_refusal(error)
        if not problem:
            raise
        if cleanup is not None:
            cleanup()
        print(f"error: {problem}; allowed: {WRITABLE}", file=sys.stderr, flush=True)
        raise SystemExit(2) from None


# --- interrupts --------------------------------------------------------------------------------


class Terminated(KeyboardInterrupt):
    """SIGTERM (``kill``, ``timeout``, ``scancel``) raised as a KeyboardInterrupt, so that it
    takes the way out Ctrl-C takes."""


def _raise_terminated(signum, frame) -> None:
    raise Terminated(signal.Signals(signum).name)


WORKER_IDLE_SECONDS = 30
"""How long an idle joblib worker waits for work before it exits (loky's default: 300 s)."""

_PARENT_POLL_SECONDS = 0.5


def _watch_parent(parent: int) -> None:
    """End this process (``os._exit``) once ``parent`` is no longer its parent: it died, even
    by SIGKILL, which no handler of its own sees, and this process was reparented."""
    while os.getppid() == parent:
        time.sleep(_PARENT_POLL_SECONDS)
    os._exit(1)


def die_with_parent(parent: int) -> None:
    """The initializer of every joblib worker of the pipelines: a daemon thread that ends the
    worker within half a second of its ``parent``'s death (the parent's pid is given, as the
    worker cannot tell it once it is orphaned)."""
    if os.getppid() != parent:  # the parent died while this worker started
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), name="die-with-parent",
                     daemon=True).start()


def worker_pool() -> dict[str, Any]:
    """``joblib.parallel_config`` keywords for loky workers that die with this process (a
    parent-watching initializer, :func:`die_with_parent`) and do not linger idle for more than
    :data:`WORKER_IDLE_SECONDS`."""
    return {"backend": "loky", "idle_worker_timeout": WORKER_IDLE_SECONDS,
            "initializer": die_with_parent, "initargs": (os.getpid(),)}


@functools.cache
def _watched_loky_backend() -> type:
    """joblib's loky backend class with the defaults of :func:`worker_pool` (made at first use,
    so that a refused config never imports joblib)."""
    from joblib._parallel_backends import LokyBackend

    class _WatchedLokyBackend(LokyBackend):
        """loky, with the defaults of :func:`worker_pool`: also a ``Parallel(backend="loky")``
        given no initializer (Hydra's joblib launcher hard-codes the name) gets workers that die
        with their parent."""

        def configure(self, n_jobs=1, parallel=None, prefer=None, require=None,
                      idle_worker_timeout=None, **executor_keywords):
            defaults = {key: value for key, value in worker_pool().items() if key != "backend"}
            if "initializer" not in {**self.backend_kwargs, **executor_keywords}:
                executor_keywords.update(initializer=defaults["initializer"],
                                         initargs=defaults["initargs"])
            if idle_worker_timeout is None:
                idle_worker_timeout = self.backend_kwargs.get("idle_worker_timeout",
                                                              defaults["idle_worker_timeout"])
            return super().configure(n_jobs, parallel, prefer, require, idle_worker_timeout,
                                     **executor_keywords)

    return _WatchedLokyBackend


@contextlib.contextmanager
def workers_die_with_parent() -> Iterator[None]:
    """Within the body, every loky pool (the default backend, or one named ``"loky"``) is a
    :func:`worker_pool`; joblib's own loky is restored after."""
    import joblib.parallel as joblib_parallel

    original = joblib_parallel.BACKENDS["loky"]
    joblib_parallel.BACKENDS["loky"] = _watched_loky_backend()
    try:
        yield
    finally:
        joblib_parallel.BACKENDS["loky"] = original


def stop_workers() -> None:
    """Kill joblib's worker processes now, and their children: every ``joblib.Parallel`` of the
    pipelines (``run_tasks``, the pools, Hydra's joblib launcher) reuses loky's one executor,
    whose idle workers would otherwise outlive an interrupted parent for minutes."""
    if "joblib.externals.loky.reusable_executor" not in sys.modules:
        return  # joblib never started a pool in this process
    executor = reusable_executor._executor  # None when no worker was ever started
    if executor is not None:
        executor.shutdown(wait=False, kill_workers=True)


@contextlib.contextmanager
def interruptible() -> Iterator[None]:
    """Run the body with SIGTERM raised like SIGINT; on either, stop the workers and exit.
    (A SIGKILL, which no handler sees, ends the workers through :func:`workers_die_with_parent`.)

    Prints one line (``interrupted by SIGTERM ...``) and raises ``SystemExit(128 + signal)``,
    the shell's code for a process ended by that signal (143, 130). Every output is written
    atomically, so an interrupted run leaves no partial file, and a rerun resumes from the
    tasks cached so far. Outside the main thread, where Python cannot set a handler, SIGTERM is
    left as it is.
    """
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _raise_terminated) if in_main_thread else None
    try:
        yield
    except KeyboardInterrupt as interrupt:
        stop_workers()
        number = signal.SIGTERM if isinstance(interrupt, Terminated) else signal.SIGINT
        print(f"interrupted by {number.name}: workers stopped; a rerun resumes from the cached "
              "tasks", file=sys.stderr, flush=True)
        raise SystemExit(128 + number) from None
    finally:
        if in_main_thread:
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)
