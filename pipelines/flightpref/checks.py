"""FlightPref's claims (D-35), checked on its tables alone."""

from __future__ import annotations

import rrc
from pipelines.flightpref.config import FIGURE, PAPER
from pipelines.framework import Claim, lazy, verdict
from rrc.stats import NOISE_STDERRS, paired_difference

pd = lazy("pandas")

GOAL = PAPER["mixed"]


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    results = tables["results"]
    return [
        Claim.check(FIGURE, "the mixed reading's held-out accuracy is above the action-only "
                    "reading's beyond 2 SE of the paired difference over games",
                    lambda: claim_above(results, "mixed", "action")),
        Claim.check(FIGURE, "the reward reading's held-out accuracy is above the regression "
                    "from words to reward weights beyond 2 SE of the paired difference over "
                    "games", lambda: claim_above(results, "reward", "regression")),
        Claim.check(FIGURE, f"goal: the mixed reading's held-out accuracy (mean over every "
                    f"evaluation round) at or above the paper's {GOAL:.1%}",
                    lambda: claim_goal(results)),
    ]


def per_game(results: pd.DataFrame, metric: str = "accuracy") -> pd.DataFrame:
    """``metric`` averaged over each game's rounds, ``[game, reading]``."""
    return results.pivot_table(index="game", columns="reading", values=metric, aggfunc="mean")


def claim_above(results: pd.DataFrame, first: str, second: str) -> tuple[bool, str]:
    paired = per_game(results)
    missing = [r for r in (first, second) if r not in paired.columns]
    if missing:
        return False, f"readings {', '.join(missing)} not run"
    difference = paired_difference(paired[first], paired[second])
    pooled = results.groupby("reading")["accuracy"].mean()
    return verdict(difference.mean > NOISE_STDERRS * difference.stderr, (
        f"{first} {pooled[first]:.1%}, {second} {pooled[second]:.1%} (every round); per game, "
        f"paired difference {float(difference.mean):+.4f} +/- {float(difference.stderr):.4f} "
        f"(SE, {len(paired)} games)"), difference)


def claim_goal(results: pd.DataFrame) -> tuple[bool, str]:
    mixed = results[results["reading"] == "mixed"]
    if mixed.empty:
        return False, "the mixed reading not run"
    accuracy = float(mixed["accuracy"].mean())
    return accuracy >= GOAL, (
        f"mixed {accuracy:.1%} +/- {float(rrc.stats.stderr(mixed['accuracy'])):.1%} (SE over "
        f"{len(mixed)} rounds) against the paper's {GOAL:.1%}; reward "
        f"{results[results['reading'] == 'reward']['accuracy'].mean():.1%} "
        f"({PAPER['reward']:.1%}), action "
        f"{results[results['reading'] == 'action']['accuracy'].mean():.1%} "
        f"({PAPER['action']:.1%})")
