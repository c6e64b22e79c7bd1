"""The study run for strangers, by its experimenter: links and tokens that a GET never turns
into a session, the experimenter's dashboard and its export, and many participants at once.

Over real HTTP (the server in a thread of this process, :func:`study_support.served`).
"""

from __future__ import annotations

import concurrent.futures
import io
import json
import sys
import time
import urllib.error
import urllib.request
import zipfile

import numpy as np
import pandas as pd
import pytest
from study_support import Server, bearer, served, study_config

from pipelines.study.access import ACCESS_FILE
from pipelines.study.learner import build_learner
from pipelines.study.server import create_app
from pipelines.study_aggregate import aggregate
from rrc.io import read_feedback


@pytest.fixture(scope="module")
def learner(tmp_path_factory):
    return build_learner(study_config(tmp_path_factory.mktemp("outputs"), "human=rational"))


@pytest.fixture
def client(tmp_path, learner):
    app = create_app(learner, tmp_path / "study")
    with served(app) as client:
        client.study_dir = tmp_path / "study"
        client.app_sessions = app.state.sessions._sessions  # the sessions open in memory
        yield client


def _files(folder) -> dict:
    return {path.relative_to(folder).as_posix(): path.stat().st_mtime_ns
            for path in folder.rglob("*")}


def _answer_all(client, participant: str, count: int | None = None) -> dict:
    headers = client.bearer_for(participant)
    opened = client.post(f"/api/sessions/{participant}/open", json={}, headers=headers).json()
    tab, state = opened["tab"], opened["state"]
    answered = 0
    while not state["done"] and (count is None or answered < count):
        response = client.post(f"/api/sessions/{participant}/simulate", headers=headers,
                               json={"tab": tab, "query_id": state["query"]["id"]})
        assert response.status_code == 200, response.text
        state, answered = response.json(), answered + 1
    return state


# --- 1. a GET of an unknown token creates nothing ---------------------------------------------


def test_a_get_of_an_unknown_token_creates_nothing(client):
    _answer_all(client, "p1", count=2)  # one real session, so that the aggregate has rows
    before = _files(client.study_dir)
    access = (client.study_dir / ACCESS_FILE).read_bytes()
    for participant in ("p1", "stranger", "p2"):
        for token in ("guessed", "A" * 43, ""):
            page = client.get(f"/session/{participant}", params={"token": token})
            assert page.status_code == 200 and "<html" in page.text  # the page, nothing more
            for path in ("state?tab=x", "posterior"):
                response = client.get(f"/api/sessions/{participant}/{path}",
                                      headers=bearer(token) if token else {})
                assert response.status_code in (401, 403), response.text
        assert client.get("/api/study", headers=bearer("guessed")).status_code == 200
    assert _files(client.study_dir) == before  # no folder, no file, not even a changed one
    assert (client.study_dir / ACCESS_FILE).read_bytes() == access
    table = aggregate(client.study_dir)
    assert set(table["participant"]) == {"p1"}  # no sessions.csv row but the real session's
    assert (table["answered"] > 0).sum() == 2


# --- 2. the experimenter's dashboard and export -----------------------------------------------


def test_the_dashboard_s_data_and_export_need_the_experimenter_s_token(client):
    _answer_all(client, "p1", count=1)
    for path in ("/api/experimenter/overview", "/api/experimenter/export"):
        assert client.get(path).status_code == 401
        assert client.get(path, headers=client.bearer_for("p1")).status_code == 403
        assert client.get(path, headers=bearer("guessed")).status_code == 403
        assert client.get(path, headers=client.experimenter()).status_code == 200
    page = client.get("/experimenter")
    assert page.status_code == 200 and "experimenter.js" in page.text


