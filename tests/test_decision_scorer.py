"""The decision-aware scorers: against plain loops over queries, answers, rewards and plans, for
every answer model; the value-of-information properties; misuse as a clear error."""

from __future__ import annotations

import numpy as np
import pytest

from rrc import FeasibleSet, GridBelief, ParticleBelief, fibonacci_sphere
from rrc.answers import CHOICE, Ordinal, Ranking, Scale, SetValued, WeakComparison, Weighted
from rrc.selection import (
    ExpectedRegretReduction,
    InformationGain,
    OptimalPlanInformation,
    QueryBatch,
    best_query,
    expected_regret_reduction,
    information_gain,
    optimal_plan_information,
    plan_table,
)
from rrc.selection.kernels import decisions

MODELS = [  # (model, choices per query, beta)
    (CHOICE, 2, 2.0),
    (CHOICE, 3, np.inf),
    (Ranking(), 3, 1.5),
    (Ordinal([0.3, 0.7]), 4, 3.0),
    (WeakComparison(0.3), 2, 2.0),
    (Scale([0.2, 0.6]), 2, 4.0),
    (SetValued([[0], [1, 2]]), 3, 2.5),
    (Weighted([1.0, 2.0, 0.5]), 3, 1.0),
]


def random_problem(seed: int, model, n_choices: int, beta: float):
    """A belief over 9 random unit rewards, 5 random queries of ``model``, two plan sets of
    4 and 3 random plans."""
    rng = np.random.default_rng(seed)
    rewards = rng.normal(size=(9, 3))
    rewards /= np.linalg.norm(rewards, axis=1, keepdims=True)
    weights = rng.dirichlet(np.ones(len(rewards)))
    groundings = rng.normal(size=(8, 3))
    choices = np.stack([rng.choice(len(groundings), n_choices, replace=False) for _ in range(5)])
    batch = QueryBatch("custom", choices, groundings, beta, model=model)  # any model
    plans = [rng.normal(size=(4, 3)), rng.normal(size=(3, 3))]
    return rewards, weights, batch, plans


def loop_plan_values(rewards, plans):
    return [[[float(np.dot(reward, plan)) for plan in plan_set] for plan_set in plans]
            for reward in rewards]


def loop_expected_regret(posterior, plan_values, plan_set):
    """The regret the robot expects of its plan in one set under ``posterior`` (a list)."""
    n_plans = len(plan_values[0][plan_set])
    expected = [sum(p * plan_values[r][plan_set][x] for r, p in enumerate(posterior))
                for x in range(n_plans)]
    chosen = max(range(n_plans), key=lambda x: expected[x])
    return sum(p * (max(plan_values[r][plan_set]) - plan_values[r][plan_set][chosen])
               for r, p in enumerate(posterior))


def loop_regret_reduction(probabilities, weights, plan_values):
    """``probabilities[reward, query, answer]``; the regret before minus the expected regret
    after, averaged over the sets, one query, answer, posterior and plan at a time."""
    n_rewards, n_queries, n_answers = probabilities.shape
    n_sets = len(plan_values[0])
    scores = []
    for query in range(n_queries):
        total = 0.0
        for plan_set in range(n_sets):
            after = 0.0
            for answer in range(n_answers):
                joint = [weights[r] * probabilities[r, query, answer] for r in range(n_rewards)]
                marginal = sum(joint)
                if marginal > 0:
                    posterior = [j / marginal for j in joint]
                    after += marginal * loop_expected_regret(posterior, plan_values, plan_set)
            total += loop_expected_regret(list(weights), plan_values, plan_set) - after
        scores.append(total / n_sets)
    return np.array(scores)


def loop_optimal_plan_information(probabilities, weights, plan_values):
    """``I(z; a)`` with z the tuple of each set's first best plan, by counting."""
    n_rewards, n_queries, n_answers = probabilities.shape
    outcome = [tuple(int(np.argmax(values)) for values in plan_values[r])
               for r in range(n_rewards)]
    gains = []
    for query in range(n_queries):
        gain = 0.0
        marginal = [sum(weights[r] * probabilities[r, query, a] for r in range(n_rewards))
                    for a in range(n_answers)]
        for z in set(outcome):
            members = [r for r in range(n_rewards) if outcome[r] == z]
            weight_z = sum(weights[r] for r in members)
            for a in range(n_answers):
                joint = sum(weights[r] * probabilities[r, query, a] for r in members)
                if joint > 0:
                    gain += joint * np.log(joint / (weight_z * marginal[a]))
        gains.append(gain)
    return np.array(gains)


def scored(scorer, belief, batch):
    kept, weights = scorer.support(belief)
    return scorer(batch, batch.values(belief.rewards[kept]), weights)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize(("model", "n_choices", "beta"), MODELS)
