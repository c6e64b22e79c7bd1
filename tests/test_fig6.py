"""Figure 6 and fig6_adaptive: configs, validation, smoke runs, claims, launchers and multirun."""

from __future__ import annotations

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
from conftest import compose_config as paper_config  # noqa: E402
from conftest import smoke_config  # noqa: E402

from pipelines import fig6, fig6_adaptive, lava_scenes  # noqa: E402
from pipelines.framework import ConfigError  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def compose_config(name, tmp_path, *overrides, hydra_config=False):
    return smoke_config(name, tmp_path, *overrides, hydra_config=hydra_config)


@pytest.fixture(scope="module")
def fig6_tables(tmp_path_factory):
    cfg = compose_config("fig6", tmp_path_factory.mktemp("fig6"))
    fig6.validate(cfg)
    return fig6.run(fig6.validate(cfg)), cfg


@pytest.fixture(scope="module")
def adaptive_tables(tmp_path_factory):
    cfg = compose_config("fig6_adaptive", tmp_path_factory.mktemp("fig6_adaptive"))
    fig6_adaptive.validate(cfg)
    return fig6_adaptive.run(fig6_adaptive.validate(cfg)), cfg


# --- configs -----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["fig6", "fig6_adaptive"])
def test_paper_configs_hold_the_papers_sizes(name, tmp_path):
    cfg = paper_config(name, [f"paths.outputs={tmp_path}"])
    module = fig6 if name == "fig6" else fig6_adaptive
    config = module.validate(cfg)
    assert config.n_ground_truths == 50
    assert lava_scenes.beta0_star_values(config) == list(lava_scenes.PAPER_BETA0_STAR)
    grid = lava_scenes.beta0_grid(config)
    assert grid[0] == 0.0 and grid[-1] == 10.0
    # every beta_0* lies on the robots' grid, so the KL can vanish at beta_0 = beta_0*
    assert all(np.isclose(grid, b).any() for b in lava_scenes.PAPER_BETA0_STAR)


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("human.beta0_star=-1", "human.beta0_star"),
        ("human.beta0_star=[]", "human.beta0_star"),
        ("scenes=[no_such_scene]", "scenes[0]"),
        ("n_ground_truths=1000", "n_ground_truths"),
        ("+n_true_rewards=3", "n_true_rewards: renamed; allowed: n_ground_truths"),
        ("reward_space=octant", "reward_space._target_: got 'rrc.reward_space.octant'"),
        ("robot.beta0_grid.num=1", "robot.beta0_grid.num"),
        ("robot.beta0_grid.stop=-1", "robot.beta0_grid.stop"),
        ("+robot.typo=1", "robot.typo"),
        ("+n_true_reward=3", "n_true_reward"),
    ],
)
@pytest.mark.parametrize("module", [fig6, fig6_adaptive])
def test_invalid_configs_name_the_key(module, override, key, tmp_path):
    cfg = compose_config(module.FIGURE, tmp_path, override)
    with pytest.raises(ConfigError, match=f"^{re.escape(key)}"):
        module.validate(cfg)


def test_adaptive_specific_keys_are_validated(tmp_path):
    for override, key in [("n_sequences=0", "n_sequences"), ("feedback_rounds=0",
                                                              "feedback_rounds")]:
        cfg = compose_config("fig6_adaptive", tmp_path, override)
        with pytest.raises(ConfigError, match=f"^{key}"):
            fig6_adaptive.validate(cfg)


def test_ground_truths_are_shared_by_every_job_of_a_sweep(tmp_path):
    first = compose_config("fig6", tmp_path, "human.beta0_star=0")
    second = compose_config("fig6", tmp_path, "human.beta0_star=7.5")
    adaptive = compose_config("fig6_adaptive", tmp_path, "n_ground_truths=10")
    indices = lava_scenes.true_reward_indices(first)
    np.testing.assert_array_equal(indices, lava_scenes.true_reward_indices(second))
    np.testing.assert_array_equal(indices, lava_scenes.true_reward_indices(adaptive))
    assert len(np.unique(indices)) == first.n_ground_truths


