"""SIGTERM (kill, timeout, scancel) ends a run as Ctrl-C does: no worker outlives it.

A real pipeline runs in a subprocess of its own session with two joblib workers; once they are
up, the signal goes to the main process only, as ``kill`` sends it. Afterwards no process of
that session may be left (loky's workers and resource trackers, reparented to PID 1, used to
live on for minutes), the exit code is 128 + the signal's number, and every file left under
the outputs is whole: no temporary file, every cache entry verified.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import REPO_ROOT, smoke_config

from pipelines.framework import write_csv_atomic
from pipelines.framework.cache import read_cache_entry

# Long enough (60 ground truths, two workers) to be running when the signal arrives.
SIZE = "n_ground_truths=60"
PIPELINE = ["fig4", "experiment=fig4_smoke", SIZE, "n_jobs=2", "progress=false"]
ENTRIES = {
    "pipeline": lambda outputs: ["-m", f"pipelines.{PIPELINE[0]}", *PIPELINE[1:],
                                 f"paths.outputs={outputs}"],
    "run_steps": lambda outputs: ["-m", "pipelines.run_steps",
                                  " ".join([*PIPELINE, f"paths.outputs={outputs}"])],
}


def _session(session_id: int) -> list[tuple[int, str, str]]:
    """(pid, state, command) of every live process of the session (zombies are dead)."""
    listing = subprocess.run(["ps", "-ww", "-eo", "pid=,sid=,stat=,args="], capture_output=True,
                             text=True, check=True).stdout
    rows = [line.split(None, 3) for line in listing.splitlines()]
    return [(int(pid), stat, command) for pid, sid, stat, command in (row + [""] * (4 - len(row))
                                                                      for row in rows)
            if int(sid) == session_id and not stat.startswith("Z")]


def _workers(session_id: int) -> list[int]:
    return [pid for pid, _, command in _session(session_id) if "popen_loky" in command]


def _wait_until(condition, deadline_seconds: float, process: subprocess.Popen | None = None):
    deadline = time.monotonic() + deadline_seconds
    while time.monotonic() < deadline:
        if condition():
            return True
        if process is not None and process.poll() is not None:
            return False
        time.sleep(0.1)
    return False


def _kill_leftovers(session_id: int) -> None:
    for pid, _, _ in _session(session_id):
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _interrupted(command: list[str], log_path: Path, number: signal.Signals, ready) -> tuple:
    """Run ``command`` in a session of its own, send ``number`` to its main process once
    ``ready(pid)`` holds, and wait for it; returns (exit code, output, what is left of the
    session a few seconds later). Whatever is left is killed afterwards."""
    with open(log_path, "w") as log:
        # its own session: every process it starts carries the session id, also once orphaned
        # SIGINT as a terminal delivers it: a shell's background job inherits SIGINT ignored,
        # and Python then installs no KeyboardInterrupt handler
        process = subprocess.Popen([sys.executable, *command], cwd=REPO_ROOT,
                                   env={**os.environ, "MPLBACKEND": "Agg"}, stdout=log,
                                   stderr=subprocess.STDOUT, start_new_session=True,
                                   preexec_fn=_default_sigint)
    try:
        started = _wait_until(lambda: ready(process.pid), 180, process)
        assert started, f"the run ended before the signal: {log_path.read_text()[-2000:]}"
        process.send_signal(number)
        process.wait(timeout=60)
        _wait_until(lambda: not _session(process.pid), 10)
        left = _session(process.pid)
    finally:
        if process.poll() is None:
            process.kill()
        _kill_leftovers(process.pid)
    return process.returncode, log_path.read_text(), left


def _two_workers(pid: int) -> bool:
    return len(_workers(pid)) >= 2


@pytest.mark.slow
@pytest.mark.parametrize("entry", ENTRIES)
@pytest.mark.parametrize("number", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_to_the_main_process_leaves_no_worker_behind(tmp_path, entry, number):
    outputs = tmp_path / "outputs"
    cache = outputs / "cache" / "tasks" / PIPELINE[0]

    def working(pid: int) -> bool:
        # two workers, and a first task done: the pool has started (a worker signalled while
        # it still unpickles its start-up state prints a harmless traceback of its own)
        return _two_workers(pid) and cache.is_dir() and any(cache.glob("*.csv"))

    code, output, left = _interrupted(ENTRIES[entry](outputs), tmp_path / "log.txt", number,
                                      working)
    assert not left, f"left running after {number.name}: {left}"
    assert code == 128 + number, output[-2000:]
    assert f"interrupted by {number.name}: workers stopped" in output
    assert "Traceback" not in output, output[-2000:]
    # nothing partial: no temporary file, and every cache entry written is whole
    assert not list(outputs.rglob("*.tmp"))
    for entry_path in (outputs / "cache" / "tasks").rglob("*.csv"):
        assert read_cache_entry(entry_path) is not None, entry_path
    assert not (outputs / "results").exists()


# A multirun on Hydra's joblib launcher: its two workers run the jobs, each with its own tasks.
KILLED = {**ENTRIES, "joblib_launcher": lambda outputs: [
    "-m", f"pipelines.{PIPELINE[0]}", "-m", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2",
    "seed=0,1", *[item for item in PIPELINE[1:] if not item.startswith("n_jobs")], "n_jobs=1",
    f"paths.outputs={outputs}"]}


@pytest.mark.slow
@pytest.mark.parametrize("entry", KILLED)
def test_a_sigkill_of_the_main_process_leaves_no_worker_after_10_s(tmp_path, entry):
    """SIGKILL cannot be caught: the workers watch their parent (``die_with_parent``) and end
    themselves; the resource trackers then see their last user gone and end too."""
    outputs = tmp_path / "outputs"
    cache = outputs / "cache" / "tasks" / PIPELINE[0]

    def working(pid: int) -> bool:  # the workers are running tasks, past their start-up
        return _two_workers(pid) and cache.is_dir() and any(cache.glob("*.csv"))

    code, output, left = _interrupted(KILLED[entry](outputs), tmp_path / "log.txt",
                                      signal.SIGKILL, working)  # left: 10 s after the kill
    assert code == -signal.SIGKILL, output[-2000:]
    assert not left, f"left running 10 s after SIGKILL: {left}"
    for entry_path in (outputs / "cache" / "tasks").rglob("*.csv"):
        assert read_cache_entry(entry_path) is not None, entry_path  # whole: atomic writes


def test_every_pool_of_a_run_has_workers_that_watch_their_parent():
    import threading

    import joblib

    from pipelines.framework import workers

    def threads(_):
        return sorted(thread.name for thread in threading.enumerate())

    with workers.workers_die_with_parent():  # as every valid run (and run_steps) does
        found = joblib.Parallel(n_jobs=2)(joblib.delayed(threads)(i) for i in range(2))
        # a pool that names its backend, as Hydra's joblib launcher does
        found += joblib.Parallel(n_jobs=2, backend="loky")(joblib.delayed(threads)(i)
                                                            for i in range(2))
    assert len(found) == 4 and all("die-with-parent" in names for names in found), found
    assert workers.worker_pool()["idle_worker_timeout"] <= 60
    workers.stop_workers()


@pytest.mark.slow
def test_a_run_stopped_by_sigterm_mid_tasks_resumes_to_the_clean_tables(tmp_path):
    outputs, clean = tmp_path / "outputs", tmp_path / "clean"
    cache = outputs / "cache" / "tasks" / "fig4"

    def some_tasks_done(pid: int) -> bool:
        return _two_workers(pid) and cache.is_dir() and any(cache.glob("*.csv"))

    code, output, left = _interrupted(ENTRIES["pipeline"](outputs), tmp_path / "log.txt",
                                      signal.SIGTERM, some_tasks_done)
    assert code == 128 + signal.SIGTERM and not left, output[-2000:]
    done_before = {path.name for path in cache.glob("*.csv")}
    finished = subprocess.run([sys.executable, *ENTRIES["pipeline"](outputs)], cwd=REPO_ROOT,
                              env={**os.environ, "MPLBACKEND": "Agg"}, capture_output=True,
                              text=True, timeout=600)
    assert finished.returncode == 0, f"resumed: {finished.stderr[-2000:]}"
    assert done_before < {path.name for path in cache.glob("*.csv")}
    # the clean run, in this process (its tables do not depend on n_jobs), written as a run
    # writes its results
    from pipelines import fig4

    cfg = smoke_config("fig4", clean, SIZE)
    tables = fig4.run(fig4.validate(cfg))
    write_csv_atomic(tables["results"], clean / "results.csv")
    resumed = outputs / "results" / "fig4" / "results.csv"
    assert resumed.read_bytes() == (clean / "results.csv").read_bytes()


def test_sigterm_is_restored_after_the_run():
    from pipelines.framework.signals import interruptible

    before = signal.getsignal(signal.SIGTERM)
    with interruptible():
        assert signal.getsignal(signal.SIGTERM) is not before
    assert signal.getsignal(signal.SIGTERM) is before


def test_an_interrupt_inside_is_an_exit_with_the_signal_s_code(capsys):
    from pipelines.framework.signals import interruptible

    with pytest.raises(SystemExit) as stop, interruptible():
        signal.raise_signal(signal.SIGTERM)
        pytest.fail("SIGTERM did not interrupt the body")
    assert stop.value.code == 128 + signal.SIGTERM
    assert "interrupted by SIGTERM" in capsys.readouterr().err
    with pytest.raises(SystemExit) as stop, interruptible():
        raise KeyboardInterrupt
    assert stop.value.code == 128 + signal.SIGINT
