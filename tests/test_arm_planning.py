"""Trajectory optimization and pools: lower cost within limits, batched argmin, merging, cache."""

from __future__ import annotations

import numpy as np
import pytest

from rrc.envs.arm.features import ArmEnvironment, trajectory_features
from rrc.envs.arm.kinematics import within_joint_limits
from rrc.envs.arm.planning import (
    TrajectoryPool,
    initial_trajectories,
    load_pool,
    merge_pools,
    minimal_improvements,
    optimize_for_thetas,
    optimize_trajectory,
    plan,
    pool_design,
    pool_from_optima,
    save_pool,
    trajectory_distances,
    unoptimized_pool,
)

START = np.array([-1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8])
GOAL = np.array([1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8])
ENVIRONMENT = ArmEnvironment("test", 0.05, [0.6, 0.1, 0.0], [0.0, 0.0, 1.0], START, GOAL)
DETOURS = np.array([[0.0, -0.5, 0.0, 0.6, 0.0, -0.3, 0.0], [0.0, 0.0, 2.5, 0.0, 0.0, 0.0, 0.0]])


def test_initializations_start_and_end_at_the_endpoints_within_limits():
    initials = initial_trajectories(ENVIRONMENT, 7, DETOURS)
    assert initials.shape == (3, 7, 7)
    np.testing.assert_allclose(initials[:, 0], np.broadcast_to(START, (3, 7)))
    np.testing.assert_allclose(initials[:, -1], np.broadcast_to(GOAL, (3, 7)))
    np.testing.assert_allclose(initials[0, 3], (START + GOAL) / 2)  # the straight line
    assert within_joint_limits(initials).all()  # the oversized twist is clipped


@pytest.mark.parametrize("theta", [[1.0, 0.0, 0.0], [0.2, 0.9, 0.4], [0.3, 0.3, 0.9]])
def test_the_optimizer_lowers_the_cost_from_every_initialization_within_limits(theta):
    theta = np.array(theta) / np.linalg.norm(theta)
    for index, initial in enumerate(initial_trajectories(ENVIRONMENT, 6, DETOURS)):
        optimized, _ = optimize_trajectory(ENVIRONMENT, theta, initial, max_iterations=100)
        before = trajectory_features(initial, ENVIRONMENT) @ theta
        after = trajectory_features(optimized, ENVIRONMENT) @ theta
        # the straight line is already optimal for efficiency alone; every other start improves
        already_optimal = index == 0 and theta[0] == 1.0
        assert after <= before if already_optimal else after < before - 1e-6
        assert within_joint_limits(optimized).all()
        np.testing.assert_array_equal(optimized[[0, -1]], np.stack([START, GOAL]))


def test_pure_efficiency_gives_the_straight_line():
    line = initial_trajectories(ENVIRONMENT, 6, np.empty((0, 7)))[0]
    start = line + np.sin(np.linspace(0, np.pi, 6))[:, None] * 0.3
    optimized, converged = optimize_trajectory(ENVIRONMENT, np.array([1.0, 0, 0]), start)
    assert converged
    np.testing.assert_allclose(optimized, line, atol=1e-4)


def test_batched_plan_equals_a_loop():
    rng = np.random.default_rng(0)
    thetas, features = rng.random((50, 3)), rng.random((17, 3))
    looped = [min(range(17), key=lambda t, theta=theta: theta @ features[t]) for theta in thetas]
    np.testing.assert_array_equal(plan(thetas, features), looped)


def _pool(features, families=None) -> TrajectoryPool:
    n = len(features)
    trajectories = np.arange(n * 14, dtype=float).reshape(n, 2, 7)
    families = np.ones((1, n), dtype=bool) if families is None else families
    return TrajectoryPool(trajectories, np.asarray(features, float), np.zeros((n, 3)), families)