def test_both_scorers_match_loops_for_every_answer_model(seed, model, n_choices, beta):
    rewards, weights, batch, plans = random_problem(seed, model, n_choices, beta)
    belief = GridBelief.from_log_weights(np.log(weights), rewards)
    probabilities = np.exp(batch.log_probabilities(batch.values(rewards)))
    plan_values = loop_plan_values(rewards, plans)
    reference = loop_regret_reduction(probabilities, weights, plan_values)
    # the value of information is never negative: the maximum of a sum is at most the sum of
    # the maxima (the loop computes it without any clipping)
    assert (reference >= -1e-12).all()
    assert reference.max() > 1e-6  # some query can change some plan on these problems
    np.testing.assert_allclose(scored(ExpectedRegretReduction(plans), belief, batch), reference,
                               rtol=1e-9, atol=1e-12)
    information = loop_optimal_plan_information(probabilities, weights, plan_values)
    np.testing.assert_allclose(scored(OptimalPlanInformation(plans), belief, batch), information,
                               rtol=1e-9, atol=1e-12)


def test_chunks_of_queries_give_the_same_scores(monkeypatch):
    rewards, weights, batch, plans = random_problem(3, CHOICE, 2, 2.0)
    log_probabilities = batch.log_probabilities(batch.values(rewards))
    plan_values = np.einsum("rf,spf->rsp", rewards, plan_table(plans))
    whole = expected_regret_reduction(log_probabilities, weights, plan_values)
    monkeypatch.setattr(decisions, "_PLAN_BLOCK_ELEMENTS", 1)  # one query at a time
    np.testing.assert_allclose(expected_regret_reduction(log_probabilities, weights, plan_values),
                               whole, rtol=1e-12, atol=1e-15)


def test_zero_when_the_plan_cannot_change():
    rewards, weights, batch, plans = random_problem(4, CHOICE, 3, 3.0)
    belief = GridBelief.from_log_weights(np.log(weights), rewards)
    # one plan per set (the repeats are one plan): nothing to choose
    single = [np.repeat(plans[0][:1], 3, axis=0), plans[1][:1]]
    np.testing.assert_allclose(scored(ExpectedRegretReduction(single), belief, batch), 0.0,
                               atol=1e-12)
    # a plan best under every reward of the belief (rewards in the positive octant, so
    # r . (1, 1, 1) >= 1): every posterior keeps it
    positive = GridBelief.from_log_weights(np.log(weights), np.abs(rewards))
    dominant = [np.concatenate([100 * np.ones((1, 3)), plans[0]]), plans[1][:1]]
    np.testing.assert_allclose(scored(ExpectedRegretReduction(dominant), positive, batch), 0.0,
                               atol=1e-12)
    # answers that do not depend on the reward (beta = 0): every posterior is the prior
    random_answers = QueryBatch("comparison", batch.choices, batch.groundings, 0.0)
    for scorer in (ExpectedRegretReduction(plans), OptimalPlanInformation(plans)):
        np.testing.assert_allclose(scored(scorer, belief, random_answers), 0.0, atol=1e-12)
    # a belief sure of its reward: no regret to remove
    sure = GridBelief.from_log_weights(np.where(np.arange(len(rewards)) == 2, 0.0, -np.inf),
                                       rewards)
    np.testing.assert_allclose(scored(ExpectedRegretReduction(plans), sure, batch), 0.0,
                               atol=1e-12)


def test_an_answer_that_names_the_reward_removes_all_the_expected_regret():
    rewards, weights, _, plans = random_problem(5, CHOICE, 2, 1.0)
    plan_values = np.einsum("rf,spf->rsp", rewards, plan_table(plans))
    names = np.where(np.eye(len(rewards)) > 0, 0.0, -np.inf)[:, None, :]   # [reward, 1, answer]
    prior = np.zeros((len(rewards), 1, 1))                                  # one sure answer
    best_then = (weights @ plan_values.reshape(len(rewards), -1)).reshape(plan_values.shape[1:])
    regret_now = np.mean([weights @ (plan_values[:, s].max(axis=1)
                                     - plan_values[:, s, best_then[s].argmax()])
                          for s in range(plan_values.shape[1])])
    assert regret_now > 0
    scores = expected_regret_reduction(np.concatenate([names, prior], axis=2)[:, :, :-1],
                                       weights, plan_values)
    np.testing.assert_allclose(scores, [regret_now], rtol=1e-12)
    np.testing.assert_allclose(expected_regret_reduction(prior, weights, plan_values), [0.0],
                               atol=1e-12)
    # any query removes at most the regret there is
    _, _, batch, _ = random_problem(5, Ranking(), 3, 8.0)
    assert (expected_regret_reduction(batch.log_probabilities(batch.values(rewards)), weights,
                                      plan_values) <= regret_now + 1e-12).all()


