"""What a study learns with, built from its config alone, and its session folders on disk.

:func:`build_learner` plans the world once (the query sets and their trajectory libraries);
a :class:`Learner` then gives every session its prior, its next query, the simulated human's
answer and the metrics of its learning curve. Everything random is seeded from the config's
``seed``, the participant and the query's number (never from the order sessions run in), so a
session resumed after a kill asks what it would have asked, and replaying its file gives its
posterior exactly.

A session folder holds ``session.json`` (the participant, the validated config, its hash and
the true reward when there is one) and ``feedback.jsonl`` (one record per answer, through
:func:`rrc.io.write_feedback`); :func:`read_session` reads and checks both.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import os
import re
import stat
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from hydra.utils import instantiate

from pipelines.framework import ConfigError, check
from pipelines.groups import (
    build_human,
    build_reward_space,
    build_scorer,
    build_worlds,
    draw_ground_truths,
)
from pipelines.lava_scenes import Lava, build_lava
from pipelines.study.config import Config, GridBelief, config_hash, valid_participant
from pipelines.study.flight import Flights, FlightStudyWorld
from pipelines.study.worlds import (
    WALK_KINDS,
    AnswerError,
    GridStudyWorld,
    LavaStudyWorld,
    StudyWorld,
)
from rrc.envs.gridworld.feedback import GridFeedbackEnvironment
from rrc.envs.gridworld.planning import trajectory_library
from rrc.feedback import Feedback
from rrc.io import (
    FeedbackFileError,
    FeedbackRecord,
    atomic_path,
    read_feedback,
    refused_write,
    write_feedback,
)
from rrc.selection import QueryBatch, ScoredQuery, best_query

log = logging.getLogger(__name__)

SESSION_FILE = "session.json"
FEEDBACK_FILE = "feedback.jsonl"
EVENTS_FILE = "events.jsonl"
SESSION_FORMAT = "rrc.study-session"
SESSION_VERSION = 2
SESSION_VERSIONS = (SESSION_VERSION,)
"""Versions read. Version 1 (before ``design``, ``completion_code`` and ``events.jsonl``) is
refused: its config lacks ``pages`` and ``design``, so it is not a config of this version's
study (replay it with the version of rrc that recorded it)."""
STATUSES = ("answered", "attention", "practice", "undone")
"""``metadata.status`` of a record: an answer the learner takes; an attention check's (the
page says its answer; never learned from); the practice question's (number 0, never learned
from); an answer the participant took back (kept, never learned from). Without it: answered."""
SKIPS = ("skip", "cant_tell")
"""Events that fill a query's place without an answer: skipped, or "can't tell"."""

# Streams of SeedSequence([seed, stream, ...]) (pipelines.groups uses 1 for sampled spaces, and
# 4 and 5 for r* and proxies): kept apart so that no two draws share one.
_PARTICLES, _TRUE_REWARD, _ANSWERS, _SCORES, _DESIGN = 6, 7, 8, 9, 10


def record_status(record: FeedbackRecord) -> str:
    """The record's ``metadata.status`` (:data:`STATUSES`; "answered" when it has none)."""
    metadata = record.metadata if isinstance(record.metadata, dict) else {}
    return metadata.get("status", "answered")


def query_key(kind: str, source, choice_features) -> tuple:
    """What makes two queries the same query: the kind, the query set and the choices'
    features (rounded to 9 digits)."""
    features = np.round(np.asarray(choice_features, dtype=float), 9) + 0.0  # no -0.0
    return kind, source, features.shape, features.tobytes()


def balanced_latin_square(k: int) -> list[list[int]]:
    """The rows of a balanced Latin square of ``k`` treatments (Williams): each treatment
    once per row and per column, and each follows every other equally often (``k`` rows for
    an even ``k``, ``2k`` for an odd one: each row and its reverse)."""
    first, low, high = [0], 1, k - 1
    while len(first) < k:
        first.append(low)
        low += 1
        if len(first) < k:
            first.append(high)
            high -= 1
    rows = [[(value + shift) % k for value in first] for shift in range(k)]
    return rows if k % 2 == 0 else rows + [row[::-1] for row in rows]


class StudyFileError(ValueError):
    """A session folder that cannot be read back: one line naming the file and what is wrong."""


def participant_stream(participant: str) -> int:
    """A participant's own random stream: the first 8 bytes of the sha256 of the id."""
    return int.from_bytes(hashlib.sha256(participant.encode()).digest()[:8], "big")


