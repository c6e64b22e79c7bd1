"""The experimenter in a real browser (Debian's Chromium, headless, driven by Playwright): links
made on the dashboard, progress watched while a participant answers, the study exported.

Run by ``make test-browser`` (RRC_BROWSER_TEST=1), as tests/test_study_browser.py is; its
browser and page fixtures are the same.
"""

from __future__ import annotations

import io
import json
import zipfile

import httpx
import pandas as pd
import pytest
from study_browser_helpers import assert_accessible, no_horizontal_scroll
from study_support import bearer
from test_study_browser import browser, page, pytestmark, study  # noqa: F401 (fixtures)

from pipelines.study.learner import FEEDBACK_FILE
from rrc.io import read_feedback

KINDS = "kinds=[comparison,off,reward_punishment]"  # answered by a choice index


def _answer(client: httpx.Client, participant: str, token: str, state: dict | None,
            tab: str | None) -> tuple[dict, str]:
    """One answer of the participant, as their page sends it (choice 0); the new state."""
    api = f"/api/sessions/{participant}"
    if state is None:
        opened = client.post(f"{api}/open", json={}, headers=bearer(token)).json()
        return opened["state"], opened["tab"]
    response = client.post(f"{api}/answer", headers=bearer(token), json={
        "tab": tab, "query_id": state["query"]["id"], "choice": 0})
    assert response.status_code == 200, response.text
    return response.json(), tab


def _row_text(tab, participant: str) -> str:
    return tab.locator(f'#participants tr[data-participant="{participant}"]').inner_text()


def test_the_experimenter_makes_links_watches_progress_and_exports(tmp_path, page):  # noqa: F811
    server = study(tmp_path, KINDS)
    try:
        page.goto(f"{server.url}/experimenter?token={server.experimenter}")
        page.wait_for_function("window.rrcDashboard && window.rrcDashboard.overview")
        assert page.url == f"{server.url}/experimenter"  # the token left the address bar
        assert_accessible(page, "the dashboard before any answer")
        page.locator("#links-n").fill("2")
        page.get_by_role("button", name="Make links").click()
        page.wait_for_function("Object.keys(window.rrcDashboard.links).length === 2")
        links = page.evaluate("window.rrcDashboard.links")
        assert sorted(links) == ["p2", "p3"]  # p1 got the link the server printed
        listed = page.locator("#links li").all_inner_texts()
        assert sorted(listed) == sorted(f"{who} {url}" for who, url in links.items())
        participant, url = "p2", links["p2"]
        token = url.split("?token=")[1]
        page.wait_for_function(
            "document.querySelector('#participants tr[data-participant=\"p3\"]')")
        assert "not started" in _row_text(page, participant)

        n_queries = server.client.get("/api/study").json()["n_queries"]
        state, tab = _answer(server.client, participant, token, None, None)
        for answered in range(1, 4):
            state, tab = _answer(server.client, participant, token, state, tab)
            page.wait_for_function(
                "([who, n]) => window.rrcDashboard.overview.participants.find("
                "(row) => row.participant === who).answered === n", arg=[participant, answered],
                timeout=20_000)
            text = _row_text(page, participant)
            assert f"{answered} of {n_queries}" in text and "incomplete" in text
        curve = page.locator(f'#participants tr[data-participant="{participant}"] polyline')
        assert curve.count() >= 1  # its learning curve is drawn
        while not state["done"]:
            state, tab = _answer(server.client, participant, token, state, tab)
        page.wait_for_function(
            "(who) => window.rrcDashboard.overview.participants.find("
            "(row) => row.participant === who).done", arg=participant, timeout=20_000)
        assert "complete" in _row_text(page, participant)
        assert "incomplete" not in _row_text(page, participant)
        assert page.locator("#across polyline").count() >= 2  # the mean, and each session
        assert_accessible(page, "the dashboard with a completed session and its curves")
        page.set_viewport_size({"width": 390, "height": 844})
        wide = page.evaluate("""[...document.querySelectorAll('body *')].filter(
            (node) => node.getBoundingClientRect().right > window.innerWidth + 0.5
            && !node.closest('.table-scroll')).map((node) => node.tagName + '#' + node.id
            + '.' + node.className + ' ' + Math.round(node.getBoundingClientRect().right))""")
        assert no_horizontal_scroll(page), f"the dashboard scrolls sideways at 390 px: {wide}"
        assert_accessible(page, "the dashboard at 390 px")

        with page.expect_download() as download:
            page.get_by_role("button", name="Export the study").click()
        archive_path = tmp_path / "export.zip"
        download.value.save_as(archive_path)
        archive = zipfile.ZipFile(archive_path)
        on_disk = (tmp_path / "study" / participant / FEEDBACK_FILE).read_bytes()
        assert archive.read(f"sessions/{participant}/{FEEDBACK_FILE}") == on_disk
        records = read_feedback(tmp_path / "study" / participant / FEEDBACK_FILE)
        assert len(records) == n_queries
        assert all(record.metadata["answered_by"] == "person" for record in records)
        lines = [json.loads(line) for line in archive.read("feedback.jsonl").splitlines()]
        assert [line["metadata"]["number"] for line in lines] == list(range(1, n_queries + 1))
        design = json.loads(archive.read("design.json"))
        assert design["design"]["kinds"] == ["comparison", "off", "reward_punishment"]
        table = pd.read_csv(io.BytesIO(archive.read("sessions.csv")))
        assert list(table["answered"]) == list(range(n_queries + 1))
        people = pd.read_csv(io.BytesIO(archive.read("participants.csv")))
        assert set(people["participant"]) == {"p1", "p2", "p3"}
        assert people.set_index("participant").loc["p2", "done"]
    finally:
        server.stop()


