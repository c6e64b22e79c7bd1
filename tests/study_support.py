"""Shared by the study's tests: its config, a learner, and its server as a real subprocess."""

from __future__ import annotations

import contextlib
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx

from pipelines.framework import CONF_DIR
from pipelines.framework.overrides import job_configs

ROOT = Path(__file__).resolve().parent.parent
ADDRESS = re.compile(r"^study: (http://127\.0\.0\.1:\d+)/session/([^?]+)\?token=(\S+) ")
EXPERIMENTER = re.compile(r"^experimenter: token (\S+) ")


def bearer(token: str) -> dict:
    return {"Authorization": f"Bearer {token}"}


def study_config(outputs: Path, *overrides: str):
    """The validated smoke config of the study, sessions under ``outputs``."""
    from pipelines.study import validate

    (cfg,) = job_configs(CONF_DIR, "study", ["experiment=study_smoke", f"paths.outputs={outputs}",
                                             *overrides])
    return validate(cfg)


class Server:
    """``python -m pipelines.study <overrides>`` on a free port, until :meth:`stop` (or
    :meth:`kill`, SIGKILL: nothing is flushed on the way out)."""

    def __init__(self, *overrides: str, timeout: float = 120):
        self.process = subprocess.Popen(
            [sys.executable, "-m", "pipelines.study", "port=0", *overrides], cwd=ROOT,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            env={**os.environ, "MPLBACKEND": "Agg"})
        deadline = time.monotonic() + timeout
        line, self.experimenter = "", None
        while time.monotonic() < deadline:
            line = self.process.stdout.readline()
            if EXPERIMENTER.match(line):
                self.experimenter = EXPERIMENTER.match(line).group(1)
            if ADDRESS.match(line) or not line:
                break
        found = ADDRESS.match(line)
        if not found:
            self.kill()
            raise RuntimeError(f"the study server did not start: {line!r} "
                               f"{self.process.stderr.read()}")
        self.line = line.strip()
        self.url = found.group(1)
        self.tokens = {found.group(2): found.group(3)}
        self.client = httpx.Client(base_url=self.url, timeout=60)

    def api(self, participant: str, path: str) -> str:
        return f"/api/sessions/{participant}/{path}"

    def link(self, participant: str) -> str:
        """The participant's link (made through the experimenter's endpoint when new)."""
        if participant not in self.tokens:
            made = self.client.post("/api/links", json={"participants": [participant]},
                                    headers=bearer(self.experimenter))
            made.raise_for_status()
            self.tokens[participant] = made.json()["links"][participant].split("token=")[1]
        return f"{self.url}/session/{participant}?token={self.tokens[participant]}"

    def auth(self, participant: str) -> dict:
        self.link(participant)
        return bearer(self.tokens[participant])

    def post(self, participant: str, path: str, body: dict):
        return self.client.post(self.api(participant, path), json=body,
                                headers=self.auth(participant))

    def get(self, participant: str, path: str, **params):
        return self.client.get(self.api(participant, path), params=params,
                               headers=self.auth(participant))

    def open(self, participant: str, tab: str | None = None, take_over: bool = False):
        return self.post(participant, "open", {"tab": tab, "take_over": take_over})

    def kill(self) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGKILL)
        self.process.wait(timeout=30)

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.kill()
        self.client.close()


@contextlib.contextmanager
def served(app):
    """``app`` served by uvicorn in a thread of this process on a free port: an
    ``httpx.Client`` on it (real HTTP, as a browser talks to it)."""
    import uvicorn

    from pipelines.study.serve import bind

    listener = bind(0)
    # Connections stay open between a test's requests: uvicorn's 5 s keep-alive could close
    # one just as a slow (loaded) test sends on it (httpx: "Server disconnected").
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning", lifespan="off",
                                           timeout_keep_alive=300))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [listener]}, daemon=True)
    thread.start()
    while not server.started and thread.is_alive():
        time.sleep(0.01)
    url = f"http://127.0.0.1:{listener.getsockname()[1]}"
    try:
        with httpx.Client(base_url=url, timeout=60) as client:
            client.access = app.state.access
            client.bearer_for = lambda participant: bearer(
                app.state.access.links([participant])[participant])
            client.experimenter = lambda: bearer(app.state.access.experimenter())
            yield client
    finally:
        server.should_exit = True
        thread.join(timeout=30)
        listener.close()


def simulate_session(server: Server, participant: str, count: int | None = None,
                     tab: str | None = None) -> dict:
    """Let the simulated human answer ``count`` queries (all when None) over HTTP, from the tab
    ``tab`` (a new one when None); the last state."""
    opened = server.open(participant, tab)
    opened.raise_for_status()
    tab, state = opened.json()["tab"], opened.json()["state"]
    answered = 0
    while not state["done"] and (count is None or answered < count):
        response = server.post(participant, "simulate",
                               {"tab": tab, "query_id": state["query"]["id"]})
        response.raise_for_status()
        state = response.json()
        answered += 1
    return state
