"""The flight world of FlightPref in the study (pipelines/study/flight.py): 3 flights, a pick or
words read by the FlightPref grounding, the exact belief over 5^8 rewards, the protocol.

The grounding is fitted once for the module (the cache of its outputs folder), as a server's
first start fits it.
"""

from __future__ import annotations

import numpy as np
import pytest
from study_support import ROOT, served, study_config

from pipelines import flightpref
from pipelines.framework import ConfigError
from pipelines.replay import main as replay_main
from pipelines.study.config import LAVA_KINDS, RGB_KINDS
from pipelines.study.flight import FLIGHT_KINDS, describe_flight, reward_index
from pipelines.study.learner import FEEDBACK_FILE, build_learner, read_session
from pipelines.study.server import create_app
from pipelines.study.worlds import GridStudyWorld, LavaStudyWorld, StudyWorld

FLIGHTS = ("env=flights", "reward_space.n=390625", "n_queries=4")


def first_scored_round(data) -> tuple[int, int, flightpref.data.Round]:
    """The first eval round with an utterance and final_correct: (its game, its index among the
    eval rounds with an utterance, the round)."""
    number = 0
    for game, played in enumerate(data.eval):
        for round_ in played.rounds:
            if round_.utterance:
                if round_.final_correct:
                    return game, number, round_
                number += 1
    raise AssertionError("eval.json has no scored round")


@pytest.fixture(scope="module")
def outputs():
    """The repository's outputs folder: its grounding cache (cache/study/) is fitted once,
    then read by every later run (the sessions go to each test's own folder)."""
    return ROOT / "outputs"


@pytest.fixture(scope="module")
def learner(outputs):
    return build_learner(study_config(outputs, *FLIGHTS))


def test_every_world_implements_the_protocol(learner):
    assert isinstance(learner.world, StudyWorld)
    assert GridStudyWorld.kinds == RGB_KINDS and LAVA_KINDS == LavaStudyWorld.kinds
    assert learner.world.kinds == FLIGHT_KINDS
    assert learner.rewards.shape == (5**8, 8)
    assert learner.prior().rewards.shape == (5**8, 8)


def test_a_flight_is_its_features_in_words():
    words = describe_flight(np.array([0.5, 0, 1, 0, 0, 0.2, 0.25, 0.37]))
    assert words == ["arrives 12.5 h before the meeting", "carrier: Delta", "longest stop 5.0 h",
                     "1 stop", "price 37"]


@pytest.mark.parametrize("overrides, message", [
    (("kinds=[comparison,off]",), "kinds[1]: got 'off'; allowed: the kinds this env grounds, "
                                  "comparison, language"),
    (("kinds=[language]",), "kinds: got no comparison"),
    (("belief=particles",), "belief: got particles; allowed: belief=grid"),
])
def test_a_flight_study_of_kinds_or_beliefs_it_cannot_read_is_one_line(outputs, overrides,
                                                                       message):
    with pytest.raises(ConfigError, match="^" + message.replace("[", r"\[")):
        study_config(outputs, *FLIGHTS, *overrides)
    with pytest.raises(ConfigError, match=r"^reward_space: got 120 rewards"):
        study_config(outputs, "env=flights", "reward_space.n=120")
    with pytest.raises(ConfigError, match=r"^n_queries: got 4; allowed: at most "
                                          r"env.option_sets = 3 \(a flight set is asked once"):
        study_config(outputs, *FLIGHTS, "env.option_sets=3")
    study_config(outputs, *FLIGHTS, "env.option_sets=3", "design.repeat=true")


def test_words_and_picks_update_the_exact_belief_and_replay_to_it(tmp_path, learner, capsys):
    data = flightpref.data.load(learner.world.pref.data)
    _, _, round_ = first_scored_round(data)
    app = create_app(learner, tmp_path / "study")
    with served(app) as client:
        headers = client.bearer_for("p1")
        opened = client.post("/api/sessions/p1/open", json={}, headers=headers).json()
        tab, state = opened["tab"], opened["state"]
        assert state["world"]["type"] == "flight" and len(state["world"]["flights"]) == 3
        assert state["query"]["kind"] == "comparison" and state["world"]["free_text"]
        assert "posterior" not in state and "plan" not in state  # a participant's page
        inside = client.get("/api/sessions/p1/state", params={"tab": tab},
                            headers=client.experimenter()).json()
        assert len(inside["posterior"]["mean"]) == 8 and inside["posterior"]["points"] == []
        assert inside["plan"] in (0, 1, 2)  # the flight the assistant would book
        answers = [{"text": round_.utterance}, {"choice": 2}, {"text": "the cheapest one"}]
        for body in answers:
            response = client.post("/api/sessions/p1/answer", headers=headers, json={
                "tab": tab, "query_id": state["query"]["id"], **body})
            assert response.status_code == 200, response.text
            state = response.json()
        for body, status in (({"text": ""}, 422), ({"text": "x", "choice": 0}, 422),
                             ({"text": "x" * 501}, 422)):
            refused = client.post("/api/sessions/p1/answer", headers=headers, json={
                "tab": tab, "query_id": state["query"]["id"], **body})
            assert refused.status_code == status and refused.json()["error"].startswith(
                "text: "), refused.text
        live = app.state.sessions.get("p1").belief
    records = read_session(tmp_path / "study" / "p1").records
    assert [record.feedback.kind for record in records] == ["language", "comparison",
                                                            "language"]
    assert records[0].metadata["utterance"] == round_.utterance
    assert records[0].metadata["reading"] == "mixed"
    replayed = learner.replay(records, "p1", tmp_path / "study" / "p1" / FEEDBACK_FILE)[-1]
    np.testing.assert_allclose(replayed.probabilities, live.probabilities, rtol=0, atol=1e-15)
    replay_main([str(tmp_path / "study" / "p1")])  # python -m pipelines.replay reads words too
    printed = capsys.readouterr().out
    assert "replayed 3 answers of p1" in printed and "option " in printed
    with np.load(tmp_path / "study" / "p1" / "replay" / "posterior.npz") as saved:
        np.testing.assert_allclose(saved["probabilities"], live.probabilities, atol=1e-15)
    # the words are read by the grounding: the record's features and answer do not decide it
    first = learner.world.update(learner.prior(), records[0].feedback, records[0].metadata)
    expected = learner.prior().condition(learner.world.log_likelihood(
        round_.utterance, records[0].feedback.choice_features))
    np.testing.assert_allclose(first.probabilities, expected.probabilities, rtol=1e-12)


