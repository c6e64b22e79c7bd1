"""Figure 5's pipeline: config, validation, the smoke run, its claims and its figure."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from conftest import smoke_config  # noqa: E402

from pipelines import fig5, lava_scenes  # noqa: E402
from pipelines.framework import ConfigError  # noqa: E402
from rrc.reward_space import circle  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def compose_fig5(tmp_path, *overrides):
    return smoke_config("fig5", tmp_path, *overrides)


@pytest.fixture(scope="module")
def smoke_tables(tmp_path_factory):
    cfg = compose_fig5(tmp_path_factory.mktemp("fig5"))
    fig5.validate(cfg)
    return fig5.run(fig5.validate(cfg)), cfg


def test_config_layouts_are_figure_5s_constants(tmp_path):
    config = fig5.validate(compose_fig5(tmp_path))
    configured, defaults = lava_scenes.build_lava(config)[0], lava_scenes.figure5_scenes()
    assert configured.keys() == defaults.keys()
    for name, scene in configured.items():
        expected = defaults[name]
        np.testing.assert_array_equal(scene.layout.lava, expected.layout.lava)
        np.testing.assert_array_equal(scene.robot_path, expected.robot_path)
        assert scene.stop_step == expected.stop_step
        for got, want in zip(scene.corrections, expected.corrections, strict=True):
            np.testing.assert_array_equal(got, want)
    held_out = {layout.name: layout for layout in lava_scenes.build_lava(config)[1]}
    for layout in lava_scenes.held_out_layouts():
        np.testing.assert_array_equal(held_out[layout.name].lava, layout.lava)
        assert held_out[layout.name].start == layout.start


def test_smoke_run_tables_cover_every_condition(smoke_tables):
    tables, cfg = smoke_tables
    results = tables["results"]
    n_rewards, n_beta0 = cfg.reward_space.n, cfg.robot.beta0_grid.num
    assert len(results) == n_rewards * 2 * len(fig5.tasks.MODELS) * n_beta0
    assert (results["expected_regret"] >= 0).all()
    beliefs = tables["beliefs"]
    sums = beliefs.groupby(["scene", "model"])["probability"].sum()
    np.testing.assert_allclose(sums, 1.0)
    assert set(tables["scenes"]["element"]) >= {"lava", "start", "goal", "robot", "stop",
                                                "correction"}


def test_smoke_claims_all_pass(smoke_tables):
    tables, _ = smoke_tables
    outcomes = fig5.claims(tables)
    assert len(outcomes) == 5
    assert all(claim.passed for claim in outcomes), [c for c in outcomes if not c.passed]


def test_claims_fail_when_the_metareasoning_curve_is_worse(smoke_tables):
    tables, _ = smoke_tables
    results = tables["results"].copy()
    worse = (results["model"] == "metareasoning") & (results["beta0"] > 0)
    results.loc[worse, "expected_regret"] += 10.0
    outcomes = {c.claim: c.passed for c in fig5.claims({**tables, "results": results})}
    assert not outcomes["the metareasoning robot's regret is at most the naive robot's for every "
                        "beta_0 > 0"]


def test_rerun_reads_the_cache_and_gives_the_identical_table(smoke_tables):
    tables, cfg = smoke_tables
    again = fig5.run(fig5.validate(cfg))
    pd.testing.assert_frame_equal(tables["results"], again["results"])


@pytest.mark.slow
def test_results_do_not_depend_on_n_jobs(smoke_tables, tmp_path):
    tables, _ = smoke_tables
    # Five blocks of ground truths, so two workers really share the tasks.
    parallel = fig5.run(fig5.validate(compose_fig5(tmp_path, "n_jobs=2",
                                                   "ground_truths_per_task=5")))
    pd.testing.assert_frame_equal(tables["results"], parallel["results"])


def test_plot_draws_every_panel(smoke_tables):
    tables, _ = smoke_tables
    figure = fig5.plot(tables)[fig5.FIGURE]
    assert len(figure.axes) == 2 * 4
    assert all(ax.has_data() for ax in figure.axes)


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("reward_space.n=0", "reward_space.n"),
        ("robot.beta0_grid.start=1.0", "robot.beta0_grid.start"),
        ("robot.beta0_grid.num=1", "robot.beta0_grid.num"),
        ("+beta0_grid.num=3", "beta0_grid: renamed"),
        ("reward_space=sphere", "reward_space._target_: got 'rrc.reward_space.fibonacci_sphere'"),
        ("+reward_space.count=5", "reward_space.count: renamed"),
        ("human.beta_off=fast", "human.beta_off"),
        ("ground_truth_angles_deg=[]", "ground_truth_angles_deg"),
        ("env.horizon=3", "env: layout 'every_correction_crosses_lava': a path of 6 steps"),
        ("env.scenes.a_correction_avoids_lava.stop_step=40", "env"),
        ("+lava.horizon=3", "lava: renamed"),
        ("env=rgb_worlds", "env._target_: got 'rrc.envs.gridworld.world.make_gridworlds'"),
        ("~env.held_out", "env.held_out: missing"),
    ],
)
def test_invalid_config_names_the_key(tmp_path, override, key):
    cfg = compose_fig5(tmp_path, override)
    with pytest.raises(ConfigError, match=rf"^{key}.*; allowed: "):
        fig5.validate(cfg)


def test_ground_truth_angles_pick_the_nearest_rewards(tmp_path):
    cfg = compose_fig5(tmp_path, "ground_truth_angles_deg=[-60,-59,30]")
    rewards = circle(24)
    indices = fig5.tasks.ground_truth_indices(fig5.validate(cfg), rewards)
    angles = fig5.tasks.reward_angles_deg(rewards)[indices]
    np.testing.assert_allclose(sorted(angles), [-60.0, 30.0], atol=1e-9)


def _command_line(*overrides):
    command = [sys.executable, "-m", "pipelines.fig5", "experiment=fig5_smoke", *overrides]
    return subprocess.run(command, cwd=ROOT, env={**os.environ, "MPLBACKEND": "Agg"},
                          capture_output=True, text=True, timeout=120)


@pytest.mark.slow
def test_command_line_smoke_run(tmp_path):
    done = _command_line(f"paths.outputs={tmp_path}")
    assert done.returncode == 0, done.stderr
    claims = pd.read_csv(tmp_path / "report" / "claims.csv")
    assert claims[claims["figure"] == "fig5"]["passed"].all()
    assert (tmp_path / "figures" / "fig5.png").exists()
    assert (tmp_path / "results" / "fig5" / "results.csv").exists()
    # provenance: the commit, the run's own config (copied beside the report), a wall time
    provenance = json.loads((tmp_path / "results" / "fig5" / "provenance.json").read_text())
    assert provenance["commit"] and provenance["wall_seconds"] > 0
    assert provenance["configs"][0].endswith(".hydra/config.yaml")
    copied = tmp_path / "report" / "configs" / "fig5.yaml"
    assert "decision_rule: posterior" in copied.read_text()
    assert 'href="configs/fig5.yaml"' in (tmp_path / "report" / "index.html").read_text()


@pytest.mark.slow
def test_command_line_bad_config_exits_2_and_writes_nothing(tmp_path):
    bad_outputs = tmp_path / "bad"
    bad = _command_line(f"paths.outputs={bad_outputs}", "reward_space.n=-3")
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines()[-1].startswith("error: reward_space.n")
    assert not bad_outputs.exists() or not any(bad_outputs.rglob("*.csv"))



def test_results_do_not_depend_on_the_task_blocks(smoke_tables, tmp_path):
    tables, _ = smoke_tables
    blocks = fig5.run(fig5.validate(compose_fig5(tmp_path, "ground_truths_per_task=5")))
    pd.testing.assert_frame_equal(tables["results"], blocks["results"])


def test_claims_with_an_se_give_the_margins_their_verdicts_compared(smoke_tables):
    """``make robustness`` reads a claim's margins (estimate, SE, threshold at 2 SE on the
    claim's side) to tell whether it sits near its threshold."""
    claims = fig5.claims(smoke_tables[0])
    for claim in claims:
        assert bool(claim.margins) == bool(re.search(r"\bSE\b|\+/-", claim.evidence)), \
            claim.claim
        for found in claim.margins:
            assert found.threshold == pytest.approx(2 * found.stderr) or \
                found.threshold == pytest.approx(-2 * found.stderr)
    assert any(claim.margins for claim in claims)