def test_slurm_preset_documents_partition_timeout_and_array_parallelism(tmp_path):
    cfg = compose_config("fig6", tmp_path, "hydra/launcher=slurm_cluster",
                         "hydra.launcher.partition=cpu", "n_jobs=3", hydra_config=True)
    launcher = cfg.hydra.launcher
    assert launcher._target_.endswith("SlurmLauncher")
    assert launcher.partition == "cpu"
    assert launcher.timeout_min > 0 and launcher.array_parallelism >= 1
    assert launcher.cpus_per_task == 3  # follows the job's joblib workers


# --- fig6 --------------------------------------------------------------------------------------


def test_fig6_table_covers_every_condition(fig6_tables):
    tables, cfg = fig6_tables
    results = tables["results"]
    n_columns, n_scenes = len(lava_scenes.beta0_star_values(fig6.validate(cfg))), len(cfg.scenes)
    assert len(results) == n_columns * n_scenes * cfg.n_ground_truths * cfg.robot.beta0_grid.num
    assert (results["kl"] >= -1e-12).all()
    assert (results["expected_regret"] >= 0).all()


def test_fig6_regret_by_type_recombines_into_the_results(fig6_tables):
    tables, cfg = fig6_tables
    results, by_type = tables["results"], tables["by_type"]
    keys = ["beta0_star", "scene", "true_index", "beta0"]
    assert len(by_type) == 2 * len(results)  # off and correction in every scene
    assert set(by_type["type"]) == {"off", "correction"}
    assert by_type["type_frequency"].between(0, 1).all()
    weighted = by_type.assign(part=by_type["type_frequency"] * by_type["expected_regret"])
    per_condition = weighted.groupby(keys).agg(total=("part", "sum"),
                                               frequency=("type_frequency", "sum"))
    merged = results.set_index(keys).join(per_condition)
    np.testing.assert_allclose(merged["frequency"], 1.0)
    np.testing.assert_allclose(merged["total"], merged["expected_regret"], rtol=1e-12)
    # a human who does not metareason picks each type equally often, whatever r* is
    zero = by_type[by_type["beta0_star"] == 0.0]
    np.testing.assert_allclose(zero["type_frequency"], 0.5)


def _zero_column_claims(results, regret):
    rigged = results.copy()
    zero = rigged["beta0_star"] == 0.0
    rigged.loc[zero, "expected_regret"] = regret(rigged.loc[zero, "beta0"].to_numpy(),
                                                 rigged.loc[zero, "true_index"].to_numpy())
    outcomes = fig6.claims({"results": rigged})
    return (next(c for c in outcomes if "does not lower" in c.claim),
            next(c for c in outcomes if "raises the expected regret" in c.claim))


def test_fig6_regret_claims_are_noise_aware(fig6_tables):
    results = fig6_tables[0]["results"]
    # r*-specific levels, a dip of 0.001 and noise of 0.1 of either sign across the r*: the
    # dip is noise, so "does not lower" passes

    def dip_within_noise(beta0, true_index):
        wiggle = 0.1 * (-1.0) ** true_index * np.sin(beta0 + true_index)
        return 1.0 + 0.1 * true_index + (beta0 > 0) * (wiggle - 0.001)

    not_lowered, _ = _zero_column_claims(results, dip_within_noise)
    assert not_lowered.passed
    # a real fall, the same for every r*: "does not lower" fails
    not_lowered, raised = _zero_column_claims(results, lambda b, t: 1.0 + 0.1 * t - 0.01 * b)
    assert not not_lowered.passed and not raised.passed
    # a real rise: both pass
    not_lowered, raised = _zero_column_claims(results, lambda b, t: 1.0 + 0.1 * t + 0.01 * b)
    assert not_lowered.passed and raised.passed
    assert "+/-" in raised.evidence


