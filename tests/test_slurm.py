"""Figure 6's sweep on a real SLURM cluster (``make test-slurm``, which starts one on this machine
with scripts/slurm-local.sh and sets RRC_SLURM_TEST=1; ``make test`` skips this file).

The multirun through ``hydra/launcher=slurm_cluster`` merges to the joblib launcher's table;
one array task cancelled mid-run (scancel) fails the sweep, and a rerun resumes from the task
cache (the entries written before it are not rewritten) to the identical table. An array task
cancelled while its two joblib workers run leaves no process behind.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parent.parent
BETA0_STAR = "0,2.5,5,7.5"
N_TASKS = 4 * 2  # four beta_0* jobs, each one task per scene of the paper's two

pytestmark = pytest.mark.skipif(
    os.environ.get("RRC_SLURM_TEST") != "1",
    reason="needs the local SLURM cluster: run `make test-slurm`",
)


def _environment() -> dict:
    return {**os.environ, "MPLBACKEND": "Agg"}


def _multirun_command(outputs: Path, sweep: Path, launcher: str, n_jobs: int = 1) -> list[str]:
    command = [sys.executable, "-m", "pipelines.fig6", "-m", f"human.beta0_star={BETA0_STAR}",
               f"hydra/launcher={launcher}", f"n_jobs={n_jobs}", "progress=false",
               f"paths.outputs={outputs}", f"hydra.sweep.dir={sweep}"]
    if launcher == "joblib":
        command.append("hydra.launcher.n_jobs=2")
    return command


def _run(command: list[str], timeout: float = 900) -> subprocess.CompletedProcess:
    return subprocess.run(command, cwd=ROOT, env=_environment(), text=True,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=timeout)


def _aggregate(outputs: Path, sweep: Path) -> dict[str, pd.DataFrame]:
    done = _run([sys.executable, "-m", "pipelines.aggregate", str(sweep), "--pipeline", "fig6",
                 "--outputs", str(outputs)])
    assert done.returncode == 0, done.stdout[-3000:]
    folder = outputs / "results" / "fig6"
    return {name: pd.read_csv(folder / f"{name}.csv") for name in ("results", "by_type")}


def _sweep(outputs: Path, sweep: Path, launcher: str) -> tuple[dict[str, pd.DataFrame], str]:
    done = _run(_multirun_command(outputs, sweep, launcher))
    assert done.returncode == 0, done.stdout[-3000:]
    return _aggregate(outputs, sweep), done.stdout


def _computed(table: pd.DataFrame) -> pd.DataFrame:
    """The table without the override columns that name where or how a sweep ran."""
    return table.drop(columns=[column for column in table.columns
                               if column.startswith(("paths.", "hydra."))])


def _assert_same_tables(first: dict[str, pd.DataFrame], second: dict[str, pd.DataFrame]) -> None:
    assert set(first) == set(second)
    for name in first:
        pd.testing.assert_frame_equal(_computed(first[name]), _computed(second[name]))


def _cache_entries(outputs: Path) -> dict[str, tuple[int, bytes]]:
    folder = outputs / "cache" / "tasks" / "fig6"
    return {path.name: (path.stat().st_mtime_ns, path.read_bytes())
            for path in sorted(folder.glob("*.csv"))} if folder.exists() else {}


def _squeue() -> list[tuple[str, str]]:
    done = subprocess.run(["squeue", "-h", "-r", "-o", "%i %T"], text=True, check=True,
                          capture_output=True)
    return [tuple(line.split()) for line in done.stdout.splitlines() if line.strip()]


def _cancel_when_running(task_suffix: str, process: subprocess.Popen, timeout: float) -> str:
    """scancel the array task ``<job>_<task_suffix>`` as soon as it runs; returns its id."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert process.poll() is None, "the sweep ended before its last array task ran"
        for job, state in _squeue():
            if job.endswith(f"_{task_suffix}") and state == "RUNNING":
                subprocess.run(["scancel", job], check=True)
                return job
        time.sleep(0.1)
    raise AssertionError(f"array task _{task_suffix} did not start within {timeout} s")