def _grid_world(config: Config, rewards: np.ndarray) -> GridStudyWorld:
    train, _ = build_worlds(config.env)
    proxies = rewards[draw_ground_truths(len(rewards), config.grounding.proxy_count,
                                         config.seed, stream=5, sort=True)]
    seeds = np.random.SeedSequence(config.env.seed).spawn(len(train))
    environments = [
        GridFeedbackEnvironment(
            trajectory_library(world, pair, rewards, detour=config.trajectories.detour,
                               noise_scale=config.trajectories.noise_scale,
                               n_noisy=config.trajectories.noisy_per_reward,
                               rng=np.random.default_rng(child)),
            n_corrections=config.grounding.n_corrections,
            segment_length=config.grounding.segment_length, proxies=proxies)
        for world, seed in zip(train, seeds, strict=True)
        for pair, child in enumerate(seed.spawn(config.query_sets_per_world))
    ]
    names = [f"{world.name}, start-goal pair {pair + 1}" for world in train
             for pair in range(config.query_sets_per_world)]
    return GridStudyWorld(environments, names)


def _lava_world(config: Config, rewards: np.ndarray) -> LavaStudyWorld:
    scenes, held_out = build_lava(config)
    names = config.scenes or list(scenes)
    return LavaStudyWorld([scenes[name] for name in names], held_out, rewards)


