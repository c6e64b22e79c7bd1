"""k queries at once (rrc.selection.best_batch) against a loop over answer combinations.

The reference of a batch's information is the mutual information of the reward and all the
answers, summed over every (reward, answer combination) in plain Python:
``sum_r sum_a b(r) P(a | r) log(P(a | r) / P(a))`` with ``P(a | r)`` the product of the
queries' answer probabilities (independent given the reward).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import rrc
from rrc.answers import Ranking
from rrc.selection import (
    QueryBatch,
    batch_information_gain,
    best_queries,
    best_query,
    query_similarity,
)


def looped_joint_information(queries, belief) -> float:
    rewards, weights = belief.rewards, belief.probabilities
    answers = [np.exp(query.log_probabilities(rewards)).tolist() for query in queries]
    total = 0.0
    for combination in itertools.product(*[range(len(table[0])) for table in answers]):
        likelihood = [math.prod(table[r][a] for table, a in zip(answers, combination,
                                                                strict=True))
                      for r in range(len(rewards))]
        marginal = sum(w * p for w, p in zip(weights, likelihood, strict=True))
        total += sum(w * p * math.log(p / marginal)
                     for w, p in zip(weights, likelihood, strict=True) if p > 0)
    return total


def _comparison(first, second, beta=3.0):
    return rrc.Feedback("comparison", np.array([first, second], dtype=float), beta=beta)


def _redundant_candidates():
    """The most informative comparison three times, then two weaker ones along other axes."""
    strong = _comparison([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0])
    return [strong, strong, strong, _comparison([0.0, 0.8, 0.0], [0.0, -0.8, 0.0]),
            _comparison([0.0, 0.0, 0.7], [0.0, 0.0, -0.7])]


def test_batch_information_gain_equals_the_loop_over_answer_combinations():
    rng = np.random.default_rng(0)
    belief = rrc.GridBelief.from_log_weights(rng.normal(size=60), rrc.sphere_samples(60, 3, rng))
    queries = [rrc.Feedback("comparison", rng.normal(size=(2, 3)), beta=2.0),
               rrc.Feedback("demonstration", rng.normal(size=(3, 3)), beta=1.5),
               rrc.Feedback("ranking", rng.normal(size=(3, 3)), beta=4.0, model=Ranking())]
    for count in (1, 2, 3):
        assert batch_information_gain(queries[:count], belief) == pytest.approx(
            looped_joint_information(queries[:count], belief), abs=1e-12)
    one = float(rrc.information_gain(queries[0].log_probabilities(belief.rewards),
                                     belief.probabilities))
    assert batch_information_gain(queries[:1], belief) == pytest.approx(one, abs=1e-12)


@pytest.mark.parametrize("case", ["soft", "hard", "particles", "costs"])
def test_a_batch_of_one_is_best_query(case):
    rng = np.random.default_rng(1)
    trajectories = rng.normal(size=(9, 3))
    candidates = [QueryBatch.comparisons(trajectories, beta=3.0),
                  QueryBatch.demonstration(trajectories, beta=3.0),
                  rrc.Feedback("off", trajectories[:2], beta=3.0)]
    belief, scorer, costs = {
        "soft": (rrc.GridBelief.uniform(rrc.fibonacci_sphere(100)), rrc.InformationGain(), None),
        "hard": (rrc.FeasibleSet.full(rrc.fibonacci_sphere(100)), rrc.HardVolumeRemoval(),
                 None),
        "particles": (rrc.ParticleBelief.uniform(150, 3, rng), rrc.SoftVolumeRemoval(), None),
        "costs": (rrc.GridBelief.uniform(rrc.fibonacci_sphere(100)), rrc.InformationGain(),
                  {"demonstration": 0.5}),
    }[case]
    candidates = candidates[:2] if case == "hard" else candidates
    (chosen,) = best_queries(candidates, belief, scorer, 1, costs=costs)
    best = best_query(candidates, belief, scorer, costs=costs)
    assert chosen.score == best.score and chosen.query.kind == best.query.kind
    assert np.array_equal(chosen.query.choice_features, best.query.choice_features)
    for method in ("greedy", "dpp"):  # the general paths agree on the first query too
        (first, *_) = best_queries(candidates, belief, scorer, 2, method=method, costs=costs)
        assert np.array_equal(first.query.choice_features, best.query.choice_features)


def test_greedy_conditional_gain_beats_the_top_k_of_redundant_queries():
    belief = rrc.GridBelief.uniform(rrc.fibonacci_sphere(200))
    candidates = _redundant_candidates()
    scorer = rrc.InformationGain()
    marginal = [best_query([query], belief, scorer).score for query in candidates]
    top_k = [candidates[i] for i in np.argsort(marginal, kind="stable")[::-1][:3]]
    assert all(query is candidates[0] for query in top_k)  # the duplicates lead
    greedy = best_queries(candidates, belief, scorer, 3)
    chosen = [query for query, _ in greedy]
    greedy_gain = looped_joint_information(chosen, belief)
    top_gain = looped_joint_information(top_k, belief)
    assert greedy_gain > top_gain + 0.1
    # the chain rule: the conditional scores add up to the joint gain
    assert sum(score for _, score in greedy) == pytest.approx(greedy_gain, abs=1e-10)
    # greedily, every query is the best given the earlier answers: no other 3 of the first
    # query's kind do better here than the greedy batch
    for batch in itertools.combinations(candidates, 3):
        assert greedy_gain >= looped_joint_information(list(batch), belief) - 1e-12


def test_a_repeated_query_gains_what_its_second_answer_adds():
    belief = rrc.GridBelief.uniform(rrc.circle(40))
    query = _comparison([1.0, 0.0], [-1.0, 0.0], beta=1.0)
    (_, first), (_, second) = best_queries([query, query], belief, rrc.InformationGain(), 2)
    assert 0 < second < first
    assert first + second == pytest.approx(looped_joint_information([query, query], belief),
                                           abs=1e-12)


def test_conditioning_on_a_feasible_set_counts_the_rewards_both_answers_keep():
    rewards = rrc.circle(16)[1::2]  # 8 rewards, none on an axis: no ties
    belief = rrc.FeasibleSet.full(rewards)
    along_x = _comparison([1.0, 0.0], [-1.0, 0.0], beta=np.inf)
    along_y = _comparison([0.0, 1.0], [0.0, -1.0], beta=np.inf)
    (_, first), (second_query, second) = best_queries([along_x, along_x, along_y], belief,
                                                      rrc.HardVolumeRemoval(), 2)
    assert np.array_equal(second_query.choice_features, along_y.choice_features)
    # either answer along x keeps 4 of the 8 rewards; then along y either answer keeps 2
    assert first == -4.0 and second == -2.0


def test_query_similarity_is_invariant_bounded_and_a_positive_semidefinite_kernel():
    rng = np.random.default_rng(3)
    queries = [rng.normal(size=(size, 4)) for size in (2, 2, 3, 4, 3)]
    gram = np.array([[query_similarity(a, b) for b in queries] for a in queries])
    assert np.allclose(np.diag(gram), 1.0) and np.allclose(gram, gram.T)
    assert (gram >= -1e-12).all() and (gram <= 1 + 1e-12).all()
    assert np.linalg.eigvalsh(gram).min() > -1e-10
    moved = queries[2][::-1] * 2.0 + rng.normal(size=4)  # reordered, scaled, translated
    assert query_similarity(queries[2], moved) == pytest.approx(1.0)
    x, y = np.array([[0.0, 0, 0, 0], [1, 0, 0, 0]]), np.array([[0.0, 0, 0, 0], [0, 1, 0, 0]])
    assert query_similarity(x, y) == 0.0


def test_the_diversity_term_and_the_dpp_pass_over_near_duplicates():
    belief = rrc.GridBelief.uniform(rrc.fibonacci_sphere(200))
    nearly = _comparison([1.0, 0.05, 0.0], [-1.0, 0.0, 0.0])  # the best, by a little
    strong = _comparison([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0])  # almost the same question
    weak = _comparison([0.0, 0.3, 0.0], [0.0, -0.3, 0.0])
    candidates = [strong, nearly, weak]
    scorer = rrc.InformationGain()
    plain = best_queries(candidates, belief, scorer, 2)
    # noisy answers (beta = 3): asking almost the same again still gains more than the weak one
    assert [query for query, _ in plain] == [nearly, strong]
    diverse = best_queries(candidates, belief, scorer, 2, diversity=1.0)
    dpp = best_queries(candidates, belief, scorer, 2, method="dpp")
    for batch in (diverse, dpp):
        assert [query for query, _ in batch] == [nearly, weak]
        assert batch[1].score == pytest.approx(
            looped_joint_information([nearly, weak], belief) - plain[0].score, abs=1e-10)


def test_pruned_answer_combinations_keep_the_most_probable_ones():
    belief = rrc.GridBelief.uniform(rrc.fibonacci_sphere(100))
    rng = np.random.default_rng(4)
    candidates = [QueryBatch.comparisons(rng.normal(size=(8, 3)), beta=2.0)]
    exact = best_queries(candidates, belief, rrc.InformationGain(), 4)
    pruned = best_queries(candidates, belief, rrc.InformationGain(), 4, max_combinations=4)
    assert [q.shown for q, _ in pruned[:3]] == [q.shown for q, _ in exact[:3]]  # 2 x 2: exact
    assert len(pruned) == 4


def test_bad_arguments_are_named():
    belief = rrc.GridBelief.uniform(rrc.circle(8))
    candidates = [_comparison([1.0, 0.0], [0.0, 1.0])]
    scorer = rrc.InformationGain()
    with pytest.raises(ValueError, match="^k: got 0"):
        best_queries(candidates, belief, scorer, 0)
    with pytest.raises(ValueError, match="^method: got 'beam'"):
        best_queries(candidates, belief, scorer, 2, method="beam")
    with pytest.raises(ValueError, match="^diversity: got -1"):
        best_queries(candidates, belief, scorer, 2, diversity=-1)
    with pytest.raises(ValueError, match="^pool: got 1"):
        best_queries(candidates, belief, scorer, 2, method="dpp", pool=1)
    with pytest.raises(TypeError, match="^scorer: got the class"):
        best_queries(candidates, belief, rrc.InformationGain, 2)
    assert len(best_queries(candidates, belief, scorer, 3)) == 1  # fewer when fewer exist
