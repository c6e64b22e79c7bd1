"""fig4_kinds on its smoke preset: tables, invariants, the figure's panels, every claim, config."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from conftest import smoke_config as shared_smoke_config

from pipelines import fig4_kinds
from pipelines._framework import ConfigError
from pipelines._gridworlds import METHOD_KINDS


def smoke_config(outputs, *overrides):
    return shared_smoke_config("fig4_kinds", outputs, *overrides)


@pytest.fixture(scope="module")
def smoke_results(tmp_path_factory):
    cfg = smoke_config(tmp_path_factory.mktemp("fig4_kinds"), "n_jobs=1")
    fig4_kinds.validate(cfg)
    return cfg, fig4_kinds.run(fig4_kinds.validate(cfg))["results"]


def test_one_row_per_method_reward_and_iteration(smoke_results):
    cfg, results = smoke_results
    assert len(results) == len(cfg.methods) * cfg.n_ground_truths * (cfg.iterations + 1)
    keys = ["method", "true_reward", "iteration"]
    assert not results.duplicated(keys).any()
    assert set(results.columns) >= {*keys, *fig4_kinds.METRICS, "feedback", "query_set"}


def test_each_method_asks_only_its_kinds(smoke_results):
    cfg, results = smoke_results
    asked = results[results["iteration"] > 0].groupby("method")["feedback"].unique()
    for method in cfg.methods:
        allowed = set(cfg.all_kinds) if method == "all_kinds" else set(METHOD_KINDS[method])
        assert set(asked[method]) <= allowed, method
    n_sets = cfg.env.n_train * cfg.query_sets_per_world
    assert results.loc[results["iteration"] > 0, "query_set"].between(0, n_sets - 1).all()


def test_metrics_are_credible_set_measurements(smoke_results):
    cfg, results = smoke_results
    prior = results[results["iteration"] == 0]
    # a uniform belief: the credible set is the smallest count of rewards holding the mass
    expected = np.ceil(cfg.credible_mass * cfg.reward_space.n - 1e-9)
    np.testing.assert_allclose(prior["volume"], expected / cfg.reward_space.n)
    np.testing.assert_allclose(prior["entropy"], np.log(cfg.reward_space.n))
    assert (results["max_regret"] >= -1e-12).all() and (results["avg_regret"] >= -1e-12).all()
    assert results["volume"].between(0, 1).all()
    mean_entropy = results.groupby("iteration")["entropy"].mean().to_numpy()
    assert mean_entropy[-1] < mean_entropy[0]


def test_results_do_not_depend_on_n_jobs(smoke_results, tmp_path):
    _, results = smoke_results
    parallel = fig4_kinds.run(fig4_kinds.validate(smoke_config(tmp_path, "n_jobs=2")))["results"]
    pd.testing.assert_frame_equal(results, parallel)


def test_a_cost_steers_all_kinds_away_from_a_kind(tmp_path):
    cfg = smoke_config(tmp_path, "n_jobs=1", "methods=[all_kinds]", "+costs.demonstration=100",
                       "+costs.comparison=100")
    fig4_kinds.validate(cfg)
    asked = fig4_kinds.run(fig4_kinds.validate(cfg))["results"].query("iteration > 0")["feedback"]
    assert not asked.isin(["demonstration", "comparison"]).any()


def test_plot_draws_the_three_curves_and_the_kind_shares(smoke_results):
    cfg, results = smoke_results
    figure = fig4_kinds.plot({"results": results})["fig4_kinds"]
    axes = figure.axes
    assert len(axes) == 4
    for ax in axes[:3]:
        assert len(ax.get_lines()) == len(cfg.methods)
    shares = fig4_kinds.kind_shares(results)
    np.testing.assert_allclose(shares.sum(axis=1), 1.0)
    assert len(axes[3].patches) == shares.size
    # the stacked bars of one iteration reach 1
    heights = [patch.get_y() + patch.get_height() for patch in axes[3].patches]
    assert max(heights) == pytest.approx(1.0)
    without = fig4_kinds.plot({"results": results[results["method"] != "all_kinds"]})
    assert len(without["fig4_kinds"].axes) == 4 and not without["fig4_kinds"].axes[3].patches


def test_every_claim_is_checked_with_evidence(smoke_results):
    _, results = smoke_results
    found = fig4_kinds.claims({"results": results})
    assert len(found) == 6
    assert all(claim.figure == "fig4_kinds" and claim.evidence for claim in found)
    assert not any("check raised" in claim.evidence for claim in found)


def synthetic(kinds_regret, both_regret, kinds_asked, noise=0.0):
    """Results with two r*: the regret curves (the same for every metric) plus +/- noise."""
    rows = []
    for method, curve in (("all_kinds", kinds_regret), ("both", both_regret)):
        for reward, sign in ((0, 1.0), (1, -1.0)):
            for iteration, value in enumerate(curve):
                value = value + sign * noise
                kind = kinds_asked[iteration] if method == "all_kinds" else "comparison"
                rows.append({"method": method, "true_reward": reward, "iteration": iteration,
                             "feedback": kind if iteration else "none", "volume": value,
                             "max_regret": value, "avg_regret": value, "entropy": value})
    return pd.DataFrame(rows)


def test_claims_pass_and_fail_with_the_data():
    better = synthetic([3, 1, 0.5, 0.2], [3, 2, 1, 0.5], ["none", "off", "comparison", "language"])
    assert all(claim.passed for claim in fig4_kinds.claims({"results": better}))
    worse = synthetic([3, 3, 3, 3], [3, 2, 1, 0.5],
                      ["none", "comparison", "comparison", "demonstration"])
    assert not any(claim.passed for claim in fig4_kinds.claims({"results": worse})[1:])
    # worse at the end, but within 2 standard errors of the paired difference: not refuted
    noisy = synthetic([3, 1, 0.5, 0.6], [3, 2, 1, 0.5], ["none"] * 4)
    noisy.loc[(noisy["method"] == "all_kinds") & (noisy["true_reward"] == 1), "avg_regret"] -= 0.2
    found = {claim.claim: claim for claim in fig4_kinds.claims({"results": noisy})}
    average = [c for text, c in found.items() if "average regret is not above" in text][0]
    assert average.passed
    missing = fig4_kinds.claims({"results": better[better["method"] == "both"]})
    assert len(missing) == 1 and not missing[0].passed


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("methods=[both,everything]", "methods[1]"),
        ("methods=[both,both]", "methods"),
        ("all_kinds=[comparison,initial_state]", "all_kinds[1]"),
        ("+costs.improvement=1", "costs.improvement"),
        ("+costs.comparison=-1", "costs.comparison"),
        ("query_sets_per_world=4", "query_sets_per_world"),
        ("grounding.n_corrections=1", "grounding.n_corrections"),
        ("beta=-1", "beta: got -1.0; allowed: a beta >= 0"),
        ("+grounding.pairs=3", "grounding.pairs"),
        ("+env.name=lava", "env.name: renamed"),
        ("n_ground_truths=500", "n_ground_truths"),
    ],
)
def test_invalid_configs_name_the_key(tmp_path, override, key):
    with pytest.raises(ConfigError, match=key.replace("[", r"\[").replace("]", r"\]")):
        fig4_kinds.validate(smoke_config(tmp_path, override))


@pytest.mark.slow
def test_smoke_runs_from_the_command_line(run_module, outputs_dir):
    finished = run_module("pipelines.fig4_kinds", "experiment=fig4_kinds_smoke", "n_jobs=1")
    assert finished.returncode == 0, finished.stderr[-2000:]
    assert (outputs_dir / "figures" / "fig4_kinds.png").exists()
    claims = pd.read_csv(outputs_dir / "report" / "claims.csv")
    assert (claims["figure"] == "fig4_kinds").sum() == 6
