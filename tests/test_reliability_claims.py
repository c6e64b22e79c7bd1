"""A claim that needs a standard error cannot pass on a nan or infinite one.

With one ground truth the standard error is nan; an infinite value in the data makes the mean
or the standard error infinite or nan. Every noise-aware test of ``rrc.stats`` then gives a
failed verdict (``pipelines.framework.claims``), and every claim resting on one fails with
the reason in its evidence.
"""

from __future__ import annotations

import importlib
import re

import numpy as np
import pytest
from conftest import smoke_config

from pipelines.framework.claims import noise_undefined, too_few, verdict
from rrc import stats

NAN, INF = np.nan, np.inf
REASON = "no verdict beyond noise"

# Paired curves [true, point] whose difference is a clear rise (+1 at every point) when all is
# finite; each case spoils it one way.
RISING = np.array([[1.0, 2.0], [2.0, 3.1], [3.0, 3.9]])
BASE = RISING - 1.0 - np.array([[0.0, 0.05], [0.0, -0.05], [0.0, 0.0]])


def _spoiled(value: float, rows: slice = slice(None)) -> np.ndarray:
    curves = RISING.copy()
    curves[rows, 1] = value
    return curves


SPOILED = {
    "one ground truth": (RISING[:1], BASE[:1]),
    "nan in one r*": (_spoiled(NAN, slice(1, 2)), BASE),
    "inf in one r*": (_spoiled(INF, slice(1, 2)), BASE),
    "-inf in one r*": (_spoiled(-INF, slice(1, 2)), BASE),
    "inf in both curves": (_spoiled(INF), _spoiled(INF)),
}


def test_the_unspoiled_curves_rise_beyond_noise():
    assert stats.rise_beyond(RISING, BASE)[0]
    assert stats.no_dip_beyond(RISING, BASE)[0]
    assert noise_undefined(stats.paired_difference(RISING, BASE)) == ""


@pytest.mark.parametrize("helper", [stats.rise_beyond, stats.no_dip_beyond])
@pytest.mark.parametrize("case", SPOILED)
def test_a_verdict_on_a_non_finite_estimate_fails(helper, case):
    # "raises" has no evidence of a rise; "does not lower" could hide a dip in unknown noise
    curves, reference = SPOILED[case]
    passed, difference = helper(curves, reference)
    assert not passed
    assert REASON in noise_undefined(difference)


@pytest.mark.parametrize("mean, error", [
    (1.0, NAN), (1.0, INF), (INF, 0.1), (INF, NAN), (INF, INF), (NAN, 0.1), (-INF, 0.1),
    (NAN, NAN),
])
def test_beyond_noise_is_false_when_the_mean_or_the_stderr_is_not_finite(mean, error):
    estimate = stats.Estimate(np.array([mean, 1.0]), np.array([error, 0.1]))
    assert stats.beyond_noise(estimate).tolist() == [False, True]
    flipped = stats.Estimate(-estimate.mean, estimate.stderr)
    assert stats.beyond_noise(flipped).tolist() == [False, False]


@pytest.mark.parametrize("samples, mean_finite", [
    ([4.0], True), ([1.0, NAN, 3.0], False), ([1.0, INF], False), ([-INF, INF], False),
])
def test_the_stderr_of_one_sample_or_non_finite_data_is_nan(samples, mean_finite):
    estimate = stats.mean_and_stderr(samples)
    assert np.isnan(estimate.stderr)
    assert bool(np.isfinite(estimate.mean)) == mean_finite
    assert noise_undefined(estimate).startswith(
        "the standard error is nan" if mean_finite else "the mean is")


def test_a_paired_difference_of_infinities_is_nan_not_a_rise():
    difference = stats.paired_difference([INF, INF, INF], [INF, INF, INF])
    assert np.isnan(difference.mean) and np.isnan(difference.stderr)
    assert not stats.beyond_noise(difference)


