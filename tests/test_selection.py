"""Query selection over any feedback kind: scorers against loop references, edge cases, costs,
the random baseline's draws, and misuse as a clear error."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.stats
from hypothesis import given, settings
from hypothesis import strategies as st

import rrc
from rrc import FeasibleSet, Feedback, GridBelief, ParticleBelief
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
    belief = GridBelief.from_log_weights(np.log(weights), rewards)
    batch = QueryBatch.comparisons(groundings, size=size, beta=beta)
    values = rewards @ groundings.T
    gains = InformationGain()(batch, values, weights)
    np.testing.assert_allclose(gains, loop_information_gain(values, batch.choices, weights, beta),
                               rtol=0, atol=1e-12)
    volumes = SoftVolumeRemoval()(batch, values, weights)
    np.testing.assert_allclose(volumes, loop_soft_volume(values, batch.choices, weights, beta),
                               rtol=0, atol=1e-12)
    query, score = best_query([batch], belief, InformationGain())
    assert score == pytest.approx(gains.max(), abs=1e-15)
    assert query.shown == tuple(batch.choices[np.argmax(gains)])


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
        belief = (FeasibleSet.full(rewards) if isinstance(scorer, HardVolumeRemoval)
                  else GridBelief.uniform(rewards))
        query, _ = best_query([lonely, twins, real], belief, scorer)
        assert query is real  # a candidate given as a Feedback comes back as itself
        with pytest.raises(ValueError, match="none is informative"):
            best_query([lonely, twins], belief, scorer)


def test_every_kind_of_table_1_can_be_a_candidate():
    rng = np.random.default_rng(2)
    rewards = rrc.sphere_samples(300, 3, rng)
    belief = GridBelief.uniform(rewards)
    # Improvements are scored by HardVolumeRemoval only: their answer's choice set
    # {xi_improved, xi_R} exists only once answered.
    candidates = [Feedback(kind, rng.normal(size=(3, 3)), beta=4.0)
                  for kind in rrc.KINDS[:10] if kind != "improvement"]  # Table 1's
    scores = {}
    for candidate in candidates:
        scores[candidate.kind] = best_query([candidate], belief, InformationGain()).score
    query, score = best_query(candidates, belief, InformationGain())
    assert query.kind == max(scores, key=scores.get)
    assert score == pytest.approx(max(scores.values()))
    improvement = Feedback("improvement", rng.normal(size=(3, 3)), beta=4.0)
    for scorer in (InformationGain(), SoftVolumeRemoval()):
        with pytest.raises(ValueError, match="improvement"):
            best_query(candidates + [improvement], belief, scorer)
    hard = best_query([improvement], FeasibleSet.full(rewards), HardVolumeRemoval())
    assert hard.query is improvement and -300 <= hard.score < 0


def test_costs_subtract_or_divide():
    rewards = rrc.fibonacci_sphere(200)
    trajectories = np.eye(3)
    comparisons = QueryBatch.comparisons(trajectories, beta=5.0)
    demonstration = QueryBatch.demonstration(trajectories, beta=5.0)
    candidates = [comparisons, demonstration]
    belief = GridBelief.uniform(rewards)
    best_comparison = best_query([comparisons], belief, InformationGain())
    best_demonstration = best_query([demonstration], belief, InformationGain())
    free = best_query(candidates, belief, InformationGain())
    assert free.query.kind == "demonstration" and free.score == best_demonstration.score
    # The cost decides; the score reported is the scorer's, before the cost.
    costly = best_query(candidates, belief, InformationGain(), costs={"demonstration": 1.0})
    assert costly.query.kind == "comparison" and costly.score == best_comparison.score
    assert best_demonstration.score - 1.0 < best_comparison.score < best_demonstration.score
    per_cost = best_query(candidates, belief, InformationGain(),
                          costs={"demonstration": 100.0, "comparison": 2.0},
                          cost_mode="per_cost")
    assert per_cost.query.kind == "comparison" and per_cost.score == best_comparison.score
    with pytest.raises(ValueError, match="non-negative scores"):
        best_query(candidates, FeasibleSet.full(rewards), HardVolumeRemoval(),
                   costs={"demonstration": 1.0}, cost_mode="per_cost")
    with pytest.raises(ValueError, match="cost_mode"):
        best_query(candidates, belief, InformationGain(), cost_mode="ratio")


def test_random_scorer_is_seeded_and_picks_informative_queries():
    rewards = rrc.fibonacci_sphere(100)
    batch = QueryBatch.comparisons(np.random.default_rng(0).normal(size=(8, 3)))
    picks = [best_query([batch], GridBelief.uniform(rewards),
                        RandomScorer(np.random.default_rng(seed))).query.shown
             for seed in range(20)]
    assert len(set(picks)) > 3  # spread over the pairs
    again = best_query([batch], GridBelief.uniform(rewards),
                       RandomScorer(np.random.default_rng(0))).query.shown
    assert again == picks[0]


def test_a_batch_rejects_choices_outside_its_groundings():
    with pytest.raises(ValueError, match="choices: got shape"):
        QueryBatch("comparison", np.array([[0, 5]]), groundings=np.eye(3))
    with pytest.raises(ValueError, match="groundings: got shape"):
        QueryBatch("comparison", np.array([[0, 1]]), groundings=np.ones(3))
    with pytest.raises(ValueError, match="unknown feedback kind"):
        QueryBatch("nod", np.array([[0, 1]]), groundings=np.eye(3))
    with pytest.raises(ValueError, match="robots"):
        QueryBatch.improvements(np.eye(3), robots=[3])


# --- misuse is a clear error ------------------------------------------------------------------

REWARDS = rrc.fibonacci_sphere(100)
TRAJECTORIES = np.random.default_rng(11).normal(size=(6, 3))


def one_line(error) -> str:
    message = str(error.value)
    assert "\n" not in message
    return message


@pytest.mark.parametrize("belief", [
    GridBelief.uniform(REWARDS),
    FeasibleSet.full(REWARDS).as_belief(),
    ParticleBelief.uniform(100, 3, np.random.default_rng(0)),
], ids=["belief", "feasible_as_belief", "particles"])
def test_hard_volume_removal_needs_a_feasible_set(belief):
    batch = QueryBatch.comparisons(TRAJECTORIES)
    with pytest.raises(ValueError, match=r"^belief:") as error:
        best_query([batch], belief, HardVolumeRemoval())
    assert type(belief).__name__ in one_line(error)
    assert "FeasibleSet" in one_line(error)
    query, score = best_query([batch], FeasibleSet.full(REWARDS), HardVolumeRemoval())
    assert query.kind == "comparison" and -100 <= score < 0


def random_kind_shares(per: str, draws: int, seed: int = 0):
    """The kind of each of ``draws`` random queries among every pair of 50 trajectories
    (1225 comparisons) and one off query."""
    pairs = QueryBatch.comparisons(np.random.default_rng(seed).normal(size=(50, 3)))
    assert len(pairs) == 1225
    off = Feedback("off", np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]))
    scorer = RandomScorer(np.random.default_rng(seed), per=per)
    belief = GridBelief.uniform(REWARDS)
    return [best_query([pairs, off], belief, scorer).query.kind for _ in range(draws)]


def within_sds(count: int, draws: int, probability: float, sds: float = 4.0) -> bool:
    """``count`` of ``draws`` Bernoulli(probability) trials within ``sds`` binomial sds."""
    sd = np.sqrt(draws * probability * (1.0 - probability))
    return abs(count - draws * probability) <= sds * sd


def test_random_scorer_draws_a_kind_uniformly_then_a_query():
    draws = 400
    kinds = random_kind_shares("kind", draws)
    assert within_sds(kinds.count("off"), draws, 0.5)
    # per="query": uniform over the 1226 queries, so "off" about once in 1226.
    kinds = random_kind_shares("query", 2452)
    assert within_sds(kinds.count("off"), 2452, 1 / 1226)


def test_random_scorer_per_query_is_uniform_over_every_query():
    pairs = QueryBatch.comparisons(TRAJECTORIES[:3])  # 3 comparisons
    off = Feedback("off", np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]))
    scorer = RandomScorer(np.random.default_rng(1), per="query")
    belief = GridBelief.uniform(REWARDS)
    draws = 400
    kinds = [best_query([pairs, off], belief, scorer).query.kind for _ in range(draws)]
    assert within_sds(kinds.count("off"), draws, 1 / 4)


def test_random_scorer_is_uniform_within_a_kind_across_batches():
    # Two comparison batches of 3 and 10 queries, and an off query: a kind with probability
    # 1/2, then each of the 13 comparisons with probability 1/13 whichever batch holds it.
    small = QueryBatch.comparisons(TRAJECTORIES[:3], source="small")
    large = QueryBatch.comparisons(TRAJECTORIES[1:], source="large")
    off = Feedback("off", np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]))
    scorer = RandomScorer(np.random.default_rng(2))
    belief = GridBelief.uniform(REWARDS)
    draws = 1300
    picks = [best_query([small, off, large], belief, scorer).query for _ in range(draws)]
    comparisons = [(query.source, query.shown) for query in picks if query.kind == "comparison"]
    assert within_sds(len(comparisons), draws, 0.5)
    cells = [(batch.source, query.shown) for batch in (small, large) for query in batch]
    assert len(cells) == 13
    counts = np.array([comparisons.count(cell) for cell in cells])
    assert counts.sum() == len(comparisons)  # every comparison drawn is one of the 13
    expected = len(comparisons) / 13
    chi_square = float(((counts - expected) ** 2 / expected).sum())
    assert chi_square < scipy.stats.chi2.ppf(1 - 1e-4, df=12)
    assert within_sds(int(counts[:3].sum()), len(comparisons), 3 / 13)


def test_an_answered_feedback_is_not_a_candidate():
    query = Feedback("comparison", TRAJECTORIES[:2], beta=2.0)
    with pytest.raises(ValueError, match=r"^candidates\[2\]:") as error:
        best_query([QueryBatch.comparisons(TRAJECTORIES), query, query.answered(0)],
                   GridBelief.uniform(REWARDS), InformationGain())
    assert "answered" in one_line(error)
    with pytest.raises(TypeError, match=r"^candidates\[1\]:"):
        best_query([query, TRAJECTORIES], GridBelief.uniform(REWARDS), InformationGain())


def test_a_scorer_class_is_not_a_scorer():
    candidates = [QueryBatch.comparisons(TRAJECTORIES)]
    with pytest.raises(TypeError, match=r"^scorer:.*InformationGain\(\)"):
        best_query(candidates, GridBelief.uniform(REWARDS), rrc.InformationGain)
    with pytest.raises(TypeError, match=r"^scorer:"):
        best_query(candidates, GridBelief.uniform(REWARDS), "information_gain")


def test_a_positional_beta_is_not_the_candidates():
    with pytest.raises(TypeError, match=r"^candidates:.*beta="):
        rrc.QueryBatch.comparisons(TRAJECTORIES, 5.0)
    with pytest.raises(TypeError, match=r"^candidates:"):
        rrc.best_query(5.0, GridBelief.uniform(REWARDS), InformationGain())
    # By keyword, beta is the batch's (and checked as a Feedback's is).
    assert rrc.QueryBatch.comparisons(TRAJECTORIES, beta=5.0).beta == 5.0
    with pytest.raises(TypeError, match=r"^comparison batch: beta:"):
        rrc.QueryBatch.comparisons(TRAJECTORIES, beta="5")


def test_candidates_need_the_beliefs_number_of_features():
    candidates = [QueryBatch.comparisons(np.random.default_rng(0).normal(size=(5, 4)))]
    for belief, scorer in ((GridBelief.uniform(REWARDS), InformationGain()),
                           (FeasibleSet.full(REWARDS), HardVolumeRemoval())):
        with pytest.raises(ValueError, match=r"^candidates:.*4 features.*allowed: 3") as error:
            best_query(candidates, belief, scorer)
        one_line(error)


def test_a_belief_without_rewards_cannot_score_queries():
    with pytest.raises(ValueError, match=r"^belief:.*no rewards"):
        best_query([QueryBatch.comparisons(TRAJECTORIES)], GridBelief.uniform(100),
                   InformationGain())


def test_a_tie_goes_to_the_earlier_candidate_across_kinds():
    weak = Feedback("comparison", np.array([[1.0, 0.0], [1.0, 0.01]]), beta=5.0)
    off = Feedback("off", np.array([[1.0, 0.0], [0.0, 1.0]]), beta=5.0)
    comparison = Feedback("comparison", np.array([[1.0, 0.0], [0.0, 1.0]]), beta=5.0)
    belief = GridBelief.uniform(rrc.circle(8))
    # off and the second comparison offer the same choices: the same gain, a tie.
    assert best_query([off], belief, InformationGain()).score == best_query(
        [comparison], belief, InformationGain()).score
    assert best_query([off, comparison], belief, InformationGain()).query is off
    assert best_query([weak, off, comparison], belief, InformationGain()).query is off