@dataclass(frozen=True, eq=False)
class Learner:
    """The study's world and its learner, shared by every session of a server (read-only).

    Attributes
    ----------
    config : Config
    rewards : ndarray, shape (reward, feature)
        The reward space (the grid belief's rewards; the libraries are planned for them).
    world : StudyWorld
        GridStudyWorld, LavaStudyWorld or FlightStudyWorld (:mod:`pipelines.study.worlds`).
    hash : str
        :func:`pipelines.study.config.config_hash` of ``config``.
    """

    config: Config
    rewards: np.ndarray
    world: StudyWorld
    hash: str

    @property
    def known_reward(self) -> bool:
        """Whether sessions have a true reward (a simulated human, or ``true_reward`` set)."""
        return self.config.human is not None or self.config.true_reward is not None

    def true_reward(self, participant: str) -> int | None:
        """The index of the participant's true reward in the reward space, or None."""
        if not self.known_reward:
            return None
        if self.config.true_reward is not None:
            return self.config.true_reward
        return int(draw_ground_truths(len(self.rewards), 1, self.config.seed,
                                      stream=_TRUE_REWARD + participant_stream(participant))[0])

    def prior(self):
        """A new prior belief (uniform): the grid of the reward space, or particles drawn from
        ``SeedSequence([seed, 6])`` (the same for every participant), with a generator of
        their own that the session's updates, and a replay's, consume in the same order."""
        built = instantiate(self.config.belief.node())
        if isinstance(self.config.belief, GridBelief):
            return built(rewards=self.rewards)
        rng = np.random.default_rng(np.random.SeedSequence([self.config.seed, _PARTICLES]))
        return built(dimension=self.rewards.shape[1], rng=rng)

    def _rng(self, stream: int, participant: str, number: int) -> np.random.Generator:
        entropy = [self.config.seed, stream, participant_stream(participant), number]
        return np.random.default_rng(np.random.SeedSequence(entropy))

    def design(self, participant: str) -> dict:
        """The participant's design (kept in the session's header): ``slots[t - 1]``, the kind
        of query t (``"attention"`` for an attention check, null for any offered kind), the
        ``order`` of the kinds, the Latin square's ``row`` and each attention check's answer.

        The row of an id ending in a number n (``p1``, ``p2``, ... as ``links n=`` makes them)
        is n - 1, so that consecutive participants take consecutive rows; of another id, its
        own seeded stream's. Nothing depends on the order sessions start in.

        ``schedule=balanced``: the kinds' counts are ``design.mix`` (or an even split of the
        queries that are not attention checks, the first kinds of ``kinds`` taking what is
        left over), laid out in the participant's order, one of each kind in turn
        (``latin_square``), or shuffled (``random``); ``round_robin``: ``kinds`` in turn;
        ``best``: any kind. The attention checks are spread evenly, never first.
        """
        config, kinds = self.config, list(self.config.kinds)
        rng = self._rng(_DESIGN, participant, 0)
        number = re.search(r"(\d+)$", participant)
        row = int(number.group(1)) - 1 if number else participant_stream(participant)
        n, checks = config.n_queries, config.design.attention_checks
        attention = sorted({min(n, max(2, round((i + 1) * n / (checks + 1))))
                            for i in range(checks)})
        while len(attention) < checks:  # few queries: the first free places after the first
            attention = sorted({*attention, next(t for t in range(2, n + 1)
                                                 if t not in attention)})
        answers = {str(number): int(rng.integers(2)) for number in attention}
        if config.design.order == "latin_square":
            rows = balanced_latin_square(len(kinds))
            order = [kinds[i] for i in rows[row % len(rows)]]
        else:
            order = [kinds[i] for i in rng.permutation(len(kinds))]
        slots_left = n - len(attention)
        sequence: list[str | None]
        if config.schedule == "balanced":
            counts = dict(config.design.mix) or {
                kind: slots_left // len(kinds) + (i < slots_left % len(kinds))
                for i, kind in enumerate(kinds)}
            if config.design.order == "random":
                sequence = [kind for kind in order for _ in range(counts.get(kind, 0))]
                sequence = [sequence[i] for i in rng.permutation(len(sequence))]
            else:
                sequence, left = [], dict(counts)
                while len(sequence) < slots_left:
                    for kind in order:
                        if left.get(kind, 0) > 0:
                            sequence.append(kind)
                            left[kind] -= 1
        else:
            sequence = [None] * slots_left
        slots, rest = [], iter(sequence)
        for number in range(1, n + 1):
            if number in attention:
                slots.append("attention")
            elif config.schedule == "round_robin":
                slots.append(kinds[(number - 1) % len(kinds)])
            else:
                slots.append(next(rest))
        return {"schedule": config.schedule, "order_rule": config.design.order, "row": row,
                "order": order, "slots": slots, "attention": answers,
                "repeat": config.design.repeat}

    def practice_query(self) -> Feedback:
        """The practice question: a comparison of the first query set's first two choices
        (:meth:`StudyWorld.comparison`; the same for everyone; its answer is recorded as
        practice and never learned from)."""
        return self.world.comparison(0, (0, 1), self.config.beta)

    def attention_query(self, number: int) -> Feedback:
        """The attention check at query ``number``: a comparison (the first and last choices
        of a query set) whose answer the page says."""
        return self.world.comparison(number - 1, (0, -1), self.config.beta)

    def select(self, belief, participant: str, number: int, asked=(),
               design: dict | None = None) -> ScoredQuery:
        """Query ``number`` (1, 2, ...) of the participant's session under ``belief``.

        ``asked`` holds the :func:`query_key` of every query the session asked before (none is
        asked again unless ``design.repeat``); ``design`` is the participant's
        (:meth:`design`; None: a session of version 1, by ``schedule`` alone). An attention
        check is :meth:`attention_query` (score nan). Else the best query of the slot's kind,
        or, when that kind has no informative candidate left, of the next kind of the
        participant's order (``schedule=best``: of every offered kind).
        """
        config = self.config
        slot = design["slots"][number - 1] if design else None
        if slot == "attention":
            return ScoredQuery(self.attention_query(number), float("nan"))
        scorer = build_scorer(config.selection, self._rng(_SCORES, participant, number))
        kinds = list(config.kinds)
        if design is not None and slot is not None:
            order, place = design["order"], design["order"].index(slot)
            turns = [[kind] for kind in order[place:] + order[:place]]
        elif config.schedule == "best" or design is not None:
            turns = [kinds]
        else:
            turns = [[kinds[(number - 1 + shift) % len(kinds)]] for shift in range(len(kinds))]
        excluded = set() if config.design.repeat else set(asked)
        failure = ValueError(f"kinds: no query left to ask at query {number}")
        for kinds_asked in turns:
            try:
                candidates = self.world.candidates(
                    kinds_asked, belief, beta=config.beta,
                    max_candidates=config.max_candidates, min_weight=config.min_weight)
                if excluded:
                    candidates = _unasked(candidates, excluded)
                return best_query(candidates, belief, scorer, costs=config.costs,
                                  cost_mode=config.cost_mode)
            except ValueError as error:  # no informative candidate of these kinds here
                failure = error
        raise failure

    def simulated_answer(self, query, participant: str, number: int, reward: np.ndarray):
        """The simulated human's answered feedback to query ``number``."""
        human = build_human(self.config.human, reward, self._rng(_ANSWERS, participant, number))
        return human(query)

    def measure(self, belief, true_index: int | None) -> dict:
        """``entropy`` of the belief, and ``regret`` of the robot's plan (nan without r*)."""
        regret = (float("nan") if true_index is None
                  else self.world.regret(belief, self.rewards[true_index]))
        return {"entropy": float(belief.entropy()), "regret": regret}

    def replay(self, records: list[FeedbackRecord], participant: str | None = None,
               source: Path | None = None, skips=(), design: dict | None = None) -> list:
        """The beliefs of a session: the prior, then after each answer's feedback (Eq. 6).

        Only records of status "answered" (:data:`STATUSES`) are learned from; attention
        checks, the practice question and answers taken back are not, nor ``skips`` (the
        session's skip and "can't tell" events, each filling its query's place). With
        ``participant``, each answer, attention check and skip must be of the query the
        participant's session asked there (its kind, choices, rationality and where it came
        from, as :meth:`select` asks it again under ``design``, the session's): a record
        written by hand or copied from another session is a :class:`StudyFileError` naming
        ``source`` (the file), the line and the member.
        """
        beliefs, asked = [self.prior()], []
        places = {}
        for line, record in enumerate(records, 1):
            if record_status(record) in ("answered", "attention"):
                places[record.metadata["number"]] = (line, record)
        for event in skips:
            places[event["number"]] = (None, event)
        for number in sorted(places):
            line, item = places[number]
            key = place_key(item)
            if participant is not None:
                query, _ = self.select(beliefs[-1], participant, number, asked, design)
                problem = (_not_the_query(item.feedback,
                                          self.world.as_answered(query, item.feedback.kind),
                                          item.metadata.get("cells"), self.world)
                           if line is not None
                           else "" if key == query_key(query.kind, query.source,
                                                       query.choice_features)
                           else f"query: got a skipped {item['kind']}; allowed: the query asked")
                if problem:
                    where = f":{line}" if line is not None else f" ({EVENTS_FILE})"
                    raise StudyFileError(f"{source or FEEDBACK_FILE}{where}: {problem} (the "
                                         f"session's query {number} under its config)")
            asked.append(key)
            if line is not None and record_status(item) == "answered":
                beliefs.append(self.world.update(beliefs[-1], item.feedback, item.metadata))
        return beliefs


