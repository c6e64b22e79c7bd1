"""The study (pipelines/study): its file format, config, sessions, server, replay and aggregate.

In-process through FastAPI's test client where the server's behaviour is what is tested, and
as a real ``python -m pipelines.study`` subprocess where the process matters (a kill, a
restart, the simulated human answering over HTTP). The browser tests are
tests/test_study_browser.py (``make test-browser``).
"""

from __future__ import annotations

import json
import threading

import numpy as np
import pandas as pd
import pytest
from conftest import files_under, run_python_module
from hypothesis import given, settings
from hypothesis import strategies as st
from study_support import Server, served, simulate_session, study_config

from pipelines.framework import ConfigError
from pipelines.study.config import RGB_KINDS, config_hash
from pipelines.study.learner import FEEDBACK_FILE, build_learner, read_session
from pipelines.study.server import create_app
from pipelines.study.session import Session
from pipelines.study.worlds import SENTENCES
from pipelines.study_aggregate import aggregate
from rrc import Feedback
from rrc.io import FeedbackFileError, FeedbackRecord, read_feedback, write_feedback

# --- rrc.io: the record format --------------------------------------------------------------


def _record(**changes) -> dict:
    feedback = Feedback("off", np.array([[0.5, 1.0], [1.0, 3.0]]), answer=0, beta=np.inf,
                        labels=("off", "continue"), source=2, shown=(3, 0))
    record = FeedbackRecord(feedback, grounding={"description": "off stops, continue goes"},
                            score=0.25, response_seconds=1.5, config_hash="abc",
                            metadata={"participant": "p1"}).to_json()
    return {**record, **changes}


def test_a_record_round_trips_every_member(tmp_path):
    path = tmp_path / "feedback.jsonl"
    write_feedback(path, FeedbackRecord(Feedback("comparison", np.eye(2), answer=1, beta=5.0)))
    with path.open("a") as handle:
        handle.write(json.dumps(_record()) + "\n")
    first, second = read_feedback(path)
    assert first.feedback.answer == 1 and first.score is None and first.grounding == {
        "description": ""}
    assert second.feedback.beta == np.inf and second.feedback.labels == ("off", "continue")
    assert second.feedback.shown == (3, 0) and second.feedback.source == 2
    assert (second.score, second.response_seconds, second.config_hash) == (0.25, 1.5, "abc")
    assert second.metadata == {"participant": "p1"}
    assert json.loads(path.read_text().splitlines()[1])["beta"] == "inf"  # JSON has no inf


@settings(max_examples=30, deadline=None)
@given(st.lists(st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=3, max_size=3),
                min_size=2, max_size=6), st.data())
def test_features_and_beta_read_back_bit_for_bit(tmp_path_factory, rows, data):
    path = tmp_path_factory.mktemp("io") / "feedback.jsonl"
    answer = data.draw(st.integers(0, len(rows) - 1))
    beta = data.draw(st.floats(-1e4, 1e4, allow_nan=False))
    write_feedback(path, Feedback("custom", np.array(rows), answer=answer, beta=beta))
    (record,) = read_feedback(path)
    assert np.array_equal(record.feedback.choice_features, np.array(rows))
    assert record.feedback.beta == beta and record.feedback.answer == answer


def test_records_are_appended_and_an_unanswered_query_is_refused(tmp_path):
    path = tmp_path / "deep" / "feedback.jsonl"
    answered = Feedback("comparison", np.eye(2), answer=0)
    write_feedback(path, [answered, answered])
    write_feedback(path, answered)
    with pytest.raises(ValueError, match=r"^answer: got null; allowed: an answer index 0\.\.1$"):
        write_feedback(path, [answered, Feedback("comparison", np.eye(2))])
    assert len(read_feedback(path)) == 3  # the refused batch wrote nothing