@pytest.mark.parametrize("token", ["", "guessed"])
def test_the_dashboard_without_the_experimenter_s_token_shows_nothing(tmp_path, page,  # noqa: F811
                                                                      token):
    server = study(tmp_path)
    try:
        page.goto(f"{server.url}/experimenter" + (f"?token={token}" if token else ""))
        message = page.locator("#message")
        message.wait_for(state="visible")
        assert message.inner_text().startswith("token: ")
        assert page.locator("#participants tbody tr").count() == 0
    finally:
        server.stop()


# --- a person's sentence in the flight world (issue: language as a reward-rational choice) -----


def test_a_real_sentence_typed_into_the_page_moves_the_belief_toward_its_writer_s_reward(
        tmp_path, page):  # noqa: F811
    import numpy as np
    from study_support import ROOT, Server
    from test_study_flight import first_scored_round

    from pipelines.study.flight import describe_flight, fitted_grounding, reward_index

    outputs = ROOT / "outputs"  # the grounding's cache (fitted here when it is not there yet)
    pref, data = fitted_grounding(str(outputs))[:2]
    game, number, round_ = first_scored_round(data)
    truth = data.eval[game].reward
    server = Server("experiment=study_smoke", "env=flights", "reward_space.n=390625",
                    "n_queries=3", f"paths.outputs={outputs}", f"study_dir={tmp_path / 'study'}",
                    "env.pool=eval", f"env.first_round={number}", "env.option_sets=1",
                    f"true_reward={reward_index(truth, pref.levels)}",
                    "pages.show_internals=true",  # the page shows the belief: read it there
                    "design.repeat=true")  # the one set of the round asked again
    try:
        page.goto(server.link("p1"))
        page.wait_for_function("window.rrcStudy && window.rrcStudy.state")
        page.get_by_role("button", name="Next").click()  # past the instructions
        before = page.evaluate("window.rrcStudy.state")
        assert before["world"]["type"] == "flight"
        cards = page.locator("#form .flight")
        assert cards.count() == 3
        assert page.locator("#belief svg[aria-label^='The reward the assistant']").count() == 1
        assert "The assistant would book flight" in page.locator("#plan").inner_text()
        for index, option in enumerate(round_.options):  # the game's own 3 flights, in words
            for words in describe_flight(option):
                assert words in cards.nth(index).inner_text()
        page.get_by_label("Or say what you want, in your own words").fill(round_.utterance)
        page.get_by_role("button", name="Send my words").click()
        page.wait_for_function("window.rrcStudy.state.answered === 1")
        after = page.evaluate("window.rrcStudy.state")
        prior_mean, mean = np.array(before["posterior"]["mean"]), np.array(
            after["posterior"]["mean"])
        assert np.linalg.norm(mean - truth) < np.linalg.norm(prior_mean - truth)
        assert mean @ truth / np.linalg.norm(mean) / np.linalg.norm(truth) > 0
        (record,) = read_feedback(tmp_path / "study" / "p1" / FEEDBACK_FILE)
        assert record.feedback.kind == "language"
        assert record.metadata["utterance"] == round_.utterance
        assert page.locator("#form .flight").count() == 3  # the next query is asked
        # a pick answers too
        page.get_by_role("button", name="Book flight B").click()
        page.wait_for_function("window.rrcStudy.state.answered === 2")
        kinds = [r.feedback.kind for r in read_feedback(tmp_path / "study" / "p1" /
                                                        FEEDBACK_FILE)]
        assert kinds == ["language", "comparison"]
    finally:
        server.stop()


