"""Figure 4's claims, checked on its table: demonstrations flatten, comparisons keep reducing
the volume, both is at most demonstrations, faster than comparisons, and asks demonstrations
first."""

from __future__ import annotations

import numpy as np

from pipelines.fig4.config import FIGURE, METRICS
from pipelines.fig4.tasks import summary
from pipelines.framework import Claim, lazy
from pipelines.gridworlds import METHODS

pd = lazy("pandas")


def _mean_curve(table: pd.DataFrame, method: str, metric: str) -> np.ndarray:
    rows = table[table["method"] == method].sort_values("iteration")
    return rows[f"{metric}_mean"].to_numpy()


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    table = summary(tables["results"], "hard")
    present = set(table["method"])
    if not set(METHODS) <= present:
        evidence = f"methods present: {sorted(present)}"
        return [Claim(FIGURE, "all three methods ran", False, evidence)]
    demo, comp, both = (
        {metric: _mean_curve(table, method, metric) for metric in (*METRICS, "chose_demonstration")}
        for method in METHODS
    )
    return [
        claim_demonstrations_flatten(demo["volume"]),
        claim_comparisons_keep_reducing(comp["volume"]),
        claim_both_at_most_demonstrations(demo, both),
        claim_both_faster_than_comparisons(comp["volume"], both["volume"]),
        claim_both_demonstrations_first(both["chose_demonstration"]),
    ]


def claim_demonstrations_flatten(volume: np.ndarray) -> Claim:
    drops = -np.diff(volume)
    late = drops[len(drops) // 2:]
    passed = bool(drops[0] == drops.max() and late.mean() < 0.1 * drops[0])
    return Claim(
        FIGURE, "demonstrations reduce volume most at iteration 1, then flatten", passed,
        f"volume drop at iteration 1: {drops[0]:.4f}; largest later drop {drops[1:].max():.4f}; "
        f"mean drop over the last {len(late)} iterations {late.mean():.5f} (< 10% of the first)",
    )


def claim_comparisons_keep_reducing(volume: np.ndarray) -> Claim:
    drops = -np.diff(volume)
    half = len(drops) // 2
    passed = bool((drops >= 0).all() and volume[-1] < volume[half])
    return Claim(
        FIGURE, "comparisons keep reducing the volume", passed,
        f"mean volume never rises; iteration {half}: {volume[half]:.4f} -> last: {volume[-1]:.4f}",
    )


def claim_both_at_most_demonstrations(demo: dict, both: dict) -> Claim:
    last = {metric: (both[metric][-1], demo[metric][-1]) for metric in METRICS}
    passed = all(b <= d + 1e-12 for b, d in last.values())
    evidence = "; ".join(
        f"{metric}: both {b:.4g} vs demonstrations {d:.4g}" for metric, (b, d) in last.items()
    )
    return Claim(FIGURE, "both <= demonstrations on all four metrics at the last iteration",
                 passed, f"at the last iteration, {evidence}")


def claim_both_faster_than_comparisons(comparison_volume: np.ndarray, both_volume: np.ndarray):
    target = comparison_volume[-1]
    reached = np.flatnonzero(both_volume <= target + 1e-12)
    first = int(reached[0]) if reached.size else None
    last_iteration = len(comparison_volume) - 1
    passed = first is not None and first < last_iteration
    return Claim(
        FIGURE, "both reaches the final volume of comparisons in fewer iterations", passed,
        f"comparisons' volume at iteration {last_iteration}: {target:.4f}; both reaches it at "
        f"iteration {first}",
    )


def claim_both_demonstrations_first(fraction: np.ndarray) -> Claim:
    early, late = fraction[1], fraction[-1]
    passed = bool(early >= 0.5 and late <= 0.5 and early > late)
    return Claim(
        FIGURE, "both picks demonstrations early and comparisons later", passed,
        f"fraction of 'both' runs asking a demonstration: {early:.2f} at iteration 1, "
        f"{late:.2f} at the last iteration",
    )
