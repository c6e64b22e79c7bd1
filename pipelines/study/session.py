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

from pipelines.study.learner import (
    FEEDBACK_FILE,
    SESSION_FILE,
    Learner,
    StudyFileError,
    append_record,
    cut_to,
    read_session,
    session_folders,
    write_description,
)
from pipelines.study.worlds import WALK_KINDS, AnswerError, Choice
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
            if stored.dropped:  # never acknowledged: cut, so the next answer starts a line
                log.warning("%s (never acknowledged; cut from the file)", stored.dropped)
                cut_to(self.folder / FEEDBACK_FILE, stored.kept)
        else:
            write_description(self.folder, self.learner, self.participant)
            self.records = []
        self.true_index = self.learner.true_reward(self.participant)
        self.beliefs = self.learner.replay(self.records, self.participant,
                                           self.folder / FEEDBACK_FILE)
        self.curve = [self.learner.measure(belief, self.true_index) for belief in self.beliefs]
        self.tab: str | None = None
        self.pending = self._ask()

    @property
    def belief(self):
        return self.beliefs[-1]

    @property
    def done(self) -> bool:
        return len(self.records) >= self.learner.config.n_queries

    def _ask(self) -> Pending | None:
        if self.done:
            return None
        number = len(self.records) + 1
        query, score = self.learner.select(self.belief, self.participant, number)
        digest = hashlib.sha256(f"{self.learner.hash}/{self.participant}/{number}".encode())
        world = self.learner.world
        return Pending(number, query, score, f"q{number}-{digest.hexdigest()[:8]}",
                       world.choices(query, self.belief), world.robot_walk(query, self.belief))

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

    def state(self, tab: str | None) -> dict:
        """What the page shows (the JSON of ``GET .../state``)."""
        with self.lock:
            if self.tab is not None and tab != self.tab:  # a read claims no session
                self._check_tab(tab)
            return self._state()

    def _state(self) -> dict:
        world, pending = self.learner.world, self.pending
        if pending is not None and pending.shown_at is None:
            pending.shown_at = time.monotonic()
        index = pending.query.source if pending is not None else (
            self.records[-1].feedback.source if self.records else 0)
        true = None if self.true_index is None else self.learner.rewards[self.true_index]
        return {
            "participant": self.participant, "answered_by": self.answered_by,
            "n_queries": self.learner.config.n_queries, "answered": len(self.records),
            "done": self.done, "query": None if pending is None else self._query_json(pending),
            **world.view(index, self.belief, true),  # grid, plan, posterior (and world)
            "curve": [{"answered": i, **measures} for i, measures in enumerate(self.curve)],
            "kinds": [{"kind": kind, "sentence": world.sentences[kind],
                       "offered": kind in self.learner.config.kinds} for kind in world.kinds],
            "last": self.records[-1].metadata.get("answer_label") if self.records else None,
        }

    def _query_json(self, pending: Pending) -> dict:
        query = pending.query
        # off: the robot's walk to where it stops, held there (choice 0's walk)
        extra = {"stop_step": len(pending.choices[0].walk) - 1} if query.kind == "off" else {}
        return {"id": pending.query_id, "number": pending.number, "kind": query.kind,
                "sentence": self.learner.world.sentences[query.kind], "score": pending.score,
                "draw": query.kind in WALK_KINDS, "set": query.source, "robot": pending.robot,
                "choices": [choice.to_json() for choice in pending.choices], **extra}

    def posterior(self) -> dict:
        """The belief exactly (floats as JSON writes them: they read back to the same)."""
        with self.lock:
            return {"rewards": self.belief.rewards.tolist(),
                    "probabilities": self.belief.probabilities.tolist(),
                    "answered": len(self.records)}

    # -- answering --

    def _pending(self, query_id: str) -> Pending:
        if self.pending is None:
            raise SessionError(409, f"query_id: got {query_id!r}, but the session is complete "
                               f"({len(self.records)} answers); allowed: no more answers")
        if query_id != self.pending.query_id:
            raise SessionError(409, f"query_id: got {query_id!r}, a query that is not the one "
                               f"asked; allowed: {self.pending.query_id!r} (reload the page)")
        return self.pending

    def answer(self, tab: str | None, query_id: str, choice: int | None,
               cells: list[int] | None, text: str | None = None) -> dict:
        """A person's answer: a choice index, for a demonstration or correction the drawn
        path's cells, or (a world that reads words, :meth:`StudyWorld.text_answer`) the
        words. Returns the new state."""
        if self.answered_by != "person":
            raise SessionError(409, "answer: a simulated human answers in this study (human="
                               "rational or boltzmann); allowed: POST .../simulate")
        with self.lock:
            self._check_tab(tab)
            pending = self._pending(query_id)
            if text is not None:
                answered, words = self._text_answer(pending, choice, cells, text)
                self._record(pending, answered, None, words)
                return self._state()
            index = self._answer_index(pending, choice, cells)
            self._record(pending, pending.query.answered(index), cells)
            return self._state()

    def _text_answer(self, pending: Pending, choice, cells, text: str):
        if choice is not None or cells is not None or "language" not in (
                self.learner.config.kinds):
            raise SessionError(422, "text: words answer a query of a study that offers "
                               "language, alone; allowed: {\"text\": \"...\"} and no choice "
                               "or cells, in such a study")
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

    def _answer_index(self, pending: Pending, choice: int | None, cells) -> int:
        kind, n_choices = pending.query.kind, pending.query.n_choices
        if kind in WALK_KINDS:
            if cells is None or choice is not None:
                raise SessionError(422, f"cells: a {kind} is answered with the drawn path; "
                                   "allowed: {\"cells\": [cell, ...]} and no choice")
            try:
                return self.learner.world.walk_answer(pending.query, cells)
            except AnswerError as error:
                raise SessionError(422, str(error)) from None
        if choice is None or cells is not None:
            raise SessionError(422, f"choice: a {kind} is answered with a choice; allowed: "
                               f"{{\"choice\": 0..{n_choices - 1}}} and no cells")
        if not 0 <= choice < n_choices:
            raise SessionError(422, f"choice: got {choice}; allowed: 0..{n_choices - 1}, the "
                               f"{n_choices} choices of this {kind}")
        return choice

    def _record(self, pending: Pending, answered, cells, words: dict | None = None) -> None:
        """Update, write (flushed), then move on: a failure before the write leaves no record,
        and the answer is acknowledged only once it is on the disk."""
        rng = getattr(self.belief, "rng", None)  # particles: the update draws from it
        drawn_from = None if rng is None else rng.bit_generator.state
        belief = self.learner.world.update(self.belief, answered, words)
        shown_at = pending.shown_at if pending.shown_at is not None else time.monotonic()
        label = (repr(words["utterance"]) if words
                 else pending.choices[answered.answer].label)
        record = FeedbackRecord(
            feedback=answered,
            grounding={"description": self.learner.world.groundings[answered.kind],
                       "query_set": pending.query.source,
                       "grid": self.learner.world.grid(pending.query.source)["name"],
                       "robot": pending.robot,
                       "choices": [choice.to_json() for choice in pending.choices]},
            score=float(pending.score),
            timestamp=datetime.now(UTC).isoformat(),
            response_seconds=round(time.monotonic() - shown_at, 6),
            config_hash=self.learner.hash,
            metadata={"participant": self.participant, "number": pending.number,
                      "query_id": pending.query_id, "answered_by": self.answered_by,
                      "answer_label": f"{answered.kind}: {label}", "cells": cells,
                      **(words or {})},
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
        self.beliefs.append(belief)
        self.curve.append(self.learner.measure(belief, self.true_index))
        self.pending = self._ask()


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
