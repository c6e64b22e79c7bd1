"""The pass-rate rule of ``make robustness`` (issue 30): which claims sit near their threshold,
which runs rate them, and whether they hold.

A claim whose evidence lies within its own standard error of its threshold at some variant
(the :class:`~pipelines.framework.claims.Margin` s its check compared, :func:`nearest`, or those
its evidence states, :func:`margin`; :func:`is_near`) is rated on its runs at seeds 0-9 (the
sweeps whose folder ends in :data:`WIDE_SWEEP`); a claim that passes at fewer than
:data:`HOLDS_SHARE` of the runs it is rated on does not hold (:func:`pass_rates`).
:mod:`pipelines.robustness` prints these rates and :mod:`pipelines.report` shows them beside
each claim.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable

from pipelines.framework import lazy
from pipelines.framework.claims import Margin
from rrc.stats import NOISE_STDERRS

pd = lazy("pandas")

NEAR_STDERRS = 1.0
"""A claim is near its boundary when its estimate is within this many of its own standard errors
of its threshold."""
WIDE_SWEEP = "-seeds10"
"""The name ending of a sweep over seeds 0-9, where a claim near its boundary is rated."""
HOLDS_SHARE = 0.5
"""A claim that passes in fewer than this share of the runs it is rated on does not hold."""


_NUMBER = r"([+-]?\d+(?:\.\d+)?(?:e[+-]?\d+)?|nan|inf)"
_PAIRED = re.compile(rf"paired difference {_NUMBER} \+/- {_NUMBER}")
_SHARE = re.compile(rf"(\d+) of (\d+) queries \({_NUMBER}%, asked >= {_NUMBER}%")
_PERCENT = re.compile(rf"{_NUMBER}% \+/- {_NUMBER}% \(SE[^)]*\) against the paper's {_NUMBER}%")


def margin(claim: str, evidence: str) -> Margin | None:
    """The estimate, standard error and threshold a claim's evidence states, or None: the
    rule's reading of a claim whose check gave no :class:`~pipelines.framework.claims.Margin`
    (a table of claims written before checks gave them).

    Three forms, the ones the claims with a standard error print:

    - a paired difference ``M +/- S`` against 2 SE (``NOISE_STDERRS``): the threshold is ``-2 S``
      for a claim that one side is *below* the other beyond 2 SE, ``+2 S`` for the others (not
      above beyond 2 SE, at or below within 2 SE, above beyond 2 SE);
    - a share of queries, ``k of n queries (p%, asked >= t%``: the binomial standard error
      ``sqrt(p (1 - p) / n)``;
    - a mean ``m% +/- s% (SE ...) against the paper's t%``.

    Evidence of another form (no standard error: a count, a monotone curve, a ratio) gives None,
    and the rule does not apply to it. Parameters are a claim's text and its evidence.

    Examples
    --------
    >>> from pipelines.framework.pass_rates import margin
    >>> margin("x is below y beyond 2 SE", "paired difference -0.030 +/- 0.017 (SE, 5 runs)")
    Margin(estimate=-0.03, stderr=0.017, threshold=-0.034)
    >>> margin("x asks other kinds", "share of other kinds 19 of 200 queries (9.50%, asked >= 10%")
    Margin(estimate=0.095, stderr=0.0207..., threshold=0.1)
    >>> margin("x falls", "a: 0.5 -> 0.2") is None
    True
    """
    evidence = str(evidence)
    if found := _PAIRED.search(evidence):
        mean, stderr = float(found[1]), float(found[2])
        below = re.search(r"\bis below\b", str(claim)) is not None
        return Margin(mean, stderr, round((-1 if below else 1) * NOISE_STDERRS * stderr, 12))
    if found := _SHARE.search(evidence):
        n, share = int(found[2]), float(found[3]) / 100
        return Margin(share, math.sqrt(share * (1 - share) / n) if n else math.nan,
                      float(found[4]) / 100)
    if found := _PERCENT.search(evidence):
        return Margin(float(found[1]) / 100, float(found[2]) / 100, float(found[3]) / 100)
    return None


def is_near(found: Margin | None, width: float = NEAR_STDERRS) -> bool:
    """Whether the estimate lies within ``width`` of its own standard errors of the threshold.

    False without a margin, or with a standard error that is not finite (the claim then fails
    on undefined noise, :func:`rrc.stats.verdict`, whatever its seeds) or 0 (no noise to lie
    within: the same value at every r*).

    Examples
    --------
    >>> from pipelines.framework.pass_rates import Margin, is_near
    >>> is_near(Margin(0.095, 0.02, 0.1)), is_near(Margin(0.2, 0.02, 0.1)), is_near(None)
    (True, False, False)
    """
    if found is None or not all(math.isfinite(value) for value in
                                (found.estimate, found.stderr, found.threshold)):
        return False
    return found.stderr > 0 and abs(found.estimate - found.threshold) <= width * found.stderr


def nearest(margins: Iterable[Margin]) -> Margin | None:
    """The margin whose estimate lies the fewest of its own standard errors from its threshold
    (the point of a claim nearest its boundary), or None when no margin has a finite, positive
    standard error.

    Examples
    --------
    >>> from pipelines.framework.claims import Margin
    >>> from pipelines.framework.pass_rates import nearest
    >>> nearest([Margin(0.5, 0.1, 0.2), Margin(0.25, 0.1, 0.2), Margin(1.0, 0.0, 0.0)])
    Margin(estimate=0.25, stderr=0.1, threshold=0.2)
    >>> nearest([]) is None
    True
    """
    scored = [(abs(m.estimate - m.threshold) / m.stderr, index, m)
              for index, m in enumerate(margins)
              if all(math.isfinite(v) for v in (m.estimate, m.stderr, m.threshold))
              and m.stderr > 0]
    return min(scored)[2] if scored else None


MARGIN_COLUMNS = ["margin_estimate", "margin_stderr", "margin_threshold"]
"""The columns of ``robustness.csv`` that hold a claim's :func:`nearest` margin at a variant."""


def row_margin(row) -> Margin | None:
    """A robustness row's margin: its :data:`MARGIN_COLUMNS` when they hold one, else the one
    its evidence states (:func:`margin`)."""
    values = [row.get(column) for column in MARGIN_COLUMNS]
    if all(value is not None and not pd.isna(value) for value in values):
        return Margin(*(float(value) for value in values))
    return margin(row["claim"], row["evidence"])


def is_wide(variant: str) -> bool:
    """Whether ``variant`` (``"<sweep>: <overrides>"``) comes from a sweep over seeds 0-9."""
    return str(variant).split(":", 1)[0].endswith(WIDE_SWEEP)


RATE_COLUMNS = ["figure", "claim", "passed", "variants", "failing", "near", "rated_on", "holds"]


def pass_rates(robustness: pd.DataFrame) -> pd.DataFrame:
    """Per (figure, claim): runs passed, runs checked, the failing runs, and the rule's verdict.

    ``near``: the claim's evidence is within its own SE of its threshold at some variant
    (:func:`is_near`). A near claim is rated on its runs at seeds 0-9 (``rated_on`` "seeds 0-9",
    the sweeps of :data:`WIDE_SWEEP`) when there are some, else on every variant with
    ``rated_on`` "variants (seeds 0-9 not run)"; a claim not near is rated on every variant but
    the seeds 0-9 reruns ("variants"). ``holds``: passed in at least :data:`HOLDS_SHARE` of the
    runs it is rated on.

    Examples
    --------
    >>> import pandas as pd
    >>> from pipelines.framework.pass_rates import pass_rates
    >>> rows = pd.DataFrame({"figure": "f", "claim": "c", "passed": [True, True, False],
    ...                      "variant": ["f-seed: seed=1", "f-seeds10: seed=0",
    ...                                  "f-seeds10: seed=4"],
    ...                      "evidence": ["paired difference 0.03 +/- 0.02", "", ""]})
    >>> rate = pass_rates(rows).iloc[0]
    >>> int(rate.passed), int(rate.variants), bool(rate.near), rate.rated_on, bool(rate.holds)
    (1, 2, True, 'seeds 0-9', True)
    """
    rows = []
    for (figure, claim), part in robustness.groupby(["figure", "claim"], sort=False):
        near = any(is_near(row_margin(row)) for _, row in part.iterrows())
        wide = part["variant"].map(is_wide)
        if near and wide.any():
            part, rated_on = part[wide], "seeds 0-9"
        else:
            part = part[~wide] if (~wide).any() else part
            rated_on = "variants (seeds 0-9 not run)" if near else "variants"
        passed = part["passed"].astype(str).str.lower() == "true"
        rows.append({"figure": figure, "claim": claim, "passed": int(passed.sum()),
                     "variants": len(part),
                     "failing": "; ".join(part.loc[~passed, "variant"].astype(str)),
                     "near": near, "rated_on": rated_on,
                     "holds": bool(passed.sum() >= HOLDS_SHARE * len(part))})
    return pd.DataFrame(rows, columns=RATE_COLUMNS)
