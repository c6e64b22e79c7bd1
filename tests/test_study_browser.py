"""The study's page in a real browser: Debian's Chromium, headless, driven by Playwright.

``make test-browser`` installs chromium when it is missing and sets RRC_BROWSER_TEST=1;
``make test`` skips this file. Each test starts ``python -m pipelines.study`` (a free port on
127.0.0.1) and a browser with a fresh profile, answers as a person would, by clicking (and by
keyboard), and stops both. The screenshots go to ``outputs/screenshots/`` (or
``$RRC_SCREENSHOTS``); docs/images/ holds a copy of them.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import pytest
from study_browser_helpers import (
    answer_by_clicking,
    answer_by_keyboard,
    assert_accessible,
    current_state,
    enabled_button,
    no_horizontal_scroll,
    tab_and_press,
    tab_to,
)
from study_support import ROOT, Server, bearer

from pipelines.study.learner import FEEDBACK_FILE, build_learner, read_session
from rrc.io import read_feedback

pytestmark = pytest.mark.skipif(os.environ.get("RRC_BROWSER_TEST") != "1",
                                reason="needs Chromium: run `make test-browser`")

CHROMIUM = os.environ.get("RRC_CHROMIUM", "/usr/bin/chromium")
# No background traffic: this machine's network is closed, and the test needs none.
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]
SCREENSHOTS = Path(os.environ.get("RRC_SCREENSHOTS", ROOT / "outputs" / "screenshots"))


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright, tempfile.TemporaryDirectory() as profile:
        context = playwright.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, headless=True, args=FLAGS,
            viewport={"width": 1280, "height": 900})
        yield context
        context.close()


@pytest.fixture
def page(browser):
    page = browser.new_page()
    errors = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    yield page
    page.close()
    assert errors == []  # the page's script never failed


def study(tmp_path, *overrides):
    return Server("experiment=study_smoke", f"paths.outputs={tmp_path}",
                  f"study_dir={tmp_path / 'study'}", *overrides)


def open_page(page, server: Server, participant: str = "p1", read: bool = True):
    """Open the participant's link (the token in it); the page takes the token out of the
    address it shows. ``read``: past the instructions ("Next")."""
    page.goto(server.link(participant))
    page.wait_for_function("window.rrcStudy && window.rrcStudy.state")
    assert page.url == f"{server.url}/session/{participant}"
    if read:
        page.get_by_role("button", name="Next").click()
    return current_state(page)


def assert_replay_matches_the_live_posterior(server: Server, folder: Path) -> None:
    assert server.get("p1", "posterior").status_code == 403  # hidden from the participant
    live = server.client.get(server.api("p1", "posterior"),
                             headers=bearer(server.experimenter)).json()
    stored = read_session(folder)
    replayed = build_learner(stored.config).replay(stored.records)[-1]
    np.testing.assert_allclose(replayed.rewards, live["rewards"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(replayed.probabilities, live["probabilities"], rtol=0, atol=1e-12)


@pytest.mark.parametrize("env", ["rgb_worlds", "lava_paper"])
def test_every_offered_kind_answered_by_clicking(tmp_path, page, env):
    server = study(tmp_path, f"env={env}", "schedule=round_robin", "n_queries=14")
    try:
        state = open_page(page, server)
        offered = [kind["kind"] for kind in state["kinds"] if kind["offered"]]
        asked, labels = [], []
        while not state["done"] and len(asked) < len(offered):
            kind = state["query"]["kind"]
            if env == "rgb_worlds" and kind in ("comparison", "demonstration"):
                SCREENSHOTS.mkdir(parents=True, exist_ok=True)
                page.wait_for_timeout(200)  # the page has drawn
                page.screenshot(path=str(SCREENSHOTS / f"study-{kind}.png"))
            answer_by_clicking(page, state)
            state = current_state(page)
            asked.append(kind)
            labels.append(state["last"])
        assert sorted(asked) == sorted(offered)
        assert page.locator("#last").inner_text() == f"{labels[-1]} Your answer is saved."
        folder = tmp_path / "study" / "p1"
        records = read_feedback(folder / FEEDBACK_FILE)
        assert [record.feedback.kind for record in records] == asked
        assert [record.metadata["answer_label"] for record in records] == labels
        assert all(record.metadata["answered_by"] == "person" for record in records)
        drawn = [record for record in records if record.feedback.kind in ("demonstration",
                                                                          "correction")]
        assert drawn and all(record.metadata["cells"] for record in drawn)
        assert_replay_matches_the_live_posterior(server, folder)
    finally:
        server.stop()


def test_the_page_is_usable_with_the_keyboard(tmp_path, page):
    server = study(tmp_path, "schedule=round_robin", "kinds=[comparison,demonstration]")
    try:
        state = open_page(page, server)
        assert state["query"]["kind"] == "comparison"
        # the question's heading has the focus: the next control is "I prefer path A"
        assert page.evaluate("document.activeElement.id") == "page-title"
        page.keyboard.press("Tab")
        assert page.evaluate("document.activeElement.textContent") == "I prefer path A"
        page.keyboard.press("Tab")
        page.keyboard.press("Enter")  # "I prefer path B"
        page.wait_for_function("window.rrcStudy.state.answered === 1")
        state = current_state(page)
        assert state["query"]["kind"] == "demonstration"
        walk = state["query"]["choices"][0]["walk"]
        assert page.evaluate("document.activeElement.id") == "page-title"  # moved on
        cols = state["grid"]["cols"]
        page.locator(".drawing").focus()
        keys = {-cols: "ArrowUp", cols: "ArrowDown", -1: "ArrowLeft", 1: "ArrowRight"}
        for here, there in zip(walk[:-1], walk[1:], strict=True):
            page.keyboard.press(keys[there - here])
        page.keyboard.press("Enter")
        page.wait_for_function("window.rrcStudy.state.answered === 2")
        (_, demonstration) = read_feedback(tmp_path / "study" / "p1" / FEEDBACK_FILE)
        assert demonstration.metadata["cells"] == walk
    finally:
        server.stop()


def test_a_second_tab_and_a_stale_query_get_a_message_and_a_4xx(tmp_path, browser, page):
    server = study(tmp_path, "kinds=[comparison]")  # every query answered by a choice
    try:
        first = open_page(page, server)
        second = browser.new_page()
        second.add_init_script("sessionStorage.setItem('rrc-study-read-p1', '1')")
        statuses = []
        second.on("response", lambda response: statuses.append(response.status)
                  if "/api/sessions/" in response.url else None)
        second.goto(server.link("p1"))
        message = second.locator("#message")
        message.wait_for(state="visible")
        assert message.inner_text().startswith("tab: this session is open in another tab")
        assert statuses == [409]
        second.get_by_role("button", name="Take over here").click()
        second.wait_for_function("window.rrcStudy.state !== null")
        assert current_state(second)["query"]["id"] == first["query"]["id"]
        answer_by_clicking(second, current_state(second))  # the second tab answers query 1
        # an answer to a query that is no longer asked: query 2 answered behind the page's back
        stale = current_state(second)["query"]["id"]
        assert second.evaluate("""async (query_id) => (await fetch(
            `/api/sessions/p1/answer`, {method: "POST", headers: {"Content-Type":
            "application/json", Authorization: `Bearer ${window.rrcStudy.token}`},
            body: JSON.stringify({tab: window.rrcStudy.tab, query_id, choice: 0})})).status""",
            stale) == 200
        answer_by_clicking(second, current_state(second), wait=False)
        second.locator("#message").wait_for(state="visible")
        assert second.locator("#message").inner_text().startswith(
            f"query_id: got '{stale}', a query that is not the one asked")
        assert statuses[-1] == 409
        # the first tab still shows query 1: its click is refused, and says why
        page.bring_to_front()  # a tab in the background gets no animation frames to click in
        answer_by_clicking(page, first, wait=False)
        page.locator("#message").wait_for(state="visible")
        assert page.locator("#message").inner_text().startswith("tab: another tab has taken")
        second.close()
        records = read_feedback(tmp_path / "study" / "p1" / FEEDBACK_FILE)
        assert len(records) == 2  # the refused answers wrote nothing
    finally:
        server.stop()


def test_a_page_without_the_link_s_token_says_so_and_opens_nothing(tmp_path, page):
    server = study(tmp_path)
    try:
        statuses = []
        page.on("response", lambda response: statuses.append(response.status)
                if "/api/sessions/" in response.url else None)
        page.goto(f"{server.url}/session/p1")  # the address without its token
        message = page.locator("#message")
        message.wait_for(state="visible")
        assert message.inner_text().startswith("token: missing; allowed: the link you were")
        page.goto(f"{server.url}/session/p1?token=guessed")
        message.wait_for(state="visible")
        page.wait_for_function("document.getElementById('message').textContent"
                               ".startsWith('token: not one')")
        assert statuses == [403] and not (tmp_path / "study" / "p1").exists()
    finally:
        server.stop()


PATH_OVERRIDES = ("n_queries=15", "design.attention_checks=1", "pages.practice=true",
                  "pages.consent='Your answers are recorded for research. You may stop at any "
                  "time.'",
                  "+pages.questionnaire=[{id: clarity, text: 'How clear were the questions?', "
                  "options: [Unclear, Clear]}, {id: comments, text: 'Anything else?'}]")


@pytest.mark.parametrize("width", [1280, 390])
def test_a_participant_s_whole_path_is_accessible_at_any_width(tmp_path, browser, width):
    """Instructions, consent, the practice question, every kind's form, an undo, a skip, an
    attention check, the questionnaire and the debrief: axe-core finds no violation on any
    page, and nothing scrolls sideways."""
    server = study(tmp_path, *PATH_OVERRIDES)
    page = browser.new_page()
    page.set_viewport_size({"width": width, "height": 900})
    errors = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    try:
        open_page(page, server, read=False)
        pages = []

        def check(name):
            pages.append(name)
            assert no_horizontal_scroll(page), name
            assert_accessible(page, name)

        assert page.locator("#progress").inner_text() == "Before you start"
        check("instructions")
        page.get_by_role("button", name="Next").click()
        check("consent")
        page.get_by_role("button", name="Continue").click()  # not agreed yet: refused
        assert page.locator("#message").inner_text().startswith("Please tick the box")
        assert current_state(page)["phase"] == "consent"
        page.get_by_label("I have read this and I agree to take part.").check()
        page.get_by_role("button", name="Continue").click()
        page.wait_for_function("window.rrcStudy.state.phase === 'practice'")
        check("practice")
        answer_by_clicking(page, current_state(page))
        assert page.locator("#last").inner_text().startswith("That was the practice question")
        kinds, undone, skipped = [], None, None
        while (state := current_state(page))["phase"] == "queries":
            query = state["query"]
            assert page.locator("#progress").inner_text() == (
                f"Question {query['number']} of 15")
            assert page.evaluate("document.activeElement.id") == "page-title"
            check(f"{query['number']} {query['kind']}")
            if skipped is None and query["number"] == 3:
                page.get_by_role("button", name="Skip this question").click()
                page.wait_for_function("window.rrcStudy.state.query.number === 4")
                assert page.locator("#last").inner_text().startswith("You skipped")
                skipped = query
                continue
            answer_by_clicking(page, state)
            kinds.append("attention" if query["attention"] else query["kind"])
            if undone is None and query["number"] == 2:
                page.get_by_role("button", name="Undo my last answer").click()
                page.wait_for_function("window.rrcStudy.state.query.number === 2")
                assert page.locator("#last").inner_text().startswith("Your last answer was "
                                                                      "taken back")
                undone = query
                assert current_state(page)["query"]["kind"] == query["kind"]  # asked again
                kinds.pop()
        offered = {entry["kind"] for entry in current_state(page)["kinds"] if entry["offered"]}
        assert "set_valued" in offered  # the default study offers every kind of the grid world
        assert "attention" in kinds and set(kinds) - {"attention"} | {skipped["kind"]} >= offered
        check("questionnaire")
        page.locator('label[for="question-clarity-1"]').click()
        page.get_by_label("Anything else?").fill("no")
        page.get_by_role("button", name="Send my answers").click()
        page.wait_for_function("window.rrcStudy.state.phase === 'debrief'")
        check("debrief")
        code = page.locator(".code").inner_text()
        folder = tmp_path / "study" / "p1"
        stored = read_session(folder)
        assert stored.completion_code == code and len(code) >= 16
        statuses = [record.metadata["status"] for record in stored.records]
        assert statuses.count("practice") == 1 and statuses.count("undone") == 1
        assert statuses.count("attention") == 1
        assert [record.metadata["attention"]["passed"] for record in stored.records
                if record.metadata["status"] == "attention"] == [True]
        assert [event["number"] for event in stored.skips] == [3]
        assert [event["event"] for event in stored.events][0] == "consent"
        assert stored.design["slots"].count("attention") == 1
        assert_replay_matches_the_live_posterior(server, folder)
        assert errors == [] and len(pages) >= 19
        if width == 1280:
            SCREENSHOTS.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(SCREENSHOTS / "study-debrief.png"))
    finally:
        page.close()
        server.stop()


def test_a_whole_session_by_keyboard_alone(tmp_path, page):
    server = study(tmp_path, *PATH_OVERRIDES)
    try:
        open_page(page, server, read=False)
        tab_and_press(page, enabled_button("Next"))
        tab_and_press(page, "el.id === 'agree'", "Space")
        tab_and_press(page, enabled_button("Continue"))
        page.wait_for_function("window.rrcStudy.state.phase === 'practice'")
        answer_by_keyboard(page, current_state(page))
        asked = set()
        while (state := current_state(page))["phase"] == "queries":
            asked.add(state["query"]["kind"])
            answer_by_keyboard(page, state)
        offered = {entry["kind"] for entry in state["kinds"] if entry["offered"]}
        assert asked == offered and len(asked) == 14  # every form, once at least
        tab_and_press(page, "el.type === 'radio'", "Space")
        tab_to(page, "el.tagName === 'TEXTAREA'")
        page.keyboard.type("by keyboard")
        tab_and_press(page, enabled_button("Send my answers"))
        page.wait_for_function("window.rrcStudy.state.phase === 'debrief'")
        (questionnaire,) = [event for event in read_session(tmp_path / "study" / "p1").events
                            if event["event"] == "questionnaire"]
        assert questionnaire["answers"] == {"clarity": "Unclear", "comments": "by keyboard"}
    finally:
        server.stop()
