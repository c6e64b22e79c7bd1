"""The linear_domain pipeline (INQUIRE's linear_combo protocol, D-32) on its smoke preset: the
table, the figure, the claims; the protocol's properties; a bad config rejected."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import smoke_config

from pipelines import linear_domain
from pipelines.framework import ConfigError
from pipelines.linear_domain.domain import LinearTeacher, sample_trajectories, true_reward
from pipelines.plots.linear_domain import LABELS


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    outputs = tmp_path_factory.mktemp("linear_domain")
    config = linear_domain.validate(smoke_config("linear_domain", outputs))
    return config, linear_domain.run(config)["results"]


def test_the_smoke_run_has_every_method_run_and_query(smoke):
    config, results = smoke
    runs = config.runs + (config.true_rewards - 1) * config.runs_per_other_reward
    assert len(results) == len(config.methods) * runs * (config.queries + 1)
    assert set(results["method"]) == set(config.methods) == set(linear_domain.RRC_METHODS)
    assert results["distance"].between(0.0, 1.0).all()
    assert results["performance"].between(0.0, 1.0).all()
    asked = results[results["query"] > 0]
    assert set(asked["kind"]) <= set(linear_domain.KINDS)
    for method, kind in linear_domain.SINGLE.items():
        assert set(asked[asked["method"] == method]["kind"]) == {kind}
    per_run = results.groupby(["method", "reward_index", "run"])["cpu_s"]
    assert (per_run.nunique() == 1).all() and (per_run.first() > 0).all()
    assert list(results.columns[-2:]) == ["cpu_s", "wall_s"]  # its own table: CPU not split


def test_all_kinds_distance_falls_and_every_method_sees_the_same_start(smoke):
    _, results = smoke
    prior = results[results["query"] == 0].groupby(["reward_index", "run"])["distance"]
    assert (prior.nunique() == 1).all()  # INQUIRE's initial weight samples, for every method
    curve = linear_domain.curves(results[results["method"] == "all_kinds"])
    assert curve["mean"].iloc[-1] < curve["mean"].iloc[0]


def test_the_figure_has_a_panel_per_reward_set_and_a_line_per_method(smoke):
    _, results = smoke
    [(name, fig)] = linear_domain.plot({"results": results}).items()
    assert name == "linear_domain"
    first, mean_over_rewards = fig.axes
    labels = [line.get_label() for line in first.get_lines()]
    assert [label for label in labels if not label.startswith("INQUIRE")] == [
        LABELS[method] for method in linear_domain.RRC_METHODS]
    assert {f"INQUIRE {name}" for name in linear_domain.INQUIRE} <= set(labels)
    assert len(mean_over_rewards.get_lines()) == len(linear_domain.RRC_METHODS)


def test_the_claims_are_checked_with_evidence(smoke):
    _, results = smoke
    claims = linear_domain.claims({"results": results})
    assert len(claims) == 5 and all(claim.evidence for claim in claims)
    goal = next(claim for claim in claims if claim.claim.startswith("goal"))
    assert not goal.passed and "20" in goal.evidence  # the smoke run has 4 queries


def test_the_teacher_is_deterministic():
    reward = true_reward()
    shown = sample_trajectories(5, np.random.RandomState(3))
    first, second = LinearTeacher(reward), LinearTeacher(reward)
    assert first.threshold == second.threshold
    assert first.preference(shown[:2]) == second.preference(shown[:2])
    assert [first.binary(xi) for xi in shown] == [second.binary(xi) for xi in shown]
    np.testing.assert_array_equal(first.correction(shown[0]), second.correction(shown[0]))


def test_inquire_streams_replay_the_runs_in_sequence(tmp_path):
    config = linear_domain.validate(smoke_config("linear_domain", tmp_path))
    initial_0, samples_0 = linear_domain.inquire_streams(0, 0, config)
    initial_1, samples_1 = linear_domain.inquire_streams(0, 1, config)
    assert not np.allclose(initial_0, initial_1)
    run_0 = [next(samples_0) for _ in range(config.queries + 1)]
    np.testing.assert_array_equal(next(samples_1), run_0[config.queries])


@pytest.mark.parametrize(("override", "key"), [
    ("methods=[all_kinds,all_kinds]", "methods"),
    ("methods=[oracle]", "methods"),
    ("candidates.pairs=1", "candidates.pairs"),
    ("candidates.binary=100000", "candidates.binary"),
    ("runs=11", "runs"),
    ("binary=maybe", "binary"),
    ("samples=0", "samples"),
    ("inquire_max_iterations.sample=0", "inquire_max_iterations.sample"),
    ("~inquire_max_iterations.pairwise", "inquire_max_iterations"),
])
def test_a_bad_config_is_rejected_in_one_line(tmp_path, override, key):
    with pytest.raises(ConfigError) as error:
        linear_domain.validate(smoke_config("linear_domain", tmp_path, override))
    assert str(error.value).startswith(key) and "\n" not in str(error.value)


def test_a_true_reward_does_not_depend_on_how_many_are_drawn():
    from pipelines.linear_domain import lds
    from pipelines.linear_domain.domain import true_rewards

    np.testing.assert_array_equal(true_rewards(3)[:2], true_rewards(2))
    more, fewer = lds.draw_tasks(3, n_query_states=4), lds.draw_tasks(2, n_query_states=4)
    for longer, shorter in zip(more, fewer, strict=False):
        np.testing.assert_array_equal(longer.reward, shorter.reward)
        np.testing.assert_array_equal(longer.query_states, shorter.query_states)


def test_more_runs_reuse_the_cached_runs_and_another_size_misses(tmp_path):
    """D-41: runs, runs_per_other_reward and true_rewards only enumerate the tasks; the
    comparison orders its tasks run by run, so 2 rewards x 1 run's tasks are read back by
    2 rewards x 2 runs, and a key that changes a task (queries) computes them again."""
    from pipelines import linear_domain_inquire

    def run(*overrides):
        config = linear_domain_inquire.validate(smoke_config(
            "linear_domain_inquire", tmp_path, "teachers=[optimal]", "readings=[pairwise]",
            "candidate_sets=null", *overrides))
        return linear_domain_inquire.run(config)["results"]

    def entries():
        folder = tmp_path / "cache" / "tasks" / linear_domain.FIGURE
        return {path.name: path.stat().st_mtime_ns for path in folder.glob("*.csv")}

    one = run("runs=1", "runs_per_other_reward=1")
    first = entries()
    assert len(first) == 2 * 2  # 2 methods x 2 rewards
    two = run("runs=2", "runs_per_other_reward=2")
    second = entries()
    assert len(second) == 2 * len(first)
    assert {name: second[name] for name in first} == first  # read back, not written again
    timing = ["cpu_s", "wall_s", "world_cpu_s", "learner_cpu_s"]
    again = two[two["run"] == 0].drop(columns=timing).reset_index(drop=True)
    assert again.equals(one.drop(columns=timing).reset_index(drop=True))
    run("runs=2", "runs_per_other_reward=2", "queries=3")
    assert len(entries()) == 2 * len(second)  # every task of the new size computed


def test_a_correction_pool_from_the_kept_best_rows_is_the_pool_drawn_again():
    teacher = LinearTeacher(true_reward(), n_samples=200)
    leasts = [0.8, 0.85, 0.7, 0.88, 0.6, 0.83, 0.3, -1.0]  # the deep pools first, then shallow
    pools = [teacher.correction_pool(least) for least in leasts]
    served = [teacher._kept_pool(least) is not None for least in leasts]
    assert any(served) and not all(served)  # both paths taken
    for least, pool in zip(leasts, pools, strict=True):
        np.testing.assert_array_equal(pool, teacher._drawn_pool(least))
        assert len(pool) >= 200 and (pool @ teacher.reward >= least).all()
    with pytest.raises(RuntimeError, match="raise max_batches"):
        LinearTeacher(true_reward(), n_samples=200, max_batches=2).correction_pool(0.9)