@pytest.mark.parametrize(("line", "message"), [
    ("not json", 'record: got "not json"; allowed: one JSON object per line'),
    (json.dumps(_record(version=3)),
     "version: got 3; allowed: 1 or 2 (the versions this rrc reads)"),
    (json.dumps(_record(model={"name": "ranking"})), "model: got"),
    (json.dumps(_record(format="csv")), "format: got \"csv\"; allowed: 'rrc.feedback'"),
    (json.dumps({k: v for k, v in _record().items() if k != "beta"}),
     "beta: got \"nothing\"; allowed: the member must be present"),
    (json.dumps(_record(extra=1)), "extra: got 1; allowed: only the members format, version"),
    (json.dumps(_record(answer=2)), "answer: got 2; allowed: an answer index 0..1"),
    (json.dumps(_record(kind="wave")), "kind: got \"wave\"; allowed: one of comparison"),
    (json.dumps(_record(choice_features=[[1.0], [1.0, 2.0]])), "choice_features: got"),
    (json.dumps(_record(beta=None)), "beta: got null; allowed: a finite number, or \"inf\""),
    (json.dumps(_record(timestamp="yesterday")), 'timestamp: got "yesterday"; allowed: an ISO'),
    (json.dumps(_record(grounding="a path")), "grounding: got \"a path\"; allowed: a JSON obj"),
    (json.dumps(_record(response_seconds=-1)), "response_seconds: got -1; allowed: a finite "
                                               "number >= 0, or null"),
])
def test_a_bad_record_is_one_line_naming_file_line_and_member(tmp_path, line, message):
    path = tmp_path / "feedback.jsonl"
    path.write_text(json.dumps(_record()) + "\n" + line + "\n")
    with pytest.raises(FeedbackFileError) as caught:
        read_feedback(path)
    text = str(caught.value)
    assert text.startswith(f"{path}:2: {message}") and "\n" not in text


def test_a_line_cut_short_by_a_killed_writer_is_named(tmp_path):
    path = tmp_path / "feedback.jsonl"
    path.write_text(json.dumps(_record()) + "\n" + json.dumps(_record())[:40])
    with pytest.raises(FeedbackFileError, match=r":2: record: .*no end of line"):
        read_feedback(path)


# --- config --------------------------------------------------------------------------------


@pytest.mark.parametrize(("overrides", "message"), [
    (["env=lava_paper", "reward_space=sphere"],
     "reward_space: 3 features; allowed: 2 for this env"),
    (["env=lava_paper", "kinds=[language]"],
     "kinds[0]: got 'language'; allowed: the kinds this env grounds"),
    (["selection=hard_volume_removal"], "selection._target_: got 'rrc.selection.HardVolume"),
    (["participant=../up"], "participant: got '../up'; allowed: 1 to 64 letters"),
    (["n_queries=0"], "n_queries: got 0; allowed: an integer >= 1"),
    (["true_reward=120"], "true_reward: got 120; allowed: an index of the reward space, 0..119"),
    (["belief=particles", "belief.ess_threshold=2"],
     "belief.ess_threshold: got 2.0; allowed: a number in (0, 1]"),
    (["scenes=[nowhere]"], "scenes[0]: got 'nowhere'"),
    (["kinds=[comparison,comparison]"], "kinds: got ['comparison', 'comparison']; allowed: each"),
])
def test_a_bad_study_config_is_one_line(tmp_path, overrides, message):
    with pytest.raises(ConfigError) as caught:
        study_config(tmp_path, *overrides)
    assert str(caught.value).startswith(message) and "\n" not in str(caught.value)


def test_a_bad_command_line_exits_2_and_writes_nothing(run_module, outputs_dir):
    finished = run_module("pipelines.study", "experiment=study_smoke", "env=lava_paper",
                          "kinds=[language]")
    assert finished.returncode == 2
    assert finished.stderr.strip().splitlines() == [
        "error: kinds[0]: got 'language'; allowed: the kinds this env grounds, comparison, "
        "demonstration, correction, off"]
    assert files_under(outputs_dir) == []


def test_the_hash_names_the_design_not_where_or_for_whom_it_runs(tmp_path):
    base = study_config(tmp_path)
    same = study_config(tmp_path / "other", "participant=p9", "port=8123", "study_dir=x")
    assert config_hash(base) == config_hash(same)
    assert config_hash(base) != config_hash(study_config(tmp_path, "beta=2.0"))


# --- sessions, in-process --------------------------------------------------------------------


@pytest.fixture(scope="module")
def person_learner(tmp_path_factory):
    return build_learner(study_config(tmp_path_factory.mktemp("out"), "schedule=round_robin"))


@pytest.fixture(scope="module")
def simulated_learner(tmp_path_factory):
    return build_learner(study_config(tmp_path_factory.mktemp("out"), "human=boltzmann"))


def _posterior_of(session: Session):
    return session.belief.rewards, session.belief.probabilities