def test_fig6_events_must_be_a_known_reading(tmp_path):
    cfg = compose_config("fig6", tmp_path, "events=both")
    with pytest.raises(ConfigError, match="^events"):
        fig6.validate(cfg)


def test_fig6_one_human_in_all_scenes(tmp_path):
    cfg = compose_config("fig6", tmp_path, "events=all_scenes", "human.beta0_star=[0,5]")
    fig6.validate(cfg)
    tables = fig6.run(fig6.validate(cfg))
    results, by_type = tables["results"], tables["by_type"]
    assert set(results["scene"]) == {"+".join(cfg.scenes)}
    assert len(results) == 2 * cfg.n_ground_truths * cfg.robot.beta0_grid.num
    assert set(by_type["type"]) == {"off+off", "off+correction", "correction+off",
                                    "correction+correction"}
    keys = ["beta0_star", "true_index", "beta0"]
    weighted = by_type.assign(part=by_type["type_frequency"] * by_type["expected_regret"])
    merged = results.set_index(keys).join(weighted.groupby(keys)["part"].sum())
    np.testing.assert_allclose(merged["part"], merged["expected_regret"], rtol=1e-12)
    matched = results[np.isclose(results["beta0"], results["beta0_star"])]
    np.testing.assert_allclose(matched["kl"], 0.0, atol=1e-12)


def test_fig6_kl_vanishes_where_the_robot_knows_beta0(fig6_tables):
    results = fig6_tables[0]["results"]
    matched = results[np.isclose(results["beta0"], results["beta0_star"])]
    assert len(matched) > 0
    np.testing.assert_allclose(matched["kl"], 0.0, atol=1e-12)
    # ... and only there, on average: a wrong beta_0 changes the posterior.
    assert (results.loc[~results.index.isin(matched.index), "kl"] > 0).mean() > 0.9


def test_fig6_plot_has_a_column_per_beta0_star(fig6_tables):
    figures = fig6.plot(fig6_tables[0])
    axes = figures["fig6"].axes
    assert len(axes) == 2 * len(lava_scenes.PAPER_BETA0_STAR)


def test_fig6_claims_are_checked_not_assumed(fig6_tables):
    results = fig6_tables[0]["results"]
    outcomes = {claim.claim: claim for claim in fig6.claims({"results": results})}
    assert len(outcomes) == 6
    argmin_claim = next(c for text, c in outcomes.items() if "not always" in text)
    for beta0_star in lava_scenes.PAPER_BETA0_STAR:
        assert f"beta_0*={beta0_star:g}: argmin" in argmin_claim.evidence
    # Make every column's regret smallest exactly at beta_0 = beta_0*: the claim must fail.
    rigged = results.copy()
    rigged["expected_regret"] = (rigged["beta0"] - rigged["beta0_star"]) ** 2
    rigged_outcomes = fig6.claims({"results": rigged})
    assert not next(c for c in rigged_outcomes if "not always" in c.claim).passed
    # A flat KL in the beta_0* = 0 column fails "grows" and "largest".
    flat = results.copy()
    flat.loc[flat["beta0_star"] == 0.0, "kl"] = 0.0
    failed = {c.claim for c in fig6.claims({"results": flat}) if not c.passed}
    assert any("grows" in text for text in failed)
    assert any("largest" in text for text in failed)


def test_fig6_claims_need_the_four_columns(fig6_tables):
    results = fig6_tables[0]["results"]
    outcomes = fig6.claims({"results": results[results["beta0_star"] != 5.0]})
    assert len(outcomes) == 1 and not outcomes[0].passed