def test_merging_keeps_one_of_each_near_copy_and_unites_their_families():
    first = _pool([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]], np.array([[True, True], [False, False]]))
    second = _pool([[1.0, 2.0, 3.0 + 1e-5], [7.0, 8.0, 9.0]], np.array([[False, False],
                                                                        [True, True]]))
    merged = merge_pools([first, second], feature_tolerance=1e-3)
    np.testing.assert_allclose(merged.features, [[1, 2, 3], [4, 5, 6], [7, 8, 9]])
    np.testing.assert_array_equal(merged.families, [[True, True, False], [True, False, True]])


def test_minimal_improvement_is_the_nearest_better_trajectory():
    rng = np.random.default_rng(1)
    features, thetas = rng.random((9, 3)), rng.random((12, 3))
    trajectories = rng.random((9, 4, 7))
    distances = trajectory_distances(trajectories)
    improved = minimal_improvements(thetas, features, distances)
    for t, theta in enumerate(thetas):
        costs = features @ theta
        for nominal in range(9):
            better = [o for o in range(9) if costs[o] < costs[nominal]]
            expected = min(better, key=lambda o, n=nominal: np.linalg.norm(
                trajectories[o] - trajectories[n])) if better else nominal
            assert improved[nominal, t] == expected


def test_pools_round_trip_through_the_cache(tmp_path):
    initials = initial_trajectories(ENVIRONMENT, 5, DETOURS[:1])
    pool = merge_pools([unoptimized_pool(ENVIRONMENT, initials),
                        optimize_for_thetas(ENVIRONMENT, np.eye(3)[:1], initials,
                                            max_iterations=20)])
    path = tmp_path / "cache" / "pool.npz"
    save_pool(pool, path)
    loaded = load_pool(path)
    for name in ("trajectories", "features", "source_thetas", "families"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(pool, name))
    assert list(path.parent.iterdir()) == [path]  # no temporary file left behind


def test_bad_sizes_are_clear_errors():
    with pytest.raises(ValueError, match="n_waypoints"):
        initial_trajectories(ENVIRONMENT, 2, DETOURS)
    with pytest.raises(ValueError, match="feature_tolerance"):
        merge_pools([_pool([[1.0, 2.0, 3.0]])], feature_tolerance=0.0)
    with pytest.raises(ValueError, match="non-empty pool"):
        plan(np.ones((2, 3)), np.empty((0, 3)))
    line = initial_trajectories(ENVIRONMENT, 5, DETOURS)[0]
    with pytest.raises(ValueError, match="theta"):
        optimize_trajectory(ENVIRONMENT, np.ones(2), line)
    with pytest.raises(ValueError, match="initial"):
        optimize_trajectory(ENVIRONMENT, np.ones(3), line[:2])


def test_the_pool_design_is_nested_and_covers_the_octant():
    large = pool_design(200)
    for n in (1, 6, 8, 20):
        np.testing.assert_array_equal(pool_design(n), large[:n])  # a prefix of every larger one
    np.testing.assert_allclose(np.linalg.norm(large, axis=1), 1.0)
    assert (large >= 0).all()
    # every prefix spreads over the octant: each coordinate's largest value is large
    for n in (6, 10, 20):
        assert (pool_design(n).max(axis=0) > 0.75).all()
    with pytest.raises(ValueError, match="n"):
        pool_design(0)


def test_a_pool_from_a_larger_design_equals_optimizing_the_smaller_design():
    initials = initial_trajectories(ENVIRONMENT, 4, DETOURS[:1])
    optima = optimize_for_thetas(ENVIRONMENT, pool_design(3), initials, max_iterations=15)
    direct = merge_pools([unoptimized_pool(ENVIRONMENT, initials),
                          optimize_for_thetas(ENVIRONMENT, pool_design(2), initials,
                                              max_iterations=15)])
    nested = pool_from_optima(ENVIRONMENT, initials, optima, 2)
    for name in ("trajectories", "features", "source_thetas", "families"):
        np.testing.assert_array_equal(getattr(nested, name), getattr(direct, name))
    with pytest.raises(ValueError, match="n_thetas"):
        pool_from_optima(ENVIRONMENT, initials, optima, 4)