@pytest.mark.parametrize("overrides", [
    ("human=boltzmann",), ("human=boltzmann", "belief=particles", "belief.n=200"),
    ("human=rational", "env=lava_paper"), ("human=boltzmann", "schedule=round_robin"),
])
def test_replaying_the_file_gives_the_live_posterior_exactly(tmp_path, overrides):
    learner = build_learner(study_config(tmp_path, *overrides))
    session = Session(learner, tmp_path / "p1", "p1", "simulated")
    while not session.done:
        session.simulate(None, session.pending.query_id)
    stored = read_session(tmp_path / "p1")
    assert len(stored.records) == learner.config.n_queries
    replayed = build_learner(stored.config).replay(stored.records)[-1]
    rewards, probabilities = _posterior_of(session)
    assert np.array_equal(replayed.rewards, rewards)
    assert np.array_equal(replayed.probabilities, probabilities)


def test_round_robin_asks_every_kind_in_turn(tmp_path, person_learner):
    session = Session(person_learner, tmp_path / "p1", "p1", "person")
    tab = session.open(None, False)
    kinds = []
    while not session.done:
        kinds.append(session.pending.query.kind)
        kind = session.pending.query.kind
        if kind in ("demonstration", "correction"):  # a correction changes the robot's path
            session.answer(tab, session.pending.query_id, None,
                           list(session.pending.choices[kind == "correction"].walk))
        elif kind == "ranking":
            session.answer(tab, session.pending.query_id, None, None,
                           list(range(session.pending.query.n_choices))[::-1])
        else:
            session.answer(tab, session.pending.query_id, 0, None)
    n = person_learner.config.n_queries  # 8 queries (smoke), one per kind in turn
    assert kinds == list(person_learner.config.kinds)[:n]
    records = read_feedback(tmp_path / "p1" / FEEDBACK_FILE)
    assert [record.feedback.kind for record in records] == kinds
    assert all(record.grounding["description"] and record.config_hash == person_learner.hash
               and record.metadata["answered_by"] == "person" for record in records)
    assert all(record.response_seconds >= 0 and record.score is not None for record in records)


def test_a_resumed_session_asks_what_it_would_have_asked(tmp_path, simulated_learner):
    whole = Session(simulated_learner, tmp_path / "whole" / "p1", "p1", "simulated")
    asked = []
    while not whole.done:
        asked.append(whole.pending.query_id)
        whole.simulate(None, whole.pending.query_id)
    stopped = Session(simulated_learner, tmp_path / "stopped" / "p1", "p1", "simulated")
    for _ in range(3):
        stopped.simulate(None, stopped.pending.query_id)
    resumed = Session(simulated_learner, tmp_path / "stopped" / "p1", "p1", "simulated")
    assert resumed.pending.query_id == asked[3] and len(resumed.records) == 3
    while not resumed.done:
        resumed.simulate(None, resumed.pending.query_id)
    assert np.array_equal(resumed.belief.probabilities, whole.belief.probabilities)


# --- the server, in-process ------------------------------------------------------------------


@pytest.fixture
def person_client(tmp_path, person_learner):
    with served(create_app(person_learner, tmp_path / "study")) as client:
        client.study_dir = tmp_path / "study"
        yield client


def _open(client, participant="p1", tab=None, take_over=False):
    return client.post(f"/api/sessions/{participant}/open",
                       json={"tab": tab, "take_over": take_over},
                       headers=client.bearer_for(participant))


def _feedback_bytes(client, participant="p1") -> bytes:
    path = client.study_dir / participant / FEEDBACK_FILE
    return path.read_bytes() if path.exists() else b""


def test_the_page_and_its_state(person_client):
    page = person_client.get("/", follow_redirects=True)
    assert page.status_code == 200 and "Teach the robot" in page.text
    assert person_client.get("/static/study.js").status_code == 200
    opened = _open(person_client).json()
    state = opened["state"]
    assert state["query"]["kind"] == "comparison" and state["answered"] == 0
    # a person sees none of the learner's internals; the experimenter reads them
    assert not {"plan", "posterior", "curve"} & set(state) and "name" not in state["grid"]
    assert not {"score", "set"} & set(state["query"])
    state = person_client.get("/api/sessions/p1/state", params={"tab": opened["tab"]},
                              headers=person_client.experimenter()).json()
    assert [kind["kind"] for kind in state["kinds"]] == list(RGB_KINDS)
    assert all(kind["sentence"] == SENTENCES[kind["kind"]] for kind in state["kinds"])
    assert state["plan"][0] == state["grid"]["start"] and state["plan"][-1] == state["grid"]["goal"]
    points = np.array(state["posterior"]["points"])
    assert points.shape == (120, 3) and abs(points[:, 2].sum() - 1) < 1e-3  # rounded for the plot