def test_the_overview_flags_incomplete_sessions(client, learner):
    n = learner.config.n_queries
    _answer_all(client, "p1")
    _answer_all(client, "p2", count=3)
    client.bearer_for("p3")  # a link, never opened
    client.app_sessions.pop("p1")  # read again from its folder, as after a restart
    shown = client.get("/api/experimenter/overview", headers=client.experimenter()).json()
    rows = {row["participant"]: row for row in shown["participants"]}
    assert set(rows) == {"p1", "p2", "p3"}
    assert (rows["p1"]["done"], rows["p1"]["completed"], rows["p1"]["incomplete"],
            rows["p1"]["failed_attention"]) == (True, True, False, False)
    assert (rows["p2"]["answered"], rows["p2"]["done"], rows["p2"]["incomplete"],
            rows["p2"]["failed_attention"]) == (3, False, True, False)
    assert not rows["p3"]["started"] and rows["p3"]["curve"] == []
    assert sum(rows["p2"]["kinds"].values()) == 3 and set(rows["p2"]["kinds"]) <= set(
        learner.config.kinds)
    for row in (rows["p1"], rows["p2"]):
        assert len(row["curve"]) == row["answered"] + 1
        assert len(row["learned_reward"]) == learner.rewards.shape[1]
        assert all(point["regret"] is not None for point in row["curve"])  # a true reward
    assert shown["counts"] == {"linked": 3, "started": 2, "done": 1, "incomplete": 1,
                               "failed_attention": 0}
    across = shown["across"]
    assert [point["sessions"] for point in across] == [2] * 4 + [1] * (n - 3)
    mean = np.mean([rows["p1"]["curve"][2]["regret"], rows["p2"]["curve"][2]["regret"]])
    assert across[2]["regret"] == pytest.approx(mean, rel=1e-12)


def test_the_overview_reads_the_participant_s_statuses(tmp_path):
    """A person's session with an attention check answered wrongly, a practice question, an
    undone answer and a skip: each counted as what it is, the session flagged."""
    learner = build_learner(study_config(
        tmp_path / "outputs", "kinds=[comparison]", "n_queries=5", "design.attention_checks=1",
        "pages.practice=true", "pages.questionnaire=[{id: clarity, text: Clear?}]"))
    app = create_app(learner, tmp_path / "study")
    with served(app) as client:
        headers = client.bearer_for("p1")
        opened = client.post("/api/sessions/p1/open", json={}, headers=headers).json()
        tab, state = opened["tab"], opened["state"]

        def post(path, **body):
            response = client.post(f"/api/sessions/p1/{path}", headers=headers,
                                   json={"tab": tab, **body})
            assert response.status_code == 200, response.text
            return response.json()

        assert state["phase"] == "practice"
        state = post("answer", query_id=state["query"]["id"], choice=0)
        state = post("answer", query_id=state["query"]["id"], choice=0)
        state = post("undo")  # the answer taken back: the same place asked again
        state = post("skip", query_id=state["query"]["id"], reason="cant_tell")
        expected = None
        while state["phase"] == "queries":
            query = state["query"]
            if query["attention"]:
                expected = learner.design("p1")["attention"][str(query["number"])]
            choice = 1 - expected if query["attention"] else 0
            state = post("answer", query_id=query["id"], choice=choice)
        assert expected is not None and state["phase"] == "questionnaire"
        shown = client.get("/api/experimenter/overview", headers=client.experimenter()).json()
        (row,) = shown["participants"]
        assert row["statuses"] == {"answered": 3, "attention": 1, "practice": 1, "undone": 1,
                                   "skip": 0, "cant_tell": 1}
        assert (row["answered"], row["done"], row["completed"], row["incomplete"]) == (
            5, True, False, True)
        assert (row["attention_checks"], row["failed_attention"]) == (1, True)
        assert row["kinds"] == {"comparison": 3} and len(row["curve"]) == 4
        post("questionnaire", answers={"clarity": "yes"})
        shown = client.get("/api/experimenter/overview", headers=client.experimenter()).json()
        assert shown["participants"][0]["completed"] and shown["counts"]["failed_attention"] == 1
        archive = zipfile.ZipFile(io.BytesIO(client.get(
            "/api/experimenter/export", headers=client.experimenter()).content))
        assert "sessions/p1/events.jsonl" in archive.namelist()
        table = pd.read_csv(archive.open("sessions.csv"))
        assert list(table["answered"]) == [0, 1, 2, 3]  # the answers learned from alone