def test_a_value_common_to_every_plan_of_a_set_changes_nothing():
    rewards, weights, batch, plans = random_problem(6, WeakComparison(0.2), 2, 3.0)
    belief = GridBelief.from_log_weights(np.log(weights), rewards)
    shifted = [plans[0] + np.array([2.0, -1.0, 0.5]), plans[1] - 3.0]   # r . c per reward
    for scorer in (ExpectedRegretReduction, OptimalPlanInformation):
        np.testing.assert_allclose(scored(scorer(shifted), belief, batch),
                                   scored(scorer(plans), belief, batch), rtol=1e-9, atol=1e-12)


def test_optimal_plan_information_is_at_most_the_information_about_the_reward():
    rewards, weights, batch, plans = random_problem(7, Ranking(), 3, 2.0)
    log_probabilities = batch.log_probabilities(batch.values(rewards))
    plan_values = np.einsum("rf,spf->rsp", rewards, plan_table(plans))
    about_plans = optimal_plan_information(log_probabilities, weights, plan_values)
    about_reward = information_gain(log_probabilities, weights)
    assert (about_plans <= about_reward + 1e-12).all() and (about_plans >= 0).all()
    # a plan set in which every reward has its own best plan: the two are one
    own = np.eye(len(rewards))[:, None, :]                       # [reward, set = 1, plan]
    np.testing.assert_allclose(optimal_plan_information(log_probabilities, weights, own),
                               about_reward, rtol=1e-9, atol=1e-12)
    # every reward with the same best plans: nothing to learn about them
    same = np.broadcast_to(np.array([1.0, 0.0, -1.0]), (len(rewards), 2, 3))
    np.testing.assert_allclose(optimal_plan_information(log_probabilities, weights, same), 0.0,
                               atol=1e-12)


def test_the_decision_scorer_asks_about_what_the_plans_depend_on():
    rewards = fibonacci_sphere(300)
    trajectories = np.eye(3)
    candidates = [QueryBatch.comparisons(trajectories, beta=5.0)]
    plans = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])  # the plans differ in features 1 and 2
    query, score = best_query(candidates, GridBelief.uniform(rewards),
                              ExpectedRegretReduction(plans))
    assert query.shown == (1, 2) and score > 0
    # information gain about the reward prefers no pair on a symmetric sphere, and so the first
    uniform = GridBelief.uniform(rewards)
    assert best_query(candidates, uniform, InformationGain()).query.shown != (1, 2)


@pytest.mark.parametrize("belief", ["feasible", "particles"])
def test_every_belief_and_the_per_cost_mode(belief):
    rewards = fibonacci_sphere(120)
    if belief == "feasible":
        state = FeasibleSet.full(rewards)
    else:
        state = ParticleBelief.uniform(120, 3, np.random.default_rng(0))
    candidates = [QueryBatch.comparisons(np.eye(3), beta=5.0),
                  QueryBatch.demonstration(np.eye(3), beta=5.0)]
    plans = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    query, score = best_query(candidates, state, ExpectedRegretReduction(plans),
                              costs={"demonstration": 2.0, "comparison": 1.0},
                              cost_mode="per_cost")
    assert score > 0 and query.answer is None


def test_misuse_is_a_clear_error():
    with pytest.raises(ValueError, match="plans: got no plan set"):
        ExpectedRegretReduction([])
    with pytest.raises(ValueError, match=r"plans\[1\]: got shape \(2, 2\)"):
        plan_table([np.eye(3), np.eye(2)])
    with pytest.raises(ValueError, match=r"plans\[0\]"):
        plan_table([np.array([[np.nan, 0.0]])])
    with pytest.raises(TypeError, match="plans: got str"):
        plan_table("plans")
    scorer = ExpectedRegretReduction(np.eye(2))
    batch = QueryBatch.comparisons(np.eye(3))
    with pytest.raises(ValueError,
                       match=r"values: got values before support\(belief\); allowed: support"):
        scorer(batch, np.zeros((4, 3)), np.full(4, 0.25))
    with pytest.raises(ValueError, match="plans: 2 features; allowed: 3"):
        scorer.support(GridBelief.uniform(fibonacci_sphere(10)))
    plans_3d = ExpectedRegretReduction(np.eye(3))
    improvements = QueryBatch.improvements(np.eye(3))
    with pytest.raises(ValueError, match="improvement queries are not scored softly"):
        scored(plans_3d, GridBelief.uniform(fibonacci_sphere(10)), improvements)
    with pytest.raises(ValueError, match="plan_values: got shape"):
        expected_regret_reduction(np.zeros((2, 1, 2)), np.full(2, 0.5), np.zeros((3, 1, 2)))
    with pytest.raises(ValueError, match="log_probabilities: got shape"):
        expected_regret_reduction(np.zeros((2, 2)), np.full(2, 0.5), np.zeros((2, 1, 2)))
    with pytest.raises(ValueError, match="min_weight"):
        ExpectedRegretReduction(np.eye(3), min_weight=1.0)
