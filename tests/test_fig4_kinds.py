"""fig4_kinds on its smoke preset: tables, invariants, the figure's panels, every claim, config."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import REPO_ROOT
from conftest import smoke_config as shared_smoke_config

from pipelines import fig4_kinds, robustness
from pipelines.fig4_kinds.config import DECISION
from pipelines.framework import ConfigError
from pipelines.framework.outputs import write_job_description
from pipelines.gridworlds import METHOD_KINDS
from pipelines.plots.fig4_kinds import LABELS as PLOT_LABELS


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
    assert set(results.columns) >= {*keys, *fig4_kinds.config.METRICS, "feedback", "query_set"}


def test_each_method_asks_only_its_kinds(smoke_results):
    cfg, results = smoke_results
    asked = results[results["iteration"] > 0].groupby("method")["feedback"].unique()
    for method in cfg.methods:
        allowed = (set(cfg.all_kinds) if method in fig4_kinds.config.ALL_KINDS_METHODS
                   else set(METHOD_KINDS[method]))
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


def test_the_other_methods_rows_do_not_depend_on_the_decision_method(smoke_results, tmp_path):
    cfg, results = smoke_results
    assert DECISION in set(results["method"])
    four = list(fig4_kinds.checks.D22_METHODS)
    alone = fig4_kinds.run(fig4_kinds.validate(smoke_config(
        tmp_path, "n_jobs=1", f"methods=[{','.join(four)}]")))["results"]
    old_rows = results[results["method"].isin(four)].reset_index(drop=True)
    assert old_rows.equals(alone.reset_index(drop=True))


@pytest.mark.parametrize(("plans", "sets"), [("held_out", "n_test * held_out_sets_per_world"),
                                             ("training", "n_train * query_sets_per_world")])
def test_the_decision_methods_plan_sets(tmp_path, plans, sets):
    config = fig4_kinds.validate(smoke_config(tmp_path, "n_jobs=1", f"decision_plans={plans}"))
    context = fig4_kinds.tasks.build_context(config)
    count = {"n_test * held_out_sets_per_world": config.env.n_test
             * config.held_out_sets_per_world,
             "n_train * query_sets_per_world": config.env.n_train
             * config.query_sets_per_world}[sets]
    table = context.decision_plans
    assert table.shape[0] == count and table.shape[2] == 3
    # every reward's own optimal trajectory is among its plans, in every set
    values = np.einsum("rf,spf->rsp", context.rewards, table)
    if plans == "held_out":
        own = np.einsum("rf,srf->rs", context.rewards, context.test_optimal)
        np.testing.assert_allclose(values.max(axis=2), own, atol=1e-9)
    assert 1 < table.shape[1] <= config.reward_space.n
    scorer = fig4_kinds.tasks.method_scorer(context, DECISION)
    assert scorer.name == "expected_regret_reduction" and scorer.plans.shape == table.shape
    assert fig4_kinds.tasks.method_scorer(context, "all_kinds").name == "information_gain"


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
    assert len(axes) == 3 + len(fig4_kinds.config.ALL_KINDS_METHODS)
    for ax in axes[:3]:
        assert len(ax.get_lines()) == len(cfg.methods)
        labels = [line.get_label() for line in ax.get_lines()]
        assert labels == [PLOT_LABELS[method] for method in fig4_kinds.config.METHODS]
        # the decision-aware method's line: its own colour and dashed
        decision = ax.get_lines()[labels.index("all kinds, decision-aware")]
        assert decision.get_linestyle() == "--"
        others = {line.get_color() for line in ax.get_lines() if line is not decision}
        assert decision.get_color() not in others
    # the curves are the means over r* of the results
    means = results.groupby(["method", "iteration"])["avg_regret"].mean()
    for line, method in zip(axes[2].get_lines(), fig4_kinds.config.METHODS, strict=True):
        np.testing.assert_allclose(line.get_ydata(), means[method].to_numpy())
    for ax, method in zip(axes[3:], fig4_kinds.config.ALL_KINDS_METHODS, strict=True):
        shares = fig4_kinds.tasks.kind_shares(results, method)
        np.testing.assert_allclose(shares.sum(axis=1), 1.0)
        assert len(ax.patches) == shares.size
        # the stacked bars of one iteration reach 1
        heights = [patch.get_y() + patch.get_height() for patch in ax.patches]
        assert max(heights) == pytest.approx(1.0)
    without = fig4_kinds.plot(
        {"results": results[~results["method"].isin(fig4_kinds.config.ALL_KINDS_METHODS)]})
    assert len(without["fig4_kinds"].axes) == 4 and not without["fig4_kinds"].axes[3].patches
    one = fig4_kinds.plot({"results": results[results["method"] != "all_kinds"]})["fig4_kinds"]
    assert len(one.axes) == 4 and one.axes[3].patches


def test_every_claim_is_checked_with_evidence(smoke_results):
    _, results = smoke_results
    found = fig4_kinds.claims({"results": results})
    assert len(found) == 11
    assert all(claim.figure == "fig4_kinds" and claim.evidence for claim in found)
    assert not any("check raised" in claim.evidence for claim in found)


def test_the_claims_evidence_names_the_decision_method_and_its_numbers(smoke_results):
    _, results = smoke_results
    found = fig4_kinds.claims({"results": results})
    decision = found[6:]
    assert all(DECISION in claim.claim for claim in decision)
    last = int(results["iteration"].max())
    final = results[results["iteration"] == last].groupby("method")["avg_regret"].mean()
    versus_both = [claim for claim in decision if "above both's" in claim.claim][0]
    assert f"{DECISION} {final[DECISION]:.4g}" in versus_both.evidence
    assert f"both {final['both']:.4g}" in versus_both.evidence
    entropy = decision[-1]
    assert "entropy" in entropy.claim and "all kinds" in entropy.evidence


@pytest.mark.parametrize(("others", "passed", "printed"),
                         [(19, False, "19 of 200 queries (9.50%"),
                          (20, True, "20 of 200 queries (10.00%"),
                          (21, True, "21 of 200 queries (10.50%")])
def test_the_share_of_other_kinds_prints_as_a_percentage(others, passed, printed):
    asked = ["language"] * others + ["comparison"] * (200 - others)
    results = pd.DataFrame({"method": "all_kinds", "true_reward": range(200),
                            "iteration": 1, "feedback": asked})
    verdict, evidence = fig4_kinds.checks.claim_other_kinds(results)
    assert verdict is passed and printed in evidence


def test_make_robustness_sweeps_fig4_kinds_at_seeds_1_to_3_and_both_plan_sets():
    makefile = (REPO_ROOT / "Makefile").read_text()
    target = makefile.split("\nrobustness:", 1)[1].split("\n\n", 1)[0]
    lines = re.findall(r"-m pipelines\.fig4_kinds \$\(SWEEP_INTO\)=\$\(ROBUSTNESS\)/\S+-plans \\\n"
                       r"\s+(.*)\n", target)  # its seeds 0-9 rerun: tests/test_robustness_rule.py
    assert len(lines) == 1
    assert sorted(lines[0].split()) == ["decision_plans=held_out,training", "seed=1,2,3"]


def test_robustness_checks_every_fig4_kinds_claim_of_each_job(smoke_results, tmp_path):
    _, results = smoke_results
    sweep = tmp_path / "fig4_kinds-plans"
    for job, overrides in enumerate((["seed=1", "decision_plans=held_out"],
                                     ["seed=1", "decision_plans=training"])):
        folder = sweep / str(job)
        (folder / ".hydra").mkdir(parents=True)
        (folder / ".hydra" / "overrides.yaml").write_text(
            "".join(f"- {item}\n" for item in ["n_jobs=1", *overrides]))
        results.to_csv(folder / "results.csv", index=False)
        write_job_description(folder, fig4_kinds)
    (sweep / "multirun.yaml").write_text("{}\n")
    found = robustness.collect(Path(tmp_path))
    expected = fig4_kinds.claims({"results": results})
    assert len(found) == 2 * len(expected) == 22
    assert set(found["variant"]) == {"fig4_kinds-plans: decision_plans=held_out seed=1",
                                     "fig4_kinds-plans: decision_plans=training seed=1"}
    assert list(found["claim"][:len(expected)]) == [claim.claim for claim in expected]
    assert list(found["passed"][:len(expected)]) == [bool(c.passed) for c in expected]
    rates = robustness.pass_rates(found)
    assert len(rates) == len(expected) and set(rates["variants"]) == {2}


def synthetic(kinds_regret, both_regret, kinds_asked, noise=0.0, decision_regret=None,
              decision_entropy=None, rewards=2):
    """Results with ``rewards`` r* (two by default): the regret curves (the same for every
    metric) plus +/- noise; all_kinds_decision's follows all_kinds' unless given, with its own
    entropy curve when ``decision_entropy`` is given."""
    rows = []
    curves = (("all_kinds", kinds_regret, None), ("both", both_regret, None),
              (DECISION, kinds_regret if decision_regret is None else decision_regret,
               decision_entropy))
    for method, curve, entropy in curves:
        for reward, sign in ((0, 1.0), (1, -1.0))[:rewards]:
            for iteration, value in enumerate(curve):
                value = value + sign * noise
                kind = (kinds_asked[iteration] if method in fig4_kinds.config.ALL_KINDS_METHODS
                        else "comparison")
                rows.append({"method": method, "true_reward": reward, "iteration": iteration,
                             "feedback": kind if iteration else "none", "volume": value,
                             "max_regret": value, "avg_regret": value,
                             "entropy": value if entropy is None else entropy[iteration]})
    return pd.DataFrame(rows)


def test_claims_pass_and_fail_with_the_data():
    asked = ["none", "off", "comparison", "language"]
    better = synthetic([3, 1, 0.5, 0.2], [3, 2, 1, 0.5], asked, decision_regret=[3, 1, 0.4, 0.1],
                       decision_entropy=[3, 2.5, 2, 1.5])
    assert all(claim.passed for claim in fig4_kinds.claims({"results": better}))
    worse = synthetic([3, 3, 3, 3], [3, 2, 1, 0.5],
                      ["none", "comparison", "comparison", "demonstration"],
                      decision_regret=[3, 3, 3, 3.5], decision_entropy=[3, 3, 3, 3])
    assert not any(claim.passed for claim in fig4_kinds.claims({"results": worse})[1:])
    # worse at the end, but within 2 standard errors of the paired difference: not refuted
    noisy = synthetic([3, 1, 0.5, 0.6], [3, 2, 1, 0.5], ["none"] * 4)
    noisy.loc[(noisy["method"] == "all_kinds") & (noisy["true_reward"] == 1), "avg_regret"] -= 0.2
    found = {claim.claim: claim for claim in fig4_kinds.claims({"results": noisy})}
    average = [c for text, c in found.items() if text.startswith("at the last iteration all "
                                                                 "kinds' average regret")][0]
    assert average.passed
    missing = fig4_kinds.claims({"results": better[better["method"] == "both"]})
    assert len(missing) == 1 and not missing[0].passed
    without = fig4_kinds.claims({"results": better[better["method"] != DECISION]})
    assert len(without) == 7 and all(claim.passed for claim in without[:6])
    assert not without[6].passed and DECISION in without[6].claim


def test_the_decision_claims_on_a_standard_error_fail_when_it_is_not_finite():
    one = synthetic([3, 1, 0.5, 0.2], [3, 2, 1, 0.5], ["none", "off", "comparison", "language"],
                    decision_regret=[3, 1, 0.4, 0.1], decision_entropy=[3, 2.5, 2, 1.5],
                    rewards=1)
    found = fig4_kinds.claims({"results": one})[6:]
    on_errors = [claim for claim in found if "standard errors" in claim.claim]
    assert len(on_errors) == 3
    assert all(not claim.passed and "no verdict beyond noise" in claim.evidence
               for claim in on_errors)
    assert all(claim.passed for claim in found if claim not in on_errors)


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
        ("decision_plans=test", "decision_plans"),
        ("methods=[all_kinds,all_kinds_decision,all_kinds]", "methods"),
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
    assert (claims["figure"] == "fig4_kinds").sum() == 11