@pytest.mark.slow  # joblib's worker processes start in a few seconds on a loaded machine
def test_fig6_results_do_not_depend_on_n_jobs(tmp_path):
    serial = fig6.run(fig6.validate(compose_config("fig6", tmp_path / "serial",
                                                   "n_ground_truths=4")))
    parallel = fig6.run(fig6.validate(compose_config("fig6", tmp_path / "parallel",
                                                     "n_ground_truths=4", "n_jobs=2")))
    pd.testing.assert_frame_equal(serial["results"], parallel["results"])


# --- fig6_adaptive -----------------------------------------------------------------------------


def test_adaptive_tables_cover_every_condition(adaptive_tables):
    tables, cfg = adaptive_tables
    results, concentration = tables["results"], tables["concentration"]
    n_columns = len(lava_scenes.beta0_star_values(fig6_adaptive.validate(cfg)))
    n_grid = cfg.robot.beta0_grid.num
    n_events = len(cfg.scenes) * cfg.feedback_rounds
    n_concentration = len(cfg.scenes) * max(cfg.feedback_rounds, cfg.concentration_rounds)
    assert len(results) == n_columns * cfg.n_ground_truths * (n_grid + 1)
    assert (results.groupby(["beta0_star", "true_index"])["robot"]
            .apply(lambda robots: (robots == "inferred").sum()) == 1).all()
    assert (results["n_events"] == n_events).all()
    assert len(concentration) == n_columns * cfg.n_ground_truths * n_concentration
    assert concentration["window_mass"].between(0, 1).all()
    grid = lava_scenes.beta0_grid(cfg)
    assert concentration["beta0_posterior_mean"].between(grid[0], grid[-1]).all()


def test_adaptive_plot_and_claims(adaptive_tables):
    tables, _ = adaptive_tables
    figure = fig6_adaptive.plot(tables)["fig6_adaptive"]
    assert len(figure.axes) == 2 * len(lava_scenes.PAPER_BETA0_STAR)
    outcomes = fig6_adaptive.claims(tables)
    assert len(outcomes) == 3
    assert all("beta_0*=0" in claim.evidence for claim in outcomes)


def test_adaptive_margin_claim_fails_for_a_poor_robot(adaptive_tables):
    tables, _ = adaptive_tables
    results = tables["results"].copy()
    inferred = results["robot"] == "inferred"
    worst = results[~inferred].groupby(["beta0_star", "true_index"])["expected_regret"].max()
    keys = pd.MultiIndex.from_frame(results.loc[inferred, ["beta0_star", "true_index"]])
    results.loc[inferred, "expected_regret"] = worst.loc[keys].to_numpy()
    outcome = fig6_adaptive.claims({**tables, "results": results})[0]
    assert not outcome.passed


def test_adaptive_concentration_claim_can_fail(adaptive_tables):
    tables, _ = adaptive_tables
    concentration = tables["concentration"].copy()
    first = concentration["n_events"] == concentration["n_events"].min()
    # error and sd fall to a tenth, with r*-specific noise: the claim passes
    shrinking = concentration.copy()
    noise = np.random.default_rng(1).normal(0, 0.01, len(shrinking))
    for column in ("beta0_posterior_error", "beta0_posterior_sd"):
        shrinking[column] = np.where(first, 3.0, 0.3) + noise
    assert fig6_adaptive.checks._concentrates(shrinking)[0]
    # a drift that leaves the sd where it was (the posterior moves, it does not concentrate)
    drifting = shrinking.copy()
    drifting["beta0_posterior_sd"] = 3.0 + noise
    assert not fig6_adaptive.checks._concentrates(drifting)[0]


@pytest.mark.slow
def test_adaptive_results_do_not_depend_on_n_jobs(tmp_path):
    overrides = ("n_ground_truths=2", "human.beta0_star=[0,5]")
    serial = fig6_adaptive.run(fig6_adaptive.validate(
        compose_config("fig6_adaptive", tmp_path / "s", *overrides)))
    parallel = fig6_adaptive.run(fig6_adaptive.validate(
        compose_config("fig6_adaptive", tmp_path / "p", *overrides, "n_jobs=2")
    ))
    for name in serial:
        pd.testing.assert_frame_equal(serial[name], parallel[name])