def _unasked(candidates: list, excluded: set) -> list:
    """``candidates`` without the queries whose :func:`query_key` is in ``excluded`` (a batch
    keeps its other queries; one untouched stays the same object)."""
    kept = []
    for candidate in candidates:
        if isinstance(candidate, QueryBatch):
            keep = [q for q in range(len(candidate)) if query_key(
                candidate.kind, candidate.source, candidate[q].choice_features) not in excluded]
            if len(keep) == len(candidate):
                kept.append(candidate)
            elif keep:
                kept.append(replace(candidate, choices=candidate.choices[keep],
                                    pair_candidates=None))
        elif query_key(candidate.kind, candidate.source,
                       candidate.choice_features) not in excluded:
            kept.append(candidate)
    if not kept:
        raise ValueError("candidates: every one was asked before; allowed: design.repeat=true")
    return kept


def place_key(item) -> tuple:
    """The :func:`query_key` of the query a place was filled for: a skip event's, or a
    record's (the kind asked, ``metadata.asked_kind`` when words answered a pick; the choices
    without a drawn path of one's own)."""
    if isinstance(item, dict):
        return query_key(item["kind"], item["source"], item["choice_features"])
    metadata = item.metadata if isinstance(item.metadata, dict) else {}
    return query_key(metadata.get("asked_kind", item.feedback.kind), item.feedback.source,
                     _asked_features(item))


def _asked_features(record: FeedbackRecord) -> np.ndarray:
    """The choices of the query a record answers: without the drawn path a demonstration or
    correction added (``metadata.drawn``)."""
    features = record.feedback.choice_features
    drawn = isinstance(record.metadata, dict) and record.metadata.get("drawn")
    return features[:-1] if drawn else features


