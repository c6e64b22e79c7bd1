"""Candidate generators (rrc.selection.generators) and the pair kernel the benchmark times.

- FixedCandidates gives the candidates of today's `candidate_queries`, so the selection is the
  same query with the same score, step after step.
- SampledCandidates draws from the call's rng only: the same seed gives the same candidates,
  the global NumPy state is neither read nor moved.
- OptimizedCandidates (the cross-entropy method) finds a query scoring at least the best of
  as many random queries, on problems whose optimum is known: for a reward uniform on the
  circle every direction is alike, so the best comparison is the pair farthest apart.
- comparison_gains' factored form (one logarithm per entry, the pairs over threads) equals
  the general path on every pair, whatever the thread count.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

import rrc
from rrc.choice import log_choice_probabilities
from rrc.selection import (
    CandidateGenerator,
    FixedCandidates,
    OptimizedCandidates,
    QueryBatch,
    SampledCandidates,
    best_query,
    candidate_queries,
)
from rrc.selection.kernels import (
    FACTORED_ENTRIES,
    FACTORED_RANGE,
    comparison_gains,
    information_gain,
    pair_gains,
)


def _same(first, second) -> bool:
    return first.score == second.score and np.array_equal(
        first.query.choice_features, second.query.choice_features) and (
        first.query.kind == second.query.kind)


def _beliefs():
    rewards = rrc.fibonacci_sphere(150)
    return [(rrc.GridBelief.uniform(rewards), rrc.InformationGain()),
            (rrc.FeasibleSet.full(rewards), rrc.HardVolumeRemoval()),
            (rrc.ParticleBelief.uniform(200, 3, np.random.default_rng(3)),
             rrc.SoftVolumeRemoval())]


@pytest.mark.parametrize("case", range(3))
def test_fixed_candidates_select_what_candidate_queries_select_at_every_step(case):
    belief, scorer = _beliefs()[case]
    sets = [np.random.default_rng(seed).normal(size=(12, 3)) for seed in (0, 1)]
    kinds = ["comparison", "demonstration"]
    generator = FixedCandidates(sets, kinds, beta=4.0, max_candidates=6)
    assert isinstance(generator, CandidateGenerator)
    human = rrc.RationalHuman(np.array([0.6, 0.0, 0.8]))
    rng = np.random.default_rng(0)
    for _ in range(3):
        mine = best_query(generator(belief, rng), belief, scorer)
        today = best_query(candidate_queries(sets, kinds, belief, beta=4.0, max_candidates=6),
                           belief, scorer)
        assert _same(mine, today)
        belief = belief.update(human(mine.query))


def test_fixed_candidates_of_a_list_return_it_unchanged_and_check_the_rng():
    batch = QueryBatch.comparisons(np.eye(3), beta=2.0)
    query = rrc.Feedback("off", np.eye(3)[:2])
    generator = FixedCandidates.of([batch, query])
    assert generator(None, np.random.default_rng(0)) == [batch, query]
    with pytest.raises(TypeError, match="^rng: got int"):
        generator(None, 0)


def _uniform_square(rng, n):
    return rng.uniform(-1.0, 1.0, size=(n, 3))


def test_sampled_candidates_draw_from_the_calls_rng_only():
    belief = rrc.GridBelief.uniform(rrc.fibonacci_sphere(100))
    seen = []

    def sampler(rng, n):
        seen.append(rng)
        return _uniform_square(rng, n)

    generator = SampledCandidates(sampler, 30, ["comparison", "demonstration"], beta=5.0)
    # The legacy global stream, on purpose: the generator must neither read nor move it.
    np.random.seed(123)  # noqa: NPY002
    global_state = np.random.get_state()[1].copy()  # noqa: NPY002
    first = generator(belief, rng := np.random.default_rng(7))
    again = generator(belief, np.random.default_rng(7))
    other = generator(belief, np.random.default_rng(8))
    assert seen[0] is rng
    assert np.array_equal(np.random.get_state()[1], global_state)  # noqa: NPY002
    assert [(batch.kind, len(batch)) for batch in first] == [("comparison", 435),
                                                             ("demonstration", 1)]
    assert all(np.array_equal(a.groundings, b.groundings) and np.array_equal(a.choices, b.choices)
               for a, b in zip(first, again, strict=True))
    assert not np.array_equal(first[0].groundings, other[0].groundings)
    # a fresh sample at every call of the same rng
    assert not np.array_equal(generator(belief, rng)[0].groundings, first[0].groundings)


def test_sampled_candidates_select_like_the_same_sample_given_as_a_fixed_set():
    belief = rrc.GridBelief.uniform(rrc.fibonacci_sphere(100))
    generator = SampledCandidates(_uniform_square, 25, ["comparison"], beta=5.0,
                                  max_candidates=10)
    sample = _uniform_square(np.random.default_rng(2), 25)
    fixed = FixedCandidates([sample], ["comparison"], beta=5.0, max_candidates=10)
    assert _same(best_query(generator(belief, np.random.default_rng(2)), belief,
                            rrc.InformationGain()),
                 best_query(fixed(belief, np.random.default_rng(0)), belief,
                            rrc.InformationGain()))


@dataclass
class _Sampled:
    """A sampled query set that grounds one more kind: a binary label of its first row."""

    features: np.ndarray

    def queries(self, kind, belief, beta):
        assert kind == "reward_punishment"
        return [rrc.Feedback(kind, np.stack([self.features[0], np.zeros(3)]), beta=beta)]


def test_sampled_query_sets_ground_their_kinds_and_bad_samples_are_named():
    belief = rrc.GridBelief.uniform(rrc.fibonacci_sphere(50))
    generator = SampledCandidates(lambda rng, n: _Sampled(_uniform_square(rng, n)), 4,
                                  ["comparison", "reward_punishment"], beta=1.0)
    kinds = [candidate.kind for candidate in generator(belief, np.random.default_rng(0))]
    assert kinds == ["comparison", "reward_punishment"]
    wrong = SampledCandidates(lambda rng, n: rng.normal(size=(n + 1, 3)), 4, beta=1.0)
    with pytest.raises(ValueError, match=r"^sampler: returned ndarray of shape \(5, 3\)"):
        wrong(belief, np.random.default_rng(0))
    with pytest.raises(ValueError, match="^n: got 1"):
        SampledCandidates(_uniform_square, 1, beta=1.0)


def _gain_of(features_pair, belief, beta):
    query = rrc.Feedback("comparison", features_pair, beta=beta)
    return float(information_gain(query.log_probabilities(belief.rewards), belief.probabilities))


def _random_best(generator, belief, rng, draw):
    """The best score of as many random queries as the generator evaluates."""
    evaluations = generator.population * generator.iterations
    batch = generator._batch(draw(rng, evaluations), belief.rewards.shape[1])
    kept, weights = generator.scorer.support(belief)
    return float(np.max(generator.scorer(batch, batch.values(belief.rewards[kept]), weights)))


def test_optimized_comparisons_in_a_box_reach_the_diagonal_and_beat_random_search():
    belief = rrc.GridBelief.uniform(rrc.circle(90))
    scorer = rrc.InformationGain()
    generator = OptimizedCandidates(lambda theta: theta, scorer, 2, low=-1.0, high=1.0,
                                    beta=2.0, population=32, iterations=15)
    (batch,) = generator(belief, np.random.default_rng(0))
    query, score = best_query([batch], belief, scorer)
    optimum = max(_gain_of(np.array([[-1.0, -1.0], [1.0, 1.0]]), belief, 2.0),
                  _gain_of(np.array([[-1.0, 1.0], [1.0, -1.0]]), belief, 2.0))
    assert score <= optimum + 1e-12
    assert score == pytest.approx(optimum, abs=1e-3)
    for seed in range(3):
        random = _random_best(generator, belief, np.random.default_rng(seed),
                              lambda rng, n: rng.uniform(-1, 1, (n, 2, 2)))
        assert score >= random
    again, _ = best_query(generator(belief, np.random.default_rng(0)), belief, scorer)
    assert np.array_equal(again.choice_features, query.choice_features)


def test_optimized_queries_over_a_gaussian_find_antipodal_choices_of_three():
    """theta an angle, features on the circle: the best 3-choice query spreads its angles."""
    belief = rrc.GridBelief.uniform(rrc.circle(72))
    scorer = rrc.InformationGain()

    def on_circle(theta):
        return np.concatenate([np.cos(theta), np.sin(theta)], axis=-1)

    generator = OptimizedCandidates(on_circle, scorer, 1, mean=0.0, scale=2.0, size=3,
                                    beta=4.0, population=48, iterations=20, keep=3)
    (batch,) = generator(belief, np.random.default_rng(1))
    assert len(batch) == 3 and batch.choices.shape == (3, 3)
    _, score = best_query([batch], belief, scorer)
    equilateral = np.array([0.0, 2 * np.pi / 3, 4 * np.pi / 3])[:, None]
    optimum = float(scorer(QueryBatch.comparisons(on_circle(equilateral), size=3, beta=4.0),
                           belief.rewards @ on_circle(equilateral).T, belief.probabilities)[0])
    assert score == pytest.approx(optimum, abs=2e-3)
    random = _random_best(generator, belief, np.random.default_rng(5),
                          lambda rng, n: rng.normal(0.0, 2.0, (n, 3, 1)))
    assert score >= random


def test_optimized_candidates_name_their_bad_arguments():
    scorer = rrc.InformationGain()
    with pytest.raises(ValueError, match="^low, high: got only one"):
        OptimizedCandidates(lambda t: t, scorer, 2, low=0.0)
    with pytest.raises(ValueError, match="^mean, scale: got them with a box"):
        OptimizedCandidates(lambda t: t, scorer, 2, low=0.0, high=1.0, mean=0.5)
    with pytest.raises(ValueError, match="^elites: got 9"):
        OptimizedCandidates(lambda t: t, scorer, 2, population=8, elites=9)
    generator = OptimizedCandidates(lambda t: t[..., :1], scorer, 2, low=0.0, high=1.0)
    with pytest.raises(ValueError, match=r"^features: returned shape \(64, 2, 1\)"):
        generator(rrc.GridBelief.uniform(rrc.circle(8)), np.random.default_rng(0))


def _pair_reference(values, weights, beta, candidates):
    first, second = np.triu_indices(len(candidates), k=1)
    pairs = np.stack([candidates[first], candidates[second]], axis=1)
    return information_gain(log_choice_probabilities(values[:, pairs], beta), weights)


@pytest.mark.parametrize("beta", [0.0, 20.0, -3.0, 250.0])
def test_factored_comparison_gains_equal_the_general_path_over_any_thread_count(beta):
    rng = np.random.default_rng(int(abs(beta)))
    features = rng.normal(size=(130, 6))
    rewards = rrc.sphere_samples(700, 6, rng)
    values = rewards @ features.T
    weights = rng.dirichlet(np.full(700, 0.5))
    candidates = np.sort(rng.permutation(130)[:120])
    one, pairs = comparison_gains(values, weights, beta, candidates, threads=1)
    assert len(pairs) == 120 * 119 // 2
    for threads in (2, 3):
        assert np.array_equal(comparison_gains(values, weights, beta, candidates,
                                               threads=threads)[0], one)
    np.testing.assert_allclose(one, _pair_reference(values, weights, beta, candidates),
                               rtol=0, atol=1e-12)


def test_the_factored_form_serves_large_narrow_problems_and_the_sigmoid_form_the_rest(
        monkeypatch):
    factored_calls = []
    factored = pair_gains._factored_pair_sums
    monkeypatch.setattr(pair_gains, "_factored_pair_sums",
                        lambda *args: factored_calls.append(1) or factored(*args))
    rng = np.random.default_rng(0)
    n_candidates = 64
    n_pairs = n_candidates * (n_candidates - 1) // 2
    n_rewards = -(-FACTORED_ENTRIES // n_pairs)  # just enough entries to factor
    values = rng.normal(size=(n_rewards, n_candidates))
    weights = rng.dirichlet(np.ones(n_rewards))
    candidates = np.arange(n_candidates)
    wide = 2 * FACTORED_RANGE / np.ptp(values, axis=1).max()
    for beta, factors in ((wide, False), (1.0, True)):
        factored_calls.clear()
        gains, _ = comparison_gains(values, weights, beta, candidates, threads=2)
        assert bool(factored_calls) is factors, beta
        np.testing.assert_allclose(gains, _pair_reference(values, weights, beta, candidates),
                                   rtol=0, atol=1e-12)
    factored_calls.clear()  # fewer entries than FACTORED_ENTRIES: the sigmoid form
    comparison_gains(values[:100], weights[:100] / weights[:100].sum(), 1.0, candidates)
    assert not factored_calls
    with pytest.raises(ValueError, match="^threads: got 0"):
        comparison_gains(values[:100], weights[:100], 1.0, np.arange(12), threads=0)
