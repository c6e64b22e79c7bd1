"""Figure 4's methods (pipelines.fig4.methods): greedy volume removal on a feasible set and
greedy information gain on a soft belief, against exhaustive searches and the kernels."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipelines.fig4.methods import select_hard, select_soft
from pipelines.gridworlds import METHOD_KINDS, METHODS
from rrc.belief import FeasibleSet, GridBelief
from rrc.learning import BoltzmannHuman, RationalHuman
from rrc.reward_space import fibonacci_sphere
from rrc.selection import candidate_pool, comparison_candidates
from rrc.selection.kernels import comparison_gains, query_gains

seeds = st.integers(0, 2**32 - 1)


def random_sets(seed, n_rewards=60, n_sets=3, n_trajectories=8):
    """Query sets over a small sphere: random trajectory features in [0, 4]^3."""
    rng = np.random.default_rng(seed)
    rewards = fibonacci_sphere(n_rewards)
    return rewards, [rng.uniform(0, 4, (n_trajectories, 3)) for _ in range(n_sets)]


def random_mask(seed: int, n_kept: int, n_rewards: int = 60) -> np.ndarray:
    """A feasible mask keeping ``n_kept`` of the ``n_rewards`` rewards, chosen by ``seed``."""
    mask = np.zeros(n_rewards, dtype=bool)
    mask[np.random.default_rng(seed).permutation(n_rewards)[:n_kept]] = True
    return mask


def answer_and_constrain(feasible, query, rewards, reward):
    """The feasible set left after the perfectly rational human with ``rewards[reward]``
    answers ``query``."""
    return feasible.update(RationalHuman(rewards[reward])(query))


def same_query(first, second) -> bool:
    return (first.kind, first.source, first.shown, first.beta) == (
        second.kind, second.source, second.shown, second.beta
    ) and np.array_equal(first.choice_features, second.choice_features)


@settings(max_examples=30, deadline=None)
@given(seed=seeds, n_kept=st.integers(1, 60))
def test_expected_demonstration_volume_is_the_mean_realized_volume(seed, n_kept):
    rewards, features_sets = random_sets(seed)
    feasible = FeasibleSet(random_mask(seed, n_kept), rewards)
    query, score = select_hard("demonstrations", features_sets, feasible, max_candidates=2)
    assert query.kind == "demonstration" and query.answer is None
    realized = [answer_and_constrain(feasible, query, rewards, r).count
                for r in np.flatnonzero(feasible.mask)]
    assert -score == pytest.approx(np.mean(realized))
    # The chosen set is the one with the smallest expected count.
    for index, features in enumerate(features_sets):
        alone = select_hard("demonstrations", [features], feasible, max_candidates=2)
        assert -alone.score >= -score - 1e-12
        if index == query.source:
            assert alone.score == score


@settings(max_examples=30, deadline=None)
@given(seed=seeds, n_kept=st.integers(2, 60))
def test_best_comparison_is_the_minimax_pair_of_an_exhaustive_search(seed, n_kept):
    rewards, features_sets = random_sets(seed)
    mask = random_mask(seed, n_kept)
    feasible = FeasibleSet(mask, rewards)
    query, score = select_hard("comparisons", features_sets, feasible, max_candidates=8)
    best = np.inf
    for features in features_sets:
        values = (rewards @ features.T)[mask]
        for i, j in itertools.combinations(range(len(features)), 2):
            prefer_i = (values[:, i] >= values[:, j]).sum()
            prefer_j = (values[:, j] >= values[:, i]).sum()
            best = min(best, max(prefer_i, prefer_j))
    assert -score == best
    # The realized count never exceeds the worst case, whichever reward answers.
    for r in np.flatnonzero(mask):
        assert answer_and_constrain(feasible, query, rewards, r).count <= best


@settings(max_examples=15, deadline=None)
@given(seed=seeds, method=st.sampled_from(METHODS))
def test_hard_runs_keep_the_true_reward_and_never_grow(seed, method):
    rewards, features_sets = random_sets(seed, n_rewards=80)
    true_reward = int(np.random.default_rng(seed).integers(80))
    feasible = FeasibleSet.full(rewards)
    for _ in range(6):
        query, _ = select_hard(method, features_sets, feasible, max_candidates=6)
        if method != "both":
            assert query.kind == ("demonstration" if method == "demonstrations" else "comparison")
        updated = answer_and_constrain(feasible, query, rewards, true_reward)
        assert updated.mask[true_reward]
        assert updated.count <= feasible.count
        assert not (updated.mask & ~feasible.mask).any()
        feasible = updated


@settings(max_examples=20, deadline=None)
@given(seed=seeds, n_kept=st.integers(1, 60))
def test_both_is_never_worse_than_the_better_single_type(seed, n_kept):
    rewards, features_sets = random_sets(seed)
    feasible = FeasibleSet(random_mask(seed, n_kept), rewards)
    both = select_hard("both", features_sets, feasible, max_candidates=8)
    demonstration = select_hard("demonstrations", features_sets, feasible, max_candidates=8)
    comparison = select_hard("comparisons", features_sets, feasible, max_candidates=8)
    # Scores are minus the remaining counts: "both" keeps the fewer, a tie to the comparison.
    assert both.score == max(demonstration.score, comparison.score)
    expected = demonstration if demonstration.score > comparison.score else comparison
    assert same_query(both.query, expected.query)


def test_both_picks_what_the_single_methods_pick_at_the_papers_scale():
    """'both' is a list of kinds: a tie goes to the comparison, the smaller volume wins."""
    rewards = fibonacci_sphere(300)
    rng = np.random.default_rng(4)
    features_sets = [rng.uniform(0, 4, (25, 3)) for _ in range(3)]
    feasible = FeasibleSet.full(rewards)
    demo = select_hard("demonstrations", features_sets, feasible, 10)
    comp = select_hard("comparisons", features_sets, feasible, 10)
    both = select_hard("both", features_sets, feasible, 10)
    expected = demo if -demo.score < -comp.score else comp
    assert (both.query.kind, both.query.source, both.query.shown) == (
        expected.query.kind, expected.query.source, expected.query.shown)


def test_information_gain_is_zero_for_a_point_mass_belief():
    rewards, features_sets = random_sets(3)
    log_weights = np.full(60, -np.inf)
    log_weights[17] = 0.0
    _, score = select_soft("both", features_sets, GridBelief(log_weights, rewards), beta=5.0,
                           max_candidates=8)
    assert score == pytest.approx(0.0, abs=1e-12)


def test_soft_both_takes_the_larger_gain_and_updates_normalize():
    rewards, features_sets = random_sets(5)
    belief = GridBelief.uniform(rewards)
    scores = {method: select_soft(method, features_sets, belief, 2.0, 8).score
              for method in METHODS}
    assert scores["both"] == max(scores["demonstrations"], scores["comparisons"])
    human = BoltzmannHuman(rewards[11], 2.0, np.random.default_rng(0))
    for _ in range(5):
        query, _ = select_soft("both", features_sets, belief, 2.0, 8)
        assert query.beta == 2.0  # the answer is read with the human model's beta
        updated = belief.update(human(query))
        assert updated.probabilities.sum() == pytest.approx(1.0)
        assert updated.entropy() <= np.log(60) + 1e-12
        belief = updated


def test_bad_method_and_shapes_raise_value_errors():
    rewards, features_sets = random_sets(0)
    with pytest.raises(ValueError, match="method"):
        select_hard("both-ways", features_sets, FeasibleSet.full(rewards), 8)
    with pytest.raises(ValueError, match="method"):
        select_soft("both-ways", features_sets, GridBelief.uniform(rewards), 2.0, 8)
    # Query sets whose trajectories have another number of features than the rewards.
    with pytest.raises(ValueError, match=r"query_sets\[1\]"):
        select_hard("both", [features_sets[0], features_sets[1][:, :2]],
                    FeasibleSet.full(rewards), 8)


def test_leaving_out_light_rewards_barely_changes_the_chosen_gain():
    rewards, features_sets = random_sets(8)
    rng = np.random.default_rng(8)
    belief = GridBelief.from_log_weights(rng.normal(scale=8.0, size=60), rewards)
    exact = select_soft("both", features_sets, belief, 3.0, 8, min_weight=0.0)
    pruned = select_soft("both", features_sets, belief, 3.0, 8, min_weight=1e-9)
    dropped = belief.probabilities <= 1e-9
    assert dropped.any()  # the pruning really leaves rewards out
    assert abs(pruned.score - exact.score) <= 1e-6


@settings(max_examples=30, deadline=None)
@given(seed=seeds, n_kept=st.integers(1, 60), position=st.integers(0, 3))
def test_a_set_with_one_trajectory_is_never_chosen(seed, n_kept, position):
    # A set with a single trajectory offers no comparison. When the other sets' best pairs
    # are uninformative (few rewards left), its count must not tie with theirs and win.
    rewards, features_sets = random_sets(seed)
    features_sets.insert(position, np.random.default_rng(seed).uniform(0, 4, (1, 3)))
    feasible = FeasibleSet(random_mask(seed, n_kept), rewards)
    for method in ("comparisons", "both"):
        query, _ = select_hard(method, features_sets, feasible, max_candidates=8)
        assert query.kind in ("comparison", "demonstration")
        assert query.source != position
        if query.kind == "comparison":
            rows = len(features_sets[query.source])
            assert len(set(query.shown)) == 2 and all(0 <= row < rows for row in query.shown)
            # The update that follows is well defined and keeps the answering reward.
            r = int(np.flatnonzero(feasible.mask)[0])
            assert answer_and_constrain(feasible, query, rewards, r).mask[r]


def test_only_single_trajectory_sets_give_no_comparison():
    rewards = fibonacci_sphere(10)
    features_sets = [np.ones((1, 3)), np.full((1, 3), 2.0)]
    feasible = FeasibleSet.full(rewards)
    belief = GridBelief.uniform(rewards)
    with pytest.raises(ValueError, match=">= 2 trajectories"):
        select_hard("comparisons", features_sets, feasible, max_candidates=8)
    # A demonstration with one trajectory teaches nothing either: it is never chosen.
    with pytest.raises(ValueError, match="none is informative"):
        select_hard("both", features_sets, feasible, max_candidates=8)
    with pytest.raises(ValueError, match=">= 2 trajectories"):
        select_soft("comparisons", features_sets, belief, 2.0, 8)
    with pytest.raises(ValueError, match="none is informative"):
        select_soft("both", features_sets, belief, 2.0, 8)
    # Beside a set that offers a choice, the one-trajectory set is never asked.
    features_sets.append(np.eye(3))
    assert select_hard("both", features_sets, feasible, max_candidates=8).query.source == 2
    assert select_soft("both", features_sets, belief, 2.0, 8).query.source == 2


def test_a_min_weight_that_leaves_out_every_reward_is_an_error():
    # Uniform over 2000 rewards: every weight is 5e-4 < 1e-3, so the support would be empty
    # and every gain 0; the first query would be "chosen" on no information.
    rewards = fibonacci_sphere(2000)
    rng = np.random.default_rng(0)
    features_sets = [rng.uniform(0, 4, (6, 3)) for _ in range(2)]
    belief = GridBelief.uniform(rewards)
    with pytest.raises(ValueError, match="min_weight"):
        select_soft("both", features_sets, belief, 2.0, 6, min_weight=1e-3)
    exact = select_soft("both", features_sets, belief, 2.0, 6, min_weight=0.0)
    assert exact.score > 0


def soft_selection_from_values(method, values_sets, belief, beta, max_candidates, min_weight):
    """Greedy information gain written out over ``values[reward, trajectory]`` of each set
    with the kernels: ``(gain, kind, set, shown)`` of the best candidate, kind by kind in the
    method's order, set by set, the earlier winning ties."""
    kept, weights = belief.support(min_weight)
    best = None
    for kind in METHOD_KINDS[method]:
        for index, values in enumerate(values_sets):
            values = values[kept]
            if values.shape[1] < 2:  # one trajectory: nothing to compare or to learn
                continue
            if kind == "comparison":
                candidates = comparison_candidates(values, max_candidates)
                gains, pairs = comparison_gains(values, weights, beta, candidates)
                top = int(np.argmax(gains))
                entry = (float(gains[top]), kind, index, tuple(int(i) for i in pairs[top]))
            else:
                entry = (float(query_gains(values, weights, beta)), kind, index,
                         tuple(range(values.shape[1])))
            if best is None or entry[0] > best[0]:
                best = entry
    return best


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("min_weight", [0.0, 1e-4])
def test_selection_from_features_equals_selection_from_values(method, min_weight):
    rng = np.random.default_rng(7)
    rewards = fibonacci_sphere(300)
    features_sets = [rng.uniform(0, 4, (n, 3)) for n in (1, 9, 14, 6)]
    values_sets = [rewards @ features.T for features in features_sets]
    belief = GridBelief.from_log_weights(rng.normal(scale=4.0, size=300), rewards)
    gain, kind, index, shown = soft_selection_from_values(method, values_sets, belief, 3.0, 6,
                                                          min_weight)
    query, score = select_soft(method, features_sets, belief, 3.0, 6, min_weight)
    assert (query.kind, query.source, query.shown) == (kind, index, shown)
    assert score == pytest.approx(gain, abs=1e-12)
    np.testing.assert_array_equal(query.choice_features, features_sets[index][list(shown)])


