"""Cost features of arm trajectories: gradients against finite differences, limits, invariances."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rrc.envs.arm.features import (
    ArmEnvironment,
    efficiency,
    end_effector_paths,
    trajectory_features,
    trajectory_features_with_gradient,
)
from rrc.envs.arm.kinematics import JOINT_LOWER, JOINT_UPPER

START = np.array([-1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8])
GOAL = np.array([1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8])


def environment(axis=(0.0, 0.0, 1.0), human=(0.6, 0.1, 0.3), table=0.05):
    return ArmEnvironment("test", table, list(human), list(axis), START, GOAL)


def random_trajectories(seed: int, shape=(3,), n_waypoints=6):
    rng = np.random.default_rng(seed)
    return rng.uniform(JOINT_LOWER, JOINT_UPPER, size=(*shape, n_waypoints, 7))


@pytest.mark.parametrize("axis", [(0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (1.0, 1.0, 0.5)])
def test_gradients_match_central_differences(axis):
    env = environment(axis)
    trajectories = random_trajectories(1, shape=(2,))
    _, gradients = trajectory_features_with_gradient(trajectories, env)
    step = 1e-6
    numeric = np.zeros_like(gradients)
    for index in np.ndindex(trajectories.shape[1:]):
        bump = np.zeros_like(trajectories)
        bump[(slice(None), *index)] = step
        difference = trajectory_features(trajectories + bump, env) - trajectory_features(
            trajectories - bump, env)
        numeric[(slice(None), slice(None), *index)] = difference / (2 * step)
    np.testing.assert_allclose(gradients, numeric, atol=1e-7)


def test_features_with_gradient_agree_with_features():
    env = environment()
    trajectories = random_trajectories(2, shape=(4, 2))
    features, gradients = trajectory_features_with_gradient(trajectories, env)
    np.testing.assert_allclose(features, trajectory_features(trajectories, env))
    assert features.shape == (4, 2, 3) and gradients.shape == (4, 2, 3, 6, 7)


@settings(max_examples=25, deadline=None)
@given(st.integers(2, 30))
def test_straight_line_efficiency_is_distance_squared_over_steps(n_waypoints):
    line = np.linspace(START, GOAL, n_waypoints)
    expected = np.sum((GOAL - START) ** 2) / (n_waypoints - 1)
    np.testing.assert_allclose(efficiency(line), expected)


def test_proximity_costs_lie_between_zero_and_the_waypoint_count():
    env = environment()
    features = trajectory_features(random_trajectories(3, shape=(20,)), env)
    assert np.all(features[:, 1:] > 0) and np.all(features[:, 1:] <= 6)


def test_proximity_fades_with_distance():
    trajectories = random_trajectories(4)
    near = trajectory_features(trajectories, environment(human=(0.5, 0.0, 0.3), table=0.0))
    far = trajectory_features(trajectories, environment(human=(5.0, 5.0, 0.3), table=-5.0))
    assert np.all(far[:, 1:] < near[:, 1:])
    assert np.all(far[:, 1:] < 6 * np.exp(-4.0))
    np.testing.assert_array_equal(far[:, 0], near[:, 0])  # efficiency does not see the scene


@settings(max_examples=20, deadline=None)
@given(st.floats(-2.0, 2.0))
def test_the_human_is_a_line_moving_along_it_changes_nothing(shift):
    trajectories = random_trajectories(5)
    for axis in ([0.0, 0.0, 1.0], [0.0, 1.0, 0.0]):
        base = np.array([0.6, 0.1, 0.3])
        moved = base + shift * np.array(axis)
        np.testing.assert_allclose(
            trajectory_features(trajectories, environment(axis, moved)),
            trajectory_features(trajectories, environment(axis, base)), atol=1e-12)


def test_human_proximity_uses_the_squared_distance_to_the_axis():
    env = environment(axis=(0.0, 0.0, 1.0), human=(0.0, 0.0, 0.0))
    trajectory = np.stack([START, GOAL])
    positions = end_effector_paths(trajectory)
    expected = np.sum(np.exp(-(positions[:, 0] ** 2 + positions[:, 1] ** 2)))
    np.testing.assert_allclose(trajectory_features(trajectory, env)[2], expected)


def test_bad_environment_and_trajectories_are_clear_errors():
    with pytest.raises(ValueError, match="human_axis"):
        ArmEnvironment("bad", 0.0, [0, 0, 0], [0, 0, 0], START, GOAL)
    with pytest.raises(ValueError, match="human_position"):
        ArmEnvironment("bad", 0.0, [0, 0], [0, 0, 1], START, GOAL)
    with pytest.raises(ValueError, match="waypoints >= 2"):
        trajectory_features(START[None], environment())
