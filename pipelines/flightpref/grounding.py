"""FlightPref's grounding, fitted on train.json's rounds only: the words of an utterance
(:class:`Vocabulary`), the action listener, the reward speaker and the regression baseline
(:func:`fit`), and the readings' likelihoods over the reward grid."""

from __future__ import annotations

import itertools
import re
from collections import Counter
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.sparse
from scipy.special import log_softmax

from pipelines.flightpref.config import FEATURES, TIE, Config

NUMERIC = (0, 5, 6, 7)
"""The features that are not one-hot (arrival, longest stop, stops, price)."""


# --- the words --------------------------------------------------------------------------------

_TOKEN = re.compile(r"[a-z]+|\d+")


def tokens(utterance: str) -> list[str]:
    """Lower-case words and numbers, then the word pairs (``a_b``)."""
    words = _TOKEN.findall(utterance.lower())
    return words + [f"{a}_{b}" for a, b in itertools.pairwise(words)]


@dataclass(frozen=True)
class Vocabulary:
    """The words and word pairs of at least ``min_count`` train rounds; the last column of
    :meth:`encode` is a constant 1."""

    index: dict

    @classmethod
    def fit(cls, utterances, min_count: int) -> Vocabulary:
        counts = Counter(token for u in utterances for token in set(tokens(u)))
        kept = sorted(token for token, count in counts.items() if count >= min_count)
        return cls({token: i for i, token in enumerate(kept)})

    def __len__(self) -> int:
        return len(self.index) + 1

    def encode(self, utterances) -> scipy.sparse.csr_matrix:
        """``x[utterance, word]``, 1 where the word occurs, shape (n, len(self))."""
        rows, columns = [], []
        for row, utterance in enumerate(utterances):
            known = sorted({self.index[t] for t in tokens(utterance) if t in self.index})
            rows += [row] * (len(known) + 1)
            columns += [*known, len(self.index)]
        return scipy.sparse.csr_matrix((np.ones(len(rows)), (rows, columns)),
                                       shape=(len(utterances), len(self)))


def option_features(options: np.ndarray) -> np.ndarray:
    """``g[..., option, k]``: the features, their difference from the options' mean, and
    whether the option is the lowest / the highest on each numeric feature (K = 24)."""
    options = np.asarray(options, dtype=float)
    numeric = options[..., NUMERIC]
    lowest = numeric <= numeric.min(axis=-2, keepdims=True) + TIE
    highest = numeric >= numeric.max(axis=-2, keepdims=True) - TIE
    return np.concatenate([options, options - options.mean(axis=-2, keepdims=True),
                           lowest, highest], axis=-1)


# --- the grounding ----------------------------------------------------------------------------

def _lbfgs(loss, size: int, iterations: int) -> np.ndarray:
    from scipy.optimize import minimize

    return minimize(loss, np.zeros(size), jac=True, method="L-BFGS-B",
                    options={"maxiter": iterations}).x


def fit_listener(x, contexts: np.ndarray, chosen: np.ndarray, l2: float,
                 iterations: int) -> np.ndarray:
    """``M[word, k]`` of ``L0(a | u, C) = softmax_a x(u)^T M g(a, C)`` by maximum likelihood of
    the ``chosen[round]`` options (``contexts[round, option, k]``), ridge ``l2``."""
    n, (vocabulary, k) = x.shape[0], (x.shape[1], contexts.shape[-1])
    rows = np.arange(n)

    def loss(flat):
        m = flat.reshape(vocabulary, k)
        log_p = log_softmax(np.einsum("nk,nak->na", x @ m, contexts), axis=1)
        p = np.exp(log_p)
        p[rows, chosen] -= 1.0
        gradient = x.T @ np.einsum("na,nak->nk", p / n, contexts) + 2 * l2 * m
        return -log_p[rows, chosen].mean() + l2 * (m ** 2).sum(), gradient.ravel()

    return _lbfgs(loss, vocabulary * k, iterations).reshape(vocabulary, k)


def fit_speaker(x, rewards: np.ndarray, l2: float, iterations: int) -> np.ndarray:
    """``W[word, feature]`` of Eq. 1 over utterances, ``P(u_j | r_i) ∝ exp(r_i . W^T x(u_j))``,
    by maximum likelihood of each round's own utterance among all of them, ridge ``l2``."""
    n, vocabulary = x.shape
    rows = np.arange(n)

    def loss(flat):
        w = flat.reshape(vocabulary, len(FEATURES))
        log_p = log_softmax(rewards @ (x @ w).T, axis=1)  # [round's reward, utterance]
        p = np.exp(log_p)
        p[rows, rows] -= 1.0
        gradient = x.T @ (p.T @ rewards / n) + 2 * l2 * w
        return -log_p[rows, rows].mean() + l2 * (w ** 2).sum(), gradient.ravel()

    return _lbfgs(loss, vocabulary * len(FEATURES), iterations).reshape(vocabulary,
                                                                          len(FEATURES))


