"""A participant's live session: the query asked, the answers taken, the file that keeps them.

A :class:`Session` asks its queries one at a time (:meth:`Learner.select`), takes an answer to
the query asked and to nothing else, updates its belief (Eq. 6) and adds the answered
feedback to its ``feedback.jsonl`` all or nothing (:func:`append_record`: on the disk before
the answer is acknowledged; a write that fails, a full disk, leaves the file as it was and is a
507 that the same answer can follow). It never writes a record it has not checked: an answer
to another query, an out-of-range choice, a path that is none of the choices, an answer from a
tab that is not the session's, each is a :class:`SessionError` (the server's 4xx) and leaves
the file as it was.

A session opened on a folder that holds answers resumes: the answers are replayed into the
belief, and the next query is the one the session would have asked had it not stopped (every
choice the learner makes is seeded by the query's number, :mod:`pipelines.study.learner`).

One tab answers a session: opening it takes a tab token; a second tab that opens the same
session is refused (409) unless it takes over, after which the first tab's requests are
refused. Only the participant's own requests get this far (the server checks the token of the
participant's link first, :mod:`pipelines.study.access`), and only an open starts a session.
"""

from __future__ import annotations

import errno
import hashlib
import logging
import secrets
import threading
import time
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from pipelines.study.learner import (
    FEEDBACK_FILE,
    SESSION_FILE,
    SKIPS,
    Learner,
    StudyFileError,
    append_event,
    append_record,
    cut_to,
    mark_undone,
    place_key,
    read_session,
    record_status,
    session_folders,
    write_description,
)
from pipelines.study.worlds import WALK_KINDS, AnswerError, Choice
from rrc.answers import Ranking
from rrc.io import FeedbackRecord, refused_write

log = logging.getLogger(__name__)