# --- the multirun through two launchers ----------------------------------------------------------


def _multirun(outputs: Path, launcher: str) -> Path:
    sweep = outputs / "sweep"
    command = [
        sys.executable, "-m", "pipelines.fig6", "-m", "experiment=fig6_smoke",
        "human.beta0_star=0,5", f"hydra/launcher={launcher}", "n_jobs=1",
        f"paths.outputs={outputs}", f"hydra.sweep.dir={sweep}",
    ]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    subprocess.run(command, cwd=ROOT, env=env, check=True, capture_output=True, timeout=180)
    # the merge in this process (the launchers are what the multirun compares)
    from pipelines import aggregate

    assert aggregate.main([str(sweep), "--pipeline", "fig6"]) == 0
    return outputs / "results" / "fig6" / "results.csv"


def _comparable(table: pd.DataFrame) -> pd.DataFrame:
    columns = ["beta0_star", "scene", "true_index", "beta0", "kl", "expected_regret"]
    return table[columns].sort_values(columns[:4]).reset_index(drop=True)


@pytest.mark.slow
def test_multirun_merged_table_is_the_same_through_submitit_and_joblib(tmp_path):
    if not (ROOT / "pipelines" / "aggregate.py").exists():
        pytest.skip("pipelines.aggregate is not there yet")
    merged = {}
    for launcher in ("submitit_local", "joblib"):
        path = _multirun(tmp_path / launcher, launcher)
        merged[launcher] = pd.read_csv(path)
    # two columns keep the test short; the claims then report the missing ones, still exit 0
    assert set(merged["joblib"]["beta0_star"]) == {0.0, 5.0}
    assert set(merged["joblib"]["human.beta0_star"]) == {0.0, 5.0}  # the override as a column
    pd.testing.assert_frame_equal(_comparable(merged["submitit_local"]),
                                  _comparable(merged["joblib"]))
    # the merged table of the multirun is the single run's table
    single = fig6.run(fig6.validate(compose_config("fig6", tmp_path / "single",
                                                   "human.beta0_star=[0,5]")))
    single = single["results"]
    pd.testing.assert_frame_equal(_comparable(merged["joblib"]), _comparable(single),
                                  check_dtype=False)


def test_fig6_and_adaptive_claims_give_the_margins_their_verdicts_compared(fig6_tables,
                                                                            adaptive_tables):
    """Every claim whose evidence compares an estimate with its SE gives the margins it compared
    (``make robustness`` reads them); a rise 2.5 SE above 0 sits within one SE of its 2 SE
    threshold, one of 10 SE does not."""
    from pipelines.framework.pass_rates import is_near, nearest
    from rrc import stats

    for module, tables in ((fig6, fig6_tables[0]), (fig6_adaptive, adaptive_tables[0])):
        for claim in module.claims(tables):
            assert bool(claim.margins) == bool(re.search(r"\bSE\b|\+/-", claim.evidence)), \
                claim.claim
    results = fig6_tables[0]["results"]
    truths = np.sort(results["true_index"].unique())
    sign = (-1.0) ** np.arange(len(truths))
    noise = dict(zip(truths, sign - sign.mean(), strict=True))  # mean 0 over the r*
    se = float(stats.stderr(np.array(list(noise.values()))))
    for rise, near in ((2.5 * se, True), (10 * se, False)):
        def regret(beta0, true_index, rise=rise):
            last = np.isclose(beta0, beta0.max())
            return 1.0 + 0.1 * true_index + last * (rise + np.vectorize(noise.get)(true_index))

        _, raised = _zero_column_claims(results, regret)
        found = nearest(raised.margins)
        assert raised.passed and found.estimate == pytest.approx(rise)
        assert found.stderr == pytest.approx(se) and is_near(found) is near
