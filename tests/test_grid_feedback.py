"""rrc.envs.gridworld.feedback: each grounding (D-21) against a hand computation on a tiny
world, the libraries against the planner, and candidates of every kind scored finite."""

from __future__ import annotations

import numpy as np
import pytest

from rrc.belief import GridBelief
from rrc.envs.gridworld import GridWorld, make_gridworlds
from rrc.envs.gridworld.feedback import GROUNDED_KINDS, GridFeedbackEnvironment
from rrc.envs.gridworld.planning import TrajectoryLibrary, Walk, manhattan, plan, trajectory_library
from rrc.feedback import Feedback
from rrc.reward_space import fibonacci_sphere
from rrc.selection import (
    InformationGain,
    QueryBatch,
    SoftVolumeRemoval,
    best_query,
    candidate_queries,
)

# A 2 x 3 world, cells   0 1 2
#                        3 4 5
RED, GREEN, BLUE, DARK_BLUE, GREY = (1, 0, 0), (0, 1, 0), (0, 0, 1), (0, 0, 0.5), (0.5, 0.5, 0.5)
CELL_COLOURS = np.array([RED, GREEN, BLUE, RED, DARK_BLUE, GREY], dtype=float)
PATHS = {"A": (0, 1, 2, 5), "B": (0, 3, 4, 5), "C": (0, 1, 4, 5)}


def colour(*cells):
    return CELL_COLOURS[list(cells)].sum(axis=0)


FEATURES = {"A": colour(1, 2, 5), "B": colour(3, 4, 5), "C": colour(1, 4, 5)}


@pytest.fixture
def env():
    world = GridWorld("tiny", CELL_COLOURS.reshape(2, 3, 3), np.array([[0, 5]]))
    paths = np.array([PATHS[name] for name in "ABC"])
    features = np.stack([FEATURES[name] for name in "ABC"])
    library = TrajectoryLibrary(world, 0, 5, 3, paths, features)
    return GridFeedbackEnvironment(library, n_corrections=2, segment_length=2)


def walk(name):
    return Walk(PATHS[name])


def test_a_walk_counts_moves_and_slices_by_moves():
    path = walk("A")
    assert len(path) == 3
    assert path[1:3].cells == (1, 2, 5)
    assert path[0:1].cells == (0, 1)
    with pytest.raises(ValueError, match="sliced by moves"):
        path[::2]


def test_features_are_the_colours_of_the_entered_cells(env):
    for name in "ABC":
        np.testing.assert_array_equal(env.trajectory_features(walk(name)), FEATURES[name])
    # a walk outside the library is summed from its cells
    np.testing.assert_array_equal(env.trajectory_features(Walk((0, 3, 0))), colour(3, 0))


def test_demonstration_and_comparison_are_library_paths(env):
    demonstration = Feedback.demonstration(env)
    np.testing.assert_array_equal(demonstration.choice_features,
                                  np.stack([FEATURES[n] for n in "ABC"]))
    comparison = Feedback.comparison(env, [walk("C"), walk("A")])
    np.testing.assert_array_equal(comparison.choice_features, [FEATURES["C"], FEATURES["A"]])


def test_corrections_are_the_robot_path_then_its_nearest_paths(env):
    # A visits {0, 1, 2, 5}; C differs in cells 2 and 4 (2), B in 1, 2, 3, 4 (4)
    assert [w.cells for w in env.deformations(walk("A"))] == [PATHS["A"], PATHS["C"]]
    env.n_corrections = 3
    correction = Feedback.correction(env, walk("A"))
    np.testing.assert_array_equal(correction.choice_features,
                                  [FEATURES["A"], FEATURES["C"], FEATURES["B"]])


def test_off_stops_and_holds_the_cell_to_the_end(env):
    assert env.stopped(walk("A"), 1).cells == (0, 1, 1, 1)
    off = Feedback.off(env, walk("A"), 2)
    np.testing.assert_array_equal(off.choice_features,
                                  [colour(1) + 2 * colour(2), FEATURES["A"]])
    assert off.labels == ("off", "continue")
    with pytest.raises(ValueError, match="off: time: got .*; allowed: a stop time"):
        env.stopped(walk("A"), 4)


def test_reward_punishment_expects_a_uniform_library_path(env):
    feedback = Feedback.reward_punishment(env, walk("B"), env.all_trajectories())
    expected = (FEATURES["A"] + FEATURES["B"] + FEATURES["C"]) / 3
    np.testing.assert_allclose(feedback.choice_features, [FEATURES["B"], expected])


def test_credit_assignment_offers_every_stretch_of_the_robot_path(env):
    feedback = Feedback.credit_assignment(env, walk("A"), 2)
    np.testing.assert_array_equal(feedback.choice_features, [colour(1, 2), colour(2, 5)])