def _not_the_query(answered, asked, cells=None, world=None) -> str:
    """How the answered feedback differs from the query asked ("" when it answers it). A drawn
    path that is none of the choices is the answered feedback's last choice: its features
    must be the world's features of ``cells``."""
    def brief(value) -> str:
        return json.dumps(value, default=str)[:60]

    for member in ("kind", "model", "beta"):
        got, allowed = getattr(answered, member), getattr(asked, member)
        if got != allowed:
            return f"{member}: got {brief(got)}; allowed: {brief(allowed)}"
    got, allowed = answered.choice_features, asked.choice_features
    if (world is not None and cells and got.shape[0] == allowed.shape[0] + 1
            and answered.kind in WALK_KINDS):
        try:
            drawn = world.walk_features(asked, cells)
        except AnswerError as error:
            return f"metadata.cells: {error}"
        if not np.array_equal(got[-1], drawn) or answered.answer != got.shape[0] - 1:
            return ("choice_features: the drawn path's features or answer; allowed: the "
                    "world's features of metadata.cells, answered as the last choice")
        got = got[:-1]
        # the rows shown are the library's: a drawn path has none (the record's shown is null)
        labels = None if answered.labels is None else answered.labels[:-1]
        if answered.shown is None:
            answered = replace(answered, choice_features=got, answer=None, shown=asked.shown,
                               labels=labels)
    if got.shape != allowed.shape or not np.array_equal(got, allowed):
        return (f"choice_features: got {got.shape[0]} choices of shape {got.shape}; allowed: "
                f"the {allowed.shape[0]} choices asked, shape {allowed.shape}, these values")
    for member in ("source", "shown", "labels"):
        got, allowed = getattr(answered, member), getattr(asked, member)
        if got != allowed:
            return f"{member}: got {brief(got)}; allowed: {brief(allowed)}"
    return ""


def build_learner(config: Config) -> Learner:
    """Plan the study's world from its validated config (seconds at the default sizes)."""
    if isinstance(config.env, Flights):  # its rewards are the grid its grounding reads
        world = FlightStudyWorld(config.env, str(config.paths.outputs),
                                 free_text="language" in config.kinds)
        return Learner(config=config, rewards=world.rewards, world=world,
                       hash=config_hash(config))
    rewards = build_reward_space(config)
    world = (_lava_world if isinstance(config.env, Lava) else _grid_world)(config, rewards)
    return Learner(config=config, rewards=rewards, world=world, hash=config_hash(config))


# --- session folders -----------------------------------------------------------------------


@dataclass(frozen=True)
class SessionFolder:
    """A session folder read back: its description and its records (each validated).

    ``kept`` is the number of bytes of ``feedback.jsonl`` that hold ``records``; ``dropped``
    says why a last line was left out (a line cut short, or one that is no record), else "".
    """

    folder: Path
    participant: str
    config: Config
    config_hash: str
    true_reward: int | None
    records: list[FeedbackRecord]
    kept: int = 0
    dropped: str = ""
    design: dict | None = None
    completion_code: str | None = None
    events: tuple = ()

    @property
    def answers(self) -> list[FeedbackRecord]:
        """The records the learner takes (status "answered"), in order."""
        return [record for record in self.records if record_status(record) == "answered"]

    @property
    def skips(self) -> list[dict]:
        """The skip and "can't tell" events (each fills its query's place)."""
        return [event for event in self.events if event.get("event") in SKIPS]


def write_description(folder: Path, learner: Learner, participant: str) -> dict:
    """``session.json``: written once, atomically, when a session starts; with the
    participant's design (:meth:`Learner.design`) and a completion code (16 random bytes,
    shown at the end). Returns what it wrote."""
    import secrets

    description = {
        "format": SESSION_FORMAT, "version": SESSION_VERSION, "participant": participant,
        "config_hash": learner.hash, "true_reward": learner.true_reward(participant),
        "design": learner.design(participant),
        "completion_code": secrets.token_urlsafe(16),
        "config": learner.config.model_dump(mode="json", by_alias=True),
    }
    folder.mkdir(parents=True, exist_ok=True)
    with atomic_path(folder / SESSION_FILE) as temporary:
        temporary.write_text(json.dumps(description, indent=1) + "\n")
    return description


def file_kind(path: Path) -> str:
    """What stands at ``path`` when it is not a regular file ("" when it is one, or nothing)."""
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        return ""
    except OSError as error:
        return f"cannot be read ({error.strerror})"
    if stat.S_ISREG(mode):
        return ""
    kinds = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"),
             (stat.S_ISSOCK, "a socket"), (stat.S_ISCHR, "a device"), (stat.S_ISBLK, "a device"))
    return next((name for test, name in kinds if test(mode)), "not a regular file")


