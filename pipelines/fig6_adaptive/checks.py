"""The adaptive robot's claims, checked on its tables alone."""

from __future__ import annotations

import numpy as np

from pipelines.fig6_adaptive.config import FIGURE
from pipelines.framework import Claim, lazy, margins_of, too_few, verdict
from pipelines.lava_scenes import PAPER_BETA0_STAR
from rrc import stats

pd = lazy("pandas")

# The claim's margin: the inferred-beta_0 robot's regret may exceed that of the fixed robot
# chosen without hindsight (the best fixed beta_0 on the other half of the r*) by at most this
# fraction of the spread between the worst and the best fixed robot of the column.
MARGIN_FRACTION = 0.1
# "Concentrates": from the first event to the last of the concentration sequence, the
# posterior's expected error |beta_0 - beta_0*| falls to at most ERROR_FACTOR of its first value
# and its sd to at most SD_FACTOR, each beyond 2 standard errors over r* (decided before the
# numbers were seen; constants so that ``pipelines.verify`` re-checks from the tables alone).
ERROR_FACTOR = 0.5
SD_FACTOR = 2.0 / 3.0


def _wide(results: pd.DataFrame, beta0_star: float):
    """One column: fixed robots ``[true, beta0]`` and the inferred robot ``[true]``."""
    column = results[np.isclose(results["beta0_star"], beta0_star)]
    fixed = column[column["robot"] == "fixed"].pivot(
        index="true_index", columns="beta0", values="expected_regret").sort_index()
    inferred = column[column["robot"] == "inferred"].set_index("true_index")["expected_regret"]
    return fixed, inferred.loc[fixed.index].to_numpy()


def _within_margin(results: pd.DataFrame) -> tuple[bool, str]:
    """Against the fixed beta_0 chosen without hindsight: the best one on the even-numbered r*
    (in index order), scored with the inferred robot on the odd-numbered ones, paired: a
    split that needs at least two r*."""
    truths = int(results["true_index"].nunique())
    if too_few(truths):
        return verdict(False, "the fixed beta_0 is chosen on half of the r* and scored "
                             "on the other half", samples=truths)
    verdicts, described, excesses, margins = [], [], [], []
    for beta0_star in sorted(results["beta0_star"].unique()):
        fixed, inferred = _wide(results, beta0_star)
        select, score = np.arange(len(fixed)) % 2 == 0, np.arange(len(fixed)) % 2 == 1
        chosen = int(np.argmin(stats.mean(fixed.to_numpy()[select])))
        held_out = fixed.to_numpy()[score]
        curve = stats.mean(held_out)
        margin = MARGIN_FRACTION * float(curve.max() - curve.min())
        excess = stats.paired_difference(inferred[score], held_out[:, chosen])
        over = stats.Estimate(excess.mean - margin, excess.stderr)
        verdicts.append(not bool(stats.beyond_noise(over)))
        excesses.append(excess)
        margins += margins_of(excess, offset=margin)  # the excess over the margin, within 2 SE
        described.append(
            f"beta_0*={beta0_star:g}: inferred - fixed beta_0={fixed.columns[chosen]:g} "
            f"(chosen on the other r*) {float(excess.mean):+.4g} +/- {float(excess.stderr):.2g}, "
            f"margin {margin:.4g}"
        )
    return (*verdict(bool(verdicts) and all(verdicts), (
        f"fails only when the excess over the margin is beyond {stats.NOISE_STDERRS:g} SE: "
        + "; ".join(described)), *excesses), margins)


def _concentrates(concentration: pd.DataFrame) -> tuple[bool, str]:
    verdicts, described, falls_by = [], [], []
    for beta0_star, column in concentration.groupby("beta0_star"):
        first_events, last_events = column["n_events"].min(), column["n_events"].max()
        first = column[column["n_events"] == first_events].set_index("true_index").sort_index()
        last = column[column["n_events"] == last_events].set_index("true_index").loc[first.index]
        parts = []
        for quantity, factor, name in (("beta0_posterior_error", ERROR_FACTOR, "error"),
                                       ("beta0_posterior_sd", SD_FACTOR, "sd")):
            before, after = first[quantity].to_numpy(), last[quantity].to_numpy()
            falls, fall = stats.rise_beyond(factor * before, after)
            verdicts.append(falls)
            falls_by.append(fall)
            parts.append(f"{name} {stats.mean(before):.3f} -> {stats.mean(after):.3f} "
                         f"(x{stats.mean(after) / stats.mean(before):.2f}, asked <= x{factor:.2g})")
        described.append(f"beta_0*={beta0_star:g}: " + ", ".join(parts))
    return (*verdict(bool(verdicts) and all(verdicts), (
        f"posterior over beta_0 after 1 and after {int(concentration['n_events'].max())} events, "
        f"each fall beyond {stats.NOISE_STDERRS:g} SE over r*: " + "; ".join(described)),
        *falls_by), [m for fall in falls_by for m in margins_of(fall)])


def _zero_column_regret_rises(results: pd.DataFrame) -> tuple[bool, str]:
    fixed, _ = _wide(results, 0.0)
    values, grid = fixed.to_numpy(), fixed.columns.to_numpy(float)
    no_dip, change = stats.no_dip_beyond(values[:, 1:], values[:, 0])
    rises, total = stats.rise_beyond(values[:, -1], values[:, 0])
    low = int(np.argmin(change.mean))
    return (*verdict(no_dip and rises, (
        f"beta_0*=0, fixed robots, paired over r*: regret {stats.mean(values[:, 0]):.4g} at "
        f"beta_0={grid[0]:g}; smallest change {change.mean[low]:+.4g} +/- "
        f"{change.stderr[low]:.2g} (beta_0={grid[1:][low]:g}); at beta_0={grid[-1]:g} "
        f"{float(total.mean):+.4g} +/- {float(total.stderr):.2g}; passes on a rise beyond "
        f"{stats.NOISE_STDERRS:g} SE and no dip beyond it"
    ), change, total), (*margins_of(change, -stats.NOISE_STDERRS), *margins_of(total)))


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    results = tables["results"]
    missing = sorted(set(PAPER_BETA0_STAR) - set(results["beta0_star"].unique()))
    if missing:
        return [Claim(FIGURE, "the four columns beta_0* = 0, 2.5, 5, 7.5 are present", False,
                      f"missing beta_0*: {missing}")]
    return [
        Claim.check(FIGURE, "inferring beta_0: the expected regret is within "
                    f"{MARGIN_FRACTION:g} x (worst - best fixed) of the fixed beta_0 chosen "
                    "without hindsight, in every column", lambda: _within_margin(results)),
        Claim.check(FIGURE, "beta_0* = 0, over the sequence of feedback: assuming metareasoning "
                    "(a fixed beta_0 > 0) raises the expected regret (Figure 6's claim)",
                    lambda: _zero_column_regret_rises(results)),
        Claim.check(FIGURE, "the posterior over beta_0 concentrates around beta_0* as feedback "
                    f"accumulates: its expected error falls to x{ERROR_FACTOR:g} and its sd to "
                    f"x{SD_FACTOR:.2g}, in every column",
                    lambda: _concentrates(tables["concentration"])),
    ]
