"""The flight world of FlightPref (docs/flightpref.md) as a study world: a person sees 3
flights and answers by picking one, or by writing what they want in their own words.

A query is a set of 3 flights, the options of one FlightPref round (``env.pool``'s rounds with an
utterance, from ``env.first_round``, ``env.option_sets`` of them). A pick is a ``comparison``
among the 3 (Eq. 1 over the options, the study's ``beta``); words are a ``language`` answer
read by :mod:`pipelines.flightpref`'s grounding, fitted on train.json alone
(``conf/flightpref.yaml``'s settings), in the ``env.reading`` reading (the mixed one unless set):
the belief is conditioned on ``log P(u | r, C)`` for every reward of the exact grid
``{-1, -0.5, 0, 0.5, 1}^8`` (390,625 rewards). The record of a written answer is a ``language``
feedback over the same 3 flights whose ``answer`` is the flight the action listener reads in the
words (``argmax L0(a | u, C)``) and whose ``metadata.utterance`` is the text: a replay reads the
text again with the same grounding (the record's own ``answer`` is not what updates the belief).

The fitted grounding and the grid's log-normaliser are cached in
``<paths.outputs>/cache/study/flightpref-<digest>.npz`` (the digest: the grounding's config and
the data's checksums), fitted once on a first start (about 12 CPU s) and read back after.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import time
from functools import lru_cache
from pathlib import Path
from typing import Literal

import numpy as np
import scipy.sparse
from pydantic import Field

from pipelines.framework import CONF_DIR, Group
from pipelines.study.worlds import AnswerError, Choice, StudyWorldBase
from rrc.feedback import Feedback
from rrc.io import atomic_path

log = logging.getLogger(__name__)

FLIGHT_KINDS = ("comparison", "language")
"""A pick among the 3 flights, and words (``language``: the page's free-text form)."""
MAX_TEXT = 500
"""The longest answer in words taken, in characters."""
SENTENCES = {
    "comparison": "Pick the flight you would book.",
    "language": "Or tell the assistant in your own words what you want in a flight.",
}
GROUNDINGS = {
    "comparison": "a pick among the 3 flights of a FlightPref round; psi = the 8 flight "
                  "features (docs/flightpref.md)",
    "language": "free text read by the FlightPref grounding fitted on train.json (its "
                "reading in metadata.reading): the belief is conditioned on log P(u | r, C) "
                "over the reward grid; answer = argmax of the action listener L0(a | u, C)",
}


class Flights(Group):
    """conf/env/flights.yaml: the study's flight world."""

    target: Literal["pipelines.study.flight.FlightStudyWorld"] = Field(alias="_target_")
    pool: Literal["train", "eval"] = "train"  # whose rounds' option sets are asked
    first_round: int = Field(0, ge=0)  # the first round (of those with an utterance) asked
    option_sets: int = Field(24, ge=1)  # query sets: this many rounds' options
    reading: Literal["mixed", "reward", "action"] = "mixed"


def describe_flight(option: np.ndarray) -> list[str]:
    """The 8 features of a flight (each in [0, 1], normalised as the data's README says) in
    words: arrival 0-25 h before the meeting, the carrier, the longest stop 0-25 h, 0-4 stops,
    price 0-100."""
    arrival, american, delta, jetblue, southwest, stop, stops, price = (float(x) for x in option)
    carrier = next((name for name, flag in (("American", american), ("Delta", delta),
                                            ("JetBlue", jetblue), ("Southwest", southwest))
                    if flag > 0.5), "another carrier")
    count = round(4 * stops)
    return [f"arrives {25 * arrival:.1f} h before the meeting", f"carrier: {carrier}",
            f"longest stop {25 * stop:.1f} h", f"{count} stop{'s' if count != 1 else ''}",
            f"price {100 * price:.0f}"]


# --- the grounding, fitted once and cached ----------------------------------------------------


def flightpref_config(outputs: str):
    """conf/flightpref.yaml, validated (the grounding's settings and the reward grid)."""
    from pipelines.flightpref import validate
    from pipelines.framework.overrides import job_configs

    (cfg,) = job_configs(CONF_DIR, "flightpref", [f"paths.outputs={outputs}"])
    return validate(cfg)


def _digest(config) -> str:
    from pipelines.flightpref.data import CHECKSUMS

    keys = {"grounding": config.grounding.model_dump(), "levels": config.levels,
            "seed": config.seed, "beta_reward": config.beta_reward, "data": CHECKSUMS}
    return hashlib.sha256(json.dumps(keys, sort_keys=True).encode()).hexdigest()[:16]


def _save(path: Path, grounding, log_z: np.ndarray) -> None:
    tokens = sorted(grounding.vocabulary.index, key=grounding.vocabulary.index.get)
    x = grounding.x_norm.tocsr()
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as temporary, open(temporary, "wb") as handle:
        np.savez(handle, tokens=np.array(tokens, dtype=str), listener=grounding.listener,
                 speaker=grounding.speaker, regression=grounding.regression,
                 x_data=x.data, x_indices=x.indices, x_indptr=x.indptr,
                 x_shape=np.array(x.shape), log_z=log_z)


def _load(path: Path):
    from pipelines.flightpref.grounding import FittedGrounding, Vocabulary

    with np.load(path, allow_pickle=False) as saved:
        vocabulary = Vocabulary({str(token): i for i, token in enumerate(saved["tokens"])})
        x_norm = scipy.sparse.csr_matrix((saved["x_data"], saved["x_indices"],
                                          saved["x_indptr"]), shape=tuple(saved["x_shape"]))
        return FittedGrounding(vocabulary, saved["listener"], saved["speaker"],
                               saved["regression"], x_norm), saved["log_z"]


@lru_cache(maxsize=2)
def fitted_grounding(outputs: str):
    """``(flightpref config, data, grounding, log_z, seconds)``: the grounding fitted on
    train.json as ``python -m pipelines.flightpref`` fits it, from the cache when it is there
    (``seconds``: the time to fit it, or to read it back)."""
    from pipelines.flightpref.data import load
    from pipelines.flightpref.grounding import fit, log_normaliser, reward_grid

    config = flightpref_config(outputs)
    data = load(config.data)
    path = Path(outputs) / "cache" / "study" / f"flightpref-{_digest(config)}.npz"
    start = time.perf_counter()
    try:
        grounding, log_z = _load(path)
    except (OSError, ValueError, KeyError):
        grounding = fit(data.train, config, np.random.default_rng([config.seed, 35, 1]))
        grid = reward_grid(tuple(config.levels))
        log_z = log_normaliser(grid, np.asarray(grounding.x_norm @ grounding.speaker),
                               config.beta_reward)
        _save(path, grounding, log_z)
        log.info("flightpref grounding fitted in %.1f s (cached in %s)",
                 time.perf_counter() - start, path)
    return config, data, grounding, log_z, time.perf_counter() - start


def reward_index(reward, levels) -> int:
    """The index of ``reward`` (feature,) in the grid ``levels^8`` (itertools.product's order)."""
    levels = list(levels)
    index = 0
    for weight in np.asarray(reward, dtype=float):
        index = index * len(levels) + levels.index(float(weight))
    return index


# --- the world --------------------------------------------------------------------------------


class FlightStudyWorld(StudyWorldBase):
    """The flight world (module docstring) over the rounds ``rounds`` (their options)."""

    n_features = 8
    kinds = FLIGHT_KINDS
    sentences = SENTENCES
    groundings = GROUNDINGS
    page_scripts = ("/static/worlds/flight.js",)

    def __init__(self, env: Flights, outputs: str, free_text: bool = True):
        from pipelines.flightpref.config import FEATURES
        from pipelines.flightpref.grounding import reward_grid

        (self.pref, data, self.grounding, self.log_z,
         self.fit_seconds) = fitted_grounding(outputs)
        self.reading, self.free_text = env.reading, free_text
        self.feature_names = FEATURES
        self.rewards = reward_grid(tuple(self.pref.levels))
        games = data.train if env.pool == "train" else data.eval
        rounds = [(g, k) for g, game in enumerate(games) for k, r in enumerate(game.rounds)
                  if r.utterance]
        chosen = rounds[env.first_round:env.first_round + env.option_sets]
        if not chosen:
            raise ValueError(f"env.first_round: got {env.first_round}; allowed: below "
                             f"{len(rounds)}, the {env.pool} rounds with an utterance")
        self.names = [f"{env.pool} game {g + 1}, round {k + 1}" for g, k in chosen]
        self.query_sets = [games[g].rounds[k].options for g, k in chosen]
        self.eval_sets = data.eval_sets

    # what the page shows

    def grid(self, index: int) -> dict:
        return {"name": self.names[index]}

    def plan(self, index: int, belief) -> int:
        """The flight the robot would book now: the best under the posterior mean."""
        return int(np.argmax(self.query_sets[index] @ belief.mean()))

    def choices(self, query: Feedback, belief) -> list[Choice]:
        return [Choice(self.choice_name(i)) for i in range(query.n_choices)]

    def choice_name(self, index: int) -> str:
        return f"flight {'ABC'[index]}"

    def comparison(self, index: int, rows: tuple[int, int], beta: float) -> Feedback:
        """The set's 3 flights whole (the page shows a set whole; ``rows`` is not used)."""
        index %= len(self.query_sets)
        return Feedback("comparison", self.query_sets[index], beta=beta, source=index)

    def robot_walk(self, query: Feedback, belief) -> list[int]:
        return []

    def walk_answer(self, query: Feedback, cells) -> int:
        raise AnswerError("cells: a flight is booked, not drawn; allowed: {\"choice\": 0..2} "
                          "or {\"text\": \"...\"}")

    def view(self, index: int, belief, true_reward) -> dict:
        mean = belief.mean()
        options = self.query_sets[index]
        return {
            "grid": self.grid(index), "plan": self.plan(index, belief),  # the flight booked
            "world": {"type": "flight", "free_text": self.free_text, "max_text": MAX_TEXT,
                      "flights": [{"label": self.choice_name(i), "features": row.tolist(),
                                   "words": describe_flight(row)}
                                  for i, row in enumerate(options)]},
            "posterior": {"features": self.n_features, "names": list(self.feature_names),
                          "points": [], "mean": np.round(mean, 6).tolist(),
                          "true": None if true_reward is None else list(map(float,
                                                                           true_reward))},
        }

    # how answers are read

    def candidates(self, kinds, belief, *, beta: float, max_candidates: int,
                   min_weight: float) -> list[Feedback]:
        """One query per option set: a pick among its 3 flights (words answer it too)."""
        return [Feedback("comparison", options, beta=beta, source=index)
                for index, options in enumerate(self.query_sets)]

    def text_answer(self, query: Feedback, text) -> tuple[Feedback, dict]:
        """The answered ``language`` feedback of words ``text`` to ``query``, and its
        metadata (the utterance, the reading)."""
        from pipelines.flightpref.grounding import listener_probabilities

        if not isinstance(text, str) or not text.strip() or len(text) > MAX_TEXT:
            raise AnswerError(f"text: got {str(text)[:40]!r}; allowed: 1 to {MAX_TEXT} "
                              "characters saying what you want")
        x = self.grounding.vocabulary.encode([text])
        read = int(np.argmax(listener_probabilities(self.grounding, x, query.choice_features)))
        answered = dataclasses.replace(self.as_answered(query, "language"), answer=read)
        return answered, {"utterance": text, "reading": self.reading}

    def as_answered(self, asked: Feedback, kind: str) -> Feedback:
        return dataclasses.replace(asked, kind=kind) if kind != asked.kind else asked

    def log_likelihood(self, utterance: str, options: np.ndarray) -> np.ndarray:
        """``log P(u | r, C)`` (reward,) of the world's reading, over the grid."""
        from pipelines.flightpref.grounding import reading_log_likelihoods

        x = self.grounding.vocabulary.encode([utterance])
        return reading_log_likelihoods(self.grounding, x, options, self.rewards, self.log_z,
                                       self.pref)[self.reading]

    def update(self, belief, feedback: Feedback, metadata: dict | None):
        if feedback.kind != "language":
            return belief.update(feedback)
        utterance = (metadata or {}).get("utterance")
        if not isinstance(utterance, str):
            raise ValueError("metadata.utterance: missing; allowed: the words of a language "
                             "answer in the flight world")
        return belief.condition(self.log_likelihood(utterance, feedback.choice_features))

    def regret(self, belief, true_reward: np.ndarray) -> float:
        """The paper's regret on the 1000 held-out option sets: what the true reward loses
        when the posterior mean books (:func:`pipelines.flightpref.tasks.score`)."""
        from pipelines.flightpref.tasks import score

        return score(belief.mean(), true_reward, self.eval_sets)["regret"]
