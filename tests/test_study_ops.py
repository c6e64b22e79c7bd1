"""The study run for strangers, by its experimenter: links and tokens that a GET never turns
into a session, the experimenter's dashboard and its export, and many participants at once.

Over real HTTP (the server in a thread of this process, :func:`study_support.served`).
"""

from __future__ import annotations

import pytest
from study_support import bearer, served, study_config

from pipelines.study.access import ACCESS_FILE
from pipelines.study.learner import build_learner
from pipelines.study.server import create_app
from pipelines.study_aggregate import aggregate


@pytest.fixture(scope="module")
def learner(tmp_path_factory):
    return build_learner(study_config(tmp_path_factory.mktemp("outputs"), "human=rational"))


@pytest.fixture
def client(tmp_path, learner):
    with served(create_app(learner, tmp_path / "study")) as client:
        client.study_dir = tmp_path / "study"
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