def read_bytes(path: Path, what: str) -> bytes:
    """The bytes of the regular file ``path``; :class:`StudyFileError` (one line) when a
    directory, a FIFO or anything but a regular file stands there, or it cannot be read."""
    kind = file_kind(path)
    if kind:
        raise StudyFileError(f"{path}: {kind}; allowed: a regular file, {what}")
    try:
        return path.read_bytes()
    except OSError as error:
        raise StudyFileError(f"{path}: cannot be read ({error.strerror}); allowed: a readable "
                             f"file, {what}") from None


def _loads(data: bytes, path: Path, what: str):
    try:
        return json.loads(data)
    except RecursionError:
        raise StudyFileError(f"{path}: JSON nested too deep; allowed: {what}") from None
    except ValueError as error:
        raise StudyFileError(f"{path}: not JSON ({str(error).splitlines()[0]}); allowed: "
                             f"{what}") from None


def _description(folder: Path) -> dict:
    path = folder / SESSION_FILE
    what = "the session.json pipelines.study writes"
    if not path.exists() and not path.is_symlink():
        raise StudyFileError(f"{path}: missing; allowed: a session folder (session.json and "
                             f"{FEEDBACK_FILE}, written by pipelines.study)")
    description = _loads(read_bytes(path, what), path, what)
    if not isinstance(description, dict) or description.get("format") != SESSION_FORMAT or (
            description.get("version") not in SESSION_VERSIONS):
        found = description if not isinstance(description, dict) else description.get("format")
        version = description.get("version") if isinstance(description, dict) else None
        raise StudyFileError(f"{path}: format/version: got {str(found)[:40]!r} {version!r}; "
                             f"allowed: {SESSION_FORMAT!r} {SESSION_VERSION}")
    return description


def _read_records(path: Path) -> tuple[list[FeedbackRecord], int, str]:
    """The records of ``feedback.jsonl``, the bytes that hold them, and why its last line was
    dropped ("": it was not). A last line cut short (a writer stopped) or that is no valid
    record is dropped, never read together with the next; a bad line before it is an error."""
    if not path.exists() and not path.is_symlink():
        return [], 0, ""
    data = read_bytes(path, f"the {FEEDBACK_FILE} pipelines.study writes")
    lines = data.split(b"\n")
    if lines[-1] == b"":
        lines.pop()
    last_start = len(data) - len(lines[-1]) - (1 if data.endswith(b"\n") else 0) if lines else 0
    try:
        return read_feedback(path), len(data), ""
    except FeedbackFileError as error:
        if not str(error).startswith(f"{path}:{len(lines)}: "):
            raise StudyFileError(str(error)) from None
        reason = str(error).removeprefix(f"{path}:{len(lines)}: ")
    except RecursionError:
        deepest = next(number for number, line in enumerate(lines, 1) if _too_deep(line))
        if deepest != len(lines):
            raise StudyFileError(f"{path}:{deepest}: record: JSON nested too deep; allowed: "
                                 "one record of rrc.feedback per line") from None
        reason = "record: JSON nested too deep"
    records = _read_prefix(data[:last_start])
    return records, last_start, f"{path}:{len(lines)}: dropped the last line ({reason[:160]})"


def _too_deep(line: bytes) -> bool:
    try:
        json.loads(line)
    except RecursionError:
        return True
    except ValueError:
        return False
    return False


def _read_prefix(data: bytes) -> list[FeedbackRecord]:
    """The records of ``data``, lines that :func:`read_feedback` has read once already."""
    if not data:
        return []
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / FEEDBACK_FILE
        path.write_bytes(data)
        return read_feedback(path)


