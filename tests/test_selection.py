"""Query selection over any feedback kind: scorers against loop references, edge cases, costs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rrc
from rrc import Belief, FeasibleSet, Feedback
from rrc.selection import (
    HardVolumeRemoval,
    InformationGain,
    QueryBatch,
    RandomScorer,
    SoftVolumeRemoval,
    best_query,
)


def loop_probabilities(values_row: np.ndarray, beta: float) -> np.ndarray:
    """Eq. 1 for one reward and one choice set, written plainly (shifted by the maximum)."""
    scaled = beta * values_row
    weights = np.exp(scaled - scaled.max())
    return weights / weights.sum()


def loop_information_gain(values, choices, weights, beta):
    gains = []
    for query in choices:
        rows = [loop_probabilities(values[r, query], beta) for r in range(len(values))]
        marginal = sum(w * p for w, p in zip(weights, rows, strict=True))
        gain = 0.0
        for w, p in zip(weights, rows, strict=True):
            positive = p > 0
            gain += w * np.sum(p[positive] * np.log(p[positive] / marginal[positive]))
        gains.append(gain)
    return np.array(gains)


def loop_soft_volume(values, choices, weights, beta):
    out = []
    for query in choices:
        marginal = sum(w * loop_probabilities(values[r, query], beta)
                       for r, w in enumerate(weights))
        out.append(1.0 - np.sum(marginal**2))
    return np.array(out)


def brute_force_remaining(values, choices, worst):
    """Remaining feasible count after each answer, exact comparisons (no ties in the data)."""
    out = []
    for query in choices:
        sub = values[:, query]
        best = sub.max(axis=1, keepdims=True)
        kept = [(sub[:, c] >= best[:, 0]).sum() for c in range(len(query))]
        answers = [int(np.argmax(row)) for row in sub]
        out.append(max(kept) if worst else np.mean([kept[a] for a in answers]))
    return np.array(out, dtype=float)


def random_problem(seed, n_rewards=40, n_groundings=9, features=4):
    rng = np.random.default_rng(seed)
    rewards = rrc.sphere_samples(n_rewards, features, rng)
    groundings = rng.normal(size=(n_groundings, features))
    weights = rng.dirichlet(np.ones(n_rewards))
    return rng, rewards, groundings, weights


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([0.5, 2.0, 7.0]), st.integers(2, 4))
def test_information_gain_and_soft_volume_match_loops(seed, beta, size):
    rng, rewards, groundings, weights = random_problem(seed)
    belief = Belief.from_log_weights(np.log(weights))
    batch = QueryBatch.comparisons(groundings, size=size, beta=beta)
    values = rewards @ groundings.T
    gains = InformationGain()(batch, values, weights)
    np.testing.assert_allclose(gains, loop_information_gain(values, batch.choices, weights, beta),
                               rtol=0, atol=1e-12)
    volumes = SoftVolumeRemoval()(batch, values, weights)
    np.testing.assert_allclose(volumes, loop_soft_volume(values, batch.choices, weights, beta),
                               rtol=0, atol=1e-12)
    choice = best_query([batch], belief, rewards, InformationGain())
    assert choice.score == pytest.approx(gains.max(), abs=1e-15)


def test_pair_kernel_and_general_path_agree():
    _, rewards, groundings, weights = random_problem(3)
    values = rewards @ groundings.T
    pairs = QueryBatch.comparisons(groundings, beta=3.0)
    general = QueryBatch("comparison", pairs.choices, groundings=groundings, beta=3.0)
    for scorer in (InformationGain(), HardVolumeRemoval()):
        np.testing.assert_allclose(scorer(pairs, values, weights),
                                   scorer(general, values, weights), rtol=0, atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(2, 5), st.booleans())
def test_hard_volume_removal_equals_brute_force(seed, size, worst):
    _, rewards, groundings, _ = random_problem(seed, n_rewards=60)
    rng = np.random.default_rng(seed + 1)
    mask = rng.random(len(rewards)) < 0.6
    mask[0] = True
    values = rewards @ groundings.T
    kind = "comparison" if size == 2 else "correction"
    batch = QueryBatch.comparisons(groundings, size=size) if size == 2 else QueryBatch(
        kind, np.array([rng.choice(len(groundings), size, replace=False) for _ in range(12)]),
        groundings=groundings)
    scorer = HardVolumeRemoval(worst_case_kinds=(kind,) if worst else ())
    scores = scorer(batch, values[mask], None)
    np.testing.assert_array_equal(-scores, brute_force_remaining(values[mask], batch.choices,
                                                                 worst))


@pytest.mark.parametrize("beta", [1.0, 1e2, 1e4])
@pytest.mark.parametrize("gap", [1.0, 1e3, 1e6])
def test_scores_stay_finite_for_large_beta_and_value_gaps(beta, gap):
    _, rewards, groundings, weights = random_problem(5)
    groundings = groundings * gap
    values = rewards @ groundings.T
    for size in (2, 3):
        batch = QueryBatch.comparisons(groundings, size=size, beta=beta)
        for scorer in (InformationGain(), SoftVolumeRemoval()):
            scores = scorer(batch, values, weights)
            assert np.isfinite(scores).all() and (scores >= -1e-12).all()
            assert (scores <= np.log(size) + 1e-9).all()
    demonstration = QueryBatch.demonstration(groundings, beta=beta)
    assert np.isfinite(InformationGain()(demonstration, values, weights)).all()


def test_one_choice_and_identical_choices_are_never_chosen():
    rewards = rrc.fibonacci_sphere(50)
    lonely = Feedback("demonstration", np.ones((1, 3)), beta=2.0)
    twins = Feedback("comparison", np.ones((2, 3)), beta=2.0)
    real = Feedback("comparison", np.eye(3)[:2], beta=2.0)
    for scorer in (InformationGain(), SoftVolumeRemoval(), HardVolumeRemoval(),
                   RandomScorer(np.random.default_rng(0))):
        belief = FeasibleSet.full(50) if isinstance(scorer, HardVolumeRemoval) else Belief.uniform(
            50)
        choice = best_query([lonely, twins, real], belief, rewards, scorer)
        assert choice.kind == "comparison"
        np.testing.assert_array_equal(choice.feedback.choice_features, real.choice_features)
        with pytest.raises(ValueError, match="no informative candidate"):
            best_query([lonely, twins], belief, rewards, scorer)


def test_every_kind_of_table_1_can_be_a_candidate():
    rng = np.random.default_rng(2)
    rewards = rrc.sphere_samples(300, 3, rng)
    candidates = [Feedback(kind, rng.normal(size=(3, 3)), beta=4.0)
                  for kind in rrc.KINDS if kind != "custom"]
    scores = {}
    for candidate in candidates:
        scores[candidate.kind] = best_query([candidate], Belief.uniform(300), rewards,
                                            InformationGain()).score
    choice = best_query(candidates, Belief.uniform(300), rewards, InformationGain())
    assert choice.kind == max(scores, key=scores.get)
    assert choice.score == pytest.approx(max(scores.values()))


def test_costs_subtract_or_divide():
    rewards = rrc.fibonacci_sphere(200)
    trajectories = np.eye(3)
    candidates = [QueryBatch.comparisons(trajectories, beta=5.0),
                  QueryBatch.demonstration(trajectories, beta=5.0)]
    belief = Belief.uniform(200)
    free = best_query(candidates, belief, rewards, InformationGain())
    assert free.kind == "demonstration" and free.objective == free.score
    costly = best_query(candidates, belief, rewards, InformationGain(),
                        costs={"demonstration": 1.0})
    assert costly.kind == "comparison"
    per_cost = best_query(candidates, belief, rewards, InformationGain(),
                          costs={"demonstration": 100.0, "comparison": 1.0}, cost_mode="per_cost")
    assert per_cost.kind == "comparison" and per_cost.objective == per_cost.score
    with pytest.raises(ValueError, match="non-negative scores"):
        best_query(candidates, FeasibleSet.full(200), rewards, HardVolumeRemoval(),
                   costs={"demonstration": 1.0}, cost_mode="per_cost")
    with pytest.raises(ValueError, match="cost_mode"):
        best_query(candidates, belief, rewards, InformationGain(), cost_mode="ratio")


def test_random_scorer_is_seeded_and_picks_informative_queries():
    rewards = rrc.fibonacci_sphere(100)
    batch = QueryBatch.comparisons(np.random.default_rng(0).normal(size=(8, 3)))
    picks = [best_query([batch], Belief.uniform(100), rewards,
                        RandomScorer(np.random.default_rng(seed))).shown for seed in range(20)]
    assert len(set(picks)) > 3  # spread over the pairs
    again = best_query([batch], Belief.uniform(100), rewards,
                       RandomScorer(np.random.default_rng(0))).shown
    assert again == picks[0]


def test_a_batch_rejects_choices_outside_its_groundings():
    with pytest.raises(ValueError, match="choices must be"):
        QueryBatch("comparison", np.array([[0, 5]]), groundings=np.eye(3))
    with pytest.raises(ValueError, match="exactly one of"):
        QueryBatch("comparison", np.array([[0, 1]]))
    with pytest.raises(ValueError, match="unknown feedback kind"):
        QueryBatch("nod", np.array([[0, 1]]), groundings=np.eye(3))


def test_fig4_methods_pick_what_the_old_rules_pick():
    """'both' is a list of kinds: a tie goes to the comparison, the smaller volume wins."""
    rewards = rrc.fibonacci_sphere(300)
    rng = np.random.default_rng(4)
    values_sets = [rewards @ rng.uniform(0, 4, (25, 3)).T for _ in range(3)]
    mask = np.ones(300, dtype=bool)
    demo = rrc.select_query("demonstrations", values_sets, mask, 10)
    comp = rrc.select_query("comparisons", values_sets, mask, 10)
    both = rrc.select_query("both", values_sets, mask, 10)
    expected = demo if demo.score < comp.score else comp
    assert (both.kind, both.query_set, both.shown) == (expected.kind, expected.query_set,
                                                       expected.shown)
