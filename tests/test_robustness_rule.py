"""Pass rates that do not flatter (issue 30, point 8): a claim whose evidence lies within its own
SE of its threshold at some variant is rated on seeds 0-9, and one that passes at fewer than half
of the runs it is rated on does not hold. Synthetic claim results, near and far from their
thresholds, in the evidence forms the pipelines print."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipelines import fig4_kinds, flightpref, linear_domain, report, robustness
from pipelines.framework import Claim, margins_of
from pipelines.framework.pass_rates import (
    MARGIN_COLUMNS,
    Margin,
    is_near,
    is_wide,
    margin,
    nearest,
    pass_rates,
)
from rrc import stats

REPO_ROOT = Path(__file__).resolve().parents[1]


def paired(mean: float, stderr: float) -> str:
    return f"query 20: a 0.1, b 0.2; paired difference {mean:+.4f} +/- {stderr:.4f} (SE, 5 runs)"


def share(others: int, n: int) -> str:
    return (f"share of other kinds {others} of {n} queries ({others / n:.2%}, asked >= 10%; "
            "comparison 100)")


NOT_ABOVE = "at the last iteration x is not above y beyond 2 standard errors"
BELOW = "x is below y at the last query beyond 2 SE of the paired difference"


@pytest.mark.parametrize("claim, mean, stderr, threshold", [
    (NOT_ABOVE, 0.03, 0.02, 0.04), (NOT_ABOVE, -0.1, 0.01, 0.02),
    (BELOW, -0.030, 0.017, -0.034), ("x is above y beyond 2 SE", 0.5, 0.1, 0.2)])
def test_a_paired_difference_is_compared_with_2_se_on_the_claims_side(claim, mean, stderr,
                                                                      threshold):
    found = margin(claim, paired(mean, stderr))
    assert found == Margin(mean, stderr, pytest.approx(threshold, abs=1e-12))


def test_a_share_of_queries_has_its_binomial_standard_error():
    found = margin("asks other kinds in at least 10%", share(19, 200))
    assert found.estimate == pytest.approx(0.095) and found.threshold == pytest.approx(0.1)
    assert found.stderr == pytest.approx(math.sqrt(0.095 * 0.905 / 200))


def test_evidence_without_a_standard_error_has_no_margin():
    for evidence in ["a: 0.5 -> 0.2", "both's regret at the last iteration: 0.1", "", "nan"]:
        assert margin("a claim", evidence) is None


@pytest.mark.parametrize("found, near", [
    (Margin(0.095, 0.02, 0.10), True),     # half an SE below: on the boundary
    (Margin(0.119, 0.02, 0.10), True),     # just under one SE above
    (Margin(0.125, 0.02, 0.10), False),    # beyond one SE
    (Margin(-0.5, 0.01, 0.02), False),     # far
    (Margin(0.0, math.nan, 0.0), False),   # undefined noise: failed anyway, not rerun
    (None, False)])
def test_near_means_within_one_own_se_of_the_threshold(found, near):
    assert is_near(found) is near


def rows(figure, claim, sweeps: dict[str, list[tuple[bool, str]]]) -> pd.DataFrame:
    """Robustness rows of one claim: for each sweep, (passed, evidence) at seeds 0, 1, ..."""
    return pd.DataFrame([{"figure": figure, "claim": claim, "variant": f"{sweep}: seed={seed}",
                          "passed": passed, "evidence": evidence}
                         for sweep, runs in sweeps.items()
                         for seed, (passed, evidence) in enumerate(runs)])


def test_a_claim_near_its_threshold_is_rated_on_seeds_0_to_9_and_may_not_hold():
    # fig4_kinds' known case: 2 of 3 at the first seeds, one of them 9.5%; 4 of 10 at seeds 0-9
    first = [(True, share(22, 200)), (True, share(24, 200)), (False, share(19, 200))]
    wide = [(share_passes, share(n, 200)) for share_passes, n in
            [(True, 21), (True, 22), (True, 24), (False, 19), (False, 19), (False, 14),
             (False, 16), (False, 14), (True, 22), (False, 13)]]
    table = rows("fig4_kinds", "asks other kinds", {"fig4_kinds-plans": first,
                                                     "fig4_kinds-seeds10": wide})
    rate = pass_rates(table).iloc[0]
    assert bool(rate.near) and rate.rated_on == "seeds 0-9"
    assert (int(rate.passed), int(rate.variants)) == (4, 10) and not rate.holds
    assert rate.failing.count("fig4_kinds-seeds10") == 6 and "plans" not in rate.failing


def test_a_claim_far_from_its_threshold_keeps_its_pass_rate_over_the_variants():
    first = [(True, paired(-0.2, 0.01))] * 3
    table = rows("f", NOT_ABOVE, {"f-seed": first, "f-seeds10": [(False, paired(-0.2, 0.01))]})
    rate = pass_rates(table).iloc[0]
    assert not rate.near and rate.rated_on == "variants" and rate.holds
    assert (int(rate.passed), int(rate.variants)) == (3, 3)


def test_a_near_claim_without_seeds_0_to_9_says_so_and_half_the_runs_hold():
    table = rows("f", BELOW, {"f-seed": [(True, paired(-0.05, 0.01)), (False, paired(-0.030,
                                                                                     0.017))]})
    rate = pass_rates(table).iloc[0]
    assert rate.near and rate.rated_on == "variants (seeds 0-9 not run)"
    assert rate.holds  # 1 of 2 is half: it holds; fewer than half would not


def test_wide_sweeps_are_named_by_their_folder():
    assert is_wide("fig4_kinds-seeds10: decision_plans=training seed=4")
    assert not is_wide("fig4_kinds-plans: seed=1") and not is_wide("seeds10-x: seed=1")


def test_the_report_gives_the_wider_rate_and_says_a_claim_does_not_hold():
    claims = pd.DataFrame({"figure": ["f"], "claim": [BELOW], "passed": [True],
                           "evidence": [paired(-0.05, 0.01)]})
    table = rows("f", BELOW, {"f-seed": [(True, paired(-0.03, 0.017))] * 3,
                              "f-seeds10": [(True, "")] * 3 + [(False, "")] * 7})
    page = report.render_report([], claims, table, {})
    assert "3/10" in page and "near its threshold; seeds 0-9" in page and "does not hold" in page


@pytest.mark.parametrize("module", [fig4_kinds, linear_domain, flightpref])
def test_every_claim_with_an_se_in_these_pipelines_prints_a_form_the_rule_reads(module):
    """The rule reads the evidence these claims print: each paired-difference or share claim's
    evidence gives a margin (here from the pipelines' own evidence builders)."""
    rng = np.random.default_rng(0)
    if module is fig4_kinds:
        asked = ["comparison"] * 180 + ["binary"] * 20
        results = pd.DataFrame({"method": "all_kinds", "true_reward": range(200),
                                "iteration": 1, "feedback": asked})
        _, evidence = fig4_kinds.checks.claim_other_kinds(results)
        assert margin("asks other kinds", evidence) == Margin(0.1, pytest.approx(0.0212, abs=1e-4),
                                                              0.1)
    elif module is linear_domain:
        runs = pd.DataFrame({"reward_index": 0, "run": range(5), "query": 20, "cpu_s": 1.0,
                             "performance": 0.9})
        results = pd.concat([runs.assign(method=m, distance=rng.normal(0.1, 0.01, 5))
                             for m in ("all_kinds", "random_kind")])
        _, evidence = linear_domain.claim_beats_random(results)
        found = margin("all kinds (information gain) is below the random kind beyond 2 SE",
                       evidence)
        assert found is not None and found.threshold < 0
    else:
        results = pd.DataFrame({"game": np.repeat(range(6), 2), "reading": ["mixed", "action"] * 6,
                                "accuracy": rng.uniform(0.5, 0.9, 12)})
        _, evidence = flightpref.checks.claim_above(results, "mixed", "action")
        assert margin("mixed is above action beyond 2 SE", evidence) is not None
        _, goal = flightpref.checks.claim_goal(results.assign(reading="mixed"))
        assert margin("goal", goal).threshold == pytest.approx(flightpref.checks.GOAL, abs=5e-4)


def test_make_robustness_reruns_the_near_claims_figures_at_seeds_0_to_9():
    makefile = (REPO_ROOT / "Makefile").read_text()
    target = makefile.split("\nrobustness:", 1)[1].split("\n\n", 1)[0]
    wide = re.findall(r"-m pipelines\.(\w+) \$\(SWEEP_INTO\)=\$\(ROBUSTNESS\)/(\S+)-seeds10 \\\n"
                      r"\s+(.*)\n", target)
    # the figures whose claims sat within one SE of their thresholds at a variant (fig5 draws
    # nothing at random: its seed is unused, so seeds 0-9 would repeat one run)
    assert {figure for figure, _, _ in wide} >= {
        "fig4_kinds", "linear_domain", "fig6", "fig6_adaptive", "fig6_scenes",
        "linear_domain_inquire", "linear_domain_inquire_lds"}
    for figure, sweep, overrides in wide:
        assert sweep == figure and "seed=0,1,2,3,4,5,6,7,8,9" in overrides.split()
    assert "-m pipelines.flightpref $(SWEEP_INTO)=$(ROBUSTNESS)/flightpref-" in target
    assert robustness.WIDE_SWEEP == "-seeds10"


# --- margins the checks give (the rule reads them before the evidence's text) -------------------

def test_margins_of_puts_each_points_threshold_at_its_own_standard_errors():
    estimate = stats.Estimate(np.array([0.3, -0.1, 0.0]), np.array([0.1, 0.05, 0.2]))
    above = margins_of(estimate)
    assert [m.estimate for m in above] == [0.3, -0.1, 0.0]
    assert [m.threshold for m in above] == pytest.approx([0.2, 0.1, 0.4])
    below = margins_of(estimate, -stats.NOISE_STDERRS, offset=0.5)
    assert [m.threshold for m in below] == pytest.approx([0.3, 0.4, 0.1])
    assert margins_of(stats.Estimate(0.2, 0.1)) == (Margin(0.2, 0.1, pytest.approx(0.2)),)


def test_a_check_may_give_its_margins_and_a_broken_check_gives_none():
    given = (Margin(0.25, 0.1, 0.2),)
    claim = Claim.check("f", "c", lambda: (True, "rise 0.25 +/- 0.1", given))
    assert claim.passed and claim.margins == given
    assert Claim.check("f", "c", lambda: (False, "a count")).margins == ()
    broken = Claim.check("f", "c", lambda: 1 / 0)
    assert not broken.passed and broken.margins == () and "ZeroDivisionError" in broken.evidence


def test_nearest_is_the_margin_fewest_of_its_standard_errors_from_its_threshold():
    rng = np.random.default_rng(3)
    for _ in range(50):
        found = [Margin(float(e), float(s), float(t)) for e, s, t in
                 zip(rng.normal(size=6), rng.uniform(0.01, 1, 6), rng.normal(size=6),
                     strict=True)]
        distances = [abs(m.estimate - m.threshold) / m.stderr for m in found]
        assert nearest(found) == found[int(np.argmin(distances))]
    # no noise (a standard error of 0) or undefined noise: nothing to be near
    assert nearest([Margin(0.0, 0.0, 0.0), Margin(1.0, math.nan, 0.0)]) is None
    assert not is_near(Margin(0.0, 0.0, 0.0))


def test_the_rule_reads_a_rows_margin_columns_before_its_evidence():
    text = "rise 0.25 +/- 0.1 (a form the evidence reader does not know)"
    near_row = {"figure": "f", "claim": "x rises", "variant": "f-seed: seed=1", "passed": True,
                "evidence": text, "margin_estimate": 0.25, "margin_stderr": 0.1,
                "margin_threshold": 0.2}
    far_row = {**near_row, "margin_estimate": 2.0}
    assert margin("x rises", text) is None
    assert bool(pass_rates(pd.DataFrame([near_row])).iloc[0].near)
    assert not pass_rates(pd.DataFrame([far_row])).iloc[0].near
    # without margin columns (a table written before checks gave them) the evidence is read
    unread = {**near_row, "evidence": paired(0.03, 0.02), "margin_estimate": math.nan}
    assert bool(pass_rates(pd.DataFrame([unread])).iloc[0].near)
    old = pd.DataFrame([unread]).drop(columns=list(MARGIN_COLUMNS))
    assert bool(pass_rates(old).iloc[0].near)