def test_a_real_sentence_moves_the_belief_toward_its_writer_s_reward(learner):
    data = flightpref.data.load(learner.world.pref.data)
    game, _, round_ = first_scored_round(data)
    truth = data.eval[game].reward
    prior = learner.prior()
    query = learner.world.candidates(["comparison"], prior, beta=5.0, max_candidates=8,
                                     min_weight=0.0)[0]
    query = query.__class__(query.kind, round_.options, beta=query.beta, source=0)
    answered, metadata = learner.world.text_answer(query, round_.utterance)
    mean = learner.world.update(prior, answered, metadata).mean()
    assert np.linalg.norm(mean - truth) < np.linalg.norm(prior.mean() - truth)
    assert mean @ truth > 0
    assert reward_index(truth, learner.world.pref.levels) < len(learner.rewards)
    np.testing.assert_array_equal(
        learner.rewards[reward_index(truth, learner.world.pref.levels)], truth)


def test_the_flight_world_under_the_participant_s_path(tmp_path, outputs):
    """Consent, a practice question, words and picks, an attention check (a pick: words are
    refused there), an undone answer in words, a skip, the questionnaire and the debrief; the
    session replays to its live belief, and the page's script is the flight world's."""
    learner = build_learner(study_config(
        outputs, *FLIGHTS, "design.attention_checks=1", "pages.practice=true",
        "pages.consent=Taking part is voluntary.", f"study_dir={tmp_path / 'study'}"))
    app = create_app(learner, tmp_path / "study")
    with served(app) as client:
        assert client.get("/api/study").json()["world_scripts"] == ["/static/worlds/flight.js"]
        headers = client.bearer_for("p1")
        opened = client.post("/api/sessions/p1/open", json={}, headers=headers).json()
        tab, state = opened["tab"], opened["state"]

        def post(path, status=200, **body):
            response = client.post(f"/api/sessions/p1/{path}", headers=headers,
                                   json={"tab": tab, **body})
            assert response.status_code == status, response.text
            return response.json()

        assert state["phase"] == "consent" and state["query"] is None
        state = post("consent", agree=True)
        assert state["phase"] == "practice" and state["world"]["type"] == "flight"
        assert len(state["query"]["choices"]) == 3  # the set's 3 flights, as the page shows
        state = post("answer", query_id=state["query"]["id"], text="the cheapest flight")
        assert state["phase"] == "queries"
        state = post("answer", query_id=state["query"]["id"], text="no stops please")
        assert state["last"] == "You wrote: \u201cno stops please\u201d." and state["can_undo"]
        state = post("undo")
        attention = skipped = False
        while state["phase"] == "queries":
            query = state["query"]
            if query["attention"]:
                attention = True
                expected = learner.design("p1")["attention"][str(query["number"])]
                assert f"flight {'ABC'[expected]}" in query["instruction"]
                refused = post("answer", 422, query_id=query["id"], text="the first one")
                assert refused["error"].startswith("text: an attention check")
                state = post("answer", query_id=query["id"], choice=expected)
            elif query["number"] >= 2 and not skipped:
                skipped = True
                state = post("skip", query_id=query["id"], reason="skip")
            else:
                state = post("answer", query_id=query["id"], text="a short flight on Delta")
        assert attention and state["phase"] == "debrief" and state["completion_code"]
        live = app.state.sessions.get("p1").belief
    stored = read_session(tmp_path / "study" / "p1")
    statuses = [record.metadata.get("status") for record in stored.records]
    assert statuses.count("practice") == 1 and statuses.count("undone") == 1
    assert statuses.count("attention") == 1 and len(stored.skips) == 1
    assert all(record.metadata["asked_kind"] == "comparison" for record in stored.records
               if record.feedback.kind == "language")
    replayed = learner.replay(stored.records, "p1", stored.folder / FEEDBACK_FILE,
                              stored.skips, stored.design)[-1]
    np.testing.assert_allclose(replayed.probabilities, live.probabilities, rtol=0, atol=1e-15)
