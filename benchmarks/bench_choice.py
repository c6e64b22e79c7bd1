"""Eq. 1 log-likelihood, batched over 10^4 rewards x 10^3 choices, against a per-reward loop.

The reference computes each reward's row on its own (a max-shifted logsumexp per row), the
way one would write Eq. 1 for a single reward; the batched kernel is
``rrc.choice.log_choice_probabilities`` on the whole ``values[reward, choice]`` matrix.
"""

from __future__ import annotations

import numpy as np

from benchmarks._timing import compare
from rrc.choice import TIE_TOLERANCE, log_choice_probabilities
from rrc.reward_space import fibonacci_sphere

N_REWARDS = 10_000
N_CHOICES = 1_000
N_PAIR_CHOICES = 2
BETA = 2.0


def make_values(rng: np.random.Generator, n_rewards: int, n_choices: int) -> np.ndarray:
    """``values[reward, choice]``: sphere rewards times random trajectory features."""
    rewards = fibonacci_sphere(n_rewards)
    choice_features = rng.normal(size=(n_choices, 3))
    return rewards @ choice_features.T


def reference_soft(values: np.ndarray, beta: float) -> np.ndarray:
    result = np.empty_like(values)
    for reward in range(values.shape[0]):
        scaled = beta * values[reward]
        top = scaled.max()
        result[reward] = scaled - (top + np.log(np.exp(scaled - top).sum()))
    return result


def reference_hard(values: np.ndarray) -> np.ndarray:
    result = np.full_like(values, -np.inf)
    for reward in range(values.shape[0]):
        row = values[reward]
        top = row.max()
        best = top - row <= TIE_TOLERANCE * np.maximum(abs(top), np.abs(row))
        result[reward, best] = -np.log(best.sum())
    return result


def main() -> dict:
    rng = np.random.default_rng(0)
    values = make_values(rng, N_REWARDS, N_CHOICES)
    shape = f"{N_REWARDS} rewards x {N_CHOICES} choices"
    soft = compare(
        f"Eq. 1 log-probabilities, beta={BETA}, {shape}",
        lambda: log_choice_probabilities(values, BETA),
        lambda: reference_soft(values, BETA),
    )
    hard = compare(
        f"Eq. 1 constraint limit, beta=inf, {shape}",
        lambda: log_choice_probabilities(values, np.inf),
        lambda: reference_hard(values),
    )
    # A comparison's choice set is a pair: per-row overhead dominates the loop there.
    pairs = make_values(rng, N_REWARDS, N_PAIR_CHOICES)
    pair = compare(
        f"Eq. 1 log-probabilities, beta={BETA}, {N_REWARDS} rewards x {N_PAIR_CHOICES} choices",
        lambda: log_choice_probabilities(pairs, BETA),
        lambda: reference_soft(pairs, BETA),
    )
    return {"soft": soft, "hard": hard, "pair": pair}


if __name__ == "__main__":
    main()