def test_language_grounds_through_and_avoid_uniformly_over_consistent_paths(env):
    # colours in np.unique's order: dark blue 0, blue 1, green 2, grey 3, red 4. Every path
    # enters grey (left out); red is entered by B only (the start's red is not entered).
    expected = {
        "through 0": "BC", "avoid 0": "A", "through 1": "A", "avoid 1": "BC",
        "through 2": "AC", "avoid 2": "B", "through 4": "B", "avoid 4": "AC",
    }
    assert sorted(env.utterances()) == sorted(expected)
    for utterance, names in expected.items():
        assert [w.cells for w in env.trajectories_for(utterance)] == [PATHS[n] for n in names]
    language = Feedback.language(env, ["through 2", "avoid 1"])
    np.testing.assert_allclose(language.choice_features, [
        (FEATURES["A"] + FEATURES["C"]) / 2, (FEATURES["B"] + FEATURES["C"]) / 2])
    for unknown in ("through 3", 2):  # grey tells no paths apart; not a string
        with pytest.raises(ValueError, match="^utterance: got .*; allowed: one of"):
            env.trajectories_for(unknown)


def test_proxy_rewards_ground_in_their_best_library_path(env):
    proxies = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    feedback = Feedback.proxy_reward(env, proxies)
    # red: B (1.5); green: A and C tie at 1.5, the first (A) is taken; blue: A (1.5)
    np.testing.assert_array_equal(feedback.choice_features,
                                  [FEATURES["B"], FEATURES["A"], FEATURES["A"]])


def test_the_robot_plans_with_the_posterior_mean(env):
    rewards = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    near_red = GridBelief.uniform(rewards).condition(np.log([0.9, 0.1]))
    assert env.robot_trajectory(near_red).cells == PATHS["B"]
    near_blue = GridBelief.uniform(rewards).condition(np.log([0.1, 0.9]))
    assert env.robot_trajectory(near_blue).cells == PATHS["A"]


def as_batches(candidates):
    """The candidates (QueryBatch and unanswered Feedback) as batches, in their order."""
    batches = []
    for candidate in candidates:
        if isinstance(candidate, QueryBatch):
            batches.append(candidate)
        else:
            assert isinstance(candidate, Feedback) and candidate.answer is None
            batches += QueryBatch.from_feedback([candidate])
    return batches


def kind_features(batches, kind):
    """``[query][choice, feature]`` of every candidate of ``kind``."""
    return [batch.groundings[choices] for batch in as_batches(batches) if batch.kind == kind
            for choices in batch.choices]


def test_batched_candidates_equal_the_feedback_constructors(env):
    rewards = np.array([[0.0, 0.0, 1.0]])  # the robot plans A
    env = GridFeedbackEnvironment(env.library, n_corrections=2, segment_length=2,
                                  proxies=rewards)
    batches = candidate_queries([env], GROUNDED_KINDS, GridBelief.uniform(rewards), beta=2.0,
                                max_candidates=3)
    robot = walk("A")
    expected = {
        "off": [Feedback.off(env, robot, t).choice_features for t in (1, 2)],
        "reward_punishment": [Feedback.reward_punishment(
            env, robot, env.all_trajectories()).choice_features],
        "credit_assignment": [Feedback.credit_assignment(env, robot, 2).choice_features],
        "correction": [Feedback.correction(env, robot).choice_features],
        "demonstration": [Feedback.demonstration(env).choice_features],
        "proxy_reward": [Feedback.proxy_reward(env, rewards).choice_features],
        "language": [Feedback.language(env, env.utterances()).choice_features],
    }
    for kind, features in expected.items():
        found = kind_features(batches, kind)
        assert len(found) == len(features), kind
        for got, want in zip(found, features, strict=True):  # the constructor itself
            np.testing.assert_array_equal(got, want, err_msg=kind)
    off = next(batch for batch in as_batches(batches) if batch.kind == "off")
    for time, query in enumerate(off, start=1):  # the stop time is the stopped path's row
        assert query.shown == (time, 0)
        np.testing.assert_array_equal(query.choice_features,
                                      Feedback.off(env, robot, time).choice_features)
    pairs = kind_features(batches, "comparison")
    assert len(pairs) == 3  # every pair of the three paths
    assert all(batch.beta == 2.0 and batch.source == 0 for batch in batches)


def test_unknown_kinds_and_missing_proxies_are_refused(env):
    belief = GridBelief.uniform(np.eye(3))
    with pytest.raises(ValueError, match="improvement"):
        candidate_queries([env], ["improvement"], belief, beta=1.0, max_candidates=3)
    with pytest.raises(ValueError, match="proxies"):
        candidate_queries([env], ["proxy_reward"], belief, beta=1.0, max_candidates=3)


@pytest.fixture(scope="module")
def planned():
    (world, *_), _ = make_gridworlds(n_train=1, n_test=1, height=9, width=9, n_pairs=2,
                                     min_pair_distance=5, seed=2)
    rewards = fibonacci_sphere(80)
    library = trajectory_library(world, 1, rewards, detour=4, noise_scale=0.5, n_noisy=2,
                                 rng=np.random.default_rng(0))
    return world, rewards, library