def read_session(folder: str | Path) -> SessionFolder:
    """Read and check a session folder; :class:`StudyFileError` (one line) when it is bad.

    Beyond each record's own checks: the folder is named after its participant (a copied
    folder is refused), and the records are the participant's, numbered 1, 2, ... in order,
    each once, at most ``n_queries`` of them, each of the session's config; that each is the
    answer to the query the session asked is :meth:`Learner.replay`'s check.
    """
    folder = Path(folder)
    description = _description(folder)
    path = folder / SESSION_FILE
    if not isinstance(description.get("config"), dict):
        raise StudyFileError(f"{path}: config: got {str(description.get('config'))[:40]!r}; "
                             "allowed: the config the session ran with")
    try:
        config = check(description["config"], Config)
    except ConfigError as error:
        raise StudyFileError(f"{path}: config.{error}") from None
    digest = config_hash(config)
    if description.get("config_hash") != digest:
        raise StudyFileError(f"{path}: config_hash: got "
                             f"{description.get('config_hash')!r}; allowed: {digest!r}, the "
                             "hash of its config")
    participant = description.get("participant")
    if not valid_participant(participant) or participant != folder.name:
        raise StudyFileError(f"{path}: participant: got {str(participant)[:70]!r} in the folder "
                             f"{folder.name!r}; allowed: the name of its folder (a session "
                             "folder copied or renamed is not a session of its own)")
    true_reward = description.get("true_reward")
    if true_reward is not None and not (type(true_reward) is int
                                        and 0 <= true_reward < config.reward_space.n):
        raise StudyFileError(f"{path}: true_reward: got {str(true_reward)[:40]!r}; allowed: "
                             "null or an index of the reward space, "
                             f"0..{config.reward_space.n - 1}")
    design = description.get("design")
    version = description["version"]
    if version >= 2 and not (isinstance(design, dict) and isinstance(design.get("slots"), list)
                             and len(design["slots"]) == config.n_queries
                             and isinstance(design.get("order"), list)):
        raise StudyFileError(f"{path}: design: got {json.dumps(design, default=str)[:60]}; "
                             f"allowed: the participant's design ({config.n_queries} slots)")
    code = description.get("completion_code")
    if version >= 2 and not (isinstance(code, str) and len(code) >= 16):
        raise StudyFileError(f"{path}: completion_code: got {str(code)[:30]!r}; allowed: the "
                             "code written when the session started")
    feedback = folder / FEEDBACK_FILE
    records, kept, dropped = _read_records(feedback)
    events = read_events(folder) if version >= 2 else []
    skipped = [event for event in events if event.get("event") in SKIPS]
    taken = {int(event["number"]) for event in skipped}
    if len(taken) < len(skipped):
        raise StudyFileError(f"{folder / EVENTS_FILE}: number: a query skipped twice; allowed: "
                             "each query's place once")
    next_number = 1
    for line, record in enumerate(records, 1):
        metadata = record.metadata if isinstance(record.metadata, dict) else {}
        status = metadata.get("status", "answered")
        number = metadata.get("number")
        while next_number in taken:
            next_number += 1
        if status not in STATUSES:
            raise StudyFileError(f"{feedback}:{line}: metadata.status: got "
                                 f"{json.dumps(status, default=str)[:40]}; allowed: "
                                 f"{', '.join(STATUSES)}")
        allowed = (0 if status == "practice" else next_number if status != "undone"
                   else number if type(number) is int and 1 <= number <= next_number else
                   next_number)
        if status != "answered" and version < 2:
            allowed = next_number
        for member, value, wanted in (
                ("config_hash", record.config_hash, digest),
                ("metadata.participant", metadata.get("participant"), participant),
                ("metadata.number", number, allowed)):
            if value != wanted or type(value) is not type(wanted):
                raise StudyFileError(f"{feedback}:{line}: {member}: got "
                                     f"{json.dumps(value, default=str)[:70]}; allowed: "
                                     f"{json.dumps(wanted)} (record {line} of "
                                     f"{participant}'s session)")
        if status in ("answered", "attention"):
            next_number += 1
    while next_number in taken:
        next_number += 1
    places = next_number - 1
    if places > config.n_queries or (taken and max(taken) > places):
        raise StudyFileError(f"{feedback}: {places} queries asked; allowed: at most n_queries = "
                             f"{config.n_queries}, the session's config, each place once")
    return SessionFolder(folder, participant, config, digest, true_reward, records, kept,
                         dropped, design if version >= 2 else None, code, tuple(events))


