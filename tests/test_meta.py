"""Properties of the meta-choice model (Eq. 9-12) against brute-force references."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rrc import meta
from rrc.feedback import Feedback
from rrc.reward_space import circle

REWARDS = circle(36)


def random_types(rng: np.random.Generator, counts=(2, 3), features=2, scale=3.0):
    return [
        Feedback("custom", rng.uniform(-scale, scale, (count, features)),
                 beta=float(rng.uniform(0.2, 3.0)),
                 labels=tuple(f"type{i}.{c}" for c in range(count)))
        for i, count in enumerate(counts)
    ]


type_counts = st.lists(st.integers(1, 4), min_size=1, max_size=4)
seeds = st.integers(0, 2**32 - 1)
beta0_values = st.floats(-20, 20, allow_nan=False)


@settings(max_examples=40, deadline=None)
@given(counts=type_counts, seed=seeds, beta0=beta0_values)
def test_joint_distribution_sums_to_one_for_every_reward(counts, seed, beta0):
    types = random_types(np.random.default_rng(seed), counts)
    joint = meta.joint_log_probabilities(REWARDS, types, beta0)
    total = sum(np.exp(lp).sum(axis=-1) for lp in joint)
    np.testing.assert_allclose(total, 1.0, atol=1e-12)
    stacked = meta.metareasoning_log_likelihoods(REWARDS, types, np.array([0.0, beta0]))
    np.testing.assert_allclose(np.exp(stacked).sum(axis=-1), 1.0, atol=1e-12)


def brute_force_eq12(reward, types, type_index, answer, beta0):
    """Eq. 12 by loops over types and choices, in plain floats."""
    def within(feedback_type, choice):
        features = feedback_type.choice_features
        scores = [feedback_type.beta * float(np.dot(reward, f)) for f in features]
        return math.exp(scores[choice]) / sum(math.exp(s) for s in scores)

    type_scores = []
    for feedback_type in types:
        features = feedback_type.choice_features
        expected = sum(within(feedback_type, c) * float(np.dot(reward, features[c]))
                       for c in range(len(features)))
        type_scores.append(beta0 * expected)
    type_probability = math.exp(type_scores[type_index]) / sum(math.exp(s) for s in type_scores)
    return within(types[type_index], answer) * type_probability


@settings(max_examples=25, deadline=None)
@given(counts=type_counts, seed=seeds, beta0=st.floats(-5, 5, allow_nan=False))
def test_metareasoning_likelihood_agrees_with_looped_eq12(counts, seed, beta0):
    rng = np.random.default_rng(seed)
    types = random_types(rng, counts, scale=1.0)
    type_index = int(rng.integers(len(types)))
    answer = int(rng.integers(len(types[type_index].choice_features)))
    fast = meta.metareasoning_log_likelihood(REWARDS, types, type_index, answer, beta0)
    reference = [brute_force_eq12(r, types, type_index, answer, beta0) for r in REWARDS]
    np.testing.assert_allclose(np.exp(fast), reference, rtol=1e-10, atol=1e-300)


def test_beta0_grid_axis_matches_scalar_calls():
    types = random_types(np.random.default_rng(1))
    grid = np.array([-1.0, 0.0, 2.5, 10.0])
    stacked = meta.metareasoning_log_likelihood(REWARDS, types, 1, 2, grid)
    assert stacked.shape == (grid.size, len(REWARDS))
    for row, beta0 in zip(stacked, grid, strict=True):
        single = meta.metareasoning_log_likelihood(REWARDS, types, 1, 2, beta0)
        np.testing.assert_allclose(row, single)


@settings(max_examples=25, deadline=None)
@given(counts=type_counts, seed=seeds)
def test_beta0_zero_gives_the_naive_posterior(counts, seed):
    types = random_types(np.random.default_rng(seed), counts)
    # P(C_i | r) = 1/n for every reward, a constant factor that normalization removes.
    log_type = meta.type_log_probabilities(REWARDS, types, 0.0)
    np.testing.assert_allclose(log_type, -np.log(len(types)))
    metareasoning = meta.posterior_log_weights(
        meta.metareasoning_log_likelihoods(REWARDS, types, 0.0)
    )
    naive = meta.posterior_log_weights(meta.naive_log_likelihoods(REWARDS, types))
    np.testing.assert_allclose(np.exp(metareasoning), np.exp(naive), atol=1e-12)


def test_type_choice_concentrates_on_the_type_with_higher_expected_return():
    types = random_types(np.random.default_rng(7), counts=(3, 2, 4))
    values = meta.type_values(REWARDS, types)
    best = values.argmax(axis=1)
    grid = np.array([0.0, 0.5, 2.0, 8.0, 32.0, 128.0, 1e4, np.inf])
    probability_of_best = np.exp(meta.type_log_probabilities(REWARDS, types, grid))[
        :, np.arange(len(REWARDS)), best
    ]
    assert (np.diff(probability_of_best, axis=0) >= -1e-12).all()
    np.testing.assert_allclose(probability_of_best[0], 1 / len(types))
    np.testing.assert_allclose(probability_of_best[-1], 1.0)
    assert (probability_of_best[-2] > 0.99).all()


def test_type_value_handles_answers_grounding_to_the_same_trajectory():
    # Eq. 9: psi_0(C_i) sums P(c | r, C_i) over the answers grounding to each trajectory.
    shared = np.array([1.0, -2.0])
    features = np.array([shared, [0.5, 0.5], shared, [-1.0, 0.0]])
    feedback_type = Feedback("custom", features, beta=1.5)
    probabilities = np.exp(meta.within_type_log_probabilities(REWARDS, [feedback_type])[0])
    trajectories, grounding = np.unique(features, axis=0, return_inverse=True)
    trajectory_probabilities = np.stack(
        [probabilities[:, grounding.ravel() == k].sum(axis=1) for k in range(len(trajectories))],
        axis=1,
    )
    expected = (trajectory_probabilities * (REWARDS @ trajectories.T)).sum(axis=1)
    np.testing.assert_allclose(meta.type_values(REWARDS, [feedback_type])[:, 0], expected)


def test_likelihoods_are_finite_for_extreme_beta0():
    types = random_types(np.random.default_rng(3))
    extreme = meta.metareasoning_log_likelihoods(REWARDS, types, np.array([-1e4, 1e4]))
    assert not np.isnan(extreme).any()
    assert (np.exp(extreme).sum(axis=-1) > 1 - 1e-9).all()


def test_naive_likelihood_is_the_within_type_choice():
    types = random_types(np.random.default_rng(4))
    stacked = meta.naive_log_likelihoods(REWARDS, types)
    type_of_answer, choice_of_answer = meta.answer_index(types)
    for column, (i, c) in enumerate(zip(type_of_answer, choice_of_answer, strict=True)):
        single = meta.naive_log_likelihood(REWARDS, types, i, c)
        np.testing.assert_allclose(stacked[:, column], single)
        np.testing.assert_allclose(
            meta.metareasoning_log_likelihoods(REWARDS, types, 3.0)[:, column],
            meta.metareasoning_log_likelihood(REWARDS, types, i, c, 3.0),
        )


def test_answer_probabilities_shapes_and_normalization():
    types = random_types(np.random.default_rng(5))
    single = meta.answer_probabilities(REWARDS[4], types, 2.0)
    assert single.shape == (5,)
    grid = meta.answer_probabilities(REWARDS, types, np.array([0.0, 2.0]))
    assert grid.shape == (2, len(REWARDS), 5)
    np.testing.assert_allclose(grid[1, 4], single)
    np.testing.assert_allclose(grid.sum(axis=-1), 1.0)


def test_posterior_is_normalized_and_uses_the_prior():
    rng = np.random.default_rng(6)
    log_likelihoods = rng.normal(size=(3, len(REWARDS), 4))
    log_prior = np.log(rng.dirichlet(np.ones(len(REWARDS))))
    posterior = meta.posterior_log_weights(log_likelihoods, log_prior)
    np.testing.assert_allclose(np.exp(posterior).sum(axis=-2), 1.0)
    direct = np.exp(log_likelihoods) * np.exp(log_prior)[:, None]
    np.testing.assert_allclose(np.exp(posterior), direct / direct.sum(axis=-2, keepdims=True))


def test_expected_regret_agrees_with_a_loop_over_answers():
    rng = np.random.default_rng(8)
    n_rewards, n_answers = 7, 5
    frequencies = rng.dirichlet(np.ones(n_answers), size=(2, n_rewards))
    log_posteriors = np.log(rng.dirichlet(np.ones(n_rewards), size=(2, n_answers))).swapaxes(1, 2)
    regret = rng.uniform(0, 1, (n_rewards, n_rewards))
    fast = meta.expected_regret_over_answers(frequencies, log_posteriors, regret)
    reference = np.zeros((2, n_rewards))
    for b in range(2):
        for true in range(n_rewards):
            for a in range(n_answers):
                for r in range(n_rewards):
                    reference[b, true] += (frequencies[b, true, a]
                                           * math.exp(log_posteriors[b, r, a]) * regret[true, r])
    np.testing.assert_allclose(fast, reference)


def test_expected_kl_is_zero_for_equal_posteriors_and_positive_otherwise():
    types = random_types(np.random.default_rng(9))
    frequencies = meta.answer_probabilities(REWARDS, types, 2.0)
    p = meta.posterior_log_weights(meta.metareasoning_log_likelihoods(REWARDS, types, 2.0))
    q = meta.posterior_log_weights(meta.metareasoning_log_likelihoods(REWARDS, types, 6.0))
    np.testing.assert_allclose(meta.expected_kl_over_answers(frequencies, p, p), 0.0, atol=1e-12)
    assert (meta.expected_kl_over_answers(frequencies, p, q) > 0).all()
    ruled_out = q.copy()
    ruled_out[0, :] = -np.inf
    assert np.isinf(meta.expected_kl_over_answers(frequencies, p, ruled_out)).all()


def test_constraint_limit_within_a_type():
    features = np.array([[1.0, 0.0], [0.0, 1.0]])
    types = [Feedback("comparison", features, beta=np.inf), Feedback("comparison", features)]
    values = meta.type_values(REWARDS, types)
    np.testing.assert_allclose(values[:, 0], (REWARDS @ features.T).max(axis=1))
    assert np.isfinite(values).all()


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda t: meta.type_values(np.ones(3), t), "rewards: got shape"),
        (lambda t: meta.type_values(np.ones((4, 3)), t), "choice_features has shape"),
        (lambda t: meta.type_values(REWARDS, []), "at least one feedback type"),
        (lambda t: meta.type_log_probabilities(REWARDS, t, np.ones((2, 2))), "beta0: got shape"),
        (lambda t: meta.type_log_probabilities(REWARDS, t, np.nan), "NaN"),
        (lambda t: meta.type_log_probabilities(REWARDS, t, []), "empty grid"),
        (lambda t: meta.naive_log_likelihood(REWARDS, t, 2, 0), "type_index 2"),
        (lambda t: meta.metareasoning_log_likelihood(REWARDS, t, 0, 5, 1.0), "answer 5"),
        (lambda t: meta.posterior_log_weights(np.zeros((36, 2)), np.zeros(3)), "log_prior"),
        (lambda t: Feedback("off", np.zeros(3)), "choice_features: got shape"),
        (lambda t: Feedback("off", np.zeros((2, 2)), labels=("a",)), "labels"),
    ],
)
def test_bad_input_raises_a_clear_error(call, message):
    types = random_types(np.random.default_rng(0))
    with pytest.raises(ValueError, match=message):
        call(types)


def test_expectations_broadcast_a_human_at_one_beta0_against_a_robot_grid():
    # Figure 6's case (D-14): answer frequencies at one beta_0*, posteriors over a beta_0 grid.
    types = random_types(np.random.default_rng(11))
    frequencies = meta.answer_probabilities(REWARDS, types, 2.0)  # [true, answer]
    grid = np.array([0.0, 2.0, 7.0])
    log_q = meta.posterior_log_weights(meta.metareasoning_log_likelihoods(REWARDS, types, grid))
    regret_matrix = np.random.default_rng(12).uniform(size=(len(REWARDS), len(REWARDS)))
    regret = meta.expected_regret_over_answers(frequencies, log_q, regret_matrix)
    kl = meta.expected_kl_over_answers(frequencies, log_q[1], log_q)
    assert regret.shape == kl.shape == (grid.size, len(REWARDS))
    for b in range(grid.size):
        np.testing.assert_allclose(
            regret[b], meta.expected_regret_over_answers(frequencies, log_q[b], regret_matrix)
        )
    np.testing.assert_allclose(kl[1], 0.0, atol=1e-12)
