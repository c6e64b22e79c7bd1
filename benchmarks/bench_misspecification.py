"""Misspecified beta_0 (Figure 6) and the beta_0-inferring robot, against looped references.

``python -m benchmarks misspecification``. Sizes are the paper's: 100 rewards on the circle, a
41-point beta_0 grid, 50 ground truths, the two lava scenes (5 answers each); for the sequences,
30 sequences of 8 events for one ground truth.
"""

from __future__ import annotations

import math

import numpy as np

from benchmarks._timing import compare
from pipelines.lava_scenes import figure5_scenes, held_out_layouts
from rrc import meta
from rrc import misspecification as mis
from rrc.envs.gridworld import lava
from rrc.reward_space import circle


def _answer_probabilities_loop(reward, types, beta0):
    """Eq. 9-12 for one reward with plain loops: P(i, c | r) for every stacked answer."""
    within, type_values = [], []
    for feedback_type in types:
        returns = [float(reward @ features) for features in feedback_type.choice_features]
        top = max(feedback_type.beta * value for value in returns)
        weights = [math.exp(feedback_type.beta * value - top) for value in returns]
        probabilities = [weight / sum(weights) for weight in weights]
        within.append(probabilities)
        type_values.append(sum(p * v for p, v in zip(probabilities, returns, strict=True)))
    top = max(beta0 * value for value in type_values)
    type_weights = [math.exp(beta0 * value - top) for value in type_values]
    return [p * type_weights[i] / sum(type_weights)
            for i, probabilities in enumerate(within) for p in probabilities]


def curves_reference(rewards, types, beta0_star, grid, true_indices, regret_matrix):
    """Appendix D.3 by loops over beta_0, rewards, ground truths and answers."""
    def likelihood_table(beta0):
        return np.array([_answer_probabilities_loop(r, types, beta0) for r in rewards])

    human = likelihood_table(beta0_star)  # (reward, answer)
    true_posterior = human / human.sum(axis=0)
    kl = np.zeros((len(true_indices), len(grid)))
    regret = np.zeros_like(kl)
    for b, beta0 in enumerate(grid):
        robot = likelihood_table(beta0)
        robot_posterior = robot / robot.sum(axis=0)
        for t, true in enumerate(true_indices):
            for a in range(human.shape[1]):
                p, q = true_posterior[:, a], robot_posterior[:, a]
                kl[t, b] += human[true, a] * float(np.sum(p * np.log(p / q)))
                regret[t, b] += human[true, a] * float(q @ regret_matrix[t])
    return kl, regret


def beta0_posterior_reference(event_log_likelihoods, answers):
    """The beta_0 posterior after every prefix: loops over sequences, events and beta_0."""
    n_sequences, n_events = answers.shape
    n_beta0, n_rewards = event_log_likelihoods[0].shape[:2]
    out = np.zeros((n_sequences, n_events, n_beta0))
    for s in range(n_sequences):
        running = np.zeros((n_beta0, n_rewards))
        for k in range(n_events):
            evidence = np.zeros(n_beta0)
            for b in range(n_beta0):
                running[b] += event_log_likelihoods[k][b, :, answers[s, k]]
                evidence[b] = np.log(np.mean(np.exp(running[b])))
            out[s, k] = np.exp(evidence) / np.exp(evidence).sum()
    return out


def main() -> None:
    rewards, grid = circle(100), np.linspace(0.0, 10.0, 41)
    scenes = figure5_scenes()
    types = lava.feedback_types(scenes["every_correction_crosses_lava"])
    true_indices = np.random.default_rng(0).choice(100, size=50, replace=False)
    regret_matrix = lava.regret_matrix(held_out_layouts(), rewards)[true_indices]

    def fast_curves():
        curves = mis.misspecification_curves(rewards, types, 2.5, grid, true_indices,
                                             regret_matrix)
        return np.stack([curves.kl, curves.expected_regret])

    compare(
        "misspecification_curves (50 r* x 41 beta_0 x 100 rewards)",
        fast_curves,
        lambda: np.stack(curves_reference(rewards, types, 2.5, grid, true_indices,
                                          regret_matrix)),
        repeats=3,
    )

    event_types = [lava.feedback_types(scene) for scene in scenes.values()] * 4
    events = [meta.metareasoning_log_likelihoods(rewards, t, grid) for t in event_types]
    frequencies = [meta.answer_probabilities(rewards[true_indices[0]], t, 5.0)
                   for t in event_types]
    answers = mis.sample_answer_sequences(frequencies, 30, np.random.default_rng(1))
    priors = (np.full(41, -np.log(41)), np.full(100, -np.log(100)))

    def log_domain_posterior():
        log_likelihood = mis.sequence_log_likelihood(events, answers, cumulative=True)
        return np.exp(mis.beta0_log_posterior(log_likelihood, *priors))

    def by_prefix_posterior():
        return np.exp(mis.beta0_log_posterior_by_prefix(events, answers, *priors))

    compare("beta_0 posterior after each of 8 events (30 sequences), log domain",
            log_domain_posterior, lambda: beta0_posterior_reference(events, answers), repeats=3)
    compare("beta_0 posterior after each of 8 events (30 sequences), by prefix",
            by_prefix_posterior, lambda: beta0_posterior_reference(events, answers), repeats=3)


if __name__ == "__main__":
    main()
