"""A beta per kind inferred jointly with the reward, against the brute-force joint posterior."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.special import logsumexp

import rrc

REWARDS = rrc.fibonacci_sphere(40)
RNG = np.random.default_rng(3)
GRIDS = {"comparison": [0.5, 2.0, 6.0], "demonstration": [1.0, 4.0]}


def answered(rng: np.random.Generator, truth: int, n: int = 6) -> list[rrc.Feedback]:
    """Comparisons (beta 1) and demonstrations (beta 5) answered by a Boltzmann human."""
    out = []
    for index in range(n):
        kind, beta, count = (("comparison", 1.0, 2) if index % 2 else ("demonstration", 5.0, 6))
        query = rrc.Feedback(kind, rng.normal(size=(count, 3)))
        out.append(rrc.BoltzmannHuman(REWARDS[truth], beta, rng)(query))
    return out


def brute_force(feedback: list[rrc.Feedback]):
    """The joint posterior over (reward, beta_comparison, beta_demonstration), every cell."""
    comparison, demonstration = GRIDS["comparison"], GRIDS["demonstration"]
    joint = np.zeros((len(REWARDS), len(comparison), len(demonstration)))
    for (i, b1), (j, b2) in itertools.product(enumerate(comparison), enumerate(demonstration)):
        for item in feedback:
            beta = b1 if item.kind == "comparison" else b2
            joint[:, i, j] += item.log_likelihood(REWARDS, beta=beta)
    joint -= logsumexp(joint)
    return np.exp(joint)


def test_the_joint_posterior_is_the_brute_force_table_marginalized():
    feedback = answered(np.random.default_rng(0), truth=7)
    belief = rrc.RationalityBelief.uniform(REWARDS, GRIDS)
    for item in feedback:
        belief = belief.update(item)
    joint = brute_force(feedback)
    np.testing.assert_allclose(belief.probabilities, joint.sum(axis=(1, 2)), rtol=1e-10)
    np.testing.assert_allclose(belief.beta_probabilities("comparison"), joint.sum(axis=(0, 2)),
                               rtol=1e-10)
    np.testing.assert_allclose(belief.beta_probabilities("demonstration"),
                               joint.sum(axis=(0, 1)), rtol=1e-10)
    assert belief.beta_mean("demonstration") == pytest.approx(
        joint.sum(axis=(0, 1)) @ GRIDS["demonstration"])


def test_a_prior_over_rewards_and_a_kind_read_with_its_own_beta_enter_as_bayes_rule_says():
    """The joint posterior with a non-uniform reward prior, the comparisons on their grid and
    the demonstrations at their own beta (no grid for them), cell by cell in the linear
    domain."""
    feedback = answered(np.random.default_rng(4), truth=21, n=8)
    prior = np.random.default_rng(6).dirichlet(np.ones(len(REWARDS)))
    grid = np.array(GRIDS["comparison"])
    belief = rrc.RationalityBelief(rrc.GridBelief(np.log(prior), REWARDS),
                                   {"comparison": grid}, {}, np.zeros(len(REWARDS)))
    bayes = np.tile(prior[:, None], (1, len(grid)))  # [reward, beta]
    for item in feedback:
        belief = belief.update(item)
        if item.kind == "comparison":
            bayes = bayes * np.exp(np.stack([item.log_likelihood(REWARDS, beta=beta)
                                             for beta in grid], axis=1))
        else:
            bayes = bayes * np.exp(item.log_likelihood(REWARDS))[:, None]
    bayes /= bayes.sum()
    np.testing.assert_allclose(belief.probabilities, bayes.sum(axis=1), rtol=1e-10)
    np.testing.assert_allclose(belief.beta_probabilities("comparison"), bayes.sum(axis=0),
                               rtol=1e-10)


def test_a_one_point_grid_is_the_fixed_beta_belief_and_other_kinds_keep_their_beta():
    feedback = answered(np.random.default_rng(1), truth=3)
    belief = rrc.RationalityBelief.uniform(REWARDS, {"comparison": [1.0]})
    fixed = rrc.GridBelief.uniform(REWARDS)
    for item in feedback:
        belief = belief.update(item)
        fixed = fixed.update(item if item.kind == "demonstration" else
                             rrc.Feedback(item.kind, item.choice_features, item.answer, 1.0))
    np.testing.assert_allclose(belief.probabilities, fixed.probabilities, rtol=1e-10)
    np.testing.assert_allclose(belief.beta_probabilities("comparison"), [1.0])


def test_the_more_rational_kind_gets_the_larger_beta_with_enough_feedback():
    rng = np.random.default_rng(5)
    grids = {"comparison": np.linspace(0.5, 12, 24), "demonstration": np.linspace(0.5, 12, 24)}
    belief = rrc.RationalityBelief.uniform(rrc.fibonacci_sphere(300), grids)
    truth = belief.rewards[17]
    for _ in range(40):
        for kind, beta, count in (("comparison", 1.0, 2), ("demonstration", 8.0, 10)):
            query = rrc.Feedback(kind, rng.normal(size=(count, 3)))
            belief = belief.update(rrc.BoltzmannHuman(truth, beta, rng)(query))
    assert belief.beta_mean("demonstration") > 2 * belief.beta_mean("comparison")
    angle = np.degrees(np.arccos(belief.mean() @ truth / np.linalg.norm(belief.mean())))
    assert angle < 30


def test_it_is_a_belief_of_the_protocol_and_errors_name_their_argument():
    belief = rrc.RationalityBelief.uniform(REWARDS, GRIDS)
    assert isinstance(belief, rrc.BeliefProtocol) and not belief.hard
    updated = belief.update(answered(np.random.default_rng(2), truth=0, n=1)[0])
    kept, weights = updated.support()
    np.testing.assert_allclose(weights.sum(), 1.0)
    np.testing.assert_allclose(updated.mean(), updated.probabilities @ REWARDS)
    query, gain = rrc.best_query([rrc.QueryBatch.comparisons(RNG.normal(size=(5, 3)))],
                                 updated, rrc.InformationGain())
    assert gain > 0 and query.kind == "comparison"
    with pytest.raises(ValueError, match=r"^grids\['comparison'\]: got"):
        rrc.RationalityBelief.uniform(REWARDS, {"comparison": [-1.0]})
    with pytest.raises(ValueError, match="^kind: got 'off'"):
        belief.beta_probabilities("off")
    with pytest.raises(TypeError, match="^feedback:"):
        belief.update(np.zeros(40))


def test_it_agrees_with_the_misspecification_modules_joint_posterior_over_a_beta_grid():
    """rrc.misspecification's joint posterior over (beta_0, reward), fed the same answers'
    likelihood at every beta of one kind's grid, is this belief with that kind alone."""
    from rrc import misspecification as mis

    grid = np.array(GRIDS["comparison"])
    feedback = [one for one in answered(np.random.default_rng(8), truth=11, n=10)
                if one.kind == "comparison"]
    belief = rrc.RationalityBelief.uniform(REWARDS, {"comparison": grid})
    for one in feedback:
        belief = belief.update(one)
    # [beta, reward]: each answer read at each beta of the grid, as Feedback reads it
    log_likelihood = np.stack([
        sum(rrc.Feedback(one.kind, one.choice_features, one.answer, beta).log_likelihood(REWARDS)
            for one in feedback)
        for beta in grid])
    uniform_beta = np.full(len(grid), -np.log(len(grid)))
    uniform_reward = np.full(len(REWARDS), -np.log(len(REWARDS)))
    joint = mis.joint_log_posterior(log_likelihood, uniform_beta, uniform_reward)
    np.testing.assert_allclose(np.exp(mis.reward_log_marginal(joint)), belief.probabilities,
                               rtol=1e-10, atol=1e-14)
    # one implementation (D-40): fed the belief's own table, the module's joint posterior is
    # the belief's, to the bit
    table = belief.log_likelihoods["comparison"].T  # [beta, reward]
    own = mis.joint_log_posterior(table, uniform_beta, uniform_reward)
    np.testing.assert_array_equal(mis.reward_log_marginal(own), belief.reward_belief.log_weights)
    np.testing.assert_array_equal(np.exp(mis.beta0_log_marginal(own)),
                                  belief.beta_probabilities("comparison"))
    beta_posterior = np.exp(mis.beta0_log_posterior(log_likelihood, uniform_beta,
                                                    uniform_reward))
    np.testing.assert_allclose(beta_posterior, belief.beta_probabilities("comparison"),
                               rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(np.exp(mis.beta0_log_marginal(joint)), beta_posterior,
                               rtol=1e-10, atol=1e-14)
    assert beta_posterior.max() < 1 - 1e-6  # the answers inform beta without settling it
