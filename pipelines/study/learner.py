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
import stat
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from hydra.utils import instantiate

from pipelines._lava import Lava, build_lava
from pipelines.framework import ConfigError, check
from pipelines.groups import (
    build_human,
    build_reward_space,
    build_scorer,
    build_worlds,
    draw_ground_truths,
)
from pipelines.study.config import Config, GridBelief, config_hash, valid_participant
from pipelines.study.flight import Flights, FlightStudyWorld
from pipelines.study.worlds import GridStudyWorld, LavaStudyWorld, StudyWorld
from rrc.envs.gridworld.feedback import GridFeedbackEnvironment
from rrc.envs.gridworld.planning import trajectory_library
from rrc.io import (
    FeedbackFileError,
    FeedbackRecord,
    atomic_path,
    read_feedback,
    refused_write,
    write_feedback,
)
from rrc.selection import ScoredQuery, best_query

log = logging.getLogger(__name__)

SESSION_FILE = "session.json"
FEEDBACK_FILE = "feedback.jsonl"
SESSION_FORMAT = "rrc.study-session"
SESSION_VERSION = 1

# Streams of SeedSequence([seed, stream, ...]) (pipelines.groups uses 1 for sampled spaces, and
# 4 and 5 for r* and proxies): kept apart so that no two draws share one.
_PARTICLES, _TRUE_REWARD, _ANSWERS, _SCORES = 6, 7, 8, 9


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

    def select(self, belief, participant: str, number: int) -> ScoredQuery:
        """Query ``number`` (1, 2, ...) of the participant's session under ``belief``.

        ``schedule=best``: the best query among every offered kind; ``round_robin``: the best
        one of the kind whose turn it is, or of the next kind when that one has no informative
        candidate here.
        """
        config = self.config
        scorer = build_scorer(config.selection, self._rng(_SCORES, participant, number))
        kinds = list(config.kinds)
        turns = [kinds] if config.schedule == "best" else [
            [kinds[(number - 1 + shift) % len(kinds)]] for shift in range(len(kinds))]
        for asked in turns:
            try:
                candidates = self.world.candidates(
                    asked, belief, beta=config.beta, max_candidates=config.max_candidates,
                    min_weight=config.min_weight)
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
               source: Path | None = None) -> list:
        """The beliefs of a session: the prior, then after each record's feedback (Eq. 6).

        With ``participant``, each record must be the answer to the query the participant's
        session asked there (its kind, choices, rationality and where it came from, as
        :meth:`select` asks it again): a record written by hand or copied from another session
        is a :class:`StudyFileError` naming ``source`` (the file), the line and the member.
        """
        beliefs = [self.prior()]
        for number, record in enumerate(records, 1):
            if participant is not None:
                asked, _ = self.select(beliefs[-1], participant, number)
                asked = self.world.as_answered(asked, record.feedback.kind)
                problem = _not_the_query(record.feedback, asked)
                if problem:
                    raise StudyFileError(f"{source or FEEDBACK_FILE}:{number}: {problem} (the "
                                         f"session's query {number} under its config)")
            beliefs.append(self.world.update(beliefs[-1], record.feedback, record.metadata))
        return beliefs


def _not_the_query(answered, asked) -> str:
    """How the answered feedback differs from the query asked ("" when it answers it)."""
    def brief(value) -> str:
        return json.dumps(value, default=str)[:60]

    for member in ("kind", "model", "beta"):
        got, allowed = getattr(answered, member), getattr(asked, member)
        if got != allowed:
            return f"{member}: got {brief(got)}; allowed: {brief(allowed)}"
    got, allowed = answered.choice_features, asked.choice_features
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


def write_description(folder: Path, learner: Learner, participant: str) -> None:
    """``session.json``: written once, atomically, when a session starts."""
    description = {
        "format": SESSION_FORMAT, "version": SESSION_VERSION, "participant": participant,
        "config_hash": learner.hash, "true_reward": learner.true_reward(participant),
        "config": learner.config.model_dump(mode="json", by_alias=True),
    }
    folder.mkdir(parents=True, exist_ok=True)
    with atomic_path(folder / SESSION_FILE) as temporary:
        temporary.write_text(json.dumps(description, indent=1) + "\n")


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
            description.get("version") != SESSION_VERSION):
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
    feedback = folder / FEEDBACK_FILE
    records, kept, dropped = _read_records(feedback)
    if len(records) > config.n_queries:
        raise StudyFileError(f"{feedback}: {len(records)} records; allowed: at most n_queries = "
                             f"{config.n_queries}, the session's config")
    for number, record in enumerate(records, 1):
        metadata = record.metadata if isinstance(record.metadata, dict) else {}
        for member, value, allowed in (
                ("config_hash", record.config_hash, digest),
                ("metadata.participant", metadata.get("participant"), participant),
                ("metadata.number", metadata.get("number"), number)):
            if value != allowed or type(value) is not type(allowed):
                raise StudyFileError(f"{feedback}:{number}: {member}: got "
                                     f"{json.dumps(value, default=str)[:70]}; allowed: "
                                     f"{json.dumps(allowed)} (record {number} of "
                                     f"{participant}'s session)")
    return SessionFolder(folder, participant, config, digest, true_reward, records, kept,
                         dropped)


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
