"""Answering the study's page as a person would: by clicking (tests/test_study_browser.py),
and axe-core's accessibility checks on the page as it is."""

from __future__ import annotations

from importlib import resources

LETTERS = "ABCDEFGHIJ"


def current_state(page) -> dict:
    """The state the page shows now (``window.rrcStudy.state``, the server's last answer)."""
    return page.evaluate("window.rrcStudy.state")


def axe_violations(page) -> list[dict]:
    """axe-core's violations on the page as it is now (every rule axe runs by default, WCAG
    2.1 AA and its best practices), each ``{id, help, nodes: [target, ...]}``. axe-core comes
    from the Python package axe-playwright-python, which bundles it."""
    if not page.evaluate("typeof window.axe !== 'undefined'"):
        script = resources.files("axe_playwright_python").joinpath("axe.min.js").read_text()
        page.evaluate(script)
    result = page.evaluate("""async () => {
        const result = await axe.run(document, {resultTypes: ["violations"]});
        return result.violations.map((v) => ({id: v.id, help: v.help,
            nodes: v.nodes.map((n) => n.target.join(" ") + " :: " + n.failureSummary)}));
    }""")
    return result


def assert_accessible(page, where: str) -> None:
    violations = axe_violations(page)
    assert violations == [], f"{where}: {violations}"


def no_horizontal_scroll(page) -> bool:
    return page.evaluate("document.documentElement.scrollWidth <= window.innerWidth")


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
        _cell(page, cell).click(force=True)
    page.get_by_role("button", name="Submit path").click()


def answer_by_clicking(page, state: dict, choice: int = 1, wait: bool = True) -> None:
    """Answer the query of ``state`` with choice ``choice`` (or the nearest there is) through
    the page's controls, and (``wait``) wait until the server has taken it."""
    query = state["query"]
    kind, choices = query["kind"], query["choices"]
    before = page.evaluate("window.rrcStudy.state.query && window.rrcStudy.state.query.id")
    if query.get("attention"):
        expected = query["instruction"].rstrip(".")[-1]
        page.get_by_role("button", name=f"I prefer path {expected}").click()
    elif kind == "comparison":
        choice = min(choice, len(choices) - 1)
        page.get_by_role("button", name=f"I prefer path {LETTERS[choice]}").click()
    elif kind == "proxy_reward":
        choice = min(choice, len(choices) - 1)
        page.get_by_role("button", name=f"Choose {choices[choice]['label']}").click()
    elif kind in ("demonstration", "correction"):
        # a correction is sent only once changed: another of the paths on offer
        pick = max(1, min(choice, len(choices) - 1)) if kind == "correction" else min(
            choice, len(choices) - 1)
        _draw(page, query, choices[pick]["walk"])
    elif kind == "off":
        page.get_by_role("button", name="Stop the robot (S)" if choice == 0 else
                         "Let it continue (C)").click()
    elif kind == "ranking":  # the last path moved to the top, by its buttons
        last = LETTERS[len(choices) - 1]
        for _ in range(len(choices) - 1):
            page.get_by_role("button", name=f"Move path {last} up").click()
        page.get_by_role("button", name="Submit this order").click()
    elif kind in ("reward_punishment", "binary", "weak_comparison", "set_valued"):
        answers = query["answers"]
        page.get_by_role("button", name=answers[min(choice, len(answers) - 1)],
                         exact=True).click()
    else:  # language, credit assignment, rating, scale: a radio button, then submit
        name = {"rating": "rating", "scale": "scale"}.get(kind, "pick")
        count = len(query["answers"]) if query.get("answers") else len(choices)
        page.locator(f'label[for="{name}-{min(choice, count - 1)}"]').click()
        page.get_by_role("button", name="Submit my answer").click()
    if wait:
        page.wait_for_function(
            "(before) => !window.rrcStudy.busy && window.rrcStudy.state.query?.id !== before",
            arg=before)


# --- by keyboard alone ------------------------------------------------------------------------


def tab_to(page, predicate: str, limit: int = 120) -> None:
    """Press Tab until ``predicate`` (JavaScript over ``el``, the focused element) holds."""
    for _ in range(limit):
        page.keyboard.press("Tab")
        script = f"(() => {{ const el = document.activeElement; return !!({predicate}); }})()"
        if page.evaluate(script):
            return
    raise AssertionError(f"Tab never reached {predicate}")


def enabled_button(text: str) -> str:
    """The :func:`tab_to` predicate of an enabled button that reads ``text``."""
    return f"el.tagName === 'BUTTON' && el.textContent === {text!r} && !el.disabled"


def tab_and_press(page, predicate: str, key: str = "Enter") -> None:
    """Tab to the control of ``predicate`` (:func:`tab_to`), then press ``key``."""
    tab_to(page, predicate)
    page.keyboard.press(key)


_button = enabled_button


def answer_by_keyboard(page, state: dict) -> None:
    """Answer the query of ``state`` with the keyboard alone (Tab, Enter, Space, the arrow
    keys, Backspace), and wait until the server has taken it."""
    query = state["query"]
    kind, choices = query["kind"], query["choices"]
    before = query["id"]
    keys = {}
    if query.get("attention"):
        tab_to(page, _button(f"I prefer path {query['instruction'].rstrip('.')[-1]}"))
        page.keyboard.press("Enter")
    elif kind == "comparison":
        tab_to(page, _button("I prefer path B"))
        page.keyboard.press("Enter")
    elif kind == "proxy_reward":
        tab_to(page, _button(f"Choose {choices[0]['label']}"))
        page.keyboard.press("Enter")
    elif kind in ("demonstration", "correction"):
        cols = state["grid"]["cols"]
        keys = {-cols: "ArrowUp", cols: "ArrowDown", -1: "ArrowLeft", 1: "ArrowRight"}
        walk = choices[1 if kind == "correction" else 0]["walk"]
        drawn = query["robot"] if kind == "correction" else walk[:1]
        common = 0
        while common < min(len(drawn), len(walk)) and drawn[common] == walk[common]:
            common += 1
        tab_to(page, "el.classList.contains('drawing')")
        for _ in range(len(drawn) - common):
            page.keyboard.press("Backspace")
        for here, there in zip(walk[common - 1:-1], walk[common:], strict=True):
            page.keyboard.press(keys[there - here])
        page.keyboard.press("Enter")
    elif kind == "off":
        tab_to(page, _button("Let it continue (C)"))
        page.keyboard.press("Enter")
    elif kind == "ranking":
        last = "ABCDEFGHIJ"[len(choices) - 1]
        tab_to(page, f"el.getAttribute('aria-label') === 'Move path {last} up'")
        for _ in range(len(choices) - 1):
            page.keyboard.press("Enter")  # the focus stays on the path moved
        tab_to(page, _button("Submit this order"))
        page.keyboard.press("Enter")
    elif kind in ("reward_punishment", "binary", "weak_comparison", "set_valued"):
        tab_to(page, _button(query["answers"][-1]))
        page.keyboard.press("Enter")
    else:  # a group of options: the first one, then the arrow key to the next, then submit
        tab_to(page, "el.type === 'radio'")
        page.keyboard.press("ArrowDown")
        tab_to(page, _button("Submit my answer"))
        page.keyboard.press("Enter")
    page.wait_for_function(
        "(before) => !window.rrcStudy.busy && window.rrcStudy.state.query?.id !== before",
        arg=before)
