"""fig6_scenes: config, a smoke run, the claims over the scene distribution, and the report's
robustness rates and provenance."""

from __future__ import annotations

import json
import re

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from conftest import compose_config as paper_config  # noqa: E402
from conftest import smoke_config  # noqa: E402

from pipelines import fig6_scenes, report, robustness  # noqa: E402
from pipelines.framework import ConfigError  # noqa: E402
from rrc.envs.gridworld import lava  # noqa: E402


def compose_config(tmp_path, *overrides):
    return smoke_config("fig6_scenes", tmp_path, *overrides)


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    cfg = compose_config(tmp_path_factory.mktemp("fig6_scenes"))
    fig6_scenes.validate(cfg)
    return fig6_scenes.run(fig6_scenes.validate(cfg)), cfg


def test_paper_config_has_forty_scenes_and_three_k(tmp_path):
    cfg = paper_config("fig6_scenes", [f"paths.outputs={tmp_path}"])
    fig6_scenes.validate(cfg)
    assert cfg.generator.n_scenes >= 40
    assert fig6_scenes.config.correction_counts(fig6_scenes.validate(cfg)) == [2, 3, 5]


@pytest.mark.parametrize(("override", "key"), [
    ("generator.corrections=0", "generator.corrections"),
    ("generator.corrections=[2,500]", "generator.corrections[1]"),
    ("generator.corrections=[3,0]", "generator.corrections[1]: got 0"),
    ("generator.cols.low=5", "generator: rows, cols: got"),
    ("robot.decision_rules=[median]", "robot.decision_rules[0]"),
    ("generator.rows.high=2", "generator.rows"),
    ("generator.spur_probability=2", "generator.spur_probability"),
    ("human.beta0_star=[0,1]", "human.beta0_star"),
    ("+generator.typo=1", "generator.typo"),
])
def test_bad_values_name_their_key(tmp_path, override, key):
    with pytest.raises(ConfigError, match="^" + re.escape(key)):
        fig6_scenes.validate(compose_config(tmp_path, override))


@pytest.mark.parametrize("spur", [-0.1, 0.0, 0.5, 1.0, 1.5])
def test_the_generator_s_ranges_are_the_library_s(tmp_path, spur):
    """The schema takes what rrc.envs.gridworld.lava.random_scene takes, and refuses the rest
    with the library's words."""
    cfg = compose_config(tmp_path, f"generator.spur_probability={spur}")
    try:
        lava.random_scene(np.random.default_rng(0), 2, spur_probability=spur)
    except ValueError as error:
        with pytest.raises(ConfigError, match="^generator." + re.escape(str(error)) + "$"):
            fig6_scenes.validate(cfg)
    else:
        assert fig6_scenes.validate(cfg).generator.spur_probability == spur


def test_tables_hold_every_scene_rule_and_k(tables):
    (results, scenes), cfg = (tables[0]["results"], tables[0]["scenes"]), tables[1]
    random = results[results["kind"] == "random"]
    ks = fig6_scenes.config.correction_counts(fig6_scenes.validate(cfg))
    assert sorted(random["k"].unique()) == ks
    assert random.groupby("k")["scene"].nunique().eq(cfg.generator.n_scenes).all()
    assert set(results["rule"]) == set(cfg.robot.decision_rules)
    assert set(results.loc[results["kind"] == "committed", "scene"]) == set(cfg.env.scenes)
    # every scene's map is saved, with its corrections
    for (_, _, k), part in scenes.groupby(["kind", "scene", "k"]):
        assert len(json.loads(part["corrections"].iloc[0])) == k
    # the KL is zero at beta_0 = beta_0* = 0 and the regret is non-negative
    assert np.allclose(results.loc[results["beta0"] == 0, "kl"], 0.0)
    assert (results["expected_regret"] >= -1e-12).all()


def test_scene_i_shares_its_layout_across_k(tables):
    scenes = tables[0]["scenes"]
    random = scenes[scenes["kind"] == "random"]
    maps = random.groupby(["scene", "k"])["map"].apply(tuple).unstack("k")
    assert (maps.nunique(axis=1) == 1).all()  # the same map at every k


def test_plot_and_claims_run(tables):
    figure = fig6_scenes.plot(tables[0])["fig6_scenes"]
    assert len(figure.axes) == 2
    outcomes = fig6_scenes.claims(tables[0])
    assert len(outcomes) == 6
    assert all("raised" not in claim.evidence for claim in outcomes)  # no check crashed