@pytest.mark.parametrize(("body", "status", "message"), [
    ({"query_id": "q7-00000000", "choice": 0}, 409, "query_id: got 'q7-00000000', a query that "
                                                    "is not the one asked; allowed: 'q1-"),
    ({"choice": 2}, 422, "choice: got 2; allowed: 0..1, the 2 choices of this comparison"),
    ({"choice": -1}, 422, "choice: got -1; allowed: 0..1"),
    ({"choice": "0"}, 422, "choice: got '0'; allowed: a valid integer"),
    ({"choice": None}, 422, "choice: a comparison is answered with a choice"),
    ({"cells": [1, 2]}, 422, "choice: a comparison is answered with a choice"),
    ({"choice": 0, "colour": "red"}, 422, "colour: not a member of this request; allowed: "
                                          "tab, query_id, choice, cells"),
    ({"choice": 0, "tab": "not-the-tab"}, 409, "tab: another tab has taken over"),
])
def test_a_bad_answer_is_a_clear_4xx_and_writes_nothing(person_client, body, status, message):
    opened = _open(person_client).json()
    request = {"tab": opened["tab"], "query_id": opened["state"]["query"]["id"], **body}
    before = _feedback_bytes(person_client)
    response = person_client.post("/api/sessions/p1/answer", json=request,
                                  headers=person_client.bearer_for("p1"))
    assert response.status_code == status
    assert response.json()["error"].startswith(message), response.json()
    assert "\n" not in response.json()["error"]
    assert _feedback_bytes(person_client) == before == b""
    good = person_client.post("/api/sessions/p1/answer", json={
        "tab": opened["tab"], "query_id": opened["state"]["query"]["id"], "choice": 0},
        headers=person_client.bearer_for("p1"))
    assert good.status_code == 200 and good.json()["answered"] == 1


def test_malformed_requests_are_422_with_one_line(person_client):
    auth = person_client.bearer_for("p1")
    for response in (
        person_client.post("/api/sessions/p1/answer", content=b"{not json",
                           headers={"Content-Type": "application/json", **auth}),
        person_client.post("/api/sessions/p1/answer", json={"choice": 0}, headers=auth),
        person_client.post("/api/sessions/bad%20id/open", json={}, headers=auth),
        person_client.post("/api/sessions/p1/open", json=[1, 2], headers=auth),
    ):
        assert response.status_code == 422
        error = response.json()["error"]
        assert "; allowed: " in error and "\n" not in error
    assert not (person_client.study_dir / "p1").exists()  # not even a session folder


def test_a_drawn_path_must_be_one_on_offer(tmp_path, person_learner):
    session = Session(person_learner, tmp_path / "p1", "p1", "person")
    tab = session.open(None, False)
    session.answer(tab, session.pending.query_id, 0, None)  # the comparison
    pending = session.pending
    assert pending.query.kind == "demonstration"
    walk = list(pending.choices[0].walk)
    refused = {
        "cells: a cell outside the grid": walk[:-1] + [10_000],
        "cells: the path starts in cell": walk[1:],
        "cells: two consecutive cells are not neighbours": [walk[0], walk[-1]],
        "cells: the path must end when it first reaches the goal": walk[:-1],
        "cells: a demonstration is answered with the drawn path": None,
    }
    for message, cells in refused.items():
        with pytest.raises(Exception) as caught:
            session.answer(tab, pending.query_id, None if cells is not None else 0, cells)
        assert str(caught.value).startswith(message) and caught.value.status == 422
    assert len(read_feedback(tmp_path / "p1" / FEEDBACK_FILE)) == 1
    session.answer(tab, pending.query_id, None, walk)
    (_, demonstration) = read_feedback(tmp_path / "p1" / FEEDBACK_FILE)
    chosen = demonstration.feedback.choice_features[demonstration.feedback.answer]
    assert np.array_equal(chosen, pending.query.choice_features[0])
    assert demonstration.metadata["cells"] == walk