def test_selection_from_features_rejects_mismatched_shapes():
    rewards = fibonacci_sphere(10)
    belief = GridBelief.uniform(rewards)
    with pytest.raises(ValueError, match=r"query_sets\[0\]"):
        select_soft("both", [np.ones((3, 2))], belief, 1.0, 4)
    with pytest.raises(ValueError, match="at least one"):
        select_soft("both", [], belief, 1.0, 4)


def test_selection_with_pools_equals_selection_without():
    rng = np.random.default_rng(9)
    rewards = fibonacci_sphere(400)
    features_sets = [rng.uniform(0, 4, (n, 3)) for n in (40, 25, 60)]
    pools = [candidate_pool(rewards @ features.T) for features in features_sets]
    assert all(len(pool) < len(features) for pool, features in zip(pools, features_sets,
                                                                    strict=True))
    belief = GridBelief.from_log_weights(rng.normal(scale=3.0, size=400), rewards)
    for method in METHODS:
        plain = select_soft(method, features_sets, belief, 2.0, 8)
        pooled = select_soft(method, features_sets, belief, 2.0, 8, pools=pools)
        assert plain.score == pooled.score
        assert same_query(plain.query, pooled.query)
    with pytest.raises(ValueError, match="pools"):
        select_soft("both", features_sets, belief, 2.0, 8, pools=pools[:1])
