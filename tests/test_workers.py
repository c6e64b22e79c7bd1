"""joblib's workers are started once per run: every pool of the steps shares them."""

import os

import joblib

from pipelines.fig6 import STEPS as FIG6_STEPS
from pipelines.framework import workers
from pipelines.framework.runner import task_pool


def _pid(_):
    return os.getpid()


def _launcher_pool():
    """``joblib.Parallel`` as Hydra's joblib launcher makes it, with the launcher's settings of
    Figure 6's steps (the launcher names the backend and passes every keyword)."""
    overrides = dict(word.removeprefix("hydra.launcher.").split("=", 1)
                     for word in FIG6_STEPS[0].split() if word.startswith("hydra.launcher."))
    return joblib.Parallel(n_jobs=int(overrides.pop("n_jobs").replace("{n_jobs}", "2")),
                           backend="loky", prefer="processes", require=None, verbose=0,
                           timeout=None, pre_dispatch="2*n_jobs", batch_size="auto",
                           temp_folder=None, max_nbytes=overrides.pop("max_nbytes", None),
                           mmap_mode="r")


def test_the_launcher_s_pool_and_the_task_pool_share_their_worker_processes():
    workers.stop_workers()
    try:
        with workers.workers_die_with_parent():  # as run_steps runs every step
            pids = []
            with task_pool():
                pids.append(set(joblib.Parallel(n_jobs=2)(joblib.delayed(_pid)(i)
                                                          for i in range(4))))
            pids.append(set(_launcher_pool()(joblib.delayed(_pid)(i) for i in range(4))))
            with task_pool():
                pids.append(set(joblib.Parallel(n_jobs=2)(joblib.delayed(_pid)(i)
                                                          for i in range(4))))
        started = set().union(*pids)
        assert os.getpid() not in started
        assert len(started) <= 2, pids  # no pool started workers of its own
    finally:
        workers.stop_workers()
