"""The lava gridworld: parsing, features, the Figure 5 scenes, planning against enumeration."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipelines import lava_scenes
from rrc import meta
from rrc.envs.gridworld import lava
from rrc.reward_space import circle

SCENES = lava_scenes.figure5_scenes()


def reward_at(degrees: float) -> np.ndarray:
    angle = np.radians(degrees)
    return np.array([np.cos(angle), np.sin(angle)])


def test_layout_parsing_finds_start_goal_and_lava():
    layout = lava.layout_from_rows("tiny", ["S.L", "..G"], horizon=4)
    assert layout.start == (0, 0) and layout.goal == (1, 2) and layout.shape == (2, 3)
    assert layout.lava.sum() == 1 and layout.lava[0, 2]
    progress = layout.progress()
    assert progress[layout.goal] == 1.0 and progress[layout.start] == 0.0


@pytest.mark.parametrize(
    ("rows", "horizon", "message"),
    [
        (["S.", "G"], 3, "equal length"),
        (["S.X", "..G"], 3, "unknown map symbols"),
        (["S..", "..."], 3, "exactly one 'G'"),
        (["SS.", "..G"], 3, "exactly one 'S'"),
        (["S..", "..G"], 0, "horizon: got 0; allowed"),
    ],
)
def test_bad_layouts_raise_a_clear_error(rows, horizon, message):
    with pytest.raises(ValueError, match=message):
        lava.layout_from_rows("bad", rows, horizon)


def test_waypoints_make_a_connected_path_and_reject_diagonals():
    path = lava.path_from_waypoints([(2, 0), (2, 1), (0, 1), (0, 3)])
    assert (np.abs(np.diff(path, axis=0)).sum(axis=1) == 1).all()
    assert tuple(path[-1]) == (0, 3) and len(path) == 1 + 1 + 2 + 2
    with pytest.raises(ValueError, match="share neither a row nor a column"):
        lava.path_from_waypoints([(0, 0), (1, 1)])


def test_features_count_lava_steps_and_final_progress():
    layout = lava.layout_from_rows("strip", ["SLLG"], horizon=5)
    through = lava.path_from_waypoints([(0, 0), (0, 3)])
    np.testing.assert_allclose(lava.trajectory_features(layout, through), [1.0, 2.0])
    # Held in lava for the rest of the horizon: every step on lava counts.
    stuck = lava.path_from_waypoints([(0, 0), (0, 1)])
    np.testing.assert_allclose(lava.trajectory_features(layout, stuck), [1 / 3, 5.0])
    with pytest.raises(ValueError, match="exceeds the horizon"):
        lava.trajectory_features(layout, np.array([[0, 0], [0, 1]] * 4))
    with pytest.raises(ValueError, match="one cell at a time"):
        lava.trajectory_features(layout, np.array([[0, 0], [0, 2]]))
    with pytest.raises(ValueError, match=r"path: got a path from \(0, 1\); allowed: a path "
                                         r"from the start \(0, 0\)"):
        lava.trajectory_features(layout, np.array([[0, 1]]))


def test_off_grounding_stops_before_lava_and_continue_is_the_robot_path():
    for scene in SCENES.values():
        off, correction = lava.feedback_types(scene)
        assert off.labels == ("off", "continue")
        stop_features, continue_features = off.choice_features
        assert stop_features[1] == 0.0 and stop_features[0] < 1.0
        np.testing.assert_allclose(
            continue_features, lava.trajectory_features(scene.layout, scene.robot_path)
        )
        assert continue_features[1] > 0, "the robot's own trajectory goes through lava"
        assert len(correction.choice_features) == len(scene.corrections)


def test_scene_geometry_matches_the_story_of_figure5():
    crossing = lava.feedback_types(SCENES["every_correction_crosses_lava"])[1].choice_features
    avoiding = lava.feedback_types(SCENES["a_correction_avoids_lava"])[1].choice_features
    assert (crossing[:, 1] > 0).all()
    assert ((avoiding[:, 1] == 0) & (avoiding[:, 0] == 1.0)).any()


@pytest.mark.parametrize(
    ("scene_name", "rational_type"),
    [("every_correction_crosses_lava", "off"), ("a_correction_avoids_lava", "correction")],
)
def test_rational_meta_choice_for_a_lava_averse_human(scene_name, rational_type):
    # A human who values the goal but dislikes lava more (-w_lava > 5/6 w_goal).
    types = lava.feedback_types(SCENES[scene_name])
    values = meta.type_values(reward_at(-60.0)[None], types)[0]
    assert types[int(values.argmax())].kind == rational_type


def enumerate_best_returns(layout, rewards):
    """Best return of every reward by trying every move sequence of the horizon."""
    best = np.full(len(rewards), -np.inf)
    for moves in itertools.product(range(len(lava.MOVES)), repeat=layout.horizon):
        cell, cells = np.array(layout.start), [np.array(layout.start)]
        for move in moves:
            cell = np.clip(cell + lava.MOVES[move], 0, np.array(layout.shape) - 1)
            cells.append(cell)
        features = lava.trajectory_features(layout, np.array(cells))
        best = np.maximum(best, rewards @ features)
    return best


@settings(max_examples=6, deadline=None)
@given(
    lava_cells=st.lists(st.tuples(st.integers(0, 1), st.integers(0, 2)), max_size=3),
    horizon=st.integers(2, 4),
)
def test_planning_agrees_with_enumerating_every_move_sequence(lava_cells, horizon):
    grid = [list("S.."), list("..G")]
    for row, col in lava_cells:
        if grid[row][col] == ".":
            grid[row][col] = "L"
    layout = lava.layout_from_rows("tiny", ["".join(row) for row in grid], horizon)
    rewards = circle(24)
    features, paths = lava.plan(layout, rewards)
    np.testing.assert_allclose(
        (rewards * features).sum(axis=1), enumerate_best_returns(layout, rewards), atol=1e-12
    )
    for features_of_reward, path in zip(features, paths, strict=True):
        np.testing.assert_allclose(lava.trajectory_features(layout, path), features_of_reward)


def test_regret_matrix_is_non_negative_with_zero_diagonal_and_matches_a_loop():
    rewards = circle(16)
    layouts = lava_scenes.held_out_layouts()
    regret = lava.regret_matrix(layouts, rewards)
    assert regret.shape == (16, 16) and (regret >= 0).all()
    np.testing.assert_allclose(np.diag(regret), 0.0, atol=1e-12)
    reference = np.zeros((16, 16))
    for layout in layouts:
        features, _ = lava.plan(layout, rewards)
        for t in range(16):
            for r in range(16):
                reference[t, r] += rewards[t] @ (features[t] - features[r]) / len(layouts)
    np.testing.assert_allclose(regret, np.clip(reference, 0, None), atol=1e-12)


def test_held_out_layouts_separate_lava_averse_rewards():
    # Among rewards that like the goal and dislike lava, the walls make some cross and some not,
    # so the regret depends on the ratio the feedback teaches.
    angles = np.radians(np.linspace(-85, -5, 17))
    rewards = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    crosses = [lava.plan(layout, rewards)[0][:, 1] > 0 for layout in lava_scenes.held_out_layouts()]
    # Sorted from strong to mild lava aversion: each informative layout switches to crossing once.
    switching = [c for c in crosses if c.any() and not c.all()]
    assert all((np.diff(c.astype(int)) >= 0).all() for c in switching)
    thresholds = {int(np.argmax(c)) for c in switching}
    assert len(thresholds) >= 2, "the layouts should put the crossing threshold at different ratios"


def test_planning_rejects_rewards_of_the_wrong_shape():
    with pytest.raises(ValueError, match=r"rewards: got shape \(3, 3\); allowed: \(reward, 2\)"):
        lava.plan(lava_scenes.held_out_layouts()[0], np.ones((3, 3)))


def _posteriors(scene_name, type_index, answer, beta0=10.0):
    rewards = circle(100)
    types = lava.feedback_types(SCENES[scene_name])
    likelihoods = {
        "naive": meta.naive_log_likelihood(rewards, types, type_index, answer),
        "metareasoning": meta.metareasoning_log_likelihood(rewards, types, type_index, answer,
                                                           beta0),
    }
    posteriors = {model: np.exp(ll - ll.max()) / np.exp(ll - ll.max()).sum()
                  for model, ll in likelihoods.items()}
    return rewards, posteriors


def test_turning_off_makes_the_metareasoning_robot_surer_that_lava_is_bad():
    # Appendix D.2: "where the person turns it off, the robot can be more confident that lava is
    # bad" -- the posterior mean lava weight after off is lower for the metareasoning robot.
    rewards, posterior = _posteriors("every_correction_crosses_lava", type_index=0, answer=0)
    assert posterior["metareasoning"] @ rewards[:, 1] < posterior["naive"] @ rewards[:, 1]


def test_not_turning_off_tells_the_metareasoning_robot_the_goal_matters():
    # "the fact that the person had the off option and did not use it informs the robot about
    # the importance of reaching the goal": after the lava-free correction, P(w_goal > 0) rises
    # for the metareasoning robot; the naive robot's corrections all reach the goal and say
    # nothing about it.
    rewards, posterior = _posteriors("a_correction_avoids_lava", type_index=1, answer=0)
    # Every correction reaches the goal, so the naive posterior is symmetric under reflecting
    # the goal weight (angle k -> 50 - k on the 100-point circle).
    mirrored = (50 - np.arange(100)) % 100
    np.testing.assert_allclose(posterior["naive"], posterior["naive"][mirrored], atol=1e-12)
    likes_goal = rewards[:, 0] > 0
    assert posterior["metareasoning"][likes_goal].sum() > posterior["naive"][likes_goal].sum()


# --- the random scene generator ----------------------------------------------------------------


@pytest.mark.parametrize("seed", range(25))
@pytest.mark.parametrize("k", [1, 2, 3, 5])
def test_random_scenes_are_valid_and_have_k_corrections(seed, k):
    scene = lava.random_scene(np.random.default_rng(seed), k)
    layout = scene.layout
    n_rows, n_cols = layout.shape
    # start and goal on opposite sides, on one row that is neither the top nor the bottom
    assert layout.start[1] == 0 and layout.goal[1] == n_cols - 1
    assert layout.start[0] == layout.goal[0] and 0 < layout.start[0] < n_rows - 1
    # the robot drives straight along that row, through lava
    assert (scene.robot_path[:, 0] == layout.start[0]).all()
    assert lava.trajectory_features(layout, scene.robot_path)[1] > 0
    # off stops it near the start, off the lava and short of the goal
    assert not layout.lava[scene.stop_cell] and scene.stop_step >= 1
    off_goal = lava.trajectory_features(layout, scene.off_path)
    assert off_goal[1] == 0 and off_goal[0] < 1
    # k distinct corrections, each a deformation that reaches the goal within the horizon
    assert len(scene.corrections) == k
    assert len({path.tobytes() for path in scene.corrections}) == k
    for path in scene.corrections:
        assert tuple(path[-1]) == layout.goal and len(path) - 1 <= layout.horizon
        assert not np.array_equal(path, scene.robot_path)
    types = lava.feedback_types(scene)
    assert types[1].choice_features.shape == (k, 2)


def test_random_scenes_are_seeded():
    first = lava.random_scene(np.random.default_rng(7), 3)
    again = lava.random_scene(np.random.default_rng(7), 3)
    other = lava.random_scene(np.random.default_rng(8), 3)
    same = [np.array_equal(a, b) for a, b in zip(first.corrections, again.corrections,
                                                  strict=True)]
    assert all(same) and np.array_equal(first.layout.lava, again.layout.lava)
    assert not (np.array_equal(first.layout.lava, other.layout.lava)
                and all(np.array_equal(a, b) for a, b in zip(first.corrections,
                                                             other.corrections, strict=True)))


def test_random_scenes_vary_around_and_through():
    # over many scenes, some corrections avoid lava and some cross it
    lava_steps = np.concatenate([
        lava.feedback_types(lava.random_scene(np.random.default_rng(seed), 3))[1]
        .choice_features[:, 1]
        for seed in range(30)
    ])
    assert (lava_steps == 0).any() and (lava_steps > 0).any()


def test_random_scene_goal_scale_scales_the_goal_feature():
    plain = lava.random_scene(np.random.default_rng(3), 2)
    scaled = lava.random_scene(np.random.default_rng(3), 2, goal_scale=2.5)
    np.testing.assert_allclose(scaled.layout.progress(), 2.5 * plain.layout.progress())


@pytest.mark.parametrize(("arguments", "match"), [
    ({"n_corrections": 0}, "n_corrections"),
    ({"n_corrections": 500}, "at most"),
    ({"n_corrections": 2, "rows": (2, 2)}, "at least 3 rows"),
    ({"n_corrections": 2, "spur_probability": 1.5}, "spur_probability"),
    ({"n_corrections": 2, "goal_scale": 0.0}, "goal_scale"),
])
def test_random_scene_rejects_bad_arguments(arguments, match):
    with pytest.raises(ValueError, match=match):
        lava.random_scene(np.random.default_rng(0), **arguments)


def test_scenes_from_specs_name_a_missing_field():
    with pytest.raises(ValueError, match="scene 'x': missing corrections"):
        lava.scenes_from_specs({"x": {"map": ["S.G"], "robot": [[0, 0], [0, 2]],
                                      "stop_step": 1}}, horizon=4)
