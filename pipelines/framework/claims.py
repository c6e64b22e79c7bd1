"""A figure's claims: each checked on the data, with its evidence, and failed when the data
cannot decide it.

A figure's ``claims(tables)`` returns :class:`Claim` s. A claim that compares noisy curves rests
on the statistics of :mod:`rrc.stats` (paired differences over the r*, "beyond noise" at
:data:`rrc.stats.NOISE_STDERRS` standard errors), and :func:`verdict` turns its outcome and its
evidence into ``(passed, evidence)``: failed, with the reason at the end of the evidence, when a
mean or a standard error it rests on is not finite (:func:`noise_undefined`) or when a share or
a split of the r* has fewer than :data:`MIN_SAMPLES` of them (:func:`too_few`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from rrc.stats import NOISE_STDERRS, Estimate

MIN_SAMPLES = 2
"""The fewest ground truths a share of them, or a split of them, can be judged on."""


@dataclass(frozen=True)
class Margin:
    """What a claim's verdict compares: ``estimate`` against ``threshold``, with the estimate's
    standard error ``stderr`` (``make robustness`` asks how many standard errors lie between
    them, :func:`pipelines.framework.pass_rates.is_near`)."""

    estimate: float
    stderr: float
    threshold: float


def margins_of(estimate: Estimate, stderrs: float = NOISE_STDERRS,
               offset: float = 0.0) -> tuple[Margin, ...]:
    """A :class:`Margin` per point of ``estimate``, against the threshold ``offset + stderrs x``
    its own standard error.

    ``stderrs`` is the side: ``+2`` (:data:`rrc.stats.NOISE_STDERRS`) for "rises beyond 2 SE"
    or "at or below within 2 SE" (the estimate a difference that must stay below, or rise
    above, twice its SE), ``-2`` for "no dip beyond 2 SE" or "below beyond 2 SE". ``offset``
    moves the threshold (a margin allowed besides the noise).

    Examples
    --------
    >>> from rrc.stats import Estimate
    >>> from pipelines.framework.claims import margins_of
    >>> margins_of(Estimate(0.5, 0.1))
    (Margin(estimate=0.5, stderr=0.1, threshold=0.2),)
    >>> [m.threshold for m in margins_of(Estimate([0.1, -0.3], [0.1, 0.1]), stderrs=-2)]
    [-0.2, -0.2]
    """
    means = np.ravel(np.asarray(estimate.mean, float))
    errors = np.broadcast_to(np.ravel(np.asarray(estimate.stderr, float)), means.shape)
    return tuple(Margin(float(mean), float(error), float(offset + stderrs * error))
                 for mean, error in zip(means, errors, strict=True))


@dataclass(frozen=True)
class Claim:
    """One claim of the paper checked on the data: ``passed`` with ``evidence`` (numbers), and
    the ``margins`` its verdict compared (empty when it compares no estimate with a standard
    error: a count, an ordering)."""

    figure: str
    claim: str
    passed: bool
    evidence: str
    margins: tuple[Margin, ...] = ()

    @classmethod
    def check(cls, figure: str, claim: str,
              check: Callable[[], tuple[bool, str] | tuple[bool, str, Sequence[Margin]]]
              ) -> Claim:
        """Run ``check() -> (passed, evidence)`` or ``(passed, evidence, margins)``; an exception
        becomes a failed claim whose evidence is the exception, so a broken check is reported
        rather than lost."""
        try:
            passed, evidence, *margins = check()
        except Exception as error:  # noqa: BLE001 - any failure of a check is a failed claim
            return cls(figure, claim, False, f"check raised {type(error).__name__}: {error}")
        return cls(figure, claim, bool(passed), str(evidence),
                   tuple(margins[0]) if margins else ())


def _non_finite(values) -> str:
    """``"nan at 2 of 5 points"`` for the values that are not finite; "" when all are."""
    values = np.ravel(np.asarray(values, float))
    bad = values[~np.isfinite(values)]
    if not bad.size:
        return ""
    kinds = "/".join(sorted({str(value) for value in bad}))  # nan, inf, -inf
    return f"{kinds} at {bad.size} of {values.size} point{'s' if values.size > 1 else ''}"


def noise_undefined(*estimates: Estimate) -> str:
    """Why no verdict beyond noise can rest on ``estimates``; "" when it can.

    A mean or a standard error that is nan or inf anywhere leaves the noise level unknown (a
    standard error of fewer than two samples is nan, see :func:`rrc.stats.stderr`).

    Returns
    -------
    str
        "" when every mean and standard error is finite, else the reason in one phrase, naming
        what is not finite and at how many points.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.stats import Estimate
    >>> from pipelines.framework.claims import noise_undefined
    >>> noise_undefined(Estimate(1.0, 0.2))
    ''
    >>> print(noise_undefined(Estimate(np.array([1.0, np.inf]), np.array([0.5, 0.5]))))
    the mean is inf at 1 of 2 points: no verdict beyond noise
    >>> print(noise_undefined(Estimate(1.0, np.nan)))  # doctest: +NORMALIZE_WHITESPACE
    the standard error is nan at 1 of 1 point (nan with fewer than 2 samples):
    no verdict beyond noise
    """
    empty = [np.zeros(0)]
    means = np.concatenate([np.ravel(np.asarray(e.mean, float)) for e in estimates] or empty)
    errors = np.concatenate([np.ravel(np.asarray(e.stderr, float)) for e in estimates] or empty)
    problems = [f"the {name} is {problem}" for name, problem in
                (("mean", _non_finite(means)), ("standard error", _non_finite(errors)))
                if problem]
    if not problems:
        return ""
    hint = " (nan with fewer than 2 samples)" if np.isnan(errors).any() else ""
    return " and ".join(problems) + hint + ": no verdict beyond noise"


def too_few(samples: int, needed: int = MIN_SAMPLES) -> str:
    """Why a share of ``samples`` ground truths (or a split of them) cannot be judged; "" when
    there are at least ``needed``.

    Examples
    --------
    >>> from pipelines.framework.claims import too_few
    >>> too_few(4)
    ''
    >>> print(too_few(1))
    1 r*, fewer than the 2 a share or a split of the r* needs: cannot be judged
    """
    if samples >= needed:
        return ""
    return (f"{samples} r*, fewer than the {needed} a share or a split of the r* needs: cannot "
            "be judged")


def verdict(passed: bool, evidence: str, *estimates: Estimate,
            samples: int | None = None) -> tuple[bool, str]:
    """A claim's ``(passed, evidence)`` resting on ``estimates`` (and, for a share or a split
    of the r*, on ``samples`` of them): failed, with the reason at the end of the evidence,
    when one of their means or standard errors is not finite, or when ``samples`` is fewer
    than :data:`MIN_SAMPLES` (:func:`too_few`).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.stats import Estimate
    >>> from pipelines.framework.claims import verdict
    >>> verdict(True, "rise 1.8 +/- nan", Estimate(1.8, np.nan))[0]
    False
    >>> verdict(True, "rise 1.8 +/- 0.2", Estimate(1.8, 0.2))
    (True, 'rise 1.8 +/- 0.2')
    >>> verdict(True, "1 of 1 r*", samples=1)[0]
    False
    """
    reason = (too_few(samples) if samples is not None else "") or noise_undefined(*estimates)
    if reason:
        return False, f"{evidence}; fails: {reason}"
    return bool(passed), evidence