@dataclass(frozen=True, eq=False)
class FittedGrounding:
    """The fitted readings: the vocabulary, the listener ``M``, the speaker ``W``, the baseline
    ``B`` and the normalising utterances' encodings ``x_norm``."""

    vocabulary: Vocabulary
    listener: np.ndarray      # (word, K)
    speaker: np.ndarray       # (word, feature)
    regression: np.ndarray    # (word, feature)
    x_norm: scipy.sparse.csr_matrix


def fit(games, config: Config, rng: np.random.Generator) -> FittedGrounding:
    """The grounding fitted on ``games``' rounds with an utterance (train.json's)."""
    setting = config.grounding
    rounds = [(game.reward, r) for game in games for r in game.rounds if r.utterance]
    utterances = [r.utterance for _, r in rounds]
    vocabulary = Vocabulary.fit(utterances, setting.min_count)
    x = vocabulary.encode(utterances)
    rewards = np.array([reward for reward, _ in rounds])
    contexts = option_features(np.array([r.options for _, r in rounds]))
    chosen = np.array([r.optimal_index for _, r in rounds])
    listener = fit_listener(x, contexts, chosen, setting.l2_listener, setting.max_iterations)
    speaker = fit_speaker(x, rewards, setting.l2_speaker, setting.max_iterations)
    dense = x.toarray()
    regression = np.linalg.solve(dense.T @ dense + setting.ridge * np.eye(len(vocabulary)),
                                 dense.T @ rewards)
    draw = np.sort(rng.choice(len(rounds), size=min(setting.normaliser_utterances, len(rounds)),
                              replace=False))
    return FittedGrounding(vocabulary, listener, speaker, regression, x[draw])


@lru_cache(maxsize=2)
def reward_grid(levels: tuple[float, ...]) -> np.ndarray:
    """Every reward of ``levels^8``, shape (len(levels)^8, 8), read-only."""
    grid = np.asfortranarray(np.array(list(itertools.product(levels, repeat=len(FEATURES))),
                                      dtype=float))  # grid.T is contiguous: (8, reward) products
    grid.flags.writeable = False
    return grid


def log_normaliser(grid: np.ndarray, directions: np.ndarray, beta: float,
                   chunk: int = 20_000) -> np.ndarray:
    """``log sum_u exp(beta r . phi(u))`` for every reward of ``grid`` (reward,), over the
    normalising utterances' ``directions[u, feature]`` (in float32, the sums in float64)."""
    directions = np.ascontiguousarray((beta * directions).T, dtype=np.float32)
    parts = []
    for start in range(0, len(grid), chunk):
        scores = grid[start:start + chunk].astype(np.float32) @ directions
        top = scores.max(axis=1, keepdims=True)
        np.exp(scores - top, out=scores)
        parts.append(np.log(scores.sum(axis=1, dtype=float)) + top[:, 0])
    return np.concatenate(parts)


def listener_probabilities(grounding: FittedGrounding, x, options: np.ndarray) -> np.ndarray:
    """``L0(a | u, C)`` for each encoded utterance ``x[u]`` among ``options`` (u, option)."""
    scores = (x @ grounding.listener) @ option_features(options).T
    return np.exp(log_softmax(scores, axis=-1))


def reading_log_likelihoods(grounding: FittedGrounding, x, options: np.ndarray,
                            grid: np.ndarray, log_z: np.ndarray,
                            config: Config) -> dict[str, np.ndarray]:
    """``log P(u | r, C)`` over ``grid``'s rewards (reward,) for the action, reward and mixed
    readings of one encoded utterance ``x`` (1, word), among ``options`` (3, 8); each is a
    distribution over the normalising utterances (``log_z``: :func:`log_normaliser`)."""
    values = config.beta_action * (options @ grid.T)              # (option, reward)
    # pi(a | r, C)'s normaliser cancels between the two sums
    weights = np.exp(values - np.maximum(np.maximum(values[0], values[1]), values[2]))
    asked = listener_probabilities(grounding, x, options)[0]
    typical = listener_probabilities(grounding, grounding.x_norm, options).sum(axis=0)
    action = np.log(asked @ weights) - np.log(typical @ weights)
    direction = np.asarray(x @ grounding.speaker).ravel()
    reward = config.beta_reward * (direction @ grid.T) - log_z
    lam = config.mixture
    if lam in (0.0, 1.0):
        mixed = action if lam == 1.0 else reward
    else:
        mixed = np.logaddexp(np.log(lam) + action, np.log1p(-lam) + reward)
    return {"action": action, "reward": reward, "mixed": mixed}
