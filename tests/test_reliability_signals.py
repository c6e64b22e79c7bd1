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

import pytest
from conftest import REPO_ROOT

from pipelines._tasks import read_cache_entry

# Long enough (60 ground truths, two workers) to be running when the signal arrives.
PIPELINE = ["fig4", "experiment=fig4_smoke", "n_ground_truths=60", "n_jobs=2", "progress=false"]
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


@pytest.mark.slow
@pytest.mark.parametrize("entry", ENTRIES)
@pytest.mark.parametrize("number", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_to_the_main_process_leaves_no_worker_behind(tmp_path, entry, number):
    outputs, log_path = tmp_path / "outputs", tmp_path / "log.txt"
    with open(log_path, "w") as log:
        # its own session: every process it starts carries the session id, also once orphaned
        process = subprocess.Popen([sys.executable, *ENTRIES[entry](outputs)], cwd=REPO_ROOT,
                                   env={**os.environ, "MPLBACKEND": "Agg"}, stdout=log,
                                   stderr=subprocess.STDOUT, start_new_session=True)
    try:
        started = _wait_until(lambda: len(_workers(process.pid)) >= 2, 180, process)
        assert started, f"no two workers before the run ended: {log_path.read_text()[-2000:]}"
        process.send_signal(number)
        process.wait(timeout=60)
        gone = _wait_until(lambda: not _session(process.pid), 10)
        left = _session(process.pid)
    finally:
        if process.poll() is None:
            process.kill()
        _kill_leftovers(process.pid)
    assert gone, f"left running after {number.name}: {left}"
    output = log_path.read_text()
    assert process.returncode == 128 + number, output[-2000:]
    assert f"interrupted by {number.name}: workers stopped" in output
    assert "Traceback" not in output, output[-2000:]
    # nothing partial: no temporary file, and every cache entry written is whole
    assert not [path for path in outputs.rglob("*.tmp")]
    for entry_path in (outputs / "cache" / "tasks").rglob("*.csv"):
        assert read_cache_entry(entry_path) is not None, entry_path
    assert not (outputs / "results").exists()


def test_sigterm_is_restored_after_the_run():
    from pipelines._tasks import interruptible

    before = signal.getsignal(signal.SIGTERM)
    with interruptible():
        assert signal.getsignal(signal.SIGTERM) is not before
    assert signal.getsignal(signal.SIGTERM) is before


def test_an_interrupt_inside_is_an_exit_with_the_signal_s_code(capsys):
    from pipelines._tasks import interruptible

    with pytest.raises(SystemExit) as stop, interruptible():
        signal.raise_signal(signal.SIGTERM)
        pytest.fail("SIGTERM did not interrupt the body")
    assert stop.value.code == 128 + signal.SIGTERM
    assert "interrupted by SIGTERM" in capsys.readouterr().err
    with pytest.raises(SystemExit) as stop, interruptible():
        raise KeyboardInterrupt
    assert stop.value.code == 128 + signal.SIGINT
