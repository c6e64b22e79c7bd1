"""Parallel, seeded, resumable tasks: :func:`run_tasks`.

A pipeline splits its work into tasks (one per ground-truth reward, seed or sweep point), each a
plain dict, and hands them to :func:`run_tasks` with a module-level function
``fn(task, rng, context) -> pandas.DataFrame``. Seeds come from
``np.random.SeedSequence(cfg.seed).spawn(len(tasks))``, so task ``i`` always sees the same
random stream whatever ``n_jobs`` is. Every finished task is cached
(:mod:`pipelines.framework.cache`); a rerun reads the finished tasks back instead of recomputing
them, and, because both paths return the frame parsed from its CSV (the computing path from
the bytes it has just written), an interrupted-then-resumed run gives the identical final
table.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import sys
import tempfile
import uuid
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pipelines.framework.cache import (
    function_name,
    read_cache_entry,
    task_hash,
    task_list_keys,
    with_task_columns,
    write_cache_entry,
)
from pipelines.framework.config import plain_config
from pipelines.framework.lazymodule import lazy
from pipelines.framework.validation import ConfigError
from pipelines.framework.workers import worker_pool

joblib = lazy("joblib")
pd = lazy("pandas")

TaskFunction = Callable[[dict, np.random.Generator, Any], "pd.DataFrame"]

def _run_one(
    fn: TaskFunction,
    task: dict,
    seed: np.random.SeedSequence,
    context: Any,
    cache_path: Path,
    code: str = "",
) -> pd.DataFrame:
    """Compute one task, cache it atomically (``code``: the version of the code, recorded in
    the entry), and return it as the cache holds it, exactly as a rerun reads it back
    (:func:`~pipelines.framework.cache.write_cache_entry` parses the bytes it wrote)."""
    frame = fn(task, np.random.default_rng(seed), context)
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(
            f"task function {fn.__qualname__} returned {type(frame).__name__}; "
            "allowed: a pandas DataFrame"
        )
    frame, added = with_task_columns(frame, task)
    if frame.columns.empty:
        raise ValueError(f"task function {fn.__qualname__} returned a frame without columns")
    return write_cache_entry(frame, cache_path, code, added)


def _figure_of(fn: Callable) -> str:
    module = sys.modules.get(fn.__module__)
    figure = getattr(module, "FIGURE", None)
    if isinstance(figure, str) and figure:
        return figure
    return fn.__module__.rsplit(".", 1)[-1]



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
        ``progress``, and the task-list keys ``fn``'s module declares,
        :func:`~pipelines.framework.cache.task_list_keys`) is part of every task's cache key.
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
        The task frames concatenated in task order, each exactly as parsed from its cache CSV
        (so a resumed run gives the identical table).
    """
    tasks = [dict(task) for task in tasks]
    cfg = plain_config(cfg)
    n_jobs = int(cfg.get("n_jobs", 1))
    if n_jobs == 0 or n_jobs < -1:
        raise ConfigError(f"n_jobs: got {n_jobs}; allowed: an integer >= 1, or -1")
    seeds = np.random.SeedSequence(int(cfg["seed"])).spawn(len(tasks))
    cache_dir = Path(str(cfg["paths"]["outputs"])) / "cache" / "tasks" / (figure or _figure_of(fn))
    name, listing = function_name(fn), task_list_keys(fn)
    paths = [cache_dir / f"{task_hash(cfg, task, i, name, listing)}.csv"
             for i, task in enumerate(tasks)]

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
    with task_pool(), _SharedContext.of(context) as shared:
        parallel = joblib.Parallel(n_jobs=n_jobs, return_as="generator_unordered")
        jobs = (
            joblib.delayed(_indexed_run)(i, fn, tasks[i], seeds[i], shared, paths[i], code)
            for i in pending
        )
        yield from parallel(jobs)


class _SharedContext:
    """A task's ``context`` as the workers get it: the name of a file holding it pickled,
    written once per :func:`run_tasks` call, instead of the context itself in every task's
    arguments (a context of a megabyte sent through the workers' pipe with each task costs
    more than the pickling: tens of milliseconds per task on a loaded machine).

    Each worker reads the file once (:meth:`get`) and unpickles its bytes for every task, so
    every task gets its own copy of the context (a change one task makes is not seen by the next).
    """

    _bytes: dict[tuple[str, str], bytes] = {}  # per worker: the one context last read

    def __init__(self, path: str):
        # a later call's file may get a removed one's name: the key is the name and a token
        self.path, self.key = path, (path, uuid.uuid4().hex)

    @classmethod
    @contextlib.contextmanager
    def of(cls, context: Any) -> Iterator[Any]:
        """``context`` written to a temporary file, as a handle (None as it is); the file
        is removed at the end."""
        if context is None:
            yield None
            return
        # pickled as loky pickles the arguments (cloudpickle: a lambda in the context works)
        from joblib.externals.loky.backend import resource_tracker
        from joblib.externals.loky.backend.reduction import dump

        handle, path = tempfile.mkstemp(prefix="rrc-task-context-", suffix=".pickle")
        # loky's tracker process removes the file should this process be killed (SIGKILL)
        resource_tracker.register(path, "file")
        try:
            with os.fdopen(handle, "wb") as file:
                dump(context, file, protocol=pickle.HIGHEST_PROTOCOL)
            yield cls(path)
        finally:
            os.unlink(path)
            resource_tracker.unregister(path, "file")

    def get(self) -> Any:
        """The context: a fresh copy, unpickled from the file's bytes read once here."""
        if self.key not in self._bytes:
            self._bytes.clear()
            with open(self.path, "rb") as file:
                self._bytes[self.key] = file.read()
        return pickle.loads(self._bytes[self.key])


def task_pool():
    """The joblib settings :func:`run_tasks` runs its workers with, as a context manager: loky
    workers that die with this process (:func:`~pipelines.framework.workers.worker_pool`) and
    one BLAS thread each (the parallelism is across tasks, and nested BLAS threads
    oversubscribing the cores make every task slower). A pipeline's own ``joblib.Parallel`` run
    under it (planning before its tasks) gets the same workers, already started, where other
    settings would make loky replace them by new ones."""
    return joblib.parallel_config(**worker_pool(), inner_max_num_threads=1)


def _indexed_run(index, fn, task, seed, context, cache_path, code):
    if isinstance(context, _SharedContext):
        context = context.get()
    return index, _run_one(fn, task, seed, context, cache_path, code)
