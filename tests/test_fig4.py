"""Figures 3 and 4 pipelines on their smoke presets: tables, invariants, figures, claims, config."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from conftest import compose_config
from conftest import smoke_config as shared_smoke_config

from pipelines import fig3, fig4
from pipelines.fig4 import config as fig4_config
from pipelines.fig4 import tasks as fig4_tasks
from pipelines.framework import ConfigError
from pipelines.groups import build_worlds
from rrc.reward_space import fibonacci_sphere


def smoke_config(outputs, *overrides):
    return shared_smoke_config("fig4", outputs, *overrides)


@pytest.fixture(scope="module")
def smoke_results(tmp_path_factory):
    cfg = smoke_config(tmp_path_factory.mktemp("fig4"), "n_jobs=1")
    fig4.validate(cfg)
    return cfg, fig4.run(fig4.validate(cfg))["results"]


def test_one_row_per_variant_method_reward_and_iteration(smoke_results):
    cfg, results = smoke_results
    runs = len(cfg.methods) * (cfg.n_ground_truths + cfg.soft.n_ground_truths)
    assert len(results) == runs * (cfg.iterations + 1)
    keys = ["variant", "method", "true_reward", "iteration"]
    assert not results.duplicated(keys).any()
    assert set(results.columns) >= {*keys, *fig4_config.METRICS, "feedback"}


def test_hard_runs_shrink_and_keep_the_true_reward(smoke_results):
    cfg, results = smoke_results
    hard = results[results["variant"] == "hard"]
    for _, run in hard.groupby(["method", "true_reward"]):
        volume = run.sort_values("iteration")["volume"].to_numpy()
        assert volume[0] == 1.0
        assert (np.diff(volume) <= 0).all()
        # r* is never removed: at least one reward, and a zero-regret one, stays feasible.
        assert volume[-1] >= 1.0 / cfg.reward_space.n
    assert (hard["max_regret"] >= hard["avg_regret"] - 1e-12).all()
    assert (hard["avg_regret"] >= -1e-12).all()
    chosen = hard[hard["iteration"] > 0].groupby("method")["feedback"].unique()
    assert set(chosen["demonstrations"]) == {"demonstration"}
    assert set(chosen["comparisons"]) == {"comparison"}


def test_soft_runs_have_a_shrinking_credible_set_on_average(smoke_results):
    _, results = smoke_results
    soft = results[results["variant"] == "soft"]
    mean_entropy = soft.groupby("iteration")["entropy"].mean().to_numpy()
    assert mean_entropy[-1] < mean_entropy[0]
    assert soft["volume"].between(0, 1).all()


def test_results_do_not_depend_on_n_jobs(smoke_results, tmp_path):
    cfg, results = smoke_results
    parallel = fig4.run(fig4.validate(smoke_config(tmp_path, "n_jobs=2")))["results"]
    pd.testing.assert_frame_equal(results, parallel)


def test_plot_draws_the_hard_and_soft_figures_with_five_panels(smoke_results):
    _, results = smoke_results
    figures = fig4.plot({"results": results})
    assert set(figures) == {"fig4", "fig4_soft"}
    assert all(len(figure.axes) == 5 for figure in figures.values())
    only_hard = fig4.plot({"results": results[results["variant"] == "hard"]})
    assert set(only_hard) == {"fig4"}


def test_claims_are_checked_on_the_data(smoke_results):
    _, results = smoke_results
    found = fig4.claims({"results": results})
    assert len(found) == 5
    assert all(claim.figure == "fig4" and claim.evidence for claim in found)


def synthetic_results(demonstration_volume, comparison_volume, both_volume, both_kinds):
    rows = []
    for method, volumes in (
        ("demonstrations", demonstration_volume),
        ("comparisons", comparison_volume),
        ("both", both_volume),
    ):
        for iteration, volume in enumerate(volumes):
            kind = {"demonstrations": "demonstration", "comparisons": "comparison"}.get(method)
            kind = both_kinds[iteration] if method == "both" else kind
            rows.append({
                "variant": "hard", "method": method, "true_reward": 0, "iteration": iteration,
                "volume": volume, "diameter": volume, "max_regret": volume,
                "avg_regret": volume, "feedback": kind if iteration else "none",
            })
    return pd.DataFrame(rows)


def test_claims_fail_when_the_data_contradict_them():
    paper_like = synthetic_results(
        [1, 0.1, 0.09, 0.09, 0.09], [1, 0.5, 0.25, 0.12, 0.06], [1, 0.1, 0.05, 0.02, 0.01],
        ["none", "demonstration", "demonstration", "comparison", "comparison"],
    )
    assert all(claim.passed for claim in fig4.claims({"results": paper_like}))
    contrary = synthetic_results(
        [1, 0.9, 0.5, 0.2, 0.1], [1, 0.5, 0.6, 0.6, 0.6], [1, 0.9, 0.8, 0.7, 0.6],
        ["none", "comparison", "comparison", "demonstration", "demonstration"],
    )
    assert not any(claim.passed for claim in fig4.claims({"results": contrary}))


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("methods=[demonstrations,queries]", "methods[1]"),
        ("+env.name=lava", "env.name: renamed; allowed: env=<option>"),
        ("soft.beta=-1.0", "soft.beta"),
        ("reward_space.n=0", "reward_space.n"),
        ("n_ground_truths=500", "n_ground_truths"),
        ("soft.n_ground_truths=7", "soft.n_ground_truths: got 7; allowed: at most"),
        ("+ground_truth_count=5", "ground_truth_count: renamed; allowed: n_ground_truths"),
        ("+soft.enabled=false", "soft.enabled: renamed; allowed: soft=none"),
        ("+selection.max_candidates=3", "selection.max_candidates: renamed; allowed: max_cand"),
        # the ranges of rrc.selection.comparison_candidates and rrc.metrics.credible_set
        ("max_candidates=1", "^max_candidates: got 1; allowed: an integer >= 2$"),
        ("soft.max_candidates=1", "^soft.max_candidates: got 1; allowed: an integer >= 2$"),
        ("soft.credible_mass=1.0", r"^soft.credible_mass: got 1.0; allowed: a number in \(0, 1\)$"),
        # the ranges of rrc.envs.gridworld.planning.check_trajectory_set (trajectory_library's)
        ("trajectories.detour=-1", "^trajectories.detour: got -1; allowed: an integer >= 0$"),
        ("trajectories.noise_scale=-0.5",
         "^trajectories.noise_scale: got -0.5; allowed: a finite number >= 0$"),
        ("trajectories.noisy_per_reward=-2",
         "^trajectories.noisy_per_reward: got -2; allowed: an integer >= 0$"),
        ("human=boltzmann", "human._target_: got 'rrc.learning.BoltzmannHuman'; allowed: one of "
                            r"rrc.learning.RationalHuman \(the options human=rational\)"),
        ("reward_space=circle", "reward_space._target_: got 'rrc.reward_space.circle'; allowed: "
                                 r".*\(the options reward_space=octant,sampled,sphere\)"),
        ("soft.min_weight=1.5", r"soft(\.selection)?\.min_weight: got 1.5; allowed: a number in"),
        ("env.colouring=stripes", "env.colouring"),
        ("+soft.temperature=2", "soft.temperature"),
        ("+env.colour=red", "env.colour"),
        ("+iteration=3", "iteration"),
        ("env.n_pairs=100000", "env.n_pairs"),
        ("+env.pairs_per_world=3", "env.pairs_per_world: renamed; allowed: env.n_pairs"),
    ],
)
def test_invalid_configs_name_the_key(tmp_path, override, key):
    with pytest.raises(ConfigError, match=key.replace("[", r"\[").replace("]", r"\]")):
        fig4.validate(smoke_config(tmp_path, override))


@pytest.mark.parametrize(
    ("override", "key"),
    [("+worlds=8", "worlds"), ("env.n_pairs=100000", "env.n_pairs"),
     ("env._target_=rrc.envs.gridworld.world.make_gridworld", "env._target_")],
)
def test_invalid_fig3_configs_name_the_key(tmp_path, override, key):
    cfg = compose_config("fig3", ["experiment=fig3_smoke", f"paths.outputs={tmp_path}", override])
    with pytest.raises(ConfigError, match=rf"^{key}: .*; allowed: "):
        fig3.validate(cfg)


def test_fig3_tables_redraw_the_worlds_exactly(tmp_path):
    cfg = compose_config("fig3", ["experiment=fig3_smoke", f"paths.outputs={tmp_path}"])
    config = fig3.validate(cfg)
    tables = fig3.run(config)
    train, test = build_worlds(config.env)
    redrawn = fig3.worlds_from_tables(tables)
    assert [w["split"] for w in redrawn] == ["train"] * len(train) + ["test"] * len(test)
    for world, original in zip(redrawn, train + test, strict=True):
        np.testing.assert_array_equal(world["colours"], original.colours)
        starts = original.coordinates(original.start_goal_pairs[:, 0])
        np.testing.assert_array_equal(world["pairs"][:, :2], starts)
    assert all(claim.passed for claim in fig3.claims(tables))
    figure = fig3.plot(tables)["fig3"]
    assert len([ax for ax in figure.axes if ax.get_images()]) == len(train) + len(test)


@pytest.mark.slow
def test_fig4_smoke_runs_from_the_command_line(run_module, outputs_dir):
    finished = run_module("pipelines.fig4", "experiment=fig4_smoke", "n_jobs=1")
    assert finished.returncode == 0, finished.stderr[-2000:]
    assert (outputs_dir / "figures" / "fig4.png").exists()
    assert (outputs_dir / "figures" / "fig4_soft.pdf").exists()
    claims = pd.read_csv(outputs_dir / "report" / "claims.csv")
    assert (claims["figure"] == "fig4").sum() == 5
    failed = run_module("pipelines.fig4", "experiment=fig4_smoke", "iterations=-1")
    assert failed.returncode == 2 and "iterations" in failed.stderr


def test_hard_query_rows_give_the_same_demonstrations_as_the_whole_set():
    from pipelines.fig4.methods import hard_query_features
    from rrc.belief import FeasibleSet
    from rrc.envs.gridworld import make_gridworlds
    from rrc.envs.gridworld.planning import trajectory_library
    from rrc.reward_space import fibonacci_sphere
    from rrc.selection import HardVolumeRemoval, QueryBatch, best_query

    def expected_demonstration_count(features, feasible):
        """V_demo: the expected count of feasible rewards left by a demonstration of Xi."""
        query, score = best_query([QueryBatch.demonstration(features, beta=np.inf)], feasible,
                                  HardVolumeRemoval())
        assert query.kind == "demonstration" and query.n_choices == len(features)
        return -score

    (world, *_), _ = make_gridworlds(
        n_train=1, n_test=1, height=10, width=10, n_pairs=2, min_pair_distance=5, seed=3
    )
    rewards = fibonacci_sphere(150)
    xi = trajectory_library(
        world, 0, rewards, detour=4, noise_scale=0.5, n_noisy=2, rng=np.random.default_rng(0)
    ).ordered_by_features()
    reduced = hard_query_features(xi.features, rewards, max_candidates=5)
    assert len(reduced) < len(xi.features)
    rng = np.random.default_rng(1)
    for _ in range(10):
        mask = rng.uniform(size=150) < rng.uniform(0.05, 1.0)
        mask[0] = True
        feasible = FeasibleSet(mask, rewards)
        full = expected_demonstration_count(xi.features, feasible)
        assert 1 <= full <= mask.sum()
        assert expected_demonstration_count(reduced, feasible) == full


def test_soft_ground_truths_are_spread_over_the_sphere(tmp_path):
    cfg = compose_config("fig4", [f"paths.outputs={tmp_path}"])
    truths = fig4_tasks.ground_truth_indices(fig4.validate(cfg))
    assert len(np.unique(truths)) == cfg.n_ground_truths
    soft_truths = truths[: cfg.soft.n_ground_truths]
    heights = fibonacci_sphere(cfg.reward_space.n)[soft_truths, 2]
    assert heights.min() < -0.3 and heights.max() > 0.3


@pytest.mark.parametrize("swap", [
    ("selection=random", "soft=none"),
    ("selection=information_gain", "selection@soft.selection=soft_volume_removal",
     "human@soft.human=rational"),
])
def test_swapped_scorers_and_humans_run(tmp_path, swap):
    cfg = smoke_config(tmp_path, "n_jobs=1", "iterations=2", *swap)
    fig4.validate(cfg)
    results = fig4.run(fig4.validate(cfg))["results"]
    hard = results[results["variant"] == "hard"]
    assert len(hard) == len(cfg.methods) * cfg.n_ground_truths * 3
    for _, run in hard.groupby(["method", "true_reward"]):
        assert (np.diff(run.sort_values("iteration")["volume"]) <= 0).all()
        assert run["volume"].min() >= 1.0 / cfg.reward_space.n  # r* is never ruled out
    assert (results["variant"] == "soft").any() == bool(cfg.soft)
    if cfg.soft:
        assert cfg.soft.human._target_ == "rrc.learning.RationalHuman"
        assert cfg.soft.selection.min_weight == cfg.soft.min_weight