def test_library_paths_are_walks_from_start_to_goal_with_their_features(planned):
    _, _, library = planned
    width = library.world.shape[1]
    for index in range(len(library)):
        cells = library.walk(index).cells
        assert cells[0] == library.start and cells[-1] == library.goal
        assert library.goal not in cells[:-1] and len(cells) - 1 <= library.horizon
        rows, columns = np.divmod(np.array(cells), width)
        assert (np.abs(np.diff(rows)) + np.abs(np.diff(columns)) == 1).all()
        np.testing.assert_allclose(
            library.world.cell_features[list(cells[1:])].sum(axis=0), library.features[index])
    assert len(np.unique(np.round(library.features, 9), axis=0)) == len(library)


def test_library_holds_every_reward_optimal_trajectory(planned):
    world, rewards, library = planned
    optimal = trajectory_library(world, 1, rewards, detour=4, noise_scale=0.0, n_noisy=0,
                                 rng=np.random.default_rng(0)).ordered_by_features()
    best = (rewards @ library.features.T).max(axis=1)
    np.testing.assert_allclose(best, np.einsum("rf,rf->r", rewards, optimal.optimal_features))
    # the noisy library's own optimal rows are the rewards' best paths too
    np.testing.assert_allclose(best, np.einsum("rf,rf->r", rewards, library.optimal_features))
    # without noise, the library is exactly the planner's optimal trajectories, deduplicated,
    # in planning order (the first of each feature vector)
    exact = trajectory_library(world, 1, rewards, detour=4)
    start, goal = (int(cell) for cell in world.start_goal_pairs[1])
    planned_features, _ = plan(world, rewards, start, goal, manhattan(world, start, goal) + 4)
    rounded = np.round(planned_features, 9)
    _, first = np.unique(rounded, axis=0, return_index=True)
    np.testing.assert_array_equal(np.round(exact.features, 9), rounded[np.sort(first)])
    assert {tuple(np.round(f, 9)) for f in exact.features} == {
        tuple(np.round(f, 9)) for f in optimal.features}


def test_credit_and_reward_punishment_candidates_are_their_constructors(planned):
    _, rewards, library = planned
    env = GridFeedbackEnvironment(library, segment_length=3)
    for reward in rewards[::9]:
        belief = GridBelief.uniform(reward[None])  # the robot plans for this reward
        credit, sign = candidate_queries([env], ["credit_assignment", "reward_punishment"],
                                         belief, beta=3.0, max_candidates=1)
        robot = env.robot_trajectory(belief)
        for candidate, built in (
                (credit, Feedback.credit_assignment(env, robot, min(3, len(robot)), beta=3.0)),
                (sign, Feedback.reward_punishment(env, robot, env.all_trajectories(), beta=3.0))):
            np.testing.assert_array_equal(candidate.choice_features, built.choice_features)
            assert (candidate.kind, candidate.labels, candidate.beta) == (
                built.kind, built.labels, built.beta)


@pytest.mark.parametrize("scorer", [InformationGain(), SoftVolumeRemoval()],
                         ids=["information_gain", "soft_volume_removal"])
def test_candidates_of_every_kind_score_finite(planned, scorer):
    _, rewards, library = planned
    env = GridFeedbackEnvironment(library, n_corrections=5, segment_length=3,
                                  proxies=rewards[::11])
    rng = np.random.default_rng(1)
    belief = GridBelief.uniform(rewards).condition(rng.normal(size=len(rewards)) * 3)
    candidates = candidate_queries([env, env], GROUNDED_KINDS, belief, beta=5.0,
                                   max_candidates=6)
    assert {candidate.kind for candidate in candidates} == set(GROUNDED_KINDS)
    kept, weights = scorer.support(belief)
    for batch in as_batches(candidates):
        scores = scorer(batch, batch.values(rewards)[kept], weights)
        assert scores.shape == (len(batch),) and np.isfinite(scores).all(), batch.kind
        assert (scores >= -1e-12).all()
    for kind in GROUNDED_KINDS:
        of_kind = [c for c in candidates if c.kind == kind]
        query, score = best_query(of_kind, belief, scorer)
        assert query.kind == kind and np.isfinite(score)
        assert isinstance(query, Feedback) and query.answer is None and query.source in (0, 1)
        # a candidate given as a Feedback comes back as that very object
        loose = [c for c in of_kind if isinstance(c, Feedback)]
        assert not loose or any(query is c for c in loose), kind


def test_selection_answers_through_the_chosen_query_set(planned):
    _, rewards, library = planned
    env = GridFeedbackEnvironment(library)
    flat = GridBelief.uniform(rewards)
    batches = candidate_queries([env, env], ["comparison", "demonstration"], flat,
                                beta=5.0, max_candidates=4)
    assert [b.source for b in batches] == [0, 1, 0, 1]
    assert isinstance(batches[0], QueryBatch) and batches[0].pair_candidates is not None