def test_a_second_tab_is_refused_until_it_takes_over(person_client):
    first = _open(person_client).json()
    second = _open(person_client)
    assert second.status_code == 409
    assert second.json()["error"].startswith("tab: this session is open in another tab")
    query_id = first["state"]["query"]["id"]
    taken = _open(person_client, take_over=True).json()
    stale = person_client.post("/api/sessions/p1/answer",
                               json={"tab": first["tab"], "query_id": query_id, "choice": 0},
                               headers=person_client.bearer_for("p1"))
    assert stale.status_code == 409 and stale.json()["error"].startswith("tab: another tab")
    assert _feedback_bytes(person_client) == b""
    fine = person_client.post("/api/sessions/p1/answer",
                              json={"tab": taken["tab"], "query_id": query_id, "choice": 0},
                              headers=person_client.bearer_for("p1"))
    assert fine.status_code == 200 and len(read_feedback(
        person_client.study_dir / "p1" / FEEDBACK_FILE)) == 1


def test_a_person_study_refuses_the_simulated_human(person_client):
    opened = _open(person_client).json()
    response = person_client.post("/api/sessions/p1/simulate", json={
        "tab": opened["tab"], "query_id": opened["state"]["query"]["id"]},
        headers=person_client.bearer_for("p1"))
    assert response.status_code == 409 and response.json()["error"].startswith("simulate: a "
                                                                               "person answers")


def test_several_participants_at_once_each_with_their_own_file(tmp_path, simulated_learner):
    study_dir = tmp_path / "study"
    participants = ["ada", "bo", "cy"]
    with served(create_app(simulated_learner, study_dir)) as client:
        def answer_all(participant):
            auth = client.bearer_for(participant)
            opened = client.post(f"/api/sessions/{participant}/open", json={},
                                 headers=auth).json()
            state = opened["state"]
            while not state["done"]:
                state = client.post(f"/api/sessions/{participant}/simulate", json={
                    "tab": opened["tab"], "query_id": state["query"]["id"]}, headers=auth).json()

        threads = [threading.Thread(target=answer_all, args=(p,)) for p in participants]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        listed = client.get("/api/study", headers=client.experimenter()).json()
        assert sorted(listed["participants"]) == participants
    alone = Session(simulated_learner, tmp_path / "alone" / "bo", "bo", "simulated")
    while not alone.done:
        alone.simulate(None, alone.pending.query_id)
    for participant in participants:
        records = read_feedback(study_dir / participant / FEEDBACK_FILE)
        assert len(records) == 8
        assert {record.metadata["participant"] for record in records} == {participant}
    # running beside the others changed nothing in a session
    assert (study_dir / "bo" / FEEDBACK_FILE).read_text().count('"answer"') == 8
    together = read_session(study_dir / "bo")
    replayed = simulated_learner.replay(together.records)[-1]
    assert np.array_equal(replayed.probabilities, alone.belief.probabilities)
    aggregate(study_dir)
    table = pd.read_csv(study_dir / "sessions.csv")
    assert sorted(set(table["participant"])) == participants and len(table) == 3 * 9
    assert (table.groupby("participant")["answered"].max() == 8).all()


# --- the server as a process: kill, restart, the simulated human over HTTP --------------------


@pytest.mark.slow
def test_a_killed_server_loses_no_answer_and_a_restart_resumes(tmp_path):
    study_dir = tmp_path / "study"
    arguments = ("experiment=study_smoke", "human=boltzmann", f"paths.outputs={tmp_path}",
                 f"study_dir={study_dir}")
    server = Server(*arguments)
    try:
        before = simulate_session(server, "p1", count=3)
    finally:
        server.kill()  # SIGKILL: no shutdown, no flush on the way out
    assert len(read_feedback(study_dir / "p1" / FEEDBACK_FILE)) == 3
    with (study_dir / "p1" / FEEDBACK_FILE).open("a") as handle:
        handle.write('{"format": "rrc.feedback", "vers')  # a write the kill cut short
    restarted = Server(*arguments)
    try:
        assert "resuming p1" in restarted.line
        opened = restarted.open("p1").json()
        state = opened["state"]
        assert state["answered"] == 3 and state["query"]["id"] == before["query"]["id"]
        final = simulate_session(restarted, "p1", tab=opened["tab"])
        live = restarted.get("p1", "posterior").json()
    finally:
        restarted.stop()
    assert final["done"] and final["answered"] == 8
    finished = run_python_module("pipelines.replay", str(study_dir / "p1"))
    assert finished.returncode == 0, finished.stderr
    replayed = np.load(study_dir / "p1" / "replay" / "posterior.npz", allow_pickle=False)
    np.testing.assert_allclose(replayed["probabilities"], live["probabilities"], rtol=0,
                               atol=1e-12)
    assert (study_dir / "p1" / "replay" / "learning_curve.png").exists()


