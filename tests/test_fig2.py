"""Figure 2's pipeline: config, validation, the smoke run, the pool cache, claims and figure."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from conftest import compose_config, files_under, run_python_module, smoke_config  # noqa: E402

from pipelines import fig2  # noqa: E402
from pipelines.fig2 import tasks as fig2_tasks  # noqa: E402
from pipelines.fig2.scenes import story  # noqa: E402
from pipelines.fig2.study import STAGES  # noqa: E402
from pipelines.framework import ConfigError  # noqa: E402


def compose_fig2(outputs, *overrides):
    return smoke_config("fig2", outputs, *overrides)


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    outputs = tmp_path_factory.mktemp("fig2")
    cfg = compose_fig2(outputs)
    fig2.validate(cfg)
    return fig2.run(fig2.validate(cfg)), cfg, outputs


def test_paper_config_has_two_training_and_two_test_environments(tmp_path):
    cfg = compose_config("fig2", [f"paths.outputs={tmp_path}"])
    fig2.validate(cfg)
    environments, training, test = fig2_tasks.build_environments(fig2.validate(cfg))
    assert len(training) == 2 and len(test) == 2 and len(environments) == 4
    assert cfg.reward_space.n == 1371
    assert list(cfg.proxy) == [0.55, 0.55, 0.55]


@pytest.mark.parametrize("override, key", [
    ("environments.test.test_arm_low.start=[0,0,0,0,0,0,0]",
     "environments.test.test_arm_low.start"),
    ("environments.test.test_arm_low.start=[0,0,0]",
     "environments.test.test_arm_low.start: got [0.0, 0.0, 0.0]; allowed: exactly 7 numbers"),
    ("environments.training.train_arm_above.human_axis=[0,0,0]",
     "train_arm_above.human_axis: got [0.0, 0.0, 0.0]; allowed: a direction"),
    ("environments.test.test_arm_low.goal=[9,0,0,0,0,0,0]",
     "test_arm_low.goal: got [9.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]; allowed: 7 joint angles "
     "within the Franka Panda joint limits"),
    ("environments.training.train_arm_above.table_height=high", "table_height"),
    ("+environments.training.train_arm_above.role=test", "train_arm_above.role: unknown key"),
    ("reward_space=circle", "reward_space._target_: got 'rrc.reward_space.circle'"),
    ("+reward_space.count=5", "reward_space.count: renamed; allowed: reward_space.n"),
    ("optimizer.n_waypoints=2", "optimizer.n_waypoints"),
    ("optimizer.detours=[[0,1]]", "optimizer.detours[0]"),
    ("+optimizer.typo=1", "optimizer.typo"),
    ("proxy=[0,0,0]", "proxy"),
    ("proxy=[1,-1,1]", "proxy"),
    ("reward_space.n=0", "reward_space.n"),
])
def test_invalid_configs_name_the_key(tmp_path, override, key):
    cfg = compose_fig2(tmp_path, override)
    with pytest.raises(ConfigError, match=key.replace("[", r"\[")):
        fig2.validate(cfg)


def test_an_octant_too_coarse_for_the_proxy_is_a_config_error(smoke):
    _, _, outputs = smoke  # its pools are cached
    cfg = compose_fig2(outputs, "reward_space.n=5")
    fig2.validate(cfg)
    with pytest.raises(ConfigError, match=r"^reward_space.n: got 5, .*; allowed: "):
        fig2.run(fig2.validate(cfg))


def test_a_config_without_test_environments_is_rejected(tmp_path):
    cfg = compose_fig2(tmp_path, "~env/arm@environments.test.test_arm_low",
                       "~env/arm@environments.test.test_body_front")
    with pytest.raises(ConfigError, match="^environments.test: missing; allowed: "):
        fig2.validate(cfg)


def test_smoke_tables_are_consistent(smoke):
    tables, cfg, _ = smoke
    results, octant = tables["results"], tables["octant"]
    assert len(results) == len(STAGES) * 4
    counts = [int(octant[f"feasible_{stage}"].sum()) for stage in STAGES]
    assert counts == results.groupby("stage", sort=False)["feasible_count"].first().tolist()
    assert len(octant) == cfg.reward_space.n
    for earlier, later in zip(STAGES, STAGES[1:], strict=False):
        assert not (octant[f"feasible_{later}"] & ~octant[f"feasible_{earlier}"]).any()
    true = octant[octant["is_true"]]
    assert len(true) == 1 and all(true[f"feasible_{stage}"].iloc[0] for stage in STAGES)
    assert (results["max_regret"] >= 0).all() and (tables["trajectories"]["regret"] >= 0).all()
    drawn = tables["paths"].groupby(["environment", "trajectory"]).size()
    for table in ("trajectories", "queries"):
        for row in tables[table][["environment", "trajectory"]].itertuples(index=False):
            assert drawn[(row.environment, row.trajectory)] == cfg.optimizer.n_waypoints


def test_the_simulated_human_answers_for_the_true_theta(smoke):
    tables, _, _ = smoke
    octant = tables["octant"]
    true_theta = octant.loc[octant["is_true"], ["theta_efficiency", "theta_table",
                                                "theta_human"]].to_numpy()[0]
    queries = tables["queries"].set_index(["stage", "shown_as"])
    cost = {key: float(row[["efficiency", "table", "human"]].to_numpy() @ true_theta)
            for key, row in queries.iterrows()}
    assert cost[("improvement", "improved")] < cost[("improvement", "nominal")]
    assert cost[("comparison", "preferred")] <= cost[("comparison", "rejected")]
    proxy_rows = tables["queries"][tables["queries"]["stage"] == "proxy"]
    shown = proxy_rows.pivot(index="environment", columns="shown_as", values="trajectory")
    assert (shown["proxy"] == shown["true"]).all()  # D-1 in the training environments


def test_smoke_claims_all_pass(smoke):
    tables, _, _ = smoke
    outcomes = fig2.claims(tables)
    assert len(outcomes) == 4
    assert all(claim.passed for claim in outcomes), [c for c in outcomes if not c.passed]


def test_claims_fail_when_a_test_environment_keeps_two_trajectories(smoke):
    tables, _, _ = smoke
    results = tables["results"].copy()
    last = (results["stage"] == "comparison") & (results["role"] == "test")
    results.loc[last, "n_distinct_trajectories"] = 2
    outcomes = fig2.claims({**tables, "results": results})
    assert not outcomes[3].passed and outcomes[1].passed


def test_claims_of_a_merged_multirun_hold_job_by_job(smoke):
    tables, _, _ = smoke
    merged = {name: pd.concat([table.assign(job=0), table.assign(job=1)], ignore_index=True)
              for name, table in tables.items()}
    outcomes = fig2.claims(merged)
    assert all(claim.passed for claim in outcomes)
    assert all("job 0: " in claim.evidence and "job 1: " in claim.evidence for claim in outcomes)
    broken = merged["results"].copy()
    broken.loc[(broken["job"] == 1) & (broken["stage"] == "comparison"), "feasible_count"] = 10**6
    assert not fig2.claims({**merged, "results": broken})[1].passed
    assert len(fig2.plot(merged)["fig2"].axes) == 3 * 4


def test_a_rerun_reads_the_cached_pools_and_gives_the_same_tables(smoke):
    tables, cfg, outputs = smoke
    cached = sorted((outputs / "cache" / "arm").glob("*.npz"))
    assert len(cached) == 4
    stamps = [path.stat().st_mtime_ns for path in cached]
    again = fig2.run(fig2.validate(cfg))
    assert [path.stat().st_mtime_ns for path in cached] == stamps
    for name, table in tables.items():
        pd.testing.assert_frame_equal(again[name], table)


def test_the_figure_is_drawn_from_tables_read_back_from_csv(smoke, tmp_path):
    tables, _, _ = smoke
    for name, table in tables.items():
        table.to_csv(tmp_path / f"{name}.csv", index=False)
    read = {name: pd.read_csv(tmp_path / f"{name}.csv") for name in tables}
    figures = fig2.plot(read)
    figure = figures["fig2"]
    assert len(figure.axes) == 3 * 4
    assert all(np.isfinite(ax.get_position().bounds).all() for ax in figure.axes)


@pytest.mark.slow
def test_pools_built_in_two_workers_give_the_same_tables(smoke, tmp_path):
    tables, _, _ = smoke
    cfg = compose_fig2(tmp_path, "n_jobs=2")
    parallel = fig2.run(fig2.validate(cfg))
    for name, table in tables.items():
        pd.testing.assert_frame_equal(parallel[name], table)


@pytest.mark.slow
def test_command_line_smoke_run_and_a_bad_config(smoke, tmp_path):
    _, _, outputs = smoke  # its pools are cached: this run exercises the warm path
    arguments = ["experiment=fig2_smoke", "n_jobs=1", "progress=false"]
    done = run_python_module("pipelines.fig2", *arguments, f"paths.outputs={outputs}")
    assert done.returncode == 0, done.stderr[-2000:]
    assert "4 cached, 0 to optimize" in done.stdout + done.stderr
    assert (outputs / "figures" / "fig2.png").exists()
    assert (outputs / "results" / "fig2" / "results.csv").exists()
    fresh = tmp_path / "outputs"
    bad = run_python_module("pipelines.fig2", *arguments, "optimizer.n_waypoints=1",
                            f"paths.outputs={fresh}")
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines()[-1].startswith("error: optimizer.n_waypoints")
    assert files_under(fresh) == []


def test_the_scene_search_criteria_agree_with_the_claims(smoke):
    tables, cfg, _ = smoke
    config = fig2.validate(cfg)
    environments, training, test = fig2_tasks.build_environments(config)
    pools = fig2_tasks.build_pools(config, environments)
    study = fig2_tasks.build_study(config, pools, training, test)
    criteria = story(study)
    outcomes = [claim.passed for claim in fig2.claims(tables)]
    assert [criteria[name] for name in ("d1", "shrinks", "proxy_ambiguous",
                                        "comparison_exact")] == outcomes
    counts = [int(tables["octant"][f"feasible_{stage}"].sum()) for stage in STAGES]
    assert counts == [criteria[f"{stage}_count"] for stage in STAGES]


def test_the_claims_hold_at_another_pool_size(tmp_path):
    # the scenes were searched for the claims to hold at several pool sizes (conf/fig2.yaml)
    cfg = compose_fig2(tmp_path, "optimizer.pool_thetas=10")
    tables = fig2.run(fig2.validate(cfg))
    outcomes = fig2.claims(tables)
    assert all(claim.passed for claim in outcomes), [c for c in outcomes if not c.passed]
    smoke_pools = compose_fig2(tmp_path)
    assert smoke_pools.optimizer.pool_thetas != cfg.optimizer.pool_thetas


@pytest.mark.slow
def test_the_scene_search_command_writes_scenes_in_the_format_of_conf_env_arm(tmp_path):
    import yaml

    done = run_python_module(
        "pipelines.fig2.scene_search", "--candidates", "1", "--pool-sizes", "2", "3",
        "--finalists", "1", "--screen-perturbations", "0", "--perturbations", "1",
        "--n-jobs", "1", "--out", str(tmp_path), "optimizer.n_waypoints=4",
        "optimizer.max_iterations=5", "reward_space.n=50")
    assert done.returncode in (0, 1), done.stderr[-2000:]  # 1: the tiny scenes do not pass
    cfg = compose_config("fig2")
    for name, spec in fig2_tasks.environment_specs(fig2.validate(cfg)).items():
        written = yaml.safe_load((tmp_path / "arm" / f"{name}.yaml").read_text())
        assert set(written) == {"_target_", "name", *fig2_tasks.GEOMETRY_KEYS}
        assert written["name"] == name  # one candidate: the incumbent itself
        assert written["table_height"] == pytest.approx(spec["table_height"])
        assert written["human_position"] == pytest.approx(spec["human_position"])
    for table in ("candidates", "screen", "robustness", "finalists"):
        assert len(pd.read_csv(tmp_path / f"{table}.csv")) > 0
    assert "| perturbation | pool_size |" in (tmp_path / "summary.md").read_text()


def test_the_scene_search_command_stops_before_searching_when_its_folder_cannot_be_made(
        tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    done = run_python_module("pipelines.fig2.scene_search", "--candidates", "1", "--n-jobs",
                             "1", "--out", str(blocker / "scenes"))
    assert done.returncode == 2, done.stderr[-2000:]
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {blocker}") and (
        "a file stands where a folder should be" in lines[0])
    assert "scene search, seed" not in done.stdout  # no search ran
    assert blocker.read_text() == "not a folder"
