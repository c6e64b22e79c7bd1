"""Active selection: volume removal (hard) and information gain (soft) against looped references."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rrc import active
from rrc.belief import Belief, FeasibleSet
from rrc.choice import choice_probabilities, log_choice_probabilities
from rrc.reward_space import fibonacci_sphere

seeds = st.integers(0, 2**32 - 1)

# The step functions of a hand-written loop over values_sets: the references the selections'
# volumes and gains are checked against.

def choice_values(query, values_sets):
    """``values[reward, choice]`` of the query's choice set (Xi, or the trajectories shown)."""
    values = values_sets[query.query_set]
    return values[:, list(query.shown)] if query.kind == "comparison" else values


def rational_answer(query, values_sets, true_reward):
    """The first best choice of the perfectly rational human with reward ``true_reward``."""
    return int(np.argmax(active.optimal_indicator(choice_values(query, values_sets)[true_reward])))


def constrain(feasible, query, answer, values_sets):
    """Keep the rewards under which ``answer`` is among the best choices."""
    log_probabilities = log_choice_probabilities(choice_values(query, values_sets), np.inf)
    return feasible.constrain(log_probabilities[:, answer])


def boltzmann_answer(query, values_sets, true_reward, beta, rng):
    probabilities = np.exp(log_choice_probabilities(choice_values(query, values_sets)[true_reward],
                                                    beta))
    return int(rng.choice(probabilities.size, p=probabilities / probabilities.sum()))


def update_soft(belief, query, answer, values_sets, beta):
    log_probabilities = log_choice_probabilities(choice_values(query, values_sets), beta)
    return belief.update(log_probabilities[:, answer])



def random_sets(seed, n_rewards=60, n_sets=3, n_trajectories=8):
    """Query sets over a small sphere: random trajectory features in [0, 4]^3."""
    rng = np.random.default_rng(seed)
    rewards = fibonacci_sphere(n_rewards)
    return rewards, [rewards @ rng.uniform(0, 4, (n_trajectories, 3)).T for _ in range(n_sets)]


def test_optimal_indicator_keeps_exact_ties():
    values = np.array([[1.0, 1.0, 0.0], [0.0, 2.0, 3.0]])
    np.testing.assert_array_equal(
        active.optimal_indicator(values), [[True, True, False], [False, False, True]]
    )


@settings(max_examples=30, deadline=None)
@given(seed=seeds)
def test_comparison_counts_match_a_loop_over_pairs(seed):
    _, (values, *_) = random_sets(seed)
    values = np.round(values, 1)  # rounding creates ties, which count both ways
    counts = active.comparison_counts(values)
    for i, j in itertools.product(range(values.shape[1]), repeat=2):
        assert counts[i, j] == sum(values[r, i] >= values[r, j] for r in range(len(values)))


def random_mask(seed: int, n_kept: int, n_rewards: int = 60) -> np.ndarray:
    """A feasible mask keeping ``n_kept`` of the ``n_rewards`` rewards, chosen by ``seed``."""
    mask = np.zeros(n_rewards, dtype=bool)
    mask[np.random.default_rng(seed).permutation(n_rewards)[:n_kept]] = True
    return mask


@settings(max_examples=30, deadline=None)
@given(seed=seeds, n_kept=st.integers(1, 60))
def test_expected_demonstration_volume_is_the_mean_realized_volume(seed, n_kept):
    _, values_sets = random_sets(seed)
    mask = random_mask(seed, n_kept)
    query = active.select_demonstration(values_sets, mask)
    feasible = FeasibleSet(mask)
    realized = [
        constrain(
            feasible, query, rational_answer(query, values_sets, r), values_sets
        ).count
        for r in np.flatnonzero(mask)
    ]
    assert query.score == pytest.approx(np.mean(realized))


@settings(max_examples=30, deadline=None)
@given(seed=seeds, n_kept=st.integers(2, 60))
def test_best_comparison_is_the_minimax_pair_of_an_exhaustive_search(seed, n_kept):
    _, values_sets = random_sets(seed)
    mask = random_mask(seed, n_kept)
    query = active.select_comparison(values_sets, mask, max_candidates=8)
    best = np.inf
    for values in values_sets:
        feasible = values[mask]
        for i, j in itertools.combinations(range(values.shape[1]), 2):
            prefer_i = (feasible[:, i] >= feasible[:, j]).sum()
            prefer_j = (feasible[:, j] >= feasible[:, i]).sum()
            best = min(best, max(prefer_i, prefer_j))
    assert query.score == best
    # The realized count never exceeds the worst case, whichever reward answers.
    for r in np.flatnonzero(mask):
        answer = rational_answer(query, values_sets, r)
        assert constrain(FeasibleSet(mask), query, answer, values_sets).count <= best