def test_the_cluster_is_up():
    done = subprocess.run(["sinfo", "-h", "-o", "%T"], text=True, capture_output=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[0] in ("idle", "mixed", "allocated"), done.stdout


def test_fig6_sweep_on_slurm_equals_joblib_and_resumes_after_scancel(tmp_path):
    joblib_tables, _ = _sweep(tmp_path / "joblib", tmp_path / "joblib" / "sweep", "joblib")

    slurm_tables, log = _sweep(tmp_path / "slurm", tmp_path / "slurm" / "sweep", "slurm_cluster")
    _assert_same_tables(slurm_tables, joblib_tables)
    # The local cluster's sacct answers submitit (no accounting: scripts/slurm-local.sh).
    assert "Bypassing sacct error" not in log

    # A fresh cache; the last array task is cancelled as soon as it runs.
    outputs, sweep = tmp_path / "resume", tmp_path / "resume" / "sweep"
    process = subprocess.Popen(_multirun_command(outputs, sweep, "slurm_cluster"), cwd=ROOT,
                               env=_environment(), text=True, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT)
    try:
        cancelled = _cancel_when_running("3", process, timeout=600)
        log, _ = process.communicate(timeout=600)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode != 0, log[-3000:]
    assert "CANCELLED" in log, log[-3000:]
    before = _cache_entries(outputs)
    assert len(before) < N_TASKS, f"{cancelled} finished its tasks before scancel reached it"

    rerun, _ = _sweep(outputs, sweep, "slurm_cluster")
    _assert_same_tables(rerun, joblib_tables)
    after = _cache_entries(outputs)
    assert len(after) == N_TASKS
    # Resumed: every entry cached before the rerun is read back, not computed and written again.
    assert {name: after[name] for name in before} == before


def _array_task_processes(array_job: str, task: str) -> list[tuple[int, str]]:
    """(pid, command) of every live process of array task ``<array_job>_<task>``: those whose
    environment carries its SLURM_ARRAY_JOB_ID and SLURM_ARRAY_TASK_ID (slurmd's step and all
    it started, joblib's workers too, also once reparented)."""
    wanted = {f"SLURM_ARRAY_JOB_ID={array_job}".encode(), f"SLURM_ARRAY_TASK_ID={task}".encode()}
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            environment = set((entry / "environ").read_bytes().split(b"\0"))
            state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
            command = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:  # ended meanwhile
            continue
        if wanted <= environment and state != "Z":
            found.append((int(entry.name), command))
    return found


def _running_with_workers(task_suffix: str, process: subprocess.Popen, timeout: float) -> str:
    """The id ``<job>_<task_suffix>`` of the array task once it runs with two joblib workers."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert process.poll() is None, "the sweep ended before the array task ran"
        for job, state in _squeue():
            if job.endswith(f"_{task_suffix}") and state == "RUNNING":
                workers = [pid for pid, command in _array_task_processes(*job.split("_"))
                           if "popen_loky" in command]
                if len(workers) >= 2:
                    return job
        time.sleep(0.1)
    raise AssertionError(f"array task _{task_suffix} did not run two workers within {timeout} s")


def test_a_cancelled_array_task_leaves_no_worker_behind(tmp_path):
    outputs, sweep = tmp_path / "orphans", tmp_path / "orphans" / "sweep"
    process = subprocess.Popen(_multirun_command(outputs, sweep, "slurm_cluster", n_jobs=2),
                               cwd=ROOT, env=_environment(), text=True, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT)
    try:
        job = _running_with_workers("1", process, timeout=600)
        subprocess.run(["scancel", job], check=True)
        # slurmd sends SIGTERM, then SIGKILL after KillWait (30 s by default)
        deadline = time.monotonic() + 90
        while _array_task_processes(*job.split("_")) and time.monotonic() < deadline:
            time.sleep(0.5)
        left = _array_task_processes(*job.split("_"))
        log, _ = process.communicate(timeout=600)
    finally:
        if process.poll() is None:
            process.kill()
    assert not left, f"left running after scancel {job}: {left}"
    # the job ends cancelled, or failed once its workers got slurmd's SIGTERM before it did
    assert process.returncode != 0, log[-3000:]
