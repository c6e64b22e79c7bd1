"""fig4_kinds' claims (D-22, D-30), checked on its table alone."""

from __future__ import annotations

import numpy as np

from pipelines.fig4_kinds.config import DECISION, FIGURE, METHODS
from pipelines.fig4_kinds.tasks import curves_of
from pipelines.framework import Claim, lazy, verdict
from rrc.stats import NOISE_STDERRS, beyond_noise, paired_difference

pd = lazy("pandas")


def paired_at(results: pd.DataFrame, metric: str, iteration: int) -> dict[str, np.ndarray]:
    """``metric`` at ``iteration`` per method, as arrays in the order of the sorted r*."""
    rows = results[results["iteration"] == iteration]
    table = rows.pivot(index="true_reward", columns="method", values=metric).sort_index()
    return {method: table[method].to_numpy(float) for method in table.columns}


D22_METHODS = METHODS[:4]
"""The methods D-22's claims are about (fixed before all_kinds_decision existed)."""
LABELS = {"all_kinds": "all kinds", "both": "both", DECISION: DECISION}


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    results = tables["results"]
    present = set(results["method"])
    if not {"both", "all_kinds"} <= present:
        return [Claim(FIGURE, "both and all_kinds ran", False,
                      f"methods present: {sorted(present)}")]
    curves = curves_of(results)
    last = int(results["iteration"].max())
    d22_curves = {method: curve for method, curve in curves.items() if method in D22_METHODS}
    return [
        Claim.check(FIGURE, "every method's average regret falls from the prior to the last "
                    "iteration", lambda: claim_regret_falls(d22_curves)),
        Claim.check(FIGURE, "all kinds reaches both's final average regret in no more "
                    "iterations than both", lambda: claim_reaches_as_fast(curves)),
        *(Claim.check(FIGURE, f"at the last iteration all kinds' {label} is not above both's "
                      "beyond 2 standard errors of the paired difference over r*",
                      lambda metric=metric: claim_not_worse(results, metric, last))
          for metric, label in (("avg_regret", "average regret"), ("max_regret", "max regret"),
                                ("volume", "credible-set volume"))),
        Claim.check(FIGURE, "all kinds asks kinds other than demonstrations and comparisons in "
                    "at least 10% of its queries", lambda: claim_other_kinds(results)),
        *decision_claims(results, curves, last, present),
    ]


def decision_claims(results: pd.DataFrame, curves: dict, last: int, present: set) -> list[Claim]:
    """D-30's claims about all_kinds_decision, against all_kinds and both, paired over r*."""
    if DECISION not in present:
        return [Claim(FIGURE, f"{DECISION} ran", False, f"methods present: {sorted(present)}")]
    return [
        Claim.check(FIGURE, f"{DECISION}'s average regret falls from the prior to the last "
                    "iteration", lambda: claim_regret_falls({DECISION: curves[DECISION]})),
        *(Claim.check(FIGURE, f"at the last iteration {DECISION}'s average regret is not above "
                      f"{whose} beyond 2 standard errors of the paired difference over r*",
                      lambda other=other: claim_not_worse(results, "avg_regret", last, DECISION,
                                                          other))
          for other, whose in (("all_kinds", "all kinds'"), ("both", "both's"))),
        Claim.check(FIGURE, f"{DECISION} reaches both's final average regret in no more "
                    "iterations than both", lambda: claim_reaches_as_fast(curves, DECISION)),
        Claim.check(FIGURE, f"at the last iteration {DECISION}'s belief entropy is above all "
                    "kinds' beyond 2 standard errors of the paired difference over r* (it "
                    "learns what the plans depend on, not the whole reward)",
                    lambda: claim_above(results, "entropy", last, DECISION, "all_kinds")),
    ]


def claim_regret_falls(curves: dict) -> tuple[bool, str]:
    falls = {method: (curve["avg_regret"][0][0], curve["avg_regret"][0][-1])
             for method, curve in curves.items()}
    passed = all(final < prior for prior, final in falls.values())
    return passed, "; ".join(f"{method}: {prior:.4g} -> {final:.4g}"
                             for method, (prior, final) in falls.items())


def claim_reaches_as_fast(curves: dict, method: str = "all_kinds") -> tuple[bool, str]:
    both = curves["both"]["avg_regret"][0]
    kinds = curves[method]["avg_regret"][0]
    target = both[-1]
    both_first = int(np.flatnonzero(both <= target + 1e-12)[0])
    reached = np.flatnonzero(kinds <= target + 1e-12)
    kinds_first = int(reached[0]) if reached.size else None
    passed = kinds_first is not None and kinds_first <= both_first
    return passed, (f"both's average regret at the last iteration: {target:.4g}, first reached "
                    f"by both at iteration {both_first}, by {LABELS[method]} at iteration "
                    f"{kinds_first}")


def _paired_evidence(paired: dict, difference, iteration: int, first: str,
                     second: str) -> str:
    return (f"iteration {iteration}: {LABELS[first]} {paired[first].mean():.4g}, "
            f"{LABELS[second]} {paired[second].mean():.4g}; paired difference "
            f"{float(difference.mean):.4g} +/- {float(difference.stderr):.2g} (standard error, "
            f"{len(paired[second])} r*)")


def claim_not_worse(results: pd.DataFrame, metric: str, iteration: int, first: str = "all_kinds",
                    second: str = "both") -> tuple[bool, str]:
    paired = paired_at(results, metric, iteration)
    difference = paired_difference(paired[first], paired[second])
    mean, stderr = float(difference.mean), float(difference.stderr)
    passed = mean <= NOISE_STDERRS * stderr + 1e-12  # nan or inf: verdict fails it, with why
    return verdict(passed, _paired_evidence(paired, difference, iteration, first, second),
                   difference)


def claim_above(results: pd.DataFrame, metric: str, iteration: int, first: str,
                second: str) -> tuple[bool, str]:
    """``first``'s metric above ``second``'s beyond noise (2 standard errors, finite)."""
    paired = paired_at(results, metric, iteration)
    difference = paired_difference(paired[first], paired[second])
    passed = bool(beyond_noise(difference))
    return verdict(passed, _paired_evidence(paired, difference, iteration, first, second),
                   difference)


def claim_other_kinds(results: pd.DataFrame) -> tuple[bool, str]:
    asked = results[(results["method"] == "all_kinds") & (results["iteration"] > 0)]["feedback"]
    counts = asked.value_counts()
    others = int((~asked.isin(["demonstration", "comparison"])).sum())
    other = others / len(asked) if len(asked) else 0.0
    listing = ", ".join(f"{kind} {count}" for kind, count in counts.items())
    return other >= 0.1, (f"share of other kinds {others} of {len(asked)} queries ({other:.2%}, "
                          f"asked >= 10%; {listing})")