def test_the_flight_world_s_pages_are_accessible_and_fit_390_px(tmp_path, page):  # noqa: F811
    """A participant's flight study (consent, practice, a query with words, an attention
    check, the debrief): axe-core clean on each page, no sideways scroll at 390 px."""
    from study_browser_helpers import assert_accessible, current_state, no_horizontal_scroll
    from study_support import ROOT, Server

    server = Server("experiment=study_smoke", "env=flights", "reward_space.n=390625",
                    "n_queries=3", f"paths.outputs={ROOT / 'outputs'}",
                    f"study_dir={tmp_path / 'study'}",
                    "env.option_sets=3", "design.attention_checks=1", "pages.practice=true",
                    "pages.consent=Taking part is voluntary.")
    try:
        page.set_viewport_size({"width": 390, "height": 800})
        page.goto(server.link("p1"))
        page.wait_for_function("window.rrcStudy && window.rrcStudy.state")
        assert_accessible(page, "flight instructions")
        page.get_by_role("button", name="Next").click()
        page.get_by_label("I have read this and I agree to take part.").check()
        page.get_by_role("button", name="Continue").click()
        page.wait_for_function("window.rrcStudy.state.phase === 'practice'")
        assert page.locator("#form .flight").count() == 3
        assert page.get_by_label("Or say what you want, in your own words").count() == 1
        assert_accessible(page, "flight practice")
        assert no_horizontal_scroll(page)
        page.get_by_role("button", name="Book flight A").click()
        page.wait_for_function("window.rrcStudy.state.phase === 'queries'")
        seen_attention = False
        while current_state(page)["phase"] == "queries":
            state = current_state(page)
            answered = state["answered"]
            assert_accessible(page, f"flight query {state['query']['number']}")
            assert no_horizontal_scroll(page)
            if state["query"]["attention"]:
                seen_attention = True
                assert page.get_by_label("Or say what you want, in your own words").count() == 0
                letter = state["query"]["instruction"].split("choose flight ")[1][0]
                page.get_by_role("button", name=f"Book flight {letter}").click()
            else:
                page.get_by_label("Or say what you want, in your own words").fill(
                    "a cheap flight with no stops")
                page.get_by_role("button", name="Send my words").click()
            page.wait_for_function(f"window.rrcStudy.state.answered > {answered}"
                                   " || window.rrcStudy.state.phase !== 'queries'")
        assert seen_attention
        page.wait_for_function("window.rrcStudy.state.phase === 'debrief'")
        assert page.locator(".code").inner_text() == current_state(page)["completion_code"]
        assert_accessible(page, "flight debrief")
        kinds = [r.feedback.kind for r in read_feedback(tmp_path / "study" / "p1" /
                                                        FEEDBACK_FILE)]
        assert kinds.count("language") == 2 and "posterior" not in current_state(page)
    finally:
        server.stop()