@pytest.mark.slow
def test_the_simulated_human_over_http_makes_the_regret_fall(tmp_path):
    server = Server("experiment=study_smoke", "human=boltzmann", "n_queries=12",
                    f"paths.outputs={tmp_path}", f"study_dir={tmp_path / 'study'}")
    try:
        curves = {participant: [point["regret"] for point in
                                simulate_session(server, participant)["curve"]]
                  for participant in ("a", "b", "d", "f")}
    finally:
        server.stop()
    for participant, regret in curves.items():
        assert len(regret) == 13 and regret[0] > 0, (participant, regret)
        assert regret[-1] < regret[0] and regret[-1] <= min(regret[:2]), (participant, regret)
    assert np.mean([regret[-1] for regret in curves.values()]) < 0.1 * np.mean(
        [regret[0] for regret in curves.values()])


def test_replay_names_a_bad_line_and_exits_2(tmp_path, simulated_learner):
    session = Session(simulated_learner, tmp_path / "p1", "p1", "simulated")
    session.simulate(None, session.pending.query_id)
    session.simulate(None, session.pending.query_id)  # a bad last line would be dropped
    path = tmp_path / "p1" / FEEDBACK_FILE
    path.write_text(path.read_text().replace('"answer":', '"answer_":', 1))
    finished = run_python_module("pipelines.replay", str(tmp_path / "p1"))
    assert finished.returncode == 2
    assert finished.stderr.strip() == (f"error: {path}:1: answer: got \"nothing\"; allowed: the "
                                       "member must be present (null where it allows it)")
    assert not (tmp_path / "p1" / "replay").exists()


def test_every_kind_round_trips_with_its_answer_model_and_version_1_still_reads(tmp_path):
    """A record carries its answer model (version 2), so a ranking or a rating replays into the
    same likelihood; a version-1 record (no model member) reads as one pick."""
    import rrc
    from rrc.feedback import Feedback as F

    class Points:
        def trajectory_features(self, trajectory):
            return np.asarray(trajectory, dtype=float)

    t, env = np.random.default_rng(0).normal(size=(6, 2)), Points()
    answered = [F.ranking(env, t[:3], [2, 0, 1]), F.rating(env, t[0], t[1:], level=2),
                F.binary(env, t[0], t[1:], good=True), F.weak_comparison(env, t[:2], 2),
                F.scale(env, t[:2], 4), F.one_of(env, t, [[0], [1, 2, 3, 4, 5]], group=1),
                F.composed(env, t[0], t[1:4], population=20), F.edit(env, t[0], t[1], t[2])]
    path = tmp_path / "feedback.jsonl"
    write_feedback(path, [FeedbackRecord(feedback) for feedback in answered])
    rewards = rrc.circle(16)
    for written, read in zip(answered, read_feedback(path), strict=True):
        assert read.feedback.model == written.model and read.feedback.answer == written.answer
        np.testing.assert_array_equal(read.feedback.log_likelihood(rewards),
                                      written.log_likelihood(rewards))
    old = {key: value for key, value in _record(version=1).items() if key != "model"}
    (tmp_path / "old.jsonl").write_text(json.dumps(old) + "\n")
    [record] = read_feedback(tmp_path / "old.jsonl")
    assert record.feedback.model == rrc.answers.CHOICE



# --- the participant's path, the kinds beyond Table 1, designs --------------------------------


def _answer_any(session: Session, tab: str, choice: int = 0) -> None:
    """Answer the query asked with a valid answer of its kind (a correction: another path)."""
    pending = session.pending
    kind = pending.query.kind
    if kind in ("demonstration", "correction"):
        walk = pending.choices[1 if kind == "correction" else choice].walk
        session.answer(tab, pending.query_id, None, list(walk))
    elif kind == "ranking":
        session.answer(tab, pending.query_id, None, None,
                       list(range(pending.query.n_choices))[::-1])
    else:
        session.answer(tab, pending.query_id, min(choice, pending.query.n_answers - 1), None)