@pytest.mark.parametrize("mean, error, named", [
    (1.0, NAN, "the standard error is nan at 1 of 1 point"),
    (1.0, INF, "the standard error is inf at 1 of 1 point"),
    (INF, 0.5, "the mean is inf at 1 of 1 point"),
    (-INF, NAN, "the mean is -inf at 1 of 1 point and the standard error is nan"),
])
def test_verdict_fails_and_says_what_is_not_finite(mean, error, named):
    passed, evidence = verdict(True, "rise 1.8 +/- x", stats.Estimate(mean, error))
    assert not passed
    assert evidence.startswith("rise 1.8 +/- x; fails: ") and named in evidence
    assert evidence.endswith(REASON)


def test_verdict_keeps_a_finite_verdict_and_its_evidence():
    finite = stats.Estimate(np.array([1.0, 2.0]), np.array([0.1, 0.2]))
    assert verdict(True, "evidence", finite) == (True, "evidence")
    assert verdict(False, "evidence", finite) == (False, "evidence")
    assert verdict(0, "evidence") == (False, "evidence")  # no estimate: nothing to check


# --- every claim of the figures that rests on a standard error --------------------------------

ONE_TRUTH = {
    "fig5": ["ground_truth_angles_deg=[30]"],
    "fig6": ["n_ground_truths=1"],
    "fig6_adaptive": ["n_ground_truths=1"],
    "fig6_scenes": ["n_ground_truths=1"],
    "beta_per_kind": ["n_ground_truths=1"],
}
# The claims whose standard error is taken over r*: with one r* each must fail.
OVER_TRUE_REWARDS = {
    "fig5": ["at most the naive robot's", "advantage grows"],
    "fig6": ["the KL grows", "the KL is the largest", "does not lower", "raises the expected"],
    "fig6_adaptive": ["within", "raises the expected regret", "concentrates"],
    "fig6_scenes": ["beyond noise in both directions", "rises beyond noise in about half",
                    "KL at beta_0 = 10 is positive"],
    "beta_per_kind": ["in at least 80% of the r*"],
}
CANNOT_BE_JUDGED = "fewer than the 2 a share or a split of the r* needs: cannot be judged"


@pytest.mark.parametrize("pipeline", ONE_TRUTH)
def test_with_one_ground_truth_every_claim_on_a_stderr_over_r_star_fails(pipeline, tmp_path):
    module = importlib.import_module(f"pipelines.{pipeline}")
    config = module.validate(smoke_config(pipeline, tmp_path, *ONE_TRUTH[pipeline]))
    claims = module.claims(module.run(config))
    for part in OVER_TRUE_REWARDS[pipeline]:
        [claim] = [claim for claim in claims if part in claim.claim]
        assert not claim.passed, claim
        # the reason: no standard error, or (a share or a split of the r*) too few r*
        assert REASON in claim.evidence or CANNOT_BE_JUDGED in claim.evidence, claim
        assert "check raised" not in claim.evidence, claim


@pytest.mark.parametrize(("samples", "judged"), [(0, False), (1, False), (2, True), (5, True)])
def test_a_share_of_the_r_star_is_judged_on_two_or_more(samples, judged):
    assert (too_few(samples) == "") == judged
    passed, evidence = verdict(True, f"{samples} of {samples} r*", samples=samples)
    assert passed == judged
    assert (CANNOT_BE_JUDGED in evidence) == (not judged)
    assert verdict(False, "none", samples=samples)[0] is False  # never turns a failure


@pytest.mark.slow
def test_fig6_with_one_ground_truth_does_not_pass_on_a_rise_of_unknown_noise(run_module):
    """The command of the report: `fig6 experiment=fig6_smoke n_ground_truths=1`."""
    done = run_module("pipelines.fig6", "experiment=fig6_smoke", "n_ground_truths=1",
                      "n_jobs=1", "progress=false")
    assert done.returncode == 0, done.stderr[-2000:]
    output = done.stdout + done.stderr
    [line] = [line for line in output.splitlines() if "the KL grows with beta_0" in line]
    assert "[FAIL]" in line and re.search(r"paired rise -?[0-9.]+ \+/- nan", line)
    assert "the standard error is nan" in line and REASON in line
