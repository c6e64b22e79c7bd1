"""The beta-per-kind figure's claim (D-31), checked on its table alone."""

from __future__ import annotations

from pipelines.beta_per_kind.config import FIGURE
from pipelines.framework import Claim, lazy, verdict

pd = lazy("pandas")

SHARE = 0.8
"""The claim: the more rational kind's posterior mean beta is the larger for at least this share
of the r* (D-31)."""


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    return [Claim.check(FIGURE, "with true betas 4x apart, the joint posterior's mean beta is "
                        f"larger for the more rational kind (demonstrations) in at least "
                        f"{SHARE:.0%} of the r*", lambda: claim_more_rational(tables["results"]))]


def claim_more_rational(results: pd.DataFrame) -> tuple[bool, str]:
    last = results[results["event"] == results["event"].max()]
    larger = last["beta_mean_demonstration"] > last["beta_mean_comparison"]
    share = float(larger.mean())
    return verdict(share >= SHARE, (
        f"after {int(last['event'].iloc[0])} events: {int(larger.sum())} of {len(last)} r* "
        f"({share:.1%}, asked >= {SHARE:.0%}); mean beta demonstrations "
        f"{last['beta_mean_demonstration'].mean():.3g}, comparisons "
        f"{last['beta_mean_comparison'].mean():.3g}"), samples=len(last))
