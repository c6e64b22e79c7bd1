"""joblib's worker processes: they die with their parent, idle ones exit, and they can be
stopped at once.

Every ``joblib.Parallel`` of the pipelines (:func:`pipelines.framework.runner.run_tasks`, a
pipeline's own pools, Hydra's joblib launcher) reuses loky's one executor. Its workers watch
their parent (:func:`die_with_parent`), so even a SIGKILLed run leaves none behind; an idle one
exits after :data:`WORKER_IDLE_SECONDS`; :func:`stop_workers` ends them all now.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
import threading
import time
from collections.abc import Iterator
from typing import Any

from pipelines.framework.lazymodule import lazy

reusable_executor = lazy("joblib.externals.loky.reusable_executor")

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
                # as a backend keyword, where joblib.parallel_config(**worker_pool()) puts it:
                # joblib compares the backend keywords to reuse loky's executor, so the
                # launcher's pool and the task pool then share the workers already started
                self.backend_kwargs.setdefault("idle_worker_timeout",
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