def test_the_kinds_beyond_table_1_are_accepted_and_asked(tmp_path):
    kinds = ["ranking", "rating", "weak_comparison", "scale", "binary", "set_valued"]
    learner = build_learner(study_config(tmp_path, f"kinds=[{','.join(kinds)}]",
                                         "n_queries=6"))
    session = Session(learner, tmp_path / "p1", "p1", "person")
    tab = session.open(None, False)
    while not session.done:
        _answer_any(session, tab)
    records = read_feedback(tmp_path / "p1" / FEEDBACK_FILE)
    assert sorted(record.feedback.kind for record in records) == sorted(kinds)  # each once
    for record in records:
        query = record.feedback
        words = record.metadata["answer_label"]
        assert words.startswith("You ") and "_" not in words
        if query.kind == "ranking":  # the order sent, best first: the last path first
            order = query.model.ordering(query.n_choices, query.answer)
            assert list(order) == list(range(query.n_choices))[::-1][:len(order)]
    replayed = learner.replay(records, "p1", tmp_path / "p1" / FEEDBACK_FILE, (),
                              read_session(tmp_path / "p1").design)[-1]
    assert np.array_equal(replayed.probabilities, session.belief.probabilities)


@pytest.fixture(scope="module")
def balanced_learner(tmp_path_factory):
    return build_learner(study_config(tmp_path_factory.mktemp("out"), "n_queries=20",
                                      "design.attention_checks=2"))


def test_a_latin_square_balances_the_order_of_the_kinds_in_a_fixed_mix(balanced_learner):
    kinds = list(balanced_learner.config.kinds)
    designs = [balanced_learner.design(f"p{i}") for i in range(1, len(kinds) + 1)]
    for place in range(len(kinds)):  # each kind comes at each place once over the rows
        assert sorted(design["order"][place] for design in designs) == sorted(kinds)
    counts = [{kind: design["slots"].count(kind) for kind in kinds} for design in designs]
    assert all(count == counts[0] for count in counts)  # one mix for everyone
    assert min(counts[0].values()) >= 1 and sum(counts[0].values()) == 18  # every kind
    for design in designs:
        assert design["slots"].count("attention") == 2 and design["slots"][0] != "attention"
        assert set(design["attention"].values()) <= {0, 1}
    assert balanced_learner.design("p3") == designs[2]  # the same participant, the same design


def test_a_seeded_random_order_and_a_mix_of_one_s_own(tmp_path):
    learner = build_learner(study_config(
        tmp_path, "design.order=random", "n_queries=6", "kinds=[comparison,rating,binary]",
        "+design.mix={comparison: 4, rating: 1, binary: 1}"))
    first, again, other = (learner.design(p) for p in ("ada", "ada", "bo"))
    assert first == again
    for design in (first, other):
        assert sorted(design["slots"]) == sorted(["comparison"] * 4 + ["rating", "binary"])
    with pytest.raises(ConfigError, match="design.mix: got 5 queries; allowed: n_queries - "):
        study_config(tmp_path, "n_queries=6", "+design.mix={comparison: 5}")


def test_no_query_is_asked_twice(tmp_path):
    learner = build_learner(study_config(tmp_path, "human=boltzmann", "kinds=[comparison,"
                                         "rating,binary]", "n_queries=8"))
    session = Session(learner, tmp_path / "p1", "p1", "simulated")
    while not session.done:
        session.simulate(None, session.pending.query_id)
    keys = session._asked()
    assert len(keys) == 8 and len(set(keys)) == 8