def test_the_export_is_one_archive_of_the_design_the_tables_and_every_record(client, learner):
    _answer_all(client, "p1")
    _answer_all(client, "p2", count=2)
    response = client.get("/api/experimenter/export", headers=client.experimenter())
    assert response.headers["content-type"] == "application/zip"
    assert "attachment" in response.headers["content-disposition"]
    archive = zipfile.ZipFile(io.BytesIO(response.content))
    names = set(archive.namelist())
    assert {"design.json", "participants.csv", "sessions.csv", "feedback.jsonl",
            "sessions/p1/session.json", "sessions/p1/feedback.jsonl",
            "sessions/p2/feedback.jsonl"} <= names
    design = json.loads(archive.read("design.json"))
    assert design["config_hash"] == learner.hash
    assert design["design"]["n_queries"] == learner.config.n_queries and "port" not in design[
        "design"]
    for participant in ("p1", "p2"):
        on_disk = (client.study_dir / participant / "feedback.jsonl").read_bytes()
        assert archive.read(f"sessions/{participant}/feedback.jsonl") == on_disk
    records = [json.loads(line) for line in archive.read("feedback.jsonl").splitlines()]
    assert [(r["metadata"]["participant"], r["metadata"]["number"]) for r in records] == [
        ("p1", k) for k in range(1, learner.config.n_queries + 1)] + [("p2", 1), ("p2", 2)]
    table = pd.read_csv(io.BytesIO(archive.read("sessions.csv")))
    expected = aggregate(client.study_dir)
    assert list(table["participant"]) == list(expected["participant"])
    for measure in ("entropy", "regret"):  # the live sessions' curves are the replay's
        np.testing.assert_allclose(table[measure], expected[measure], rtol=1e-12, atol=1e-15)
    people = pd.read_csv(io.BytesIO(archive.read("participants.csv")))
    assert dict(zip(people["participant"], people["answered"], strict=True)) == {
        "p1": learner.config.n_queries, "p2": 2}


# --- 4. load: 20 participants at once ---------------------------------------------------------

PARTICIPANTS = 20
LOAD_SECONDS = 60


def _call(url: str, token: str, body: dict | None = None) -> tuple[int, dict]:
    request = urllib.request.Request(
        url, data=None if body is None else json.dumps(body).encode(),
        headers={"Authorization": f"Bearer {token}", "Content-Type": "application/json"},
        method="GET" if body is None else "POST")
    try:
        with urllib.request.urlopen(request, timeout=LOAD_SECONDS) as response:
            return response.status, json.loads(response.read())
    except urllib.error.HTTPError as error:
        return error.code, json.loads(error.read())


def _whole_session(base: str, participant: str, token: str) -> list[str]:
    """Open, then answer every query (the simulated human), each answer sent twice as a double
    click would: the query ids the server took."""
    api = f"{base}/api/sessions/{participant}"
    status, opened = _call(f"{api}/open", token, {})
    assert status == 200, opened
    tab, state, taken = opened["tab"], opened["state"], []
    while not state["done"]:
        body = {"tab": tab, "query_id": state["query"]["id"]}
        status, answered = _call(f"{api}/simulate", token, body)
        assert status == 200, answered
        again, refused = _call(f"{api}/simulate", token, body)  # the same answer again
        assert again == 409 and refused["error"].startswith("query_id: "), refused
        taken.append(body["query_id"])
        state = answered
    return taken


def test_twenty_participants_at_once_lose_and_duplicate_no_answer(tmp_path):
    server = Server("experiment=study_smoke", "human=rational", f"paths.outputs={tmp_path}",
                    f"study_dir={tmp_path / 'study'}")
    try:
        made = server.client.post("/api/links", json={"n": PARTICIPANTS},
                                  headers=bearer(server.experimenter)).json()["links"]
        tokens = {who: path.split("?token=")[1] for who, path in made.items()}
        start = time.monotonic()
        with concurrent.futures.ThreadPoolExecutor(PARTICIPANTS) as pool:
            futures = {who: pool.submit(_whole_session, server.url, who, token)
                       for who, token in tokens.items()}
            taken = {who: future.result(timeout=LOAD_SECONDS) for who, future in futures.items()}
        elapsed = time.monotonic() - start
        n_queries = server.client.get("/api/study").json()["n_queries"]
        assert elapsed < LOAD_SECONDS, elapsed
        for participant, query_ids in taken.items():
            records = read_feedback(tmp_path / "study" / participant / "feedback.jsonl")
            assert [record.metadata["number"] for record in records] == list(
                range(1, n_queries + 1))
            assert [record.metadata["query_id"] for record in records] == query_ids
            assert {record.metadata["participant"] for record in records} == {participant}
        overview = server.client.get("/api/experimenter/overview",
                                     headers=bearer(server.experimenter)).json()
        assert overview["counts"]["done"] == PARTICIPANTS
    finally:
        server.stop()


def test_anyio_is_imported_before_a_server_thread_could_import_it():
    # conftest's _import_anyio_now: no lazy import of a rewritten plugin package in a thread
    import anyio

    unresolved = [name for name in dir(anyio) if name not in vars(anyio)]
    assert not unresolved  # each resolved, none left to anyio's lazy __getattr__
    assert "anyio._core._fileio" in sys.modules  # the file responses' module
