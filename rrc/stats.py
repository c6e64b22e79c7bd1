"""Statistics over ground-truth rewards: means, standard errors and paired differences.

Every figure averages a metric over the ground-truth rewards ``r*`` of its runs and draws a band
of one standard error; every claim that compares two curves compares them *paired* over the same
``r*`` (the same true rewards, the same held-out worlds), which removes the spread between
rewards from the comparison. One module computes these, so the figures, the claims and the
report agree on what "mean" and "standard error" are.

Array convention: ``samples[true_reward, ...]``, the statistic taken over axis 0 (or ``axis``).
The standard error is ``std(ddof=1) / sqrt(n)``; with fewer than two samples it is undefined and
returned as nan (a plot draws no band, a claim treats it as no evidence of noise).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Estimate", "mean", "stderr", "mean_and_stderr", "paired_difference"]


class Estimate(NamedTuple):
    """A mean over ground-truth rewards and its standard error (arrays of the same shape)."""

    mean: np.ndarray
    stderr: np.ndarray


def _samples(samples, axis: int) -> np.ndarray:
    samples = np.asarray(samples, dtype=float)
    if samples.ndim == 0:
        raise ValueError("samples must have at least one axis (the ground-truth rewards)")
    if samples.shape[axis] == 0:
        raise ValueError("samples is empty along the ground-truth axis: need at least one")
    return samples


def mean(samples, axis: int = 0) -> np.ndarray:
    """Mean over ground-truth rewards.

    Parameters
    ----------
    samples : array_like, shape (true_reward, ...)

    Returns
    -------
    ndarray, shape (...)

    Examples
    --------
    >>> from rrc.stats import mean
    >>> float(mean([1.0, 2.0, 6.0]))
    3.0
    """
    return _samples(samples, axis).mean(axis=axis)


def stderr(samples, axis: int = 0) -> np.ndarray:
    """Standard error of the mean over ground-truth rewards, ``std(ddof=1) / sqrt(n)``.

    Parameters
    ----------
    samples : array_like, shape (true_reward, ...)

    Returns
    -------
    ndarray, shape (...)
        nan where fewer than two samples exist.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.stats import stderr
    >>> round(float(stderr([1.0, 2.0, 3.0])), 6)   # std 1, three samples
    0.57735
    >>> bool(np.isnan(stderr([4.0])))
    True
    """
    samples = _samples(samples, axis)
    count = samples.shape[axis]
    if count < 2:
        return np.full(np.delete(samples.shape, axis), np.nan)[()]
    return samples.std(axis=axis, ddof=1) / np.sqrt(count)


def mean_and_stderr(samples, axis: int = 0) -> Estimate:
    """``Estimate(mean, stderr)`` over ground-truth rewards (shapes as in :func:`mean`).

    Examples
    --------
    >>> from rrc.stats import mean_and_stderr
    >>> estimate = mean_and_stderr([[1.0, 10.0], [3.0, 10.0]])   # [true_reward, iteration]
    >>> estimate.mean.tolist(), estimate.stderr.tolist()
    ([2.0, 10.0], [1.0, 0.0])
    """
    return Estimate(mean(samples, axis), stderr(samples, axis))


def paired_difference(first, second, axis: int = 0) -> Estimate:
    """Mean and standard error of ``first - second``, paired over the same ground-truth rewards.

    Parameters
    ----------
    first, second : array_like, shape (true_reward, ...)
        The two curves, row ``t`` of each measured on the same ``r*``.

    Returns
    -------
    Estimate
        Of shape (...).

    Examples
    --------
    >>> from rrc.stats import paired_difference
    >>> difference = paired_difference([2.0, 3.0, 4.5], [1.0, 2.0, 3.5])
    >>> float(difference.mean), float(difference.stderr)
    (1.0, 0.0)
    """
    first, second = _samples(first, axis), _samples(second, axis)
    if first.shape != second.shape:
        raise ValueError(
            f"paired samples must have one shape; got {first.shape} and {second.shape}"
        )
    return mean_and_stderr(first - second, axis)