def read_events(folder: Path) -> list[dict]:
    """The session's events (``events.jsonl``: consent, skips, the questionnaire, the end),
    each a JSON object with ``event`` and ``timestamp``; a last line cut short (never
    acknowledged) is dropped."""
    path = folder / EVENTS_FILE
    if not path.exists() and not path.is_symlink():
        return []
    lines = read_bytes(path, f"the {EVENTS_FILE} pipelines.study writes").split(b"\n")
    events = []
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            event = json.loads(line)
        except (ValueError, RecursionError):
            if number >= len(lines) - 1:  # the last line: cut short, never acknowledged
                break
            raise StudyFileError(f"{path}:{number}: not JSON; allowed: one event a line") from None
        if not isinstance(event, dict) or not isinstance(event.get("event"), str):
            raise StudyFileError(f"{path}:{number}: event: got {str(event)[:40]!r}; allowed: "
                                 "an object with an event")
        if event["event"] in SKIPS and not (type(event.get("number")) is int
                                            and isinstance(event.get("kind"), str)
                                            and isinstance(event.get("choice_features"), list)):
            raise StudyFileError(f"{path}:{number}: a {event['event']} event without its "
                                 "number, kind and choice_features; allowed: the query skipped")
        events.append(event)
    return events


def append_event(folder: Path, event: dict) -> None:
    """Add one event to ``events.jsonl``, all or nothing (as :func:`append_record`)."""
    path = folder / EVENTS_FILE
    old = read_bytes(path, f"the {EVENTS_FILE} pipelines.study writes") if path.exists() else b""
    old = old[:old.rfind(b"\n") + 1]
    line = json.dumps(event, separators=(",", ":"), allow_nan=False).encode() + b"\n"
    _replace_bytes(folder, path, old + line)


def mark_undone(folder: Path, line: int, when: str) -> None:
    """Set record ``line``'s (1-based) ``metadata.status`` to "undone" (and ``undone_at``),
    the file rewritten whole and renamed onto itself (as :func:`append_record`)."""
    path = folder / FEEDBACK_FILE
    lines = read_bytes(path, f"the {FEEDBACK_FILE} pipelines.study writes").split(b"\n")
    record = json.loads(lines[line - 1])
    record["metadata"] = {**record["metadata"], "status": "undone", "undone_at": when}
    lines[line - 1] = json.dumps(record, separators=(",", ":"), allow_nan=False).encode()
    _replace_bytes(folder, path, b"\n".join(lines))


def _replace_bytes(folder: Path, path: Path, data: bytes) -> None:
    with atomic_path(path) as temporary:
        with temporary.open("wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
    _flush_folder(folder)


def session_folders(study_dir: Path) -> list[Path]:
    """The session folders of a study folder (each with a ``session.json``), sorted."""
    if not study_dir.is_dir():
        return []
    return sorted(path.parent for path in study_dir.glob(f"*/{SESSION_FILE}"))


def warn_dropped(stored: SessionFolder) -> None:
    """Log the last line a read dropped (a line cut short, never acknowledged), if any."""
    if stored.dropped:
        log.warning("warning: %s (never acknowledged: replayed without it)", stored.dropped)


@contextlib.contextmanager
def refused_as_study_error():
    """An OSError writing outputs as one line (:class:`StudyFileError`)."""
    try:
        yield
    except OSError as error:
        reason = refused_write(error) or (f"{error.filename}: {error.strerror}" if
                                          error.filename else str(error))
        raise StudyFileError(f"{reason}; allowed: a folder the replay can write") from None


def append_record(folder: Path, record: FeedbackRecord) -> None:
    """Add one answer to the session's file, all or nothing: the file with the new line is
    written next to it and flushed to the disk, then renamed onto it (and the folder flushed).
    A failed write (a full disk) leaves the file as it was and raises the OSError."""
    path = folder / FEEDBACK_FILE
    old = read_bytes(path, f"the {FEEDBACK_FILE} pipelines.study writes") if path.exists() else b""
    old = old[:old.rfind(b"\n") + 1]  # never a line glued onto one cut short
    with atomic_path(path) as temporary:
        temporary.write_bytes(old)
        write_feedback(temporary, record)  # appends the line, then fsync
    _flush_folder(folder)


def _flush_folder(folder: Path) -> None:
    try:  # the rename itself to the disk; the answer is in the file already
        descriptor = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(descriptor)
        finally:
            os.close(descriptor)
    except OSError as error:
        log.warning("%s: the folder could not be flushed (%s)", folder, error.strerror)


def cut_to(path: Path, kept: int) -> None:
    """Cut ``path`` to its first ``kept`` bytes (a dropped last line, never acknowledged)."""
    with path.open("r+b") as handle:
        handle.truncate(kept)
        handle.flush()
        os.fsync(handle.fileno())