def test_undo_skip_practice_and_attention_are_kept_as_what_they_are(tmp_path):
    learner = build_learner(study_config(
        tmp_path, "pages.practice=true", "design.attention_checks=1",
        "pages.consent='I agree.'", "+pages.questionnaire=[{id: fun, text: 'Fun?', "
        "options: [no, yes]}]"))
    folder = tmp_path / "study" / "p1"
    session = Session(learner, folder, "p1", "person")
    tab = session.open(None, False)
    with pytest.raises(Exception, match="phase: the session is at its consent page"):
        session.answer(tab, session.pending and session.pending.query_id or "q0", 0, None)
    assert session.phase == "consent"
    session.consent(tab, True)
    assert session.phase == "practice" and session.pending.number == 0
    prior = session.belief.probabilities.copy()
    _answer_any(session, tab)  # the practice question: not learned from
    assert np.array_equal(session.belief.probabilities, prior)
    first = session.pending
    _answer_any(session, tab)
    assert not np.array_equal(session.belief.probabilities, prior)
    state = session.undo(tab)
    assert np.array_equal(session.belief.probabilities, prior)  # rebuilt without it
    assert state["query"]["number"] == 1 and state["query"]["kind"] == first.query.kind
    assert np.array_equal(session.pending.query.choice_features, first.query.choice_features)
    with pytest.raises(Exception, match="undo: the last question has no answer"):
        session.undo(tab)
    _answer_any(session, tab, choice=1)
    session.skip(tab, session.pending.query_id, "skip")
    session.skip(tab, session.pending.query_id, "cant_tell")
    while session.phase == "queries":
        if session.design["slots"][session.pending.number - 1] == "attention":
            expected = session.design["attention"][str(session.pending.number)]
            session.answer(tab, session.pending.query_id, 1 - expected, None)  # failed
        else:
            _answer_any(session, tab)
    assert session.phase == "questionnaire"
    with pytest.raises(Exception, match="answers.fun: got 'maybe'; allowed: one of no, yes"):
        session.questionnaire(tab, {"fun": "maybe"})
    state = session.questionnaire(tab, {"fun": "yes"})
    assert state["phase"] == "debrief" and state["completion_code"] == session.code
    stored = read_session(folder)
    statuses = [record.metadata["status"] for record in stored.records]
    assert statuses[:3] == ["practice", "undone", "answered"]
    (attention,) = [r for r in stored.records if r.metadata["status"] == "attention"]
    assert attention.metadata["attention"]["passed"] is False
    assert [event["event"] for event in stored.skips] == ["skip", "cant_tell"]
    assert [event["number"] for event in stored.skips] == [2, 3]
    assert [event["event"] for event in stored.events][-2:] == ["questionnaire", "complete"]
    assert len(stored.answers) == learner.config.n_queries - 3  # two skips, one check
    resumed = Session(learner, folder, "p1", "person")  # the file alone gives it all back
    assert np.array_equal(resumed.belief.probabilities, session.belief.probabilities)
    assert resumed.phase == "debrief" and resumed.code == session.code
    table = aggregate(tmp_path / "study")
    assert len(table) == len(stored.answers) + 1
    assert list(table["kind"][1:]) == [record.feedback.kind for record in stored.answers]


def test_a_path_of_one_s_own_is_taken_grounded_by_its_features(tmp_path):
    learner = build_learner(study_config(tmp_path, "kinds=[demonstration,correction]",
                                         "schedule=round_robin", "n_queries=2"))
    session = Session(learner, tmp_path / "p1", "p1", "person")
    tab = session.open(None, False)
    pending = session.pending
    grid = learner.world.grid(pending.query.source)
    library = learner.world.query_sets[pending.query.source].library
    walks = sorted((list(c.walk) for c in pending.choices), key=len)
    own = None
    for walk in walks:  # a library path with a step out and back: a path of one's own
        for i in range(1, len(walk) - 1):
            cell, cols = walk[i], grid["cols"]
            for side in (cell - cols, cell + cols, cell - 1, cell + 1):
                if (0 <= side < grid["rows"] * cols and side not in (grid["goal"],)
                        and abs(side % cols - cell % cols) <= 1):
                    candidate = walk[:i + 1] + [side, cell] + walk[i + 1:]
                    if len(candidate) - 1 > library.horizon:
                        continue
                    features = learner.world.walk_features(pending.query, candidate)
                    if not np.any(np.all(np.abs(pending.query.choice_features - features)
                                         <= 1e-9, axis=1)):
                        own = candidate
                        break
            if own:
                break
        if own:
            break
    assert own is not None
    session.answer(tab, pending.query_id, None, own)
    (record,) = read_feedback(tmp_path / "p1" / FEEDBACK_FILE)
    answered = record.feedback
    assert record.metadata["drawn"] and answered.n_choices == pending.query.n_choices + 1
    assert answered.answer == answered.n_choices - 1
    np.testing.assert_array_equal(answered.choice_features[-1],
                                  learner.world.walk_features(pending.query, own))
    robot = list(session.pending.robot)  # the correction: unchanged is refused
    with pytest.raises(Exception, match="cells: the robot's path unchanged"):
        session.answer(tab, session.pending.query_id, None, robot)
    _answer_any(session, tab)
    stored = read_session(tmp_path / "p1")
    replayed = learner.replay(stored.records, "p1", None, stored.skips, stored.design)[-1]
    assert np.array_equal(replayed.probabilities, session.belief.probabilities)
