"""Answering the study's page as a person would: by clicking (tests/test_study_browser.py)."""

from __future__ import annotations


def current_state(page) -> dict:
    """The state the page shows now (``window.rrcStudy.state``, the server's last answer)."""
    return page.evaluate("window.rrcStudy.state")


def _cell(page, cell: int):
    return page.locator(f'#form rect[data-cell="{cell}"]')


def _draw(page, query: dict, walk: list[int]) -> None:
    """Click the cells of ``walk`` on the drawing grid: for a correction, first take back the
    robot's path to where ``walk`` leaves it ("Undo a step"), then click onwards."""
    drawn = query["robot"] if query["kind"] == "correction" else walk[:1]
    common = 0
    while common < min(len(drawn), len(walk)) and drawn[common] == walk[common]:
        common += 1
    for _ in range(len(drawn) - common):
        page.get_by_role("button", name="Undo a step").click()
    for cell in walk[common:]:
        _cell(page, cell).click()
    page.get_by_role("button", name="Submit path").click()


def answer_by_clicking(page, state: dict, choice: int = 1, wait: bool = True) -> None:
    """Answer the query of ``state`` with choice ``choice`` (or the nearest there is) through
    the page's controls, and (``wait``) wait until the server has taken it."""
    query = state["query"]
    kind, choices = query["kind"], query["choices"]
    choice = min(choice, len(choices) - 1)
    if kind == "comparison":
        page.get_by_role("button", name=f"I prefer path {'AB'[choice]}").click()
    elif kind == "proxy_reward":
        page.get_by_role("button", name=f"Choose {choices[choice]['label']}").click()
    elif kind in ("demonstration", "correction"):
        _draw(page, query, choices[choice]["walk"])
    elif kind == "off":
        page.get_by_role("button", name="Stop the robot (S)" if choice == 0 else
                         "Let it continue (C)").click()
    elif kind == "reward_punishment":
        page.get_by_role("button", name="+1 Reward the robot" if choice == 0 else
                         "−1 Punish the robot").click()
    else:  # language, credit assignment: a radio button, then Submit
        page.locator(f'label[for="pick-{choice}"]').click()
        page.get_by_role("button", name="Submit").click()
    if wait:
        page.wait_for_function(f"window.rrcStudy.state.answered > {state['answered']}")
