"""The Figure 2 stages (pipelines.fig2.study) on synthetic pools: constraints, the selected
queries and their scores against brute force."""

from __future__ import annotations

import numpy as np
import pytest

from pipelines.fig2.study import (
    STAGES,
    MinimalEdit,
    Study,
    all_plan_like,
    comparison_query,
    d1_candidates,
    improvement_query,
    planned_choices,
    proxy_mask,
    proxy_stage,
    run_stages,
    search_true_theta,
)
from rrc.choice import TIE_TOLERANCE
from rrc.envs.arm.planning import plan, trajectory_distances
from rrc.feedback import Feedback
from rrc.reward_space import octant
from rrc.selection import HardVolumeRemoval, QueryBatch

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


def expected_kept_after_improvement(feasible, features, distances, nominal):
    """Brute force: each feasible theta, as the human, improves ``nominal`` to the nearest
    (joint-space) pooled trajectory of strictly lower cost; the mean count of thetas that then
    prefer the improvement to the nominal."""
    kept = []
    for human in feasible:
        costs = features @ human
        better = np.flatnonzero(costs < costs[nominal])
        improved = better[np.argmin(distances[nominal, better])] if better.size else nominal
        kept.append(sum(t @ features[improved] <= t @ features[nominal] for t in feasible))
    return np.mean(kept)


def worst_kept_after_comparison(feasible, features, a, b):
    """Brute force: the larger count of thetas kept by either answer to ``(a, b)``."""
    first = sum(t @ features[a] <= t @ features[b] for t in feasible)
    second = sum(t @ features[b] <= t @ features[a] for t in feasible)
    return max(first, second)


def loop_argmin(scored):
    """The first ``(key, score)`` of smallest score, in the loop's order."""
    best = None
    for key, score in scored:
        if best is None or score < best[1]:
            best = (key, score)
    return best


def test_improvement_scores_match_a_loop():
    """The scorer of the improvement stage (volume removal with the minimal-edit human) scores
    every nominal by minus the brute-force expected kept count."""
    study = synthetic_study(3)
    mask = np.zeros(len(study.thetas), dtype=bool)
    mask[::3] = True
    features, distances = study.pool_features[0], study.distances[0]
    batch = QueryBatch.improvements(features, beta=np.inf, source=0)
    scorer = HardVolumeRemoval(improvement=MinimalEdit(study.distances))
    kept, weights = scorer.support(study.feasible_set(mask))
    np.testing.assert_array_equal(kept, mask)
    scores = scorer(batch, batch.values(-study.thetas[kept]), weights)
    feasible = study.thetas[mask]
    np.testing.assert_array_equal(batch.robots, np.arange(len(features)))
    for nominal in range(len(features)):
        np.testing.assert_allclose(
            -scores[nominal], expected_kept_after_improvement(feasible, features, distances,
                                                              nominal))


def test_comparison_scores_match_a_loop():
    """The scorer of the comparison stage scores every pair by minus the brute-force
    worst-case kept count."""
    study = synthetic_study(4)
    mask = np.arange(len(study.thetas)) % 2 == 0
    features = study.pool_features[1]
    batch = QueryBatch.comparisons(features, beta=np.inf, source=1)
    scorer = HardVolumeRemoval()
    kept, weights = scorer.support(study.feasible_set(mask))
    scores = scorer(batch, batch.values(-study.thetas[kept]), weights)
    feasible = study.thetas[mask]
    assert len(batch) == len(features) * (len(features) - 1) // 2
    for (a, b), score in zip(batch.choices.tolist(), scores, strict=True):
        assert a < b
        assert -score == worst_kept_after_comparison(feasible, features, a, b)
        assert worst_kept_after_comparison(feasible, features, b, a) == -score  # symmetric


@pytest.mark.parametrize("seed", [3, 7, 8])
def test_improvement_query_is_the_brute_force_choice(seed):
    study = synthetic_study(seed)
    mask = np.zeros(len(study.thetas), dtype=bool)
    mask[seed % 3 :: 3] = True
    feasible = study.thetas[mask]
    (environment, nominal), expected = loop_argmin(
        ((e, nominal), expected_kept_after_improvement(feasible, study.pool_features[e],
                                                       study.distances[e], nominal))
        for e in study.training for nominal in range(len(study.pool_features[e])))
    query, score = improvement_query(study, mask)
    assert isinstance(query, Feedback) and query.kind == "improvement" and query.answer is None
    assert query.source == environment
    count = len(study.pool_features[environment])
    assert query.shown == (*range(count), nominal)  # every pooled trajectory, then xi_R
    np.testing.assert_array_equal(query.choice_features,
                                  study.pool_features[environment][list(query.shown)])
    np.testing.assert_allclose(-score, expected)


@pytest.mark.parametrize("seed", [4, 5, 9])
def test_comparison_query_is_the_brute_force_choice(seed):
    study = synthetic_study(seed)
    mask = np.arange(len(study.thetas)) % 2 == seed % 2
    feasible = study.thetas[mask]
    (environment, pair), worst = loop_argmin(
        ((e, (a, b)), worst_kept_after_comparison(feasible, study.pool_features[e], a, b))
        for e in study.training for a in range(len(study.pool_features[e]))
        for b in range(a + 1, len(study.pool_features[e])))
    query, score = comparison_query(study, mask)
    assert isinstance(query, Feedback) and query.kind == "comparison" and query.answer is None
    assert query.source == environment and query.shown == pair
    np.testing.assert_array_equal(query.choice_features,
                                  study.pool_features[environment][list(pair)])
    assert -score == worst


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
    improvement, comparison = result.feedback
    assert (improvement.kind, comparison.kind) == ("improvement", "comparison")
    assert improvement.source in study.training and comparison.source in study.training
    assert improvement.answer is not None and comparison.answer is not None
    # the stages ask the selected queries, and record their scores
    asked_improvement = improvement_query(study, result.masks["proxy"])
    asked_comparison = comparison_query(study, result.masks["improvement"])
    assert improvement.source == asked_improvement.query.source
    assert improvement.shown[-1] == asked_improvement.query.shown[-1]  # xi_R
    assert (comparison.source, comparison.shown) == (asked_comparison.query.source,
                                                     asked_comparison.query.shown)
    assert result.scores == [asked_improvement.score, asked_comparison.score]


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
    improvement, comparison = result.feedback
    # the answered improvement is Table 1's {xi_improved, xi_R}, answer 0 (pool indices shown)
    assert improvement.answer == 0 and len(improvement.shown) == 2
    improved_index, nominal_index = improvement.shown
    improved = features[improvement.source][improved_index]
    nominal = features[improvement.source][nominal_index]
    np.testing.assert_array_equal(improvement.choice_features, [improved, nominal])
    np.testing.assert_array_equal(
        result.masks["improvement"], result.masks["proxy"] & (thetas @ improved <= thetas @ nominal)
    )
    preferred = features[comparison.source][comparison.shown[comparison.answer]]
    rejected = features[comparison.source][comparison.shown[1 - comparison.answer]]
    np.testing.assert_array_equal(
        result.masks["comparison"],
        result.masks["improvement"] & (thetas @ preferred <= thetas @ rejected),
    )
    assert thetas[true_index] @ preferred <= thetas[true_index] @ rejected
