"""Figure 6's claims, checked on the merged tables alone."""

from __future__ import annotations

import numpy as np

from pipelines.fig6.config import FIGURE
from pipelines.fig6.tasks import curves_by_column, per_truth
from pipelines.framework import Claim, lazy, margins_of, verdict
from pipelines.lava_scenes import PAPER_BETA0_STAR
from rrc import stats

pd = lazy("pandas")

# "The KL stays small" for beta_0* > 0: its largest value over the grid is at most this fraction
# of the largest KL of the beta_0* = 0 column. A constant, not a config value, so that
# ``pipelines.verify`` re-checks the claim from the saved table alone.
SMALL_KL_FRACTION = 1.0 / 3.0


def _kl_grows_for_zero(results: pd.DataFrame) -> tuple[bool, str]:
    kl = per_truth(results, "kl", 0.0)
    values, grid = kl.to_numpy(), kl.columns.to_numpy(float)
    no_step_down, steps = stats.no_dip_beyond(values[:, 1:], values[:, :-1])
    rises, total = stats.rise_beyond(values[:, -1], values[:, 0])
    curve = stats.mean(values)
    return (*verdict(no_step_down and rises, (
        f"beta_0*=0: KL {curve[0]:.4g} at beta_0={grid[0]:g} -> {curve[-1]:.4g} at "
        f"beta_0={grid[-1]:g} (paired rise {float(total.mean):.4g} +/- {float(total.stderr):.2g}); "
        f"smallest step {steps.mean.min():.3g}; passes on a rise beyond {stats.NOISE_STDERRS:g} SE "
        "and no step down beyond it"
    ), steps, total), (*margins_of(steps, -stats.NOISE_STDERRS), *margins_of(total)))


def _kl_largest_for_zero(results: pd.DataFrame) -> tuple[bool, str]:
    """Column 0's largest KL against each other column's, paired over r* at each peak."""
    zero = per_truth(results, "kl", 0.0)
    peak_zero = int(np.argmax(stats.mean(zero.to_numpy())))
    verdicts, differences = [], []
    described = [f"beta_0*=0: {stats.mean(zero.to_numpy())[peak_zero]:.4g}"]
    for beta0_star in sorted(set(results["beta0_star"].unique()) - {0.0}):
        other = per_truth(results, "kl", beta0_star).loc[zero.index]
        peak = int(np.argmax(stats.mean(other.to_numpy())))
        above, difference = stats.rise_beyond(zero.to_numpy()[:, peak_zero],
                                              other.to_numpy()[:, peak])
        verdicts.append(above)
        differences.append(difference)
        described.append(f"beta_0*={beta0_star:g}: {stats.mean(other.to_numpy())[peak]:.4g} "
                         f"(difference {float(difference.mean):.4g} +/- "
                         f"{float(difference.stderr):.2g})")
    return (*verdict(bool(verdicts) and all(verdicts), (
        "largest KL over the grid per column, paired over r*: " + ", ".join(described)),
        *differences), [m for difference in differences for m in margins_of(difference)])


def _kl_small_for_positive(kl: pd.DataFrame, fraction: float) -> tuple[bool, str]:
    peaks = kl.max(axis=1)
    threshold = fraction * peaks.loc[0.0]
    others = peaks.drop(0.0)
    passed = bool(len(others) > 0 and (others <= threshold).all())
    described = ", ".join(f"beta_0*={b:g}: {v:.4g}" for b, v in others.items())
    return passed, (
        f"threshold {fraction:.3g} x {peaks.loc[0.0]:.4g} (beta_0*=0 column) = {threshold:.4g}; "
        f"largest KL: {described}"
    )


def _regret_argmin_not_always_true(regret: pd.DataFrame) -> tuple[bool, str]:
    grid = regret.columns.to_numpy(float)
    half_step = 0.5 * float(np.min(np.diff(grid)))
    argmins = {b: float(grid[np.argmin(row)]) for b, row in zip(regret.index, regret.to_numpy(),
                                                                strict=True)}
    away = [b for b, argmin in argmins.items() if abs(argmin - b) > half_step]
    described = ", ".join(f"beta_0*={b:g}: argmin beta_0={a:g}" for b, a in argmins.items())
    return bool(away), f"{described}; columns with argmin != beta_0*: {len(away)}/{len(argmins)}"


