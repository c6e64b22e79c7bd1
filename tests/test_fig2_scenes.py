"""The Figure 2 scene search (pipelines.fig2.scenes): placements, perturbations, the story's
criteria, a tiny search."""

from __future__ import annotations

import numpy as np
import pytest

from pipelines.fig2.scenes import (
    CRITERIA,
    OptimizerSettings,
    PlacementBox,
    SearchSettings,
    perturb,
    search_scenes,
)
from rrc.envs.arm.features import ArmEnvironment

START = np.array([-1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8])
GOAL = np.array([1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8])
BODY, ARM = [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]
ENVIRONMENTS = [
    ArmEnvironment("a", 0.05, [0.6, -1.0, 0.0], BODY, START, GOAL),
    ArmEnvironment("b", -0.2, [1.2, 0.0, 0.7], ARM, START, GOAL),
    ArmEnvironment("c", 0.0, [0.7, 0.1, 0.0], BODY, START, GOAL),
    ArmEnvironment("d", -0.1, [0.5, 0.0, 0.3], ARM, START, GOAL),
]
BOXES = [
    PlacementBox((-0.3, 0.1), (0.2, -1.3, 0.0), (1.0, -0.6, 0.0)),
    PlacementBox((-0.3, 0.1), (0.3, 0.0, 0.5), (1.6, 0.0, 1.0)),
    PlacementBox((-0.3, 0.1), (0.5, -0.35, 0.0), (1.0, 0.35, 0.0)),
    PlacementBox((-0.3, 0.1), (0.3, 0.0, 0.05), (0.9, 0.0, 0.45)),
]
TINY_OPTIMIZER = OptimizerSettings(n_waypoints=4, max_iterations=10, feature_tolerance=1e-3,
                                   detours=np.array([[0.0, -0.5, 0.0, 0.6, 0.0, -0.3, 0.0]]))
TINY_SEARCH = SearchSettings(n_candidates=2, pool_sizes=(2, 3), n_finalists=1,
                             n_screen_perturbations=1, n_perturbations=1, perturbation=0.02,
                             min_proxy_fraction=0.0, n_thetas=60)


def test_placements_are_sampled_in_the_box_rounded_and_from_the_generator():
    box = BOXES[2]
    first = box.sample(ENVIRONMENTS[2], 20, np.random.default_rng(3))
    again = box.sample(ENVIRONMENTS[2], 20, np.random.default_rng(3))
    for env, copy in zip(first, again, strict=True):
        assert env.table_height == copy.table_height
        np.testing.assert_array_equal(env.human_position, copy.human_position)
        assert -0.3 - 1e-9 <= env.table_height <= 0.1 + 1e-9
        assert np.all(env.human_position >= np.array(box.human_low) - 1e-9)
        assert np.all(env.human_position <= np.array(box.human_high) + 1e-9)
        np.testing.assert_allclose(env.human_position * 100, np.round(env.human_position * 100),
                                   atol=1e-9)
        np.testing.assert_array_equal(env.human_axis, ENVIRONMENTS[2].human_axis)
        np.testing.assert_array_equal(env.start, START)
    with pytest.raises(ValueError, match="human_low"):
        PlacementBox((0.0, 0.1), (1.0, 0.0, 0.0), (0.0, 0.0, 0.0))


@pytest.mark.parametrize("environment", ENVIRONMENTS[:2])
def test_a_perturbation_is_small_and_never_along_the_human_axis(environment):
    rng = np.random.default_rng(0)
    for _ in range(20):
        moved = perturb(environment, 0.02, rng)
        step = moved.human_position - environment.human_position
        assert abs(moved.table_height - environment.table_height) <= 0.02
        assert np.all(np.abs(step) <= 0.02 + 1e-12)
        assert abs(step @ environment.human_axis) < 1e-12
    unmoved = perturb(environment, 0.0, rng)
    np.testing.assert_array_equal(unmoved.human_position, environment.human_position)


@pytest.fixture(scope="module")
def tiny_search():
    return search_scenes(ENVIRONMENTS, BOXES, (0, 1), (2, 3), np.ones(3), TINY_OPTIMIZER,
                         TINY_SEARCH, np.random.default_rng(7))


def test_a_tiny_search_reports_consistent_tables(tiny_search):
    search = tiny_search
    sizes = TINY_SEARCH.pool_sizes
    # the incumbents are candidate 0, and the chosen scenes are sampled candidates
    placements = {(row["environment"], row["candidate"]): row for row in search.candidates}
    for env in ENVIRONMENTS:
        assert placements[(env.name, 0)]["table_height"] == env.table_height
    chosen = [row for row in search.finalists if row["chosen"]]
    assert len(chosen) == 1
    for env, c in zip(search.environments, chosen[0]["scene_set"], strict=True):
        assert placements[(env.name, c)]["table_height"] == env.table_height
    # every finalist: unperturbed and perturbed, at every pool size
    runs = TINY_SEARCH.n_finalists * (1 + TINY_SEARCH.n_perturbations) * len(sizes)
    assert len(search.robustness) == runs
    for row in search.robustness:
        assert row["passed"] == all(row[name] for name in CRITERIA)
        assert row["pool_size"] in sizes
        if row["shrinks"]:
            assert row["proxy_count"] > row["improvement_count"] > row["comparison_count"] > 0
    # the screen (the story from per-environment parts) agrees with the story of the pipeline
    screened = {(tuple(row["scene_set"]), row["pool_size"]): row for row in search.screen
                if row["perturbation"] == 0}
    assert len(screened) == TINY_SEARCH.n_candidates ** 4 * len(sizes)
    for row in search.robustness:
        if row["perturbation"] == 0:
            screen_row = screened[(tuple(row["scene_set"]), row["pool_size"])]
            assert screen_row["passed"] == row["passed"]
            assert screen_row["proxy_count"] == row["proxy_count"]
    for row in search.robustness:
        moves = [value for key, value in row.items() if key.endswith("_move")]
        assert len(moves) == 4 and max(moves) <= TINY_SEARCH.perturbation + 1e-12
        assert (max(moves) == 0) == (row["perturbation"] == 0)
    outcomes = [row["passed"] for row in search.robustness
                if row["finalist"] == chosen[0]["finalist"]]
    assert search.passed == all(outcomes)
    assert chosen[0]["pass_rate"] == pytest.approx(np.mean(outcomes))


def test_the_search_is_reproducible_from_its_seed(tiny_search):
    again = search_scenes(ENVIRONMENTS, BOXES, (0, 1), (2, 3), np.ones(3), TINY_OPTIMIZER,
                          TINY_SEARCH, np.random.default_rng(7))
    assert again.screen == tiny_search.screen
    assert again.robustness == tiny_search.robustness
    for env, copy in zip(again.environments, tiny_search.environments, strict=True):
        assert env.table_height == copy.table_height
        np.testing.assert_array_equal(env.human_position, copy.human_position)


def test_bad_search_settings_are_clear_errors():
    with pytest.raises(ValueError, match="pool_sizes"):
        SearchSettings(pool_sizes=())
    with pytest.raises(ValueError, match="min_proxy_fraction"):
        SearchSettings(min_proxy_fraction=1.0)
    with pytest.raises(ValueError, match="boxes"):
        search_scenes(ENVIRONMENTS, BOXES[:3], (0, 1), (2, 3), np.ones(3), TINY_OPTIMIZER,
                      TINY_SEARCH, np.random.default_rng(0))
