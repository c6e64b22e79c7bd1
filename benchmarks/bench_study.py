"""A 20-query study session answered by the simulated human over HTTP: seconds per query.

The study's server runs as it does for a person (``python -m pipelines.study``, uvicorn on
127.0.0.1, the default RGB-worlds study: 500 rewards, every grounded kind offered, information
gain), and an HTTP client lets the Boltzmann human answer 20 queries (``POST .../simulate``:
the answer, its record written and flushed, the belief updated, the next query chosen among
every kind, the new state). The time per query is the wall time of those requests over 20;
the target is at most 2 s per query on a 2-core machine.

The reference in the same run is the same session in-process (no HTTP, no JSON): the learner's
own share of the time.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parent.parent
QUERIES = 20
TARGET_SECONDS = 2.0


def over_http(outputs: Path) -> float:
    """Seconds per query of a 20-query session through the real server."""
    server = subprocess.Popen(
        [sys.executable, "-m", "pipelines.study", "port=0", "human=boltzmann", "participant=bench",
         f"n_queries={QUERIES}", f"paths.outputs={outputs}", f"study_dir={outputs / 'study'}"],
        cwd=ROOT, stdout=subprocess.PIPE, text=True, env={**os.environ, "MPLBACKEND": "Agg"})
    try:
        found = None
        for line in server.stdout:  # the experimenter's line, then the participant's link
            found = re.match(r"^study: (http://127\.0\.0\.1:\d+)/session/bench\?token=(\S+) ",
                             line)
            if found:
                break
        if not found:
            raise RuntimeError("the study server did not start")
        headers = {"Authorization": f"Bearer {found.group(2)}"}
        with httpx.Client(base_url=found.group(1), timeout=60, headers=headers) as client:
            opened = client.post("/api/sessions/bench/open", json={}).json()
            state, started = opened["state"], time.perf_counter()
            for _ in range(QUERIES):
                response = client.post("/api/sessions/bench/simulate", json={
                    "tab": opened["tab"], "query_id": state["query"]["id"]})
                response.raise_for_status()
                state = response.json()
            elapsed = time.perf_counter() - started
        assert state["done"] and state["answered"] == QUERIES
        return elapsed / QUERIES
    finally:
        server.terminate()
        server.wait(timeout=30)


def in_process(outputs: Path) -> float:
    """Seconds per query of the same session without the server."""
    from pipelines.framework import CONF_DIR
    from pipelines.framework.overrides import job_configs
    from pipelines.study import validate
    from pipelines.study.learner import build_learner
    from pipelines.study.session import Session

    (cfg,) = job_configs(CONF_DIR, "study", ["human=boltzmann", f"n_queries={QUERIES}",
                                             f"paths.outputs={outputs}"])
    session = Session(build_learner(validate(cfg)), outputs / "alone" / "bench", "bench",
                      "simulated")
    started = time.perf_counter()
    while not session.done:
        session.simulate(None, session.pending.query_id)
    return (time.perf_counter() - started) / QUERIES


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        http = over_http(Path(folder))
        alone = in_process(Path(folder))
    verdict = "within" if http <= TARGET_SECONDS else "OVER"
    print(f"study session, {QUERIES} queries by the simulated human over HTTP: "
          f"{http * 1000:.1f} ms per query ({verdict} the {TARGET_SECONDS:g} s target); "
          f"in-process {alone * 1000:.1f} ms per query (ratio {http / alone:.2f}x)")


if __name__ == "__main__":
    main()
