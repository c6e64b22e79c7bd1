"""Tests of rrc.misspecification: Appendix D.3 against loops, and the beta_0-inferring robot."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import logsumexp
from scipy.stats import binom

from rrc import meta
from rrc import misspecification as mis
from rrc.feedback import Feedback
from rrc.reward_space import circle

# Two features (goal reached, lava cells crossed). "off" stops short of the goal; "continue" and
# the corrections reach it through different amounts of lava, so the better type depends on r.
OFF = Feedback("off", np.array([[0.0, 0.0], [1.0, 1.0]]), beta=1.0)
CORRECTION = Feedback(
    "correction", np.array([[1.0, 1.5], [0.8, 1.0], [0.5, 2.0]]), beta=2.0
)
TYPES = (OFF, CORRECTION)


def _reference_answer_probabilities(reward, types, beta0):
    """Eq. 9-12 with plain loops: P(i, c | r) for every stacked answer."""
    within, type_values = [], []
    for feedback_type in types:
        returns = [float(np.dot(reward, f)) for f in feedback_type.choice_features]
        weights = [math.exp(feedback_type.beta * value) for value in returns]
        probabilities = [w / sum(weights) for w in weights]
        within.append(probabilities)
        type_values.append(sum(p * v for p, v in zip(probabilities, returns, strict=True)))
    type_weights = [math.exp(beta0 * value) for value in type_values]
    answers = []
    for i, probabilities in enumerate(within):
        for p in probabilities:
            answers.append(p * type_weights[i] / sum(type_weights))
    return answers


def _reference_curves(rewards, types, beta0_star, grid, true_indices, regret_matrix):
    """Appendix D.3 (KL and expected regret) with loops over r*, beta_0 and the answers."""
    n_rewards = len(rewards)
    kl = np.zeros((len(true_indices), len(grid)))
    regret = np.zeros((len(true_indices), len(grid)))
    human = [_reference_answer_probabilities(r, types, beta0_star) for r in rewards]
    for t, true in enumerate(true_indices):
        for b, beta0 in enumerate(grid):
            robot = [_reference_answer_probabilities(r, types, beta0) for r in rewards]
            for a, frequency in enumerate(human[true]):
                p = np.array([human[r][a] for r in range(n_rewards)])
                q = np.array([robot[r][a] for r in range(n_rewards)])
                p, q = p / p.sum(), q / q.sum()
                kl[t, b] += frequency * sum(p[r] * math.log(p[r] / q[r]) for r in range(n_rewards))
                regret[t, b] += frequency * float(q @ regret_matrix[t])
    return kl, regret


def _random_regret(rng, n_true, n_rewards):
    return rng.uniform(0.0, 2.0, size=(n_true, n_rewards))


def test_curves_agree_with_looped_reference():
    rng = np.random.default_rng(3)
    rewards = circle(12)
    grid = np.array([0.0, 1.0, 2.5, 6.0])
    true_indices = np.array([0, 4, 7])
    regret_matrix = _random_regret(rng, len(true_indices), len(rewards))
    curves = mis.misspecification_curves(rewards, TYPES, 2.5, grid, true_indices, regret_matrix)
    kl, regret = _reference_curves(rewards, TYPES, 2.5, grid, true_indices, regret_matrix)
    np.testing.assert_allclose(curves.kl, kl, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(curves.expected_regret, regret, rtol=1e-9)


@settings(max_examples=25, deadline=None)
@given(
    beta0_star=st.sampled_from([0.0, 2.5, 5.0, 7.5]),
    n_rewards=st.integers(3, 40),
    seed=st.integers(0, 2**16),
)
def test_kl_is_nonnegative_and_zero_at_the_true_beta0(beta0_star, n_rewards, seed):
    rng = np.random.default_rng(seed)
    grid = np.linspace(0.0, 10.0, 41)
    true_indices = rng.choice(n_rewards, size=min(5, n_rewards), replace=False)
    regret_matrix = _random_regret(rng, len(true_indices), n_rewards)
    curves = mis.misspecification_curves(
        circle(n_rewards), TYPES, beta0_star, grid, true_indices, regret_matrix
    )
    assert curves.kl.shape == curves.expected_regret.shape == (len(true_indices), len(grid))
    assert np.all(curves.kl >= -1e-12)
    at_truth = np.flatnonzero(np.isclose(grid, beta0_star))
    np.testing.assert_allclose(curves.kl[:, at_truth], 0.0, atol=1e-12)
    # The expected regret is an average of the regret matrix's rows: inside their range.
    assert np.all(curves.expected_regret >= regret_matrix.min(axis=1, keepdims=True) - 1e-12)
    assert np.all(curves.expected_regret <= regret_matrix.max(axis=1, keepdims=True) + 1e-12)


def test_answer_frequencies_use_the_humans_beta0_not_the_robots():
    # D-14: at a grid point beta_0 != beta_0*, the regret is the average over the human's answers
    # at beta_0*; computing it with frequencies at beta_0 (the paper's formula as printed) differs.
    rewards = circle(16)
    true_indices = np.array([1, 5, 9, 13])
    regret_matrix = _random_regret(np.random.default_rng(0), 4, 16)
    curves = mis.misspecification_curves(rewards, TYPES, 0.0, [8.0], true_indices, regret_matrix)
    log_q = meta.posterior_log_weights(meta.metareasoning_log_likelihoods(rewards, TYPES, 8.0))
    at_robot_beta = meta.expected_regret_over_answers(
        meta.answer_probabilities(rewards[true_indices], TYPES, 8.0), log_q, regret_matrix
    )
    at_human_beta = meta.expected_regret_over_answers(
        meta.answer_probabilities(rewards[true_indices], TYPES, 0.0), log_q, regret_matrix
    )
    np.testing.assert_allclose(curves.expected_regret[:, 0], at_human_beta)
    assert not np.allclose(curves.expected_regret[:, 0], at_robot_beta)

def test_two_events_agree_with_looped_reference():
    # One human, two independent events with their own types: the answer pairs by loops.
    other = (Feedback("off", np.array([[0.1, 0.0], [1.0, 2.0]]), beta=1.0),
             Feedback("correction", np.array([[1.0, 0.0], [0.9, 1.0]]), beta=1.5))
    events = (TYPES, other)
    rewards, grid = circle(10), np.array([0.0, 1.5, 5.0])
    true_indices = np.array([2, 6])
    regret_matrix = _random_regret(np.random.default_rng(5), 2, 10)
    curves = mis.event_sequence_curves(rewards, events, 2.5, grid, true_indices, regret_matrix)
    kl = np.zeros((2, len(grid)))
    regret = np.zeros((2, len(grid)))
    by_type = np.zeros((2, len(grid), 4))
    type_frequency = np.zeros((2, 4))
    answer_types = [np.repeat(np.arange(len(e)), [len(t.choice_features) for t in e])
                    for e in events]

    def pairs(reward, beta0):
        first = _reference_answer_probabilities(reward, events[0], beta0)
        second = _reference_answer_probabilities(reward, events[1], beta0)
        return [f * g for f in first for g in second]

    human = [pairs(r, 2.5) for r in rewards]
    pair_type = [2 * a + b for a in answer_types[0] for b in answer_types[1]]
    for t, true in enumerate(true_indices):
        for answer, frequency in enumerate(human[true]):
            type_frequency[t, pair_type[answer]] += frequency
        for b, beta0 in enumerate(grid):
            robot = [pairs(r, beta0) for r in rewards]
            for answer, frequency in enumerate(human[true]):
                p = np.array([h[answer] for h in human])
                q = np.array([r[answer] for r in robot])
                p, q = p / p.sum(), q / q.sum()
                kl[t, b] += frequency * float(np.sum(p * np.log(p / q)))
                regret[t, b] += frequency * float(q @ regret_matrix[t])
                by_type[t, b, pair_type[answer]] += frequency * float(q @ regret_matrix[t])
    by_type /= type_frequency[:, None, :]
    np.testing.assert_allclose(curves.kl, kl, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(curves.expected_regret, regret, rtol=1e-9)
    np.testing.assert_allclose(curves.type_frequency, type_frequency, rtol=1e-9)
    np.testing.assert_allclose(curves.regret_by_type, by_type, rtol=1e-9)
    assert mis.event_type_names(events) == ["off+off", "off+correction", "correction+off",
                                            "correction+correction"]
    # one event is misspecification_curves
    single = mis.event_sequence_curves(rewards, [TYPES], 2.5, grid, true_indices, regret_matrix)
    reference = mis.misspecification_curves(rewards, TYPES, 2.5, grid, true_indices,
                                            regret_matrix)
    for name in reference._fields:
        np.testing.assert_allclose(getattr(single, name), getattr(reference, name))


@settings(max_examples=20, deadline=None)
@given(beta0_star=st.sampled_from([0.0, 2.5, 7.5]), seed=st.integers(0, 2**16))
def test_regret_by_type_recombines_into_the_expected_regret(beta0_star, seed):
    rng = np.random.default_rng(seed)
    rewards, grid = circle(20), np.linspace(0.0, 10.0, 6)
    true_indices = rng.choice(20, size=4, replace=False)
    regret_matrix = _random_regret(rng, 4, 20)
    curves = mis.misspecification_curves(rewards, TYPES, beta0_star, grid, true_indices,
                                         regret_matrix)
    assert curves.type_frequency.shape == (4, len(TYPES))
    assert curves.regret_by_type.shape == (4, len(grid), len(TYPES))
    np.testing.assert_allclose(curves.type_frequency.sum(axis=-1), 1.0)
    recombined = np.einsum("ti,tbi->tb", curves.type_frequency, curves.regret_by_type)
    np.testing.assert_allclose(recombined, curves.expected_regret, rtol=1e-12)
    if beta0_star == 0.0:  # no metareasoning: every type equally often, whatever r* is
        np.testing.assert_allclose(curves.type_frequency, 1.0 / len(TYPES))


@pytest.mark.parametrize("n_rewards", [8, 24, 100])
def test_a_fair_coin_type_choice_moves_the_kl_but_not_the_regret(n_rewards):
    # At beta_0* = 0 with answers that carry no information within their type (one choice each)
    # and an antipodally symmetric circle, the robot's two opposite misreadings of the type
    # average back to the prior: the posterior-weighted regret is the same for every beta_0,
    # for any regret matrix, while every single answer's posterior (the KL) moves.
    types = (Feedback("off", np.array([[0.2, 0.0]])),
             Feedback("correction", np.array([[1.0, 1.0]])))
    rng = np.random.default_rng(n_rewards)
    true_indices = np.arange(0, n_rewards, 3)
    regret_matrix = _random_regret(rng, len(true_indices), n_rewards)
    grid = np.linspace(0.0, 10.0, 11)
    curves = mis.misspecification_curves(circle(n_rewards), types, 0.0, grid, true_indices,
                                         regret_matrix)
    np.testing.assert_allclose(curves.expected_regret,
                               np.broadcast_to(regret_matrix.mean(axis=1)[:, None],
                                               curves.expected_regret.shape), rtol=1e-10)
    assert np.all(np.diff(curves.kl, axis=1) > 0)
    # ... because the regret given each type moves, in opposite directions.
    moved = curves.regret_by_type[:, -1] - curves.regret_by_type[:, 0]
    assert np.all(np.abs(moved).max(axis=1) > 1e-3)
    np.testing.assert_allclose(moved.sum(axis=1), 0.0, atol=1e-10)



@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"beta0_grid": []}, "beta0_grid"),
        ({"beta0_grid": [[0.0, 1.0]]}, "beta0_grid"),
        ({"beta0_star": float("nan")}, "beta0_star"),
        ({"true_indices": np.array([0, 99])}, "true_indices"),
        ({"true_indices": np.array([0.5])}, "true_indices"),
        ({"regret_matrix": np.zeros((2, 3))}, "regret_matrix"),
    ],
)
def test_bad_input_names_the_argument(kwargs, message):
    arguments = {
        "rewards": circle(8),
        "types": TYPES,
        "beta0_star": 1.0,
        "beta0_grid": [0.0, 1.0],
        "true_indices": np.array([0, 1]),
        "regret_matrix": np.zeros((2, 8)),
    }
    arguments.update(kwargs)
    with pytest.raises(ValueError, match=message):
        mis.misspecification_curves(**arguments)


# ---- the robot that infers beta_0 -------------------------------------------------------------


def _event_likelihoods(rewards, grid, n_events):
    return [meta.metareasoning_log_likelihoods(rewards, TYPES, grid)] * n_events


def test_sampled_answers_follow_the_frequencies():
    frequencies = np.array([0.5, 0.0, 0.2, 0.3])
    n = 20_000
    answers = mis.sample_answer_sequences([frequencies], n, np.random.default_rng(1))[:, 0]
    counts = np.bincount(answers, minlength=4)
    assert counts[1] == 0  # an answer the human never gives is never drawn
    # Binomial standard deviation sqrt(n p (1-p)): five of them is a false alarm 1 in 10^6.
    tolerance = 5 * np.sqrt(n * frequencies * (1 - frequencies))
    assert np.all(np.abs(counts - n * frequencies) <= tolerance)


def test_sampling_is_reproducible_from_the_generator():
    frequencies = [np.array([0.3, 0.7]), np.array([0.1, 0.1, 0.8])]
    first = mis.sample_answer_sequences(frequencies, 50, np.random.default_rng(7))
    second = mis.sample_answer_sequences(frequencies, 50, np.random.default_rng(7))
    np.testing.assert_array_equal(first, second)
    assert first.shape == (50, 2)


def test_sequence_log_likelihood_sums_the_events():
    rewards, grid = circle(10), np.array([0.0, 3.0, 9.0])
    events = [
        meta.metareasoning_log_likelihoods(rewards, TYPES, grid),
        meta.metareasoning_log_likelihoods(rewards, (OFF,), grid),
    ]
    answers = np.array([[0, 1], [4, 0], [2, 1]])
    total = mis.sequence_log_likelihood(events, answers)
    running = mis.sequence_log_likelihood(events, answers, cumulative=True)
    for s, (first, second) in enumerate(answers):
        np.testing.assert_allclose(total[s], events[0][:, :, first] + events[1][:, :, second])
        np.testing.assert_allclose(running[s, 0], events[0][:, :, first])
    np.testing.assert_allclose(running[:, -1], total)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**16), n_events=st.integers(1, 6), point=st.integers(0, 5))
def test_joint_posterior_marginals(seed, n_events, point):
    rng = np.random.default_rng(seed)
    rewards, grid = circle(20), np.linspace(0.0, 10.0, 6)
    events = _event_likelihoods(rewards, grid, n_events)
    answers = rng.integers(0, 5, size=(8, n_events))
    log_likelihood = mis.sequence_log_likelihood(events, answers)
    log_prior_reward = np.full(20, -np.log(20))
    joint = mis.joint_log_posterior(log_likelihood, np.full(6, -np.log(6)), log_prior_reward)
    np.testing.assert_allclose(logsumexp(joint, axis=(-2, -1)), 0.0, atol=1e-12)
    # The reward marginal is the mixture of the fixed-beta_0 posteriors weighted by P(beta_0 | a).
    fixed = mis.fixed_beta0_log_posteriors(log_likelihood, log_prior_reward)
    mixture = logsumexp(mis.beta0_log_marginal(joint)[..., None] + fixed, axis=-2)
    np.testing.assert_allclose(mis.reward_log_marginal(joint), mixture, atol=1e-10)
    # So the adaptive robot's regret lies between the best and worst fixed robot's, per sequence.
    regret_row = rng.uniform(0, 1, size=20)
    adaptive = mis.posterior_expected_regret(mis.reward_log_marginal(joint), regret_row)
    fixed_regret = mis.posterior_expected_regret(fixed, regret_row)
    assert np.all(adaptive >= fixed_regret.min(axis=-1) - 1e-12)
    assert np.all(adaptive <= fixed_regret.max(axis=-1) + 1e-12)
    # A prior that puts all its mass on one beta_0 gives back that fixed robot.
    point_prior = np.where(np.arange(6) == point, 0.0, -np.inf)
    pinned = mis.joint_log_posterior(log_likelihood, point_prior, log_prior_reward)
    np.testing.assert_allclose(
        np.exp(mis.reward_log_marginal(pinned)), np.exp(fixed[:, point]), atol=1e-12
    )


def test_joint_posterior_is_bayes_rule_by_enumeration_with_any_priors():
    """Every (beta_0, reward) cell by hand, in the linear domain: prior times the product of
    the events' answer probabilities (Eq. 12), normalized; the fixed-beta_0 posteriors are its
    rows given beta_0, the marginals its sums."""
    rng = np.random.default_rng(11)
    rewards, grid = circle(12), np.linspace(0.0, 6.0, 5)
    events = [meta.metareasoning_log_likelihoods(rewards, TYPES, grid),
              meta.metareasoning_log_likelihoods(rewards, (OFF,), grid)] * 2
    answers = np.array([[rng.integers(0, np.shape(event)[-1]) for event in events]
                        for _ in range(3)])
    prior_beta0, prior_reward = rng.dirichlet(np.ones(5)), rng.dirichlet(np.ones(12))
    for answer in answers:
        bayes = prior_beta0[:, None] * prior_reward[None, :]  # [beta0, reward]
        for event, index in zip(events, answer, strict=True):
            bayes = bayes * np.exp(event[:, :, index])
        bayes /= bayes.sum()
        log_likelihood = mis.sequence_log_likelihood(events, answer[None])
        joint = mis.joint_log_posterior(log_likelihood, np.log(prior_beta0),
                                        np.log(prior_reward))[0]
        np.testing.assert_allclose(np.exp(joint), bayes, rtol=1e-10, atol=1e-15)
        np.testing.assert_allclose(np.exp(mis.reward_log_marginal(joint)), bayes.sum(axis=0),
                                   rtol=1e-10)
        np.testing.assert_allclose(np.exp(mis.beta0_log_marginal(joint)), bayes.sum(axis=1),
                                   rtol=1e-10)
        np.testing.assert_allclose(
            np.exp(mis.beta0_log_posterior(log_likelihood, np.log(prior_beta0),
                                           np.log(prior_reward)))[0], bayes.sum(axis=1),
            rtol=1e-10)
        fixed = mis.fixed_beta0_log_posteriors(log_likelihood, np.log(prior_reward))[0]
        np.testing.assert_allclose(np.exp(fixed), bayes / bayes.sum(axis=1, keepdims=True),
                                   rtol=1e-10, atol=1e-15)
        prefix = mis.beta0_log_posterior_by_prefix(events, answer[None], np.log(prior_beta0),
                                                   np.log(prior_reward))
        np.testing.assert_allclose(np.exp(prefix[0, -1]), bayes.sum(axis=1), rtol=1e-10)


def test_the_joint_of_several_kinds_is_bayes_rule_by_enumeration_with_any_priors():
    """Two kinds, each with its own beta grid and prior: every (reward, beta_1, beta_2) cell by
    hand in the linear domain; the joint of each kind is that table with the other beta summed
    out, and its reward marginal is the same whichever kind keeps its beta."""
    rng = np.random.default_rng(12)
    rewards, grids = circle(10), (np.linspace(0.0, 4.0, 4), np.array([0.5, 3.0, 9.0]))
    tables = [np.log(rng.dirichlet(np.ones(10), size=len(grid))) for grid in grids]
    priors = [rng.dirichlet(np.ones(len(grid))) for grid in grids]
    prior_reward = rng.dirichlet(np.ones(len(rewards)))
    bayes = (prior_reward[:, None, None] * (priors[0] * np.exp(tables[0]).T)[:, :, None]
             * (priors[1] * np.exp(tables[1]).T)[:, None, :])  # [reward, beta_1, beta_2]
    bayes /= bayes.sum()
    log_priors = [np.log(prior) for prior in priors]
    first = mis.kind_joint_log_posterior(tables, log_priors, np.log(prior_reward), 0)
    second = mis.kind_joint_log_posterior(tables, log_priors, np.log(prior_reward), 1)
    np.testing.assert_allclose(np.exp(first), bayes.sum(axis=2).T, rtol=1e-10, atol=1e-15)
    np.testing.assert_allclose(np.exp(second), bayes.sum(axis=1).T, rtol=1e-10, atol=1e-15)
    for joint in (first, second):
        np.testing.assert_allclose(np.exp(mis.reward_log_marginal(joint)),
                                   bayes.sum(axis=(1, 2)), rtol=1e-10)
    np.testing.assert_allclose(np.exp(mis.beta0_log_marginal(second)), bayes.sum(axis=(0, 1)),
                               rtol=1e-10)
    np.testing.assert_allclose(  # a kind's evidence: its beta summed out under its prior
        np.exp(mis.reward_log_evidence(tables[1], log_priors[1])),
        (priors[1] * np.exp(tables[1]).T).sum(axis=1), rtol=1e-12)
    alone = mis.kind_joint_log_posterior(tables[:1], log_priors[:1], np.log(prior_reward), 0)
    np.testing.assert_array_equal(  # one kind: the joint posterior itself, to the bit
        alone, mis.joint_log_posterior(tables[0], log_priors[0], np.log(prior_reward)))
    with pytest.raises(ValueError, match=r"^kind: got 2 of 2 tables"):
        mis.kind_joint_log_posterior(tables, log_priors, np.log(prior_reward), 2)


def _window_mass(log_marginal, grid, centre, half_width):
    return np.exp(log_marginal)[..., np.abs(grid - centre) <= half_width].sum(axis=-1)


def test_beta0_posterior_concentrates_exactly_when_the_reward_is_known():
    # One reward: the within-type answers carry no information on beta_0, so the beta_0
    # posterior depends on how many of the K events chose "off"; that count is Binomial(K, p*),
    # and the expected posterior mass near beta_0* is an exact finite sum over it.
    reward = np.array([[0.0, -1.0]])  # lava-averse: stopping beats every correction
    grid = np.linspace(0.0, 10.0, 41)
    beta0_star, half_width = 2.5, 1.0
    log_type = meta.type_log_probabilities(reward, TYPES, grid)[:, 0, :]  # (beta0, type)
    p_off = math.exp(meta.type_log_probabilities(reward, TYPES, beta0_star)[0, 0])
    gap = float(np.diff(meta.type_values(reward, TYPES)[0])[0])
    # Fisher information of one Bernoulli type choice with logit beta_0 * gap: gap^2 p (1 - p).
    posterior_sd = lambda k: 1.0 / math.sqrt(k * gap**2 * p_off * (1 - p_off))  # noqa: E731
    expected_mass = []
    for n_events in (1, 4, 16, 64, 256):
        offs = np.arange(n_events + 1)
        log_marginal = offs[:, None] * log_type[:, 0] + (n_events - offs[:, None]) * log_type[:, 1]
        log_marginal -= logsumexp(log_marginal, axis=-1, keepdims=True)
        mass = _window_mass(log_marginal, grid, beta0_star, half_width)
        expected_mass.append(float(binom.pmf(offs, n_events, p_off) @ mass))
    assert np.all(np.diff(expected_mass) > 0)
    # Asymptotic normality at K = 256: the posterior has standard deviation sd and its centre
    # (the maximum-likelihood beta_0) deviates from beta_0* by about N(0, sd^2), so the expected
    # mass outside the window is about P(|N(0, 2 sd^2)| > half_width); allow twice that tail.
    sigmas = half_width / (math.sqrt(2) * posterior_sd(256))
    assert sigmas > 2.5
    assert expected_mass[-1] > 1 - 2 * math.erfc(sigmas / math.sqrt(2))
    # With one event the posterior is close to the uniform prior's mass in the window.
    assert expected_mass[0] < 0.5


def test_beta0_posterior_concentrates_for_a_simulated_human_with_unknown_reward():
    rng = np.random.default_rng(2024)
    rewards, grid = circle(36), np.linspace(0.0, 10.0, 41)
    beta0_star, half_width = 2.5, 1.5
    # beta_0 is identifiable where the two types differ in value: take the r* where they differ
    # most (lava-averse), so the type choice carries the signal.
    gaps = np.abs(np.diff(meta.type_values(rewards, TYPES), axis=-1)[:, 0])
    true_index = int(np.argmax(gaps))
    assert gaps[true_index] > 0.5
    n_events, n_sequences = 64, 200
    frequencies = meta.answer_probabilities(rewards[true_index], TYPES, beta0_star)
    answers = mis.sample_answer_sequences([frequencies] * n_events, n_sequences, rng)

    def mass_after(k):
        log_likelihood = mis.sequence_log_likelihood(
            _event_likelihoods(rewards, grid, k), answers[:, :k]
        )
        joint = mis.joint_log_posterior(
            log_likelihood, np.full(41, -np.log(41)), np.full(36, -np.log(36))
        )
        return _window_mass(mis.beta0_log_marginal(joint), grid, beta0_star, half_width)

    few, many = mass_after(2), mass_after(n_events)
    difference = many - few
    standard_error = difference.std(ddof=1) / math.sqrt(n_sequences)
    # The mean mass grows by far more than its Monte Carlo error (4 standard errors).
    assert difference.mean() > 4 * standard_error
    assert many.mean() > few.mean()


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**16), n_events=st.integers(1, 12))
def test_beta0_posterior_by_prefix_equals_the_log_domain_one(seed, n_events):
    rng = np.random.default_rng(seed)
    rewards, grid = circle(30), np.linspace(0.0, 10.0, 11)
    events = _event_likelihoods(rewards, grid, n_events)
    answers = rng.integers(0, 5, size=(6, n_events))
    log_prior_beta0 = np.log(rng.dirichlet(np.ones(11)))
    log_prior_reward = np.log(rng.dirichlet(np.ones(30)))
    expected = mis.beta0_log_posterior(
        mis.sequence_log_likelihood(events, answers, cumulative=True),
        log_prior_beta0, log_prior_reward,
    )
    got = mis.beta0_log_posterior_by_prefix(events, answers, log_prior_beta0, log_prior_reward)
    np.testing.assert_allclose(np.exp(got), np.exp(expected), atol=1e-12)
    joint = mis.joint_log_posterior(mis.sequence_log_likelihood(events, answers),
                                    log_prior_beta0, log_prior_reward)
    np.testing.assert_allclose(np.exp(got[:, -1]), np.exp(mis.beta0_log_marginal(joint)),
                               atol=1e-12)


# --- decision rules ----------------------------------------------------------------------------


def _random_log_posterior(rng, shape):
    logits = rng.normal(size=shape)
    return logits - np.log(np.exp(logits).sum(axis=-2, keepdims=True))


def test_decision_weights_sum_to_one_and_pick_the_rule():
    rng = np.random.default_rng(0)
    rewards = circle(24)
    log_posterior = _random_log_posterior(rng, (3, 24, 5))  # (beta0, reward, answer)
    for rule in mis.DECISION_RULES:
        weights = mis.decision_weights(log_posterior, rule, rewards, axis=-2)
        np.testing.assert_allclose(weights.sum(axis=-2), 1.0)
    posterior = np.exp(log_posterior)
    chosen = mis.decision_weights(log_posterior, "map", rewards, axis=-2).argmax(axis=-2)
    np.testing.assert_array_equal(chosen, posterior.argmax(axis=-2))
    mean_direction = np.einsum("bra,rf->baf", posterior, rewards)
    nearest = np.einsum("baf,rf->bar", mean_direction, rewards).argmax(axis=-1)
    chosen = mis.decision_weights(log_posterior, "mean", rewards, axis=-2).argmax(axis=-2)
    np.testing.assert_array_equal(chosen, nearest)


def test_decision_rules_agree_on_a_certain_posterior_and_split_ties():
    rewards = circle(8)
    certain = np.full(8, -np.inf)
    certain[3] = 0.0
    for rule in mis.DECISION_RULES:
        with np.errstate(invalid="ignore"):
            weights = mis.decision_weights(certain, rule, rewards)
        assert weights.argmax() == 3 and weights[3] == 1.0
    uniform = np.full(8, -np.log(8))
    for rule in ("map", "mean"):  # every reward ties: the weight is shared
        np.testing.assert_allclose(mis.decision_weights(uniform, rule, rewards), 1 / 8)


def test_decision_rule_regret_is_the_regret_of_the_reward_acted_on():
    rng = np.random.default_rng(1)
    regret = rng.random((4, 12))
    log_posterior = _random_log_posterior(rng, (12, 3))
    frequencies = rng.dirichlet(np.ones(3), size=4)
    by_map = mis.expected_regret_under_rule(frequencies, log_posterior, regret, "map")
    picked = log_posterior.argmax(axis=0)  # (answer,)
    np.testing.assert_allclose(by_map, (frequencies * regret[:, picked]).sum(axis=-1))
    posterior = mis.expected_regret_under_rule(frequencies, log_posterior, regret)
    np.testing.assert_allclose(posterior, (frequencies * (regret @ np.exp(log_posterior))).sum(-1))


def test_unknown_decision_rule_is_refused():
    with pytest.raises(ValueError, match="allowed: one of posterior, map, mean"):
        mis.decision_weights(np.zeros(3), "median")
    with pytest.raises(ValueError, match="needs the rewards"):
        mis.decision_weights(np.zeros(3), "mean")


@pytest.mark.parametrize("rule", ["map", "mean"])
def test_curves_under_a_rule_split_by_type_consistently(rule):
    rewards = circle(16)
    types = [Feedback("off", np.array([[1.0, 0.0], [0.0, 1.0]]), beta=1.0),
             Feedback("correction", np.array([[0.5, -0.5], [-1.0, 0.2], [0.3, 0.3]]), beta=2.0)]
    regret = np.random.default_rng(2).random((5, 16))
    curves = mis.misspecification_curves(rewards, types, 0.0, np.array([0.0, 2.0, 8.0]),
                                         np.arange(5), regret, rule=rule)
    recombined = np.einsum("ti,tbi->tb", curves.type_frequency, curves.regret_by_type)
    np.testing.assert_allclose(curves.expected_regret, recombined)
    # the KL does not depend on how the robot acts; the regret lies within the regret row's range
    posterior = mis.misspecification_curves(rewards, types, 0.0, np.array([0.0, 2.0, 8.0]),
                                            np.arange(5), regret)
    np.testing.assert_allclose(curves.kl, posterior.kl)
    assert (curves.expected_regret >= regret.min(axis=1, keepdims=True) - 1e-12).all()
    assert (curves.expected_regret <= regret.max(axis=1, keepdims=True) + 1e-12).all()
