"""Appendix A's claims, checked on its tables alone."""

from __future__ import annotations

import numpy as np

from pipelines.appendix_a.config import FIGURE
from pipelines.framework import Claim, lazy

pd = lazy("pandas")


def _monotone(tables) -> tuple[bool, str]:
    worst, points = -np.inf, 0
    curves = tables["curve"]
    by = [column for column in ("job", "set") if column in curves.columns]
    for _, curve in curves.groupby(by, sort=False):
        beta = curve.sort_values("epsilon")["beta"].to_numpy()
        finite = beta[np.isfinite(beta)]
        points += len(beta)
        steps = np.diff(finite)
        worst = max(worst, steps.max() if len(steps) else -np.inf)
        if not (beta[0] >= finite.max() and beta[-1] <= finite.min()):
            return False, "an infinite end of the curve is out of order"
    evidence = f"largest step of beta between neighbouring eps: {worst:.3g} over {points} points"
    return worst < 0, evidence


def _zero_at_random(tables) -> tuple[bool, str]:
    results = tables["results"]
    scaled = (results["beta_at_random"] * (results["max"] - results["min"])).abs().max()
    tolerance = results["tolerance_zero_beta"].min()
    return scaled <= tolerance, (f"max |beta (max - min)| at eps = max - mean: {scaled:.3g} "
                                 f"(tolerance {tolerance:.3g})")


def _limits(tables) -> tuple[bool, str]:
    results = tables["results"]
    threshold = results["tolerance_limit_threshold"].min()
    ends = (results["beta_at_zero"] == np.inf).all() and (results["beta_at_max"] == -np.inf).all()
    near_zero = results["scaled_beta_near_zero"].min()
    near_max = results["scaled_beta_near_max"].max()
    passed = ends and near_zero > threshold and near_max < -threshold
    return passed, (f"beta = +inf at eps = 0 and -inf at eps = max - min: {ends}; beta (max - min) "
                    f"at the innermost eps: >= {near_zero:.3g} and <= {near_max:.3g} "
                    f"(threshold {threshold:.3g})")


def _maxent(tables) -> tuple[bool, str]:
    results = tables["results"]
    kl, gap = results["max_kl"].max(), results["max_entropy_gap"].max()
    kl_tolerance = results["tolerance_kl"].min()
    entropy_tolerance = results["tolerance_entropy"].min()
    feasible, runs = results["n_feasible_runs"].sum(), results["n_optimizer_runs"].sum()
    passed = kl <= kl_tolerance and gap <= entropy_tolerance and feasible > 0
    return passed, (f"largest KL(optimizer || Boltzmann) {kl:.3g} (tolerance {kl_tolerance:.3g}); "
                    f"largest entropy excess over Boltzmann {gap:.3g} nats (tolerance "
                    f"{entropy_tolerance:.3g}); {feasible} of {runs} optimizer runs feasible")


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    checks = [
        ("beta decreases monotonically in eps (Corollary A.1)", _monotone),
        ("beta = 0 at eps = max - mean (random chooser)", _zero_at_random),
        ("beta -> +inf as eps -> 0 and -> -inf as eps -> max - min", _limits),
        ("the maximum-entropy distribution under the satisficing constraint is Boltzmann "
         "(Theorem A.1)", _maxent),
    ]
    return [Claim.check(FIGURE, text, lambda check=check: check(tables)) for text, check in checks]