def test_candidates_put_the_most_often_optimal_trajectories_first():
    values = np.array([[0.0, 3.0, 1.0, 2.0], [0.0, 3.0, 1.0, 2.0], [0.0, 0.0, 1.0, 5.0]])
    np.testing.assert_array_equal(active.comparison_candidates(values, 2), [1, 3])
    np.testing.assert_array_equal(active.comparison_candidates(values, 3), [0, 1, 3])


@settings(max_examples=15, deadline=None)
@given(seed=seeds, method=st.sampled_from(active.METHODS))
def test_hard_runs_keep_the_true_reward_and_never_grow(seed, method):
    _, values_sets = random_sets(seed, n_rewards=80)
    true_reward = int(np.random.default_rng(seed).integers(80))
    feasible = FeasibleSet.full(80)
    for _ in range(6):
        query = active.select_query(method, values_sets, feasible.mask, max_candidates=6)
        if method != "both":
            assert query.kind == ("demonstration" if method == "demonstrations" else "comparison")
        answer = rational_answer(query, values_sets, true_reward)
        updated = constrain(feasible, query, answer, values_sets)
        assert updated.mask[true_reward]
        assert updated.count <= feasible.count
        assert not (updated.mask & ~feasible.mask).any()
        feasible = updated


@settings(max_examples=20, deadline=None)
@given(seed=seeds, n_kept=st.integers(1, 60))
def test_both_is_never_worse_than_the_better_single_type(seed, n_kept):
    _, values_sets = random_sets(seed)
    mask = random_mask(seed, n_kept)
    both = active.select_query("both", values_sets, mask, max_candidates=8)
    demonstration = active.select_demonstration(values_sets, mask)
    comparison = active.select_comparison(values_sets, mask, max_candidates=8)
    assert both.score == min(demonstration.score, comparison.score)
    assert both == (demonstration if demonstration.score < comparison.score else comparison)


def looped_information_gain(values, weights, beta):
    """Appendix C written out: E_{r, c}[log p(c | r) / sum_r' p(c | r') b(r')]."""
    n_rewards, n_choices = values.shape
    p = [choice_probabilities(values[r], beta) for r in range(n_rewards)]
    total = 0.0
    for r in range(n_rewards):
        for c in range(n_choices):
            marginal = sum(p[s][c] * weights[s] for s in range(n_rewards))
            if p[r][c] > 0:
                total += weights[r] * p[r][c] * np.log(p[r][c] / marginal)
    return total


@settings(max_examples=30, deadline=None)
@given(seed=seeds, beta=st.floats(0.0, 20.0))
def test_information_gain_matches_the_looped_formula(seed, beta):
    rng = np.random.default_rng(seed)
    values = rng.normal(size=(7, 4))
    weights = rng.dirichlet(np.ones(7))
    gain = active.demonstration_gain(values, weights, beta)
    assert gain >= 0
    assert gain == pytest.approx(looped_information_gain(values, weights, beta), abs=1e-10)
    assert gain <= np.log(4) + 1e-12


@settings(max_examples=20, deadline=None)
@given(seed=seeds, beta=st.floats(0.1, 20.0))
def test_comparison_gains_match_the_looped_formula_pair_by_pair(seed, beta):
    rng = np.random.default_rng(seed)
    values = rng.normal(size=(6, 5))
    weights = rng.dirichlet(np.ones(6))
    gains, pairs = active.comparison_gains(values, weights, beta, np.arange(5))
    assert len(pairs) == 10 and (gains >= 0).all()
    for gain, (i, j) in zip(gains, pairs, strict=True):
        expected = looped_information_gain(values[:, [i, j]], weights, beta)
        assert gain == pytest.approx(expected, abs=1e-10)


def test_information_gain_is_zero_for_a_point_mass_belief():
    _, values_sets = random_sets(3)
    log_weights = np.full(60, -np.inf)
    log_weights[17] = 0.0
    query = active.select_query_soft(
        "both", values_sets, Belief(log_weights), beta=5.0, max_candidates=8
    )
    assert query.score == pytest.approx(0.0, abs=1e-12)


def test_soft_both_takes_the_larger_gain_and_updates_normalize():
    _, values_sets = random_sets(5)
    belief = Belief.uniform(60)
    scores = {
        method: active.select_query_soft(method, values_sets, belief, 2.0, 8)
        for method in active.METHODS
    }
    assert scores["both"].score == max(scores["demonstrations"].score, scores["comparisons"].score)
    rng = np.random.default_rng(0)
    for _ in range(5):
        query = active.select_query_soft("both", values_sets, belief, 2.0, 8)
        answer = boltzmann_answer(query, values_sets, 11, 2.0, rng)
        updated = update_soft(belief, query, answer, values_sets, 2.0)
        assert updated.probabilities.sum() == pytest.approx(1.0)
        assert updated.entropy() <= np.log(60) + 1e-12
        belief = updated


