"""The fused information-gain kernels of rrc.selection.kernels against Eq. 1's general path.

The reference is ``information_gain(log_choice_probabilities(values, beta), weights)``: the
log-probabilities of every choice materialized, then the mutual information (itself checked
against a looped formula in test_selection_kernels.py). The fast kernels (a log-sigmoid of the value
difference for 2 options, Eq. 1 fused with the gain for more) must agree to 1e-12 on random
inputs, stay finite for large beta and large value gaps, and raise no RuntimeWarning (pytest
turns those into errors).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rrc.choice import log_choice_probabilities
from rrc.envs.gridworld import make_gridworlds
from rrc.envs.gridworld.planning import (
    _padded,
    manhattan,
    plan,
    reachable_region,
    rollouts,
    value_iteration,
)
from rrc.reward_space import fibonacci_sphere
from rrc.selection import candidate_pool, comparison_candidates
from rrc.selection.kernels import (
    FACTORED_ENTRIES,
    SINGLE_RANGE,
    comparison_gain_bounds,
    comparison_gains,
    information_gain,
    query_gains,
)
from rrc.selection.kernels.pair_gains import _log_groups

seeds = st.integers(0, 2**32 - 1)
betas = st.one_of(
    st.floats(-20.0, 20.0), st.sampled_from([0.0, 1e2, 1e3, 1e4, -1e4])
)
scales = st.sampled_from([1e-3, 1.0, 30.0, 1e3, 1e6])


def reference_gains(values, weights, beta):
    return information_gain(log_choice_probabilities(values, beta), weights)


def random_problem(seed, shape, scale):
    rng = np.random.default_rng(seed)
    values = scale * rng.normal(size=shape)
    # a few exact ties and near-ties, where the sigmoid is 1/2 or saturates
    values[:, ..., -1] = values[:, ..., 0] if rng.random() < 0.3 else values[:, ..., -1]
    weights = rng.dirichlet(np.full(shape[0], 0.3))
    return values, weights


@settings(max_examples=60, deadline=None)
@given(seed=seeds, beta=betas, scale=scales, n_choices=st.sampled_from([2, 3, 5, 40]))
def test_query_gains_equal_the_general_path(seed, beta, scale, n_choices):
    values, weights = random_problem(seed, (50, 3, n_choices), scale)
    gains = query_gains(values, weights, beta)
    assert gains.shape == (3,)
    assert np.isfinite(gains).all() and (gains >= 0).all()
    assert (gains <= np.log(n_choices) + 1e-12).all()
    np.testing.assert_allclose(gains, reference_gains(values, weights, beta), rtol=0, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(seed=seeds, beta=betas, scale=scales, n_candidates=st.integers(2, 33))
def test_comparison_gains_equal_the_general_path_on_every_pair(seed, beta, scale, n_candidates):
    # enough rewards for several blocks of rewards
    values, weights = random_problem(seed, (2500, 40), scale)
    candidates = np.sort(np.random.default_rng(seed).permutation(40)[:n_candidates])
    gains, pairs = comparison_gains(values, weights, beta, candidates)
    assert len(pairs) == n_candidates * (n_candidates - 1) // 2
    assert np.isfinite(gains).all() and (gains >= 0).all() and (gains <= np.log(2) + 1e-12).all()
    np.testing.assert_allclose(
        gains, reference_gains(values[:, pairs], weights, beta), rtol=0, atol=1e-12
    )


@pytest.mark.parametrize("beta", [1e2, 1e3, 1e4])
@pytest.mark.parametrize("gap", [1.0, 1e3, 1e6])
def test_large_beta_and_large_gaps_stay_finite_and_exact(beta, gap):
    rng = np.random.default_rng(int(beta + gap))
    base = rng.normal(size=(300, 1))
    # every pair's difference spans 0, tiny and up to `gap`
    values = base + gap * np.concatenate(
        [np.zeros((300, 1)), rng.uniform(-1, 1, (300, 5)), 1e-9 * rng.normal(size=(300, 2))],
        axis=1,
    )
    weights = rng.dirichlet(np.ones(300))
    gains, pairs = comparison_gains(values, weights, beta, np.arange(8))
    demonstration = float(query_gains(values, weights, beta))
    assert np.isfinite(gains).all() and np.isfinite(demonstration)
    np.testing.assert_allclose(
        gains, reference_gains(values[:, pairs], weights, beta), rtol=0, atol=1e-12
    )
    assert demonstration == pytest.approx(
        float(reference_gains(values, weights, beta)), abs=1e-12
    )


def test_beta_overflowing_the_difference_still_gives_finite_gains():
    values = np.array([[0.0, 1e300, -1e300], [1e300, 0.0, 5.0]])
    weights = np.array([0.5, 0.5])
    gains, _ = comparison_gains(values, weights, 1e10, np.arange(3))
    assert np.isfinite(gains).all()
    assert np.isfinite(query_gains(values, weights, 1e10))


@pytest.mark.parametrize("beta", [np.inf, -np.inf, 3.0])
def test_unreachable_choices_and_infinite_beta_take_the_general_path(beta):
    rng = np.random.default_rng(4)
    values = rng.normal(size=(30, 4))
    values[::3, 1] = -np.inf
    weights = rng.dirichlet(np.ones(30))
    np.testing.assert_allclose(
        query_gains(values, weights, beta), reference_gains(values, weights, beta),
        atol=1e-12,
    )
    gains, pairs = comparison_gains(values, weights, beta, np.arange(4))
    np.testing.assert_allclose(gains, reference_gains(values[:, pairs], weights, beta),
                               atol=1e-12)



@settings(max_examples=12, deadline=None, derandomize=True)
@given(seed=seeds, reach=st.floats(0.0, SINGLE_RANGE), negative=st.booleans(),
       levels=st.integers(1, 6), zeros=st.floats(0.0, 0.5))
def test_the_bounds_hold_when_rewards_share_weights_as_resampled_particles_do(
        seed, reach, negative, levels, zeros):
    """Rewards of one weight have their sums multiplied before one logarithm (a few weight
    levels, as particles resampled then reweighted have, with left-over rewards of each level
    taken one by one); ``reach`` is beta times the widest range, which sets how many."""
    rng = np.random.default_rng(seed)
    n_candidates = 64
    n_rewards = -(-FACTORED_ENTRIES // (n_candidates * (n_candidates - 1) // 2)) + 37
    values = rng.normal(size=(n_rewards, n_candidates))
    weights = rng.dirichlet(np.ones(levels))[rng.integers(0, levels, n_rewards)]
    weights[rng.random(n_rewards) < zeros] = 0.0
    weights[0] = max(weights[0], 1e-3)
    weights /= weights.sum()
    beta = (-1 if negative else 1) * reach / np.ptp(values, axis=1).max()
    candidates = np.arange(n_candidates)
    low, high = comparison_gain_bounds(values, weights, beta, candidates)
    gains, _ = comparison_gains(values, weights, beta, candidates)
    assert np.all(low <= gains) and np.all(gains <= high)
    assert (high - low).max() < 0.05


@pytest.mark.parametrize("widest", [0.0, 9.0, 20.0, 41.0, 79.0])
def test_log_groups_take_each_reward_once_and_keep_products_in_float32_s_range(widest):
    rng = np.random.default_rng(int(widest))
    weights = np.round(rng.random(1001), 1)  # 11 weight levels, runs of uneven lengths
    order, size, n_groups = _log_groups(weights, widest)
    assert np.array_equal(np.sort(order), np.arange(len(weights)))
    assert size in (1, 2, 4, 8, 16)
    # each |log s'| <= widest / 2 + log 2; a product of `size` of them is a normal float32
    assert size * (widest / 2 + np.log(2.0)) < -np.log(np.finfo(np.float32).tiny)
    assert size == 16 or 2 * size * (widest / 2 + np.log(2.0)) > 86.0  # no smaller than that
    members = weights[order[: size * n_groups]].reshape(size, n_groups)
    assert np.all(members == members[0])  # a group's rewards share a weight
    rest = weights[order[size * n_groups :]]
    assert all(np.sum(rest == level) < size for level in np.unique(rest))  # as many grouped


def test_query_gains_reject_mismatched_weights_and_empty_choice_sets():
    with pytest.raises(ValueError, match="weights"):
        query_gains(np.zeros((4, 2)), np.ones(3) / 3, 1.0)
    with pytest.raises(ValueError, match="choice"):
        query_gains(np.zeros((4, 0)), np.ones(4) / 4, 1.0)


def looped_value_iteration(world, cell_reward, goal, horizon):
    """W_t for one reward, cell by cell (the recursion of rrc.envs.gridworld.planning)."""
    height, width = world.shape
    values = np.full((horizon + 1, height * width), -np.inf)
    values[0, goal] = 0.0
    for t in range(1, horizon + 1):
        for cell in range(height * width):
            row, column = divmod(cell, width)
            best = -np.inf
            for d_row, d_column in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                r, c = row + d_row, column + d_column
                if 0 <= r < height and 0 <= c < width:
                    best = max(best, cell_reward[r * width + c] + values[t - 1, r * width + c])
            values[t, cell] = 0.0 if cell == goal else best
    return values


def test_value_iteration_matches_a_cell_loop_and_ignores_what_a_reused_buffer_held():
    (world, *_), _ = make_gridworlds(
        n_train=1, n_test=1, height=6, width=7, n_pairs=2, min_pair_distance=4, seed=3
    )
    rewards = fibonacci_sphere(5)
    start, goal = (int(c) for c in world.start_goal_pairs[0])
    horizon = manhattan(world, start, goal) + 3
    cell_rewards = rewards @ world.cell_features.T
    # a buffer left by a call with another reward count and goal, then filled with garbage
    other = value_iteration(world, cell_rewards[:3], (goal + 5) % 42, horizon + 2).reshape(-1)
    other[:] = 7.0
    values = value_iteration(world, cell_rewards, goal, horizon, out=other)
    fresh = value_iteration(world, cell_rewards, goal, horizon)
    np.testing.assert_array_equal(values, fresh)
    inner = _padded(world, np.arange(42.0), -1.0) >= 0
    for reward in range(5):
        expected = looped_value_iteration(world, cell_rewards[reward], goal, horizon)
        np.testing.assert_array_equal(values[:, inner, reward], expected)
        assert (values[:, ~inner, reward] == -np.inf).all()


@pytest.mark.parametrize("detour", [0, 3, 8])
def test_plan_on_walk_boxes_equals_full_value_iteration(detour):
    (world, *_), _ = make_gridworlds(
        n_train=1, n_test=1, height=12, width=11, n_pairs=4, min_pair_distance=5, seed=8
    )
    rewards = fibonacci_sphere(300)
    for start, goal in world.start_goal_pairs:
        start, goal = int(start), int(goal)
        horizon = manhattan(world, start, goal) + detour
        optimal, noisy = plan(world, rewards, start, goal, horizon, noise_scale=0.5, n_noisy=1,
                              rng=np.random.default_rng(1), chunk_size=128)
        cropped, cropped_start, cropped_goal = reachable_region(world, start, goal, horizon)
        rng = np.random.default_rng(1)
        expected_optimal, expected_noisy = [], []
        for first in range(0, 300, 128):
            cell_rewards = rewards[first : first + 128] @ cropped.cell_features.T
            values = value_iteration(cropped, cell_rewards, cropped_goal, horizon)
            expected_optimal.append(rollouts(cropped, cell_rewards, values, cropped_start,
                                             cropped_goal)[0])
            expected_noisy.append(rollouts(cropped, cell_rewards, values, cropped_start,
                                           cropped_goal, noise_scale=0.5, rng=rng)[0])
        np.testing.assert_array_equal(optimal, np.concatenate(expected_optimal))
        np.testing.assert_array_equal(noisy, np.concatenate(expected_noisy))


@settings(max_examples=30, deadline=None)
@given(seed=seeds, max_candidates=st.integers(2, 12), kept_fraction=st.floats(0.05, 1.0))
def test_candidates_from_the_pool_equal_candidates_from_every_column(
    seed, max_candidates, kept_fraction
):
    rng = np.random.default_rng(seed)
    rewards = fibonacci_sphere(200)
    features = np.round(rng.uniform(0, 4, (30, 3)), 1)
    features[5] = features[3]  # an exact tie under every reward
    values = rewards @ features.T
    pool = candidate_pool(values)
    kept = rng.random(200) < kept_fraction
    kept[rng.integers(200)] = True
    np.testing.assert_array_equal(
        comparison_candidates(values[kept], max_candidates, pool),
        comparison_candidates(values[kept], max_candidates),
    )
