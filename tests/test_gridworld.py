"""RGB gridworlds and the planner batched over rewards, against brute-force enumeration."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rrc.envs.gridworld import (
    GridWorld,
    colour_field,
    colour_regions,
    make_gridworlds,
    sample_start_goal_pairs,
)
from rrc.envs.gridworld.planning import (
    check_trajectory_set,
    manhattan,
    plan,
    rollouts,
    trajectory_library,
    value_iteration,
)


def tiny_world(seed: int, height: int = 3, width: int = 3) -> GridWorld:
    rng = np.random.default_rng(seed)
    colours = rng.uniform(size=(height, width, 3))
    pairs = sample_start_goal_pairs(height, width, 1, 2, rng)
    return GridWorld(name="tiny", colours=colours, start_goal_pairs=pairs)


def all_trajectory_features(world: GridWorld, start: int, goal: int, horizon: int) -> np.ndarray:
    """Every walk that first reaches the goal within the horizon, enumerated depth first."""
    height, width = world.shape
    found = []

    def extend(cell, features, moves_left):
        if cell == goal:
            found.append(features)
            return
        if moves_left == 0:
            return
        row, column = divmod(cell, width)
        for d_row, d_column in ((-1, 0), (1, 0), (0, -1), (0, 1)):
            next_row, next_column = row + d_row, column + d_column
            if 0 <= next_row < height and 0 <= next_column < width:
                nxt = next_row * width + next_column
                extend(nxt, features + world.colours[next_row, next_column], moves_left - 1)

    extend(start, np.zeros(3), horizon)
    return np.array(found)


def random_rewards(rng, n):
    rewards = rng.standard_normal((n, 3))
    return rewards / np.linalg.norm(rewards, axis=1, keepdims=True)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), detour=st.integers(0, 3))
def test_batched_planner_matches_brute_force(seed, detour):
    world = tiny_world(seed)
    start, goal = (int(c) for c in world.start_goal_pairs[0])
    horizon = manhattan(world, start, goal) + detour
    signed = np.array([[1.0, 1.0, 1.0], [-1.0, -1.0, -1.0]]) / np.sqrt(3)
    rewards = np.concatenate([signed, random_rewards(np.random.default_rng(seed), 40)])
    optimal, _ = plan(world, rewards, start, goal, horizon, chunk_size=16)
    every = all_trajectory_features(world, start, goal, horizon)
    best = (rewards @ every.T).max(axis=1)
    np.testing.assert_allclose(np.einsum("rf,rf->r", rewards, optimal), best, atol=1e-9)


def test_positive_and_negative_rewards_are_both_covered():
    """The all-positive reward detours (longer walk), the all-negative one takes a shortest path."""
    world = tiny_world(3, 4, 4)
    start, goal = (int(c) for c in world.start_goal_pairs[0])
    distance = manhattan(world, start, goal)
    rewards = np.array([[1.0, 1.0, 1.0], [-1.0, -1.0, -1.0]]) / np.sqrt(3)
    features, _ = plan(world, rewards, start, goal, distance + 2)
    total = features.sum(axis=1)
    assert total[0] > total[1]
    every = all_trajectory_features(world, start, goal, distance + 2)
    np.testing.assert_allclose(total[1], every.sum(axis=1).min(), atol=1e-9)


@pytest.fixture(scope="module")
def rollout_problem():
    """(world, rewards, cell_rewards, values, start, goal, horizon) of one small query set."""
    world = make_gridworlds(
        n_train=1, n_test=1, height=8, width=9, n_pairs=2, min_pair_distance=4,
        seed=5,
    )[0][0]
    rewards = random_rewards(np.random.default_rng(0), 30)
    start, goal = (int(c) for c in world.start_goal_pairs[1])
    cell_rewards = rewards @ world.cell_features.T
    horizon = manhattan(world, start, goal) + 4
    values = value_iteration(world, cell_rewards, goal, horizon)
    return world, rewards, cell_rewards, values, start, goal, horizon


def test_rollout_paths_are_walks_that_end_at_the_goal(rollout_problem):
    world, _, cell_rewards, values, start, goal, _ = rollout_problem
    features, paths = rollouts(
        world, cell_rewards, values, start, goal, noise_scale=1.0, rng=np.random.default_rng(1)
    )
    for path, feature in zip(paths, features, strict=True):
        visited = path[path >= 0]
        assert visited[0] == start and visited[-1] == goal and (visited[:-1] != goal).all()
        steps = np.abs(np.diff(world.coordinates(visited), axis=0)).sum(axis=1)
        assert (steps == 1).all()
        np.testing.assert_allclose(feature, world.cell_features[visited[1:]].sum(axis=0))


def test_noisy_rollouts_draw_one_step_after_another_and_need_a_generator(rollout_problem):
    world, rewards, cell_rewards, values, start, goal, horizon = rollout_problem
    stepwise = np.random.default_rng(1)
    noise = np.stack([stepwise.standard_normal((len(rewards), 4)) for _ in range(horizon)])
    drawn = rollouts(world, cell_rewards, values, start, goal, noise_scale=1.0,
                     rng=np.random.default_rng(1))
    given_noise = rollouts(world, cell_rewards, values, start, goal, noise_scale=1.0,
                           noise=noise)
    for a, b in zip(drawn, given_noise, strict=True):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="^rng: got None; allowed: "):
        rollouts(world, cell_rewards, values, start, goal, noise_scale=1.0)
    with pytest.raises(ValueError, match="^rng: got None; allowed: "):
        plan(world, rewards, start, goal, horizon, noise_scale=1.0, n_noisy=1)


@pytest.fixture(scope="module")
def small_set():
    train, _ = make_gridworlds(
        n_train=1, n_test=1, height=10, width=10, n_pairs=3, min_pair_distance=5,
        seed=11,
    )
    rewards = random_rewards(np.random.default_rng(2), 200)
    library = trajectory_library(
        train[0], 0, rewards, detour=4, noise_scale=0.5, n_noisy=2, rng=np.random.default_rng(3)
    )
    return rewards, library.ordered_by_features()


def test_every_planned_trajectory_is_optimal_in_its_set(small_set):
    rewards, xi = small_set
    values = rewards @ xi.features.T
    planned = values[np.arange(len(rewards)), xi.optimal]
    assert (planned >= values.max(axis=1) - 1e-9).all()


def test_trajectory_set_is_deduplicated_and_holds_noisy_trajectories(small_set):
    rewards, xi = small_set
    assert len(np.unique(np.round(xi.features, 9), axis=0)) == len(xi.features)
    assert len(xi.features) > len(np.unique(xi.optimal))


@pytest.mark.parametrize("decimals", [9, 0])  # 0: rows tie after rounding
def test_ordering_by_features_permutes_rows_and_keeps_paths_and_optima(decimals):
    """``ordered_by_features`` is a permutation of the rows (each path keeps its features, each
    reward its optimal features) into the lexicographic order of the rounded features."""
    train, _ = make_gridworlds(
        n_train=1, n_test=1, height=10, width=10, n_pairs=2, min_pair_distance=5, seed=4,
    )
    rewards = random_rewards(np.random.default_rng(5), 120)
    library = trajectory_library(train[0], 1, rewards, detour=4, noise_scale=0.5, n_noisy=2,
                                 rng=np.random.default_rng(6))
    ordered = library.ordered_by_features(decimals)
    assert len(ordered) == len(library) > 2
    rows = {tuple(path): i for i, path in enumerate(library.paths.tolist())}
    assert len(rows) == len(library)  # distinct paths: each ordered row names one original row
    permutation = np.array([rows[tuple(path)] for path in ordered.paths.tolist()])
    np.testing.assert_array_equal(np.sort(permutation), np.arange(len(library)))
    np.testing.assert_array_equal(ordered.features, library.features[permutation])
    np.testing.assert_array_equal(ordered.optimal_features, library.optimal_features)
    np.testing.assert_array_equal(ordered.paths[ordered.optimal], library.paths[library.optimal])
    # the order: the rounded features, compared as tuples (ties keep the planning order)
    reference = sorted(range(len(library)),
                       key=lambda i: tuple(np.round(library.features[i], decimals)))
    np.testing.assert_array_equal(permutation, reference)
    assert ordered.world is library.world
    assert (ordered.start, ordered.goal, ordered.horizon) == (
        library.start, library.goal, library.horizon)


def test_planning_is_deterministic_given_the_seed():
    def build():
        train, test = make_gridworlds(
            n_train=1, n_test=1, height=9, width=9, n_pairs=2, min_pair_distance=4,
            seed=7,
        )
        rewards = random_rewards(np.random.default_rng(0), 50)
        xi = trajectory_library(
            test[0], 1, rewards, detour=3, noise_scale=0.3, n_noisy=1,
            rng=np.random.default_rng(9),
        ).ordered_by_features()
        return test[0], xi

    (world_a, xi_a), (world_b, xi_b) = build(), build()
    np.testing.assert_array_equal(world_a.colours, world_b.colours)
    np.testing.assert_array_equal(xi_a.features, xi_b.features)
    np.testing.assert_array_equal(xi_a.optimal, xi_b.optimal)


@pytest.mark.parametrize("colouring", ["regions", "smooth"])
def test_worlds_differ_and_colours_stay_in_the_unit_cube(colouring):
    train, test = make_gridworlds(
        n_train=2, n_test=2, height=12, width=12, n_pairs=3, min_pair_distance=6, seed=0,
        colouring=colouring, n_regions=5, smoothness=2.0,
    )
    worlds = train + test
    assert len({w.colours.tobytes() for w in worlds}) == 4
    for world in worlds:
        assert world.colours.min() >= 0.0 and world.colours.max() <= 1.0
        distinct = len(np.unique(world.cell_features, axis=0))
        assert distinct <= 5 if colouring == "regions" else distinct == 144
        starts, goals = world.start_goal_pairs.T
        assert all(manhattan(world, s, g) >= 6 for s, g in zip(starts, goals, strict=True))


@pytest.mark.parametrize(
    "call",
    [
        lambda: colour_field(1, 5, 1.0, np.random.default_rng(0)),
        lambda: colour_field(5, 5, -1.0, np.random.default_rng(0)),
        lambda: colour_regions(5, 5, 0, np.random.default_rng(0)),
        lambda: make_gridworlds(n_train=1, n_test=1, height=5, width=5, n_pairs=1,
                                min_pair_distance=2, seed=0, colouring="stripes"),
        lambda: sample_start_goal_pairs(3, 3, 5, 10, np.random.default_rng(0)),
        lambda: plan(tiny_world(0), np.ones((1, 3)), 0, 8, 1),
    ],
)
def test_bad_input_raises_a_value_error(call):
    with pytest.raises(ValueError):
        call()


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"detour": -1}, "^detour: got -1; allowed: an integer >= 0$"),
        ({"detour": 1.5}, "^detour: got 1.5; allowed: an integer >= 0$"),
        ({"noise_scale": -0.5}, "^noise_scale: got -0.5; allowed: a finite number >= 0$"),
        ({"noise_scale": float("inf")}, "^noise_scale: got inf; allowed: a finite number >= 0$"),
        ({"noise_scale": True}, "^noise_scale: got True; allowed: a finite number >= 0$"),
        ({"n_noisy": -2}, "^n_noisy: got -2; allowed: an integer >= 0$"),
    ],
)
def test_a_trajectory_set_s_arguments_are_refused_in_one_line_before_any_planning(
        arguments, message):
    with pytest.raises(ValueError, match=message):
        check_trajectory_set(**arguments)
    world, _ = make_gridworlds(n_train=1, n_test=1, height=5, width=5, n_pairs=1,
                               min_pair_distance=2, seed=0)
    # the library's own entry point refuses the same arguments with the same line
    with pytest.raises(ValueError, match=message):
        trajectory_library(world[0], 0, np.eye(3), **{"detour": 1, **arguments})