def regret_given_type(by_type: pd.DataFrame, beta0_star: float) -> pd.DataFrame:
    """Mean over scenes and r* of the regret given the type the human chose, and the type's
    mean frequency: rows type, columns beta0 plus ``type_frequency``."""
    column = by_type[np.isclose(by_type["beta0_star"], beta0_star)]
    regret = column.groupby(["type", "beta0"])["expected_regret"].mean().unstack("beta0")
    regret["type_frequency"] = column.groupby("type")["type_frequency"].mean()
    return regret


def _zero_column(results: pd.DataFrame):
    regret = per_truth(results, "expected_regret", 0.0)
    return regret.columns.to_numpy(float), regret.to_numpy()


def _regret_not_lowered_for_zero(results: pd.DataFrame) -> tuple[bool, str]:
    grid, regret = _zero_column(results)
    passed, difference = stats.no_dip_beyond(regret[:, 1:], regret[:, 0])
    at_zero = stats.mean(regret[:, 0])
    low, high = int(np.argmin(difference.mean)), int(np.argmax(difference.mean))
    with np.errstate(divide="ignore", invalid="ignore"):  # a zero regret at beta_0 = 0
        relative = difference.mean / at_zero
    return (*verdict(passed, (
        f"beta_0*=0: regret {at_zero:.4g} at beta_0={grid[0]:g}; paired over r*, the change "
        f"ranges from {difference.mean[low]:+.4g} +/- {difference.stderr[low]:.2g} "
        f"({relative[low]:+.1%}, beta_0={grid[1:][low]:g}) to {difference.mean[high]:+.4g} +/- "
        f"{difference.stderr[high]:.2g} ({relative[high]:+.1%}, beta_0={grid[1:][high]:g}); "
        f"fails only on a dip beyond {stats.NOISE_STDERRS:g} SE (D-15)"
    ), difference), margins_of(difference, -stats.NOISE_STDERRS))


def _regret_raised_for_zero(results: pd.DataFrame) -> tuple[bool, str]:
    grid, regret = _zero_column(results)
    passed, difference = stats.rise_beyond(regret[:, -1], regret[:, 0])
    at_zero = stats.mean(regret[:, 0])
    return (*verdict(passed, (
        f"beta_0*=0: regret {at_zero:.4g} at beta_0={grid[0]:g} -> "
        f"{stats.mean(regret[:, -1]):.4g} at beta_0={grid[-1]:g}, paired change "
        f"{float(difference.mean):+.4g} +/- {float(difference.stderr):.2g} "
        f"({float(difference.mean) / at_zero:+.1%}); passes on a rise beyond "
        f"{stats.NOISE_STDERRS:g} SE (D-15)"
    ), difference), margins_of(difference))


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    results = tables["results"]
    columns = set(results["beta0_star"].unique())
    missing = sorted(set(PAPER_BETA0_STAR) - columns)
    if missing:
        return [Claim(FIGURE, "the four columns beta_0* = 0, 2.5, 5, 7.5 are present", False,
                      f"missing beta_0*: {missing}")]
    kl = curves_by_column(results, "kl")
    regret = curves_by_column(results, "expected_regret")
    fraction = SMALL_KL_FRACTION
    return [
        Claim.check(FIGURE, "beta_0* = 0: the KL grows with beta_0",
                    lambda: _kl_grows_for_zero(results)),
        Claim.check(FIGURE, "beta_0* = 0: the KL is the largest of the four columns",
                    lambda: _kl_largest_for_zero(results)),
        Claim.check(FIGURE, f"beta_0* in {{2.5, 5, 7.5}}: the KL stays small over the grid "
                    f"(at most {fraction:.3g} of the beta_0* = 0 column's largest KL)",
                    lambda: _kl_small_for_positive(kl, fraction)),
        Claim.check(FIGURE, "beta_0* = 0: assuming metareasoning (beta_0 > 0) does not lower "
                    "the expected regret",
                    lambda: _regret_not_lowered_for_zero(results)),
        Claim.check(FIGURE, "beta_0* = 0: assuming metareasoning raises the expected regret "
                    "(beta_0 = 10 against beta_0 = 0, the paper's 'high')",
                    lambda: _regret_raised_for_zero(results)),
        Claim.check(FIGURE, "the expected regret is not always smallest at beta_0 = beta_0*",
                    lambda: _regret_argmin_not_always_true(regret)),
    ]