def _summary_with_changes(changes, stderr=0.01, rule="posterior", k=3):
    return pd.DataFrame({
        "kind": "random", "scene": [f"s{i}" for i in range(len(changes))], "k": k, "rule": rule,
        "regret_first": 1.0, "regret_last": 1.0 + np.asarray(changes),
        "change": changes, "change_stderr": stderr, "relative_change": changes,
        "kl_last": 1.0, "kl_last_stderr": 0.1,
    })


def test_both_signs_needs_a_rise_and_a_fall_beyond_noise():
    assert fig6_scenes.checks._both_signs(_summary_with_changes([0.1, -0.1, 0.0]))[0]
    # a dip within noise is not a fall
    assert not fig6_scenes.checks._both_signs(_summary_with_changes([0.1, -0.015, 0.0]))[0]


def test_more_corrections_fails_on_a_real_effect():
    low = _summary_with_changes(np.linspace(0, 0.1, 10), k=2)
    same = _summary_with_changes(np.linspace(0, 0.1, 10) + 0.001 * (-1) ** np.arange(10), k=5)
    higher = _summary_with_changes(np.linspace(0, 0.1, 10) + 0.05, k=5)
    assert fig6_scenes.checks._more_corrections(pd.concat([low, same]))[0]
    assert not fig6_scenes.checks._more_corrections(pd.concat([low, higher]))[0]


# --- robustness rates and provenance in the report ---------------------------------------------


def test_report_shows_pass_rates_and_provenance(tmp_path):
    claims = pd.DataFrame({"figure": ["fig5", "fig5"], "claim": ["a", "b"],
                           "passed": [True, False], "evidence": ["x", "y"]})
    rates = pd.DataFrame({"figure": ["fig5"] * 3, "claim": ["a", "a", "a"],
                          "variant": ["v1", "v2", "v3"], "passed": [True, False, True],
                          "evidence": ["", "", ""]})
    config = tmp_path / "run" / ".hydra" / "config.yaml"
    config.parent.mkdir(parents=True)
    config.write_text("seed: 0\n")
    folder = tmp_path / "results" / "fig5"
    report.record_provenance(folder, [config], started=0.0, commit="abc123")
    provenance = report.load_provenance(tmp_path)
    page = report.render_report([], claims, rates, provenance)
    assert "2/3" in page and "failing: v2" in page and "not run" in page
    assert "abc123" in page and 'href="configs/fig5.yaml"' in page
    assert (tmp_path / "report" / "configs" / "fig5.yaml").read_text() == "seed: 0\n"


def test_variant_names_keep_only_settings():
    name = robustness.variant_name({"seed": 2, "n_jobs": 1, "hydra/launcher": "joblib",
                                    "reward_space.n": 50, "paths.outputs": "x"})
    assert name == "reward_space.n=50 seed=2"
    assert robustness.variant_name({"n_jobs": 1}) == "defaults"


def test_pass_rates_count_and_name_the_failures():
    rows = pd.DataFrame({"figure": "f", "claim": ["c", "c", "d"], "variant": ["v1", "v2", "v1"],
                         "passed": [True, False, True], "evidence": ""})
    rates = robustness.pass_rates(rows).set_index("claim")
    assert rates.loc["c", "passed"] == 1 and rates.loc["c", "variants"] == 2
    assert rates.loc["c", "failing"] == "v2" and rates.loc["d", "failing"] == ""


def test_claims_that_compare_estimates_with_their_se_give_their_margins(tables):
    """``make robustness`` reads these margins: the mean change, the MAP share (its binomial SE
    against both ends of 'about half'), the k = 5 against k = 2 difference (both sides of 'no
    move beyond noise') and each scene's KL; the counts of scenes and the quantiles give none."""
    outcomes = {claim.claim: claim for claim in fig6_scenes.claims(tables[0])}
    with_margins = {text for text, claim in outcomes.items() if claim.margins}
    assert len(with_margins) == 4
    assert not any("depends on the scene" in text or "typical" in text for text in with_margins)
    share = next(claim for text, claim in outcomes.items() if "about half" in text)
    assert sorted(m.threshold for m in share.margins) == list(fig6_scenes.checks.ABOUT_HALF)
    moved = next(claim for text, claim in outcomes.items() if "more corrections" in text)
    assert sorted(m.threshold for m in moved.margins) == pytest.approx(
        [-2 * moved.margins[0].stderr, 2 * moved.margins[0].stderr])
