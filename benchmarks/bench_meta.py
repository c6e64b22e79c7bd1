"""Eq. 12 over the reward circle and a beta_0 grid, against loops over beta_0, rewards and answers.

Inputs are the Figure 5 scene where a correction avoids lava (two types, five answers), with
1000 rewards on the circle and 41 values of beta_0 (Figure 6's grid). The fast kernel is
``rrc.meta.metareasoning_log_likelihoods`` (every answer's ``log P(i, c | r)`` at once); the
reference evaluates Eq. 9, 10 and 1 for one (beta_0, reward) at a time in plain Python, as one
would transcribe Eq. 12. A second pair times the exact expectation of regret over the human's
answers (D-13) against the triple loop over ground truths, answers and rewards.
"""

from __future__ import annotations

import math

import numpy as np

from benchmarks._timing import compare
from pipelines.lava_scenes import figure5_scenes, held_out_layouts
from rrc import meta
from rrc.envs.gridworld import lava
from rrc.reward_space import circle

N_REWARDS = 1_000
BETA0_GRID = np.linspace(0.0, 10.0, 41)
N_REGRET_REWARDS = 100


def _boltzmann(scores: list[float]) -> list[float]:
    top = max(scores)
    weights = [math.exp(s - top) for s in scores]
    total = sum(weights)
    return [w / total for w in weights]


def reference_eq12(rewards: np.ndarray, types, beta0_grid: np.ndarray) -> np.ndarray:
    """``log P(i, c | r)`` for every beta_0, reward and answer, one at a time."""
    n_answers = sum(len(t.choice_features) for t in types)
    result = np.empty((len(beta0_grid), len(rewards), n_answers))
    for b, beta0 in enumerate(beta0_grid):
        for r, reward in enumerate(rewards):
            within, type_values = [], []
            for feedback_type in types:
                returns = [float(reward @ f) for f in feedback_type.choice_features]
                probabilities = _boltzmann([feedback_type.beta * v for v in returns])
                within.append(probabilities)
                type_values.append(sum(p * v for p, v in zip(probabilities, returns, strict=True)))
            type_probabilities = _boltzmann([beta0 * v for v in type_values])
            column = 0
            for probabilities, type_probability in zip(within, type_probabilities, strict=True):
                for p in probabilities:
                    result[b, r, column] = math.log(p * type_probability)
                    column += 1
    return result


def reference_expected_regret(frequencies, log_posteriors, regret_matrix) -> np.ndarray:
    n_beta0, n_true, n_answers = frequencies.shape
    result = np.zeros((n_beta0, n_true))
    for b in range(n_beta0):
        for t in range(n_true):
            for a in range(n_answers):
                belief_regret = sum(math.exp(log_posteriors[b, r, a]) * regret_matrix[t, r]
                                    for r in range(regret_matrix.shape[1]))
                result[b, t] += frequencies[b, t, a] * belief_regret
    return result


def main() -> dict:
    types = lava.feedback_types(figure5_scenes()["a_correction_avoids_lava"])
    rewards = circle(N_REWARDS)
    likelihood = compare(
        f"Eq. 12 log P(i, c | r), {N_REWARDS} rewards x {len(BETA0_GRID)} beta_0 x 5 answers",
        lambda: meta.metareasoning_log_likelihoods(rewards, types, BETA0_GRID),
        lambda: reference_eq12(rewards, types, BETA0_GRID),
        repeats=3,
    )
    small = circle(N_REGRET_REWARDS)
    frequencies = meta.answer_probabilities(small, types, BETA0_GRID)
    posteriors = meta.posterior_log_weights(
        meta.metareasoning_log_likelihoods(small, types, BETA0_GRID)
    )
    regret_matrix = lava.regret_matrix(held_out_layouts(), small)
    regret = compare(
        f"expected regret over answers (D-13), {N_REGRET_REWARDS} ground truths x "
        f"{len(BETA0_GRID)} beta_0",
        lambda: meta.expected_regret_over_answers(frequencies, posteriors, regret_matrix),
        lambda: reference_expected_regret(frequencies, posteriors, regret_matrix),
        repeats=3,
    )
    return {"likelihood": likelihood, "regret": regret}


if __name__ == "__main__":
    main()