def test_bad_method_and_shapes_raise_value_errors():
    _, values_sets = random_sets(0)
    with pytest.raises(ValueError, match="method"):
        active.select_query("both-ways", values_sets, np.ones(60, dtype=bool), 8)
    with pytest.raises(ValueError, match="values_sets"):
        active.select_query("both", values_sets, np.ones(59, dtype=bool), 8)
    with pytest.raises(ValueError, match="max_candidates"):
        active.comparison_candidates(values_sets[0], 1)


def test_leaving_out_light_rewards_barely_changes_the_chosen_gain():
    _, values_sets = random_sets(8)
    rng = np.random.default_rng(8)
    log_weights = rng.normal(scale=8.0, size=60)
    belief = Belief.from_log_weights(log_weights)
    exact = active.select_query_soft("both", values_sets, belief, 3.0, 8, min_weight=0.0)
    pruned = active.select_query_soft("both", values_sets, belief, 3.0, 8, min_weight=1e-9)
    dropped = belief.probabilities <= 1e-9
    assert dropped.any()  # the pruning really leaves rewards out
    assert abs(pruned.score - exact.score) <= 1e-6


@settings(max_examples=30, deadline=None)
@given(seed=seeds, n_kept=st.integers(1, 60), position=st.integers(0, 3))
def test_a_set_with_one_trajectory_is_never_chosen_for_a_comparison(seed, n_kept, position):
    # A set with a single trajectory offers no comparison. When the other sets' best pairs
    # are uninformative (few rewards left), its count must not tie with theirs and win.
    rewards, values_sets = random_sets(seed)
    single = rewards @ np.random.default_rng(seed).uniform(0, 4, (1, 3)).T
    values_sets.insert(position, single)
    mask = random_mask(seed, n_kept)
    for method in ("comparisons", "both"):
        query = active.select_query(method, values_sets, mask, max_candidates=8)
        if query.kind == "comparison":
            assert query.query_set != position and min(query.shown) >= 0
            # The update that follows is well defined and keeps the answering reward.
            r = int(np.flatnonzero(mask)[0])
            answer = rational_answer(query, values_sets, r)
            assert constrain(FeasibleSet(mask), query, answer, values_sets).mask[r]
        else:
            assert query.kind == "demonstration"


def test_only_single_trajectory_sets_give_no_comparison():
    rewards = fibonacci_sphere(10)
    values_sets = [rewards @ np.ones((1, 3)).T, rewards @ np.full((1, 3), 2.0).T]
    mask = np.ones(10, dtype=bool)
    with pytest.raises(ValueError, match="two trajectories"):
        active.select_query("comparisons", values_sets, mask, max_candidates=8)
    # A demonstration with one trajectory teaches nothing either: it is never chosen.
    with pytest.raises(ValueError, match="no informative candidate"):
        active.select_query("both", values_sets, mask, max_candidates=8)
    belief = Belief.uniform(10)
    with pytest.raises(ValueError, match="two trajectories"):
        active.select_query_soft("comparisons", values_sets, belief, 2.0, 8)
    with pytest.raises(ValueError, match="no informative candidate"):
        active.select_query_soft("both", values_sets, belief, 2.0, 8)
    # Beside a set that offers a choice, the one-trajectory set is never asked.
    values_sets.append(rewards @ np.eye(3).T)
    assert active.select_query("both", values_sets, mask, max_candidates=8).query_set == 2
    assert active.select_query_soft("both", values_sets, belief, 2.0, 8).query_set == 2


def test_a_min_weight_that_leaves_out_every_reward_is_an_error():
    # Uniform over 2000 rewards: every weight is 5e-4 < 1e-3, so the support would be empty
    # and every gain 0; the first query would be "chosen" on no information.
    rewards = fibonacci_sphere(2000)
    rng = np.random.default_rng(0)
    values_sets = [rewards @ rng.uniform(0, 4, (6, 3)).T for _ in range(2)]
    belief = Belief.uniform(2000)
    with pytest.raises(ValueError, match="min_weight"):
        active.select_query_soft("both", values_sets, belief, 2.0, 6, min_weight=1e-3)
    exact = active.select_query_soft("both", values_sets, belief, 2.0, 6, min_weight=0.0)
    assert exact.score > 0