class SessionError(Exception):
    """A request the session refuses: an HTTP status and one line saying what is allowed."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status
        self.message = message


@dataclass
class Pending:
    """The query asked now: its number, the unanswered Feedback, what its choices show."""

    number: int
    query: object
    score: float
    query_id: str
    choices: list[Choice]
    robot: list[int]
    shown_at: float | None = None  # time.monotonic() when a tab first received it


PHASES = ("consent", "practice", "queries", "questionnaire", "debrief")
"""A participant's path: consent (when the study has one), the practice question (when it has
one), the queries, the questionnaire (when it has one), the debrief and completion code. A
simulated human goes straight to the queries."""
LETTERS = "ABCDEFGHIJ"

ANSWERS = {
    "reward_punishment": ("Reward the robot", "Punish the robot"),
    "binary": ("No, it is not a good path", "Yes, it is a good path"),
    "weak_comparison": ("I prefer path A", "I prefer path B", "About the same"),
    "set_valued": ("The robot's path is the best", "Another path is better"),
}
RATING_LEVELS = {5: ("Very bad", "Bad", "Okay", "Good", "Very good"),
                 3: ("Bad", "Okay", "Good"), 2: ("Bad", "Good")}


def answer_options(query) -> list[str] | None:
    """The words of each answer of a query answered on a scale (rating, binary, weak
    comparison, scale, reward or punishment), in the order of its answer indices; None for a
    query answered by picking one of its choices, drawing or ordering."""
    kind, n = query.kind, query.n_answers
    if kind in ANSWERS:
        return list(ANSWERS[kind])
    if kind == "rating":
        return list(RATING_LEVELS.get(n, [f"{level} of {n}" for level in range(1, n + 1)]))
    if kind == "scale":  # levels: the second much better ... the first much better
        half = n // 2
        words = []
        for level in range(n):
            distance = level - half
            if distance == 0:
                words.append("About the same")
            else:
                better = "A" if distance > 0 else "B"
                much = " much" * (abs(distance) - 1) if half > 1 else ""
                words.append(f"Path {better} is{much} better")
        return words
    return None


def _lower_first(text: str) -> str:
    return text[:1].lower() + text[1:]


def plain_words(query, choices: list[Choice], answer: int, drawn: list[int] | None,
                name=lambda index: f"path {LETTERS[index]}") -> str:
    """What the participant answered, in a sentence (the page's confirmation, and the
    record's ``metadata.answer_label``); ``name``: what the world calls a comparison's choice
    (:meth:`StudyWorld.choice_name`)."""
    kind = query.kind
    options = answer_options(query)
    if kind in ("comparison",):
        return f"You preferred {name(answer)}."
    if kind == "demonstration":
        return f"You drew your own path ({len(drawn or []) - 1} moves)."
    if kind == "correction":
        return f"You changed the robot's path ({len(drawn or []) - 1} moves)."
    if kind == "off":
        return ("You stopped the robot." if answer == 0 else "You let the robot continue.")
    if kind == "reward_punishment":
        return "You rewarded the robot." if answer == 0 else "You punished the robot."
    if kind == "ranking":
        order = (query.model.ordering(query.n_choices, answer)
                 if isinstance(query.model, Ranking) else ())
        order = list(order) + [c for c in range(query.n_choices) if c not in order]
        return ("You ranked the paths, best first: "
                + ", ".join(f"path {LETTERS[c]}" for c in order) + ".")
    if kind == "rating":
        return f"You rated the robot's path: {_lower_first(options[answer])}."
    if kind == "binary":
        return ("You said the robot's path is good." if answer == 1
                else "You said the robot's path is not good.")
    if kind in ("weak_comparison", "scale"):
        return f"You said: {_lower_first(options[answer])}."
    if kind == "set_valued":
        return ("You said the robot's path is the best." if answer == 0
                else "You said another path is better.")
    if kind == "language":
        return f"You told the robot: {_lower_first(choices[answer].label)}."
    return f"You picked: {_lower_first(choices[answer].label)}."


@dataclass
class Session:
    """One participant's session over ``folder`` (see the module docstring)."""

    learner: Learner
    folder: Path
    participant: str
    answered_by: str  # "person" or "simulated"
    lock: threading.Lock = field(default_factory=threading.Lock)

    def __post_init__(self) -> None:
        self.folder = Path(self.folder)
        if (self.folder / SESSION_FILE).exists() or (self.folder / SESSION_FILE).is_symlink():
            stored = read_session(self.folder)
            if stored.config_hash != self.learner.hash:
                raise StudyFileError(
                    f"{self.folder / SESSION_FILE}: config_hash: got {stored.config_hash!r}; "
                    f"allowed: {self.learner.hash!r}, the hash of the config this server runs "
                    "(start it with the session's config, or another study_dir)")
            self.records = stored.records
            self.events = list(stored.events)
            self.design, self.code = stored.design, stored.completion_code
            if stored.dropped:  # never acknowledged: cut, so the next answer starts a line
                log.warning("%s (never acknowledged; cut from the file)", stored.dropped)
                cut_to(self.folder / FEEDBACK_FILE, stored.kept)
        else:
            description = write_description(self.folder, self.learner, self.participant)
            self.records, self.events = [], []
            self.design, self.code = description["design"], description["completion_code"]
        self.true_index = self.learner.true_reward(self.participant)
        self.beliefs = self.learner.replay(self.records, self.participant,
                                           self.folder / FEEDBACK_FILE, self._skips(),
                                           self.design)
        self.curve = [self.learner.measure(belief, self.true_index) for belief in self.beliefs]
        self.tab: str | None = None
        self.pending = self._ask()

    @property
    def belief(self):
        return self.beliefs[-1]

    @property
    def pages(self):
        return self.learner.config.pages

    def _skips(self) -> list[dict]:
        return [event for event in self.events if event.get("event") in SKIPS]

    def _filled(self) -> list:
        """Each query's place taken so far, by number: a record (answer or attention check)
        or a skip event."""
        places = {record.metadata["number"]: record for record in self.records
                  if record_status(record) in ("answered", "attention")}
        places.update({event["number"]: event for event in self._skips()})
        return [places[number] for number in sorted(places)]

    def _asked(self) -> list[tuple]:
        return [place_key(item) for item in self._filled()]

    def _has(self, event: str) -> bool:
        return any(item.get("event") == event for item in self.events)

    @property
    def done(self) -> bool:
        return len(self._filled()) >= self.learner.config.n_queries

    @property
    def phase(self) -> str:
        person = self.answered_by == "person"
        if person and self.pages.consent and not self._has("consent"):
            return "consent"
        if person and self.pages.practice and not any(
                record_status(record) == "practice" for record in self.records):
            return "practice"
        if not self.done:
            return "queries"
        if person and self.pages.questionnaire and not self._has("questionnaire"):
            return "questionnaire"
        return "debrief"

    def _ask(self) -> Pending | None:
        phase = self.phase
        if phase not in ("practice", "queries"):
            return None
        if phase == "practice":
            number, query, score = 0, self.learner.practice_query(), float("nan")
        else:
            number = len(self._filled()) + 1
            query, score = self.learner.select(self.belief, self.participant, number,
                                               self._asked(), self.design)
        seen = len(self.records) + len(self.events)
        digest = hashlib.sha256(f"{self.learner.hash}/{self.participant}/{number}/{seen}"
                                .encode())
        world = self.learner.world
        return Pending(number, query, score, f"q{number}-{digest.hexdigest()[:8]}",
                       world.choices(query, self.belief), world.robot_walk(query, self.belief))

    def _slot(self, number: int):
        return self.design["slots"][number - 1] if self.design and number >= 1 else None

    # -- tabs --

    def open(self, tab: str | None, take_over: bool) -> str:
        """The token of the tab that answers the session from now on."""
        with self.lock:
            if self.tab is None or tab == self.tab or take_over:
                # a tab keeps its token (a reload, or the server restarted under it); one that
                # takes the session over from another gets a new one
                keeps = tab and (self.tab is None or tab == self.tab)
                self.tab = tab if keeps else secrets.token_hex(8)
                return self.tab
            raise SessionError(409, "tab: this session is open in another tab; allowed: "
                               "answer there, or take over here (the other tab then stops)")

    def _check_tab(self, tab: str | None) -> None:
        if self.tab is None and tab:  # the server restarted: the open page carries on
            self.tab = tab
        if tab != self.tab:
            raise SessionError(409, "tab: another tab has taken over this session; allowed: "
                               "answer in that tab, or reload this page and take over")

    # -- reading --

    def state(self, tab: str | None, internals: bool = False) -> dict:
        """What the page shows (the JSON of ``GET .../state``); ``internals``: the learner's
        belief and curve too (the experimenter reads it), as :attr:`internals` does."""
        with self.lock:
            if self.tab is not None and tab != self.tab:  # a read claims no session
                self._check_tab(tab)
            return self._state(internals)

    @property
    def internals(self) -> bool:
        """Whether the page shows the learner's internals: ``pages.show_internals``, or a
        simulated human answers (no person's answers to bias)."""
        return self.pages.show_internals or self.answered_by == "simulated"

    def _state(self, internals: bool = False) -> dict:
        world, pending, config = self.learner.world, self.pending, self.learner.config
        if pending is not None and pending.shown_at is None:
            pending.shown_at = time.monotonic()
        index = pending.query.source if pending is not None else (
            self.records[-1].feedback.source if self.records else 0)
        internals = internals or self.internals
        phase = self.phase
        true = None if self.true_index is None else self.learner.rewards[self.true_index]
        view = world.view(index, self.belief, true)  # grid, world, plan, posterior
        grid = dict(view["grid"])
        if not internals:
            grid.pop("name", None)
        filled = self._filled()
        last = filled[-1] if filled else None
        state = {
            "participant": self.participant, "answered_by": self.answered_by,
            "n_queries": config.n_queries, "answered": len(filled),
            "done": self.done, "phase": phase, "internals": internals,
            "query": None if pending is None else self._query_json(pending),
            "world": view["world"], "grid": grid,
            "kinds": [{"kind": kind, "sentence": world.sentences[kind],
                       "offered": kind in config.kinds} for kind in world.kinds],
            "last": (last["words"] if isinstance(last, dict) else
                     last.metadata.get("answer_label")) if last is not None else None,
            "can_undo": not isinstance(last, dict) and last is not None and phase == "queries",
            "pages": {"task": config.pages.task, "consent": config.pages.consent,
                      "questionnaire": [question.model_dump() for question in
                                        config.pages.questionnaire]},
        }
        if phase == "debrief":
            state.update(debrief=config.pages.debrief, completion_code=self.code)
        if internals:
            state.update(
                plan=view["plan"], posterior=view["posterior"],
                curve=[{"answered": i, **measures} for i, measures in enumerate(self.curve)])
        return state

    def _query_json(self, pending: Pending) -> dict:
        query = pending.query
        # off: the robot's walk to where it stops, held there (choice 0's walk)
        extra = {"stop_step": len(pending.choices[0].walk) - 1} if query.kind == "off" else {}
        world = self.learner.world
        attention = self._slot(pending.number) == "attention"
        if attention:
            expected = self.design["attention"][str(pending.number)]
            extra["instruction"] = (f"This question checks that the page is read: please "
                                    f"choose {world.choice_name(expected)}.")
        shown = {"id": pending.query_id, "number": pending.number, "kind": query.kind,
                 "practice": pending.number == 0, "attention": attention,
                 "sentence": world.sentences[query.kind], "draw": query.kind in WALK_KINDS,
                 "robot": pending.robot, "answers": answer_options(query),
                 "choices": [choice.to_json() for choice in pending.choices], **extra}
        if self.internals:
            shown.update(score=pending.score, set=query.source)
        return shown

    def posterior(self) -> dict:
        """The belief exactly (floats as JSON writes them: they read back to the same)."""
        with self.lock:
            return {"rewards": self.belief.rewards.tolist(),
                    "probabilities": self.belief.probabilities.tolist(),
                    "answered": len(self.beliefs) - 1}

    # -- the participant's path --

    def _in_phase(self, tab: str | None, *phases: str) -> None:
        self._check_tab(tab)
        if self.phase not in phases:
            raise SessionError(409, f"phase: the session is at its {self.phase} page; allowed: "
                               f"this only at the {' or '.join(phases)} page (reload the page)")

    def _event(self, event: dict) -> None:
        event = {**event, "timestamp": datetime.now(UTC).isoformat()}
        try:
            append_event(self.folder, event)
        except (OSError, StudyFileError) as error:
            raise SessionError(503, f"{event['event']}: not recorded ({error}); allowed: the "
                               "same again once the server can write") from None
        self.events.append(event)

    def consent(self, tab: str | None, agree: bool) -> dict:
        """The participant agrees to take part (the study's consent text)."""
        with self.lock:
            self._in_phase(tab, "consent")
            if agree is not True:
                raise SessionError(422, "agree: not given; allowed: true, once the participant "
                                   "has read and accepted the consent text")
            digest = hashlib.sha256(self.pages.consent.encode()).hexdigest()[:16]
            self._event({"event": "consent", "agree": True, "text_sha256": digest})
            self.pending = self._ask()
            return self._state()

    def skip(self, tab: str | None, query_id: str, reason: str) -> dict:
        """The participant skips the query asked, or says they can't tell (``reason``): its
        place is taken, nothing is learned from it."""
        with self.lock:
            self._in_phase(tab, "queries")
            pending = self._pending(query_id)
            query = pending.query
            words = ("You skipped this question." if reason == "skip"
                     else "You said you can't tell.")
            event = {"event": reason, "number": pending.number, "query_id": query_id,
                     "kind": query.kind, "source": query.source,
                     "shown": None if query.shown is None else list(query.shown),
                     "choice_features": query.choice_features.tolist(), "words": words,
                     "response_seconds": round(time.monotonic() - (pending.shown_at or
                                                                   time.monotonic()), 6)}
            if self._slot(pending.number) == "attention":
                event["attention"] = {"expected": self.design["attention"][str(
                    pending.number)], "passed": False}
            self._event(event)
            self.pending = self._ask()
            self._completed()
            return self._state()

    def undo(self, tab: str | None) -> dict:
        """Take back the last answer: its record is kept, marked undone; the belief is rebuilt
        without it and its query is asked again."""
        with self.lock:
            self._in_phase(tab, "queries", "questionnaire")
            filled = self._filled()
            if not filled or isinstance(filled[-1], dict):
                raise SessionError(409, "undo: the last question has no answer to take back; "
                                   "allowed: undo right after an answer")
            record = filled[-1]
            line = next(i for i, item in enumerate(self.records, 1) if item is record)
            when = datetime.now(UTC).isoformat()
            try:
                mark_undone(self.folder, line, when)
            except (OSError, StudyFileError) as error:
                raise SessionError(503, f"undo: not recorded ({error}); allowed: the same "
                                   "again once the server can write") from None
            record.metadata.update(status="undone", undone_at=when)
            self.beliefs = self.learner.replay(self.records)
            self.curve = [self.learner.measure(b, self.true_index) for b in self.beliefs]
            self.pending = self._ask()
            return self._state()

    def questionnaire(self, tab: str | None, answers: dict) -> dict:
        """The closing questionnaire's answers (question id -> an option, or free text)."""
        with self.lock:
            self._in_phase(tab, "questionnaire")
            checked = {}
            for question in self.pages.questionnaire:
                value = answers.get(question.id, "")
                if not isinstance(value, str) or len(value) > 2000:
                    raise SessionError(422, f"answers.{question.id}: got {str(value)[:40]!r}; "
                                       "allowed: text of at most 2000 characters")
                if question.options and value and value not in question.options:
                    raise SessionError(422, f"answers.{question.id}: got {value[:40]!r}; "
                                       f"allowed: one of {', '.join(question.options)}")
                checked[question.id] = value
            unknown = sorted(set(answers) - set(checked))
            if unknown:
                raise SessionError(422, f"answers.{unknown[0][:40]}: not a question; allowed: "
                                   f"{', '.join(checked)}")
            self._event({"event": "questionnaire", "answers": checked})
            self._completed()
            return self._state()

    def _completed(self) -> None:
        if self.phase == "debrief" and not self._has("complete"):
            self._event({"event": "complete", "code": self.code})

    # -- answering --

    def _pending(self, query_id: str) -> Pending:
        if self.pending is None:
            raise SessionError(409, f"query_id: got {query_id!r}, but the session is complete "
                               f"({len(self._filled())} answers); allowed: no more answers")
        if query_id != self.pending.query_id:
            raise SessionError(409, f"query_id: got {query_id!r}, a query that is not the one "
                               f"asked; allowed: {self.pending.query_id!r} (reload the page)")
        return self.pending

    def answer(self, tab: str | None, query_id: str, choice: int | None,
               cells: list[int] | None, order: list[int] | None = None,
               text: str | None = None) -> dict:
        """A person's answer: a choice index, for a demonstration or correction the drawn
        path's cells, for a ranking the order of the choices (best first), or (a world that
        reads words, :meth:`StudyWorld.text_answer`) the words. Returns the new state."""
        if self.answered_by != "person":
            raise SessionError(409, "answer: a simulated human answers in this study (human="
                               "rational or boltzmann); allowed: POST .../simulate")
        with self.lock:
            self._in_phase(tab, "practice", "queries")
            pending = self._pending(query_id)
            if text is not None:
                answered, words = self._text_answer(pending, choice, cells, order, text)
                self._record(pending, answered, None, words)
                return self._state()
            answered = self._answered(pending, choice, cells, order)
            self._record(pending, answered, cells)
            return self._state()

    def _text_answer(self, pending: Pending, choice, cells, order, text: str):
        if choice is not None or cells is not None or order is not None or "language" not in (
                self.learner.config.kinds):
            raise SessionError(422, "text: words answer a query of a study that offers "
                               "language, alone; allowed: {\"text\": \"...\"} and no choice "
                               "or cells, in such a study")
        if self._slot(pending.number) == "attention":
            raise SessionError(422, "text: an attention check is answered by the pick it "
                               "names; allowed: {\"choice\": ...}")
        try:
            return self.learner.world.text_answer(pending.query, text)
        except AnswerError as error:
            raise SessionError(422, str(error)) from None

    def simulate(self, tab: str | None, query_id: str) -> dict:
        """The simulated human answers the query asked. Returns the new state."""
        if self.answered_by != "simulated":
            raise SessionError(409, "simulate: a person answers in this study (human=null); "
                               "allowed: POST .../answer with the person's answer")
        with self.lock:
            self._check_tab(tab)
            pending = self._pending(query_id)
            answered = self.learner.simulated_answer(
                pending.query, self.participant, pending.number,
                self.learner.rewards[self.true_index])
            self._record(pending, answered, None)
            return self._state()

    def _answered(self, pending: Pending, choice, cells, order):
        query = pending.query
        kind, n_answers = query.kind, query.n_answers
        given = [name for name, value in (("choice", choice), ("cells", cells),
                                          ("order", order)) if value is not None]
        wanted = "cells" if kind in WALK_KINDS else "order" if kind == "ranking" else "choice"
        if given != [wanted]:
            what, how = {"cells": ("the drawn path", "{\"cells\": [cell, ...]}"),
                         "order": ("the order of its choices", "{\"order\": [choice, ...]}, "
                                   "best first"),
                         "choice": ("a choice", f"{{\"choice\": 0..{n_answers - 1}}}")}[wanted]
            raise SessionError(422, f"{wanted}: a {kind} is answered with {what}; allowed: "
                               f"{how} and nothing else")
        if kind in WALK_KINDS:
            try:
                features = self.learner.world.walk_features(query, cells)
            except AnswerError as error:
                raise SessionError(422, str(error)) from None
            if kind == "correction" and list(cells) == list(pending.robot):
                raise SessionError(422, "cells: the robot's path unchanged; allowed: a path "
                                   "you have changed (a correction changes the robot's path)")
            close = np.all(np.abs(query.choice_features - features) <= 1e-9, axis=1)
            if close.any():
                return query.answered(int(np.argmax(close)))
            # a path of the participant's own: the last choice, grounded by its features (no
            # row of the library: the record's shown is null, the choices' walks say it all)
            shown = None
            grown = type(query)(query.kind, np.vstack([query.choice_features, features]),
                                beta=query.beta, labels=None if query.labels is None else
                                (*query.labels, "drawn"), source=query.source, shown=shown,
                                model=query.model)
            return grown.answered(grown.n_choices - 1)
        if kind == "ranking":
            n = query.n_choices
            if sorted(order) != list(range(n)):
                raise SessionError(422, f"order: got {order!r:.60}; allowed: each of the {n} "
                                   f"choices 0..{n - 1} once, best first")
            return query.answered(query.model.answer_of(n, order))
        if not 0 <= choice < n_answers:
            what = "choices" if n_answers == query.n_choices else "answers"
            raise SessionError(422, f"choice: got {choice}; allowed: 0..{n_answers - 1}, the "
                               f"{n_answers} {what} of this {kind}")
        return query.answered(choice)

    def _record(self, pending: Pending, answered, cells, words: dict | None = None) -> None:
        """Update, write (flushed), then move on: a failure before the write leaves no record,
        and the answer is acknowledged only once it is on the disk."""
        attention = self._slot(pending.number) == "attention"
        status = "practice" if pending.number == 0 else "attention" if attention else "answered"
        learns = status == "answered"
        rng = getattr(self.belief, "rng", None)  # particles: the update draws from it
        drawn_from = None if rng is None else rng.bit_generator.state
        belief = self.learner.world.update(self.belief, answered, words) if learns else None
        shown_at = pending.shown_at if pending.shown_at is not None else time.monotonic()
        drawn = answered.kind in WALK_KINDS and answered.n_choices > pending.query.n_choices
        choices = [choice.to_json() for choice in pending.choices]
        if drawn:
            choices.append({"label": "the participant's own path", "walk": list(cells),
                            "colour": None})
        label = (f"You wrote: \u201c{words['utterance']}\u201d." if words else
                 plain_words(answered, pending.choices, answered.answer, cells,
                             self.learner.world.choice_name))
        metadata = {"participant": self.participant, "number": pending.number,
                    "query_id": pending.query_id, "answered_by": self.answered_by,
                    "answer_label": label, "cells": cells, "status": status, "drawn": drawn,
                    "planned_kind": self._slot(pending.number), **(words or {})}
        if answered.kind != pending.query.kind:  # words answering a pick: the query's kind
            metadata["asked_kind"] = pending.query.kind
        if attention:
            expected = self.design["attention"][str(pending.number)]
            metadata["attention"] = {"expected": expected, "passed": answered.answer == expected}
        record = FeedbackRecord(
            feedback=answered,
            grounding={"description": self.learner.world.groundings[answered.kind],
                       "query_set": pending.query.source,
                       "grid": self.learner.world.grid(pending.query.source)["name"],
                       "robot": pending.robot, "choices": choices},
            score=None if not np.isfinite(pending.score) else float(pending.score),
            timestamp=datetime.now(UTC).isoformat(),
            response_seconds=round(time.monotonic() - shown_at, 6),
            config_hash=self.learner.hash, metadata=metadata,
        )
        try:
            append_record(self.folder, record)
        except (OSError, StudyFileError) as error:
            if rng is not None:  # as if never updated: the answer again draws what replay does
                rng.bit_generator.state = drawn_from
            if isinstance(error, StudyFileError):  # the file was replaced by a directory, say
                raise SessionError(503, f"answer: not recorded ({error})") from None
            # a full disk: the file is as it was, the query still asked
            reason = refused_write(error) or f"{self.folder / FEEDBACK_FILE}: {error.strerror}"
            log.warning("answer not recorded: %s", reason)
            raise SessionError(507 if error.errno in (errno.ENOSPC, errno.EDQUOT) else 503,
                               f"answer: not recorded ({reason}); allowed: the same answer "
                               "again once the server can write (nothing of it was kept)"
                               ) from None
        self.records.append(record)
        if learns:
            self.beliefs.append(belief)
            self.curve.append(self.learner.measure(belief, self.true_index))
        self.pending = self._ask()
        self._completed()


class Sessions:
    """Every session of a study folder, one per participant, opened on demand."""

    def __init__(self, learner: Learner, study_dir: Path):
        self.learner = learner
        self.study_dir = Path(study_dir)
        self.answered_by = "person" if learner.config.human is None else "simulated"
        self._sessions: dict[str, Session] = {}
        self._lock = threading.Lock()

    def existing(self) -> list[str]:
        """The participants with a session folder in the study folder."""
        return [folder.name for folder in session_folders(self.study_dir)]

    def get(self, participant: str, create: bool = False) -> Session:
        """The participant's session: opened from its folder, or (``create``: an open) begun."""
        with self._lock:
            if participant not in self._sessions:
                folder = self.study_dir / participant
                if not create and not (folder / SESSION_FILE).exists():
                    raise SessionError(404, f"participant: {participant!r} has no session yet; "
                                       "allowed: open it first (POST .../open), from the "
                                       "participant's link")
                try:
                    self._sessions[participant] = Session(
                        self.learner, folder, participant, self.answered_by)
                except StudyFileError as error:
                    raise SessionError(409, str(error)) from None
            return self._sessions[participant]
