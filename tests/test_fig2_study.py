"""The Figure 2 stages on synthetic pools: constraints and query scores against brute force."""

from __future__ import annotations

import numpy as np
import pytest

from rrc.choice import TIE_TOLERANCE
from rrc.envs.arm_planning import plan, trajectory_distances
from rrc.envs.arm_study import (
    STAGES,
    Study,
    all_plan_like,
    comparison_scores,
    d1_candidates,
    improvement_scores,
    planned_choices,
    proxy_mask,
    proxy_stage,
    run_stages,
    search_true_theta,
)
from rrc.reward_space import octant

PROXY = np.ones(3) / np.sqrt(3)


def synthetic_study(seed: int, n_thetas: int = 150, n_trajectories: int = 12) -> Study:
    rng = np.random.default_rng(seed)
    thetas = octant(n_thetas)
    features = [rng.random((n_trajectories, 3)) for _ in range(4)]
    distances = [trajectory_distances(rng.random((n_trajectories, 3, 7))) for _ in range(4)]
    return Study(thetas, features, planned_choices(thetas, features), distances, (0, 1), (2, 3),
                 PROXY)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_proxy_set_is_the_brute_force_constraint(seed):
    study = synthetic_study(seed)
    proxies = np.vstack([study.thetas, PROXY])
    expected = []
    for theta in study.thetas:
        keep = True
        for e in study.training:
            features = study.pool_features[e]
            costs = np.array([theta @ features[plan(p, features)[0]] for p in proxies])
            scale = max(abs(costs.min()), abs(costs[-1]))  # TIE_TOLERANCE's rule: own scale
            keep &= costs[-1] - costs.min() <= TIE_TOLERANCE * scale
        expected.append(keep)
    mask = proxy_mask(study.thetas, [study.pool_features[e] for e in study.training], PROXY)
    np.testing.assert_array_equal(mask, expected)


def test_improvement_scores_match_a_loop():
    study = synthetic_study(3)
    mask = np.zeros(len(study.thetas), dtype=bool)
    mask[::3] = True
    features, distances = study.pool_features[0], study.distances[0]
    scores = improvement_scores(study.thetas, mask, features, distances)
    feasible = study.thetas[mask]
    for nominal in range(len(features)):
        kept = []
        for human in feasible:
            costs = features @ human
            better = np.flatnonzero(costs < costs[nominal])
            improved = better[np.argmin(distances[nominal, better])] if better.size else nominal
            kept.append(sum(t @ features[improved] <= t @ features[nominal] for t in feasible))
        np.testing.assert_allclose(scores[nominal], np.mean(kept))


def test_comparison_scores_match_a_loop():
    study = synthetic_study(4)
    mask = np.arange(len(study.thetas)) % 2 == 0
    features = study.pool_features[1]
    scores = comparison_scores(study.thetas, mask, features)
    feasible = study.thetas[mask]
    for a in range(len(features)):
        for b in range(len(features)):
            first = sum(t @ features[a] <= t @ features[b] for t in feasible)
            second = sum(t @ features[b] <= t @ features[a] for t in feasible)
            assert scores[a, b] == max(first, second)


@pytest.mark.parametrize("seed", range(6))
def test_stages_nest_and_always_keep_the_true_theta(seed):
    study = synthetic_study(seed)
    feasible = proxy_stage(study)
    candidates = np.flatnonzero(d1_candidates(study, feasible))
    if candidates.size == 0:
        pytest.skip("no D-1 candidate in this synthetic study")
    true_index = int(candidates[0])
    result = run_stages(study, true_index)
    previous = np.ones(len(study.thetas), dtype=bool)
    for stage in STAGES:
        mask = result.masks[stage]
        assert not np.any(mask & ~previous)  # each stage only removes
        assert mask[true_index]  # the human answers for theta*, so theta* stays
        previous = mask
    improvement, comparison = result.queries
    assert improvement.environment in study.training and comparison.environment in study.training


def test_search_reports_the_conditions_of_its_choice():
    for seed in range(12):
        study = synthetic_study(seed)
        search = search_true_theta(study)
        table = search.candidates
        if search.true_index < 0:
            continue
        row = int(np.flatnonzero(table["theta_index"] == search.true_index)[0])
        result = run_stages(study, search.true_index)
        counts = [int(result.masks[stage].sum()) for stage in STAGES]
        assert counts == [table[f"{stage}_count"][row] for stage in STAGES]
        final = all_plan_like(study.choices, result.masks["comparison"], search.true_index)
        assert final == table["all_true_trajectories"][row]
        assert search.passed == bool(table["shrinks"][row] and final)
        if search.passed:  # the ranking: each stage needed first, then the largest regret
            qualifying = table["shrinks"] & table["all_true_trajectories"]
            several = table["improvement_leaves_several"]
            assert several[row] == several[qualifying].any()
            peers = qualifying & (several == several[row])
            assert table["proxy_test_regret"][row] == table["proxy_test_regret"][peers].max()


@pytest.mark.parametrize("scale", [0.55, 1.0, 40.0])
def test_d4_the_proxy_scale_does_not_change_the_proxy_set(scale):
    study = synthetic_study(5)
    training = [study.pool_features[e] for e in study.training]
    np.testing.assert_array_equal(proxy_mask(study.thetas, training, scale * PROXY),
                                  proxy_mask(study.thetas, training, PROXY))


def test_d2_improvement_and_comparison_keep_the_lower_cost_side():
    study = synthetic_study(6)
    thetas, features = study.thetas, study.pool_features
    true_index = int(np.flatnonzero(proxy_stage(study))[0])
    result = run_stages(study, true_index)
    improvement, comparison = result.queries
    improved = features[improvement.environment][improvement.answer]
    nominal = features[improvement.environment][improvement.shown[0]]
    np.testing.assert_array_equal(
        result.masks["improvement"], result.masks["proxy"] & (thetas @ improved <= thetas @ nominal)
    )
    preferred = features[comparison.environment][comparison.answer]
    rejected = [t for t in comparison.shown if t != comparison.answer][0]
    rejected = features[comparison.environment][rejected]
    np.testing.assert_array_equal(
        result.masks["comparison"],
        result.masks["improvement"] & (thetas @ preferred <= thetas @ rejected),
    )
    assert thetas[true_index] @ preferred <= thetas[true_index] @ rejected
