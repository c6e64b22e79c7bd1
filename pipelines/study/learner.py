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

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from hydra.utils import instantiate

from pipelines._groups import (
    build_human,
    build_reward_space,
    build_scorer,
    build_worlds,
    draw_ground_truths,
)
from pipelines._lava import Lava, build_lava
from pipelines._validation import ConfigError, check
from pipelines.study.config import Config, GridBelief, config_hash
from pipelines.study.worlds import GridStudyWorld, LavaStudyWorld
from rrc.envs.grid_feedback import GridFeedbackEnvironment
from rrc.envs.planning import trajectory_library
from rrc.io import FeedbackRecord, atomic_path, read_feedback, write_feedback
from rrc.selection import ScoredQuery, best_query, candidate_queries

SESSION_FILE = "session.json"
FEEDBACK_FILE = "feedback.jsonl"
SESSION_FORMAT = "rrc.study-session"
SESSION_VERSION = 1

# Streams of SeedSequence([seed, stream, ...]) (pipelines._groups uses 1 for sampled spaces, and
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
    world : GridStudyWorld or LavaStudyWorld
    hash : str
        :func:`pipelines.study.config.config_hash` of ``config``.
    """

    config: Config
    rewards: np.ndarray
    world: GridStudyWorld | LavaStudyWorld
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
                candidates = candidate_queries(
                    self.world.query_sets, asked, belief, beta=config.beta,
                    max_candidates=config.max_candidates, min_weight=config.min_weight)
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

    def replay(self, records: list[FeedbackRecord]) -> list:
        """The beliefs of a session: the prior, then after each record's feedback (Eq. 6)."""
        beliefs = [self.prior()]
        for record in records:
            beliefs.append(beliefs[-1].update(record.feedback))
        return beliefs


def build_learner(config: Config) -> Learner:
    """Plan the study's world from its validated config (seconds at the default sizes)."""
    rewards = build_reward_space(config)
    world = (_lava_world if isinstance(config.env, Lava) else _grid_world)(config, rewards)
    return Learner(config=config, rewards=rewards, world=world, hash=config_hash(config))


# --- session folders -----------------------------------------------------------------------


@dataclass(frozen=True)
class SessionFolder:
    """A session folder read back: its description and its records (each validated)."""

    folder: Path
    participant: str
    config: Config
    config_hash: str
    true_reward: int | None
    records: list[FeedbackRecord]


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


def _description(folder: Path) -> dict:
    path = folder / SESSION_FILE
    if not path.is_file():
        raise StudyFileError(f"{path}: missing; allowed: a session folder (session.json and "
                             f"{FEEDBACK_FILE}, written by pipelines.study)")
    try:
        description = json.loads(path.read_text())
    except ValueError as error:
        raise StudyFileError(f"{path}: not JSON ({error}); allowed: the session.json "
                             "pipelines.study writes") from None
    if not isinstance(description, dict) or description.get("format") != SESSION_FORMAT or (
            description.get("version") != SESSION_VERSION):
        raise StudyFileError(f"{path}: format/version: got {description.get('format')!r} "
                             f"{description.get('version')!r}; allowed: {SESSION_FORMAT!r} "
                             f"{SESSION_VERSION}")
    return description


def read_session(folder: str | Path) -> SessionFolder:
    """Read and check a session folder; :class:`StudyFileError` (one line) when it is bad."""
    folder = Path(folder)
    description = _description(folder)
    try:
        config = check(description["config"], Config)
    except ConfigError as error:
        raise StudyFileError(f"{folder / SESSION_FILE}: config.{error}") from None
    digest = config_hash(config)
    if description.get("config_hash") != digest:
        raise StudyFileError(f"{folder / SESSION_FILE}: config_hash: got "
                             f"{description.get('config_hash')!r}; allowed: {digest!r}, the "
                             "hash of its config")
    feedback = folder / FEEDBACK_FILE
    try:
        records = read_feedback(feedback) if feedback.exists() else []
    except ValueError as error:
        raise StudyFileError(str(error)) from None
    for number, record in enumerate(records, 1):
        if record.config_hash != digest:
            raise StudyFileError(f"{feedback}:{number}: config_hash: got "
                                 f"{record.config_hash!r}; allowed: {digest!r} (session.json)")
    return SessionFolder(folder, str(description.get("participant")), config, digest,
                         description.get("true_reward"), records)


def append_record(folder: Path, record: FeedbackRecord) -> None:
    """Append one answer to the session's file, flushed to the disk before this returns."""
    write_feedback(folder / FEEDBACK_FILE, record)


def drop_unfinished_line(path: Path) -> int:
    """Cut a last line left without its end of line (a writer killed while writing it, so its
    answer was never acknowledged); returns the bytes cut."""
    if not path.exists():
        return 0
    data = path.read_bytes()
    if not data or data.endswith(b"\n"):
        return 0
    keep = data.rfind(b"\n") + 1
    with path.open("r+b") as handle:
        handle.truncate(keep)
    return len(data) - keep
