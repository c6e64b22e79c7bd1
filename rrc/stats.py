"""Statistics over ground-truth rewards: means, standard errors and paired differences.

Every figure averages a metric over the ground-truth rewards ``r*`` of its runs and draws a band
of one standard error; every claim that compares two curves compares them *paired* over the same
``r*`` (the same true rewards, the same held-out worlds), which removes the spread between
rewards from the comparison. One module computes these, so the figures, the claims and the
report agree on what "mean" and "standard error" are.

Array convention: ``samples[true_reward, ...]``, the statistic taken over axis 0 (or ``axis``).
The standard error is ``std(ddof=1) / sqrt(n)``; with fewer than two samples it is undefined and
returned as nan (a plot draws no band, and nothing is beyond noise on it).

Noise-aware tests (``beyond_noise``, ``no_dip_beyond``, ``rise_beyond``): an effect counts
when its mean exceeds ``NOISE_STDERRS`` (2) standard errors. "Does not lower" fails only on a
dip beyond that; "raises" passes only on a rise beyond it. A test needs a finite mean and a
finite standard error: where either is nan or inf (one sample, an infinite value in the data)
nothing is beyond noise, and "does not lower" fails as well, since an unknown noise level can
hide any dip. How a claim of a figure turns these into a verdict with its evidence is the
pipelines' (``pipelines.framework.claims``), not the library's.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = [
    "Estimate",
    "NOISE_STDERRS",
    "beyond_noise",
    "mean",
    "mean_and_stderr",
    "no_dip_beyond",
    "paired_difference",
    "rise_beyond",
    "stderr",
]

NOISE_STDERRS = 2.0
"""How many standard errors an effect must exceed to count as beyond noise."""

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
    samples = _samples(samples, axis)
    with np.errstate(invalid="ignore"):  # -inf + inf: a nan mean, which verdicts reject
        return samples.mean(axis=axis)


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
    with np.errstate(invalid="ignore"):  # inf in the data: a nan standard error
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
    with np.errstate(invalid="ignore"):  # inf - inf: a nan difference, which verdicts reject
        return mean_and_stderr(first - second, axis)


def beyond_noise(estimate: Estimate, n_stderr: float = NOISE_STDERRS) -> np.ndarray:
    """Where an estimate is above zero by more than ``n_stderr`` standard errors.

    Parameters
    ----------
    estimate : Estimate
        E.g. a ``paired_difference``, arrays of shape (...).
    n_stderr : float

    Returns
    -------
    ndarray of bool, shape (...)
        False where the mean or the standard error is not finite: no evidence either way.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.stats import Estimate, beyond_noise
    >>> beyond_noise(Estimate(mean=[0.5, 0.1, -0.5], stderr=[0.1, 0.1, 0.1])).tolist()
    [True, False, False]
    >>> beyond_noise(Estimate(mean=[0.5, np.inf], stderr=[np.nan, 0.1])).tolist()
    [False, False]
    """
    mean_, error = np.asarray(estimate.mean, float), np.asarray(estimate.stderr, float)
    with np.errstate(invalid="ignore"):  # inf - inf in the comparison is the nan we exclude
        return _finite(estimate) & (mean_ > n_stderr * error)


def _finite(estimate: Estimate) -> np.ndarray:
    """Where both the mean and the standard error are finite."""
    return np.isfinite(np.asarray(estimate.mean, float)) & np.isfinite(
        np.asarray(estimate.stderr, float))


def no_dip_beyond(curves, reference, n_stderr: float = NOISE_STDERRS) -> tuple[bool, Estimate]:
    """"Does not lower": no point of the curves lies below the reference beyond noise.

    Parameters
    ----------
    curves : array_like, shape (true_reward, point)
        The curve of each ground truth at each point (e.g. each beta_0 > 0).
    reference : array_like, shape (true_reward,) or (true_reward, point)
        The value it is compared with, paired over the same ground truths (e.g. the curve at
        beta_0 = 0).

    Returns
    -------
    passed : bool
        False when ``mean(curves - reference)`` is below zero by more than ``n_stderr``
        standard errors at some point, or when its mean or standard error is not finite at
        some point (then a dip could hide in the unknown noise).
    difference : Estimate
        ``paired_difference(curves, reference)``, shape (point,).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.stats import no_dip_beyond
    >>> truth = np.array([1.0, 2.0, 3.0, 4.0])
    >>> noisy = truth[:, None] + np.array([[0.1], [-0.2], [0.1], [-0.1]])   # a dip of -0.025
    >>> no_dip_beyond(noisy, truth)[0]
    True
    >>> no_dip_beyond(truth[:, None] - 0.5, truth)[0]   # a real fall
    False
    >>> no_dip_beyond(truth[:1, None], truth[:1])[0]   # one ground truth: no standard error
    False
    """
    curves = _samples(curves, 0)
    reference = _samples(reference, 0)
    if curves.ndim == 1:
        curves = curves[:, None]
    if reference.ndim == 1:
        reference = np.broadcast_to(reference[:, None], curves.shape)
    difference = paired_difference(curves, reference)
    dip = Estimate(-difference.mean, difference.stderr)
    passed = bool(_finite(difference).all()) and not bool(beyond_noise(dip, n_stderr).any())
    return passed, difference


def rise_beyond(curve, reference, n_stderr: float = NOISE_STDERRS) -> tuple[bool, Estimate]:
    """"Raises": the curve lies above the reference beyond noise, paired over ground truths.

    Parameters
    ----------
    curve : array_like, shape (true_reward, ...)
    reference : array_like, shape (true_reward,) or that of ``curve``

    Returns
    -------
    passed : bool
        True when ``mean(curve - reference)`` exceeds ``n_stderr`` standard errors everywhere,
        both finite.
    difference : Estimate

    Examples
    --------
    >>> from rrc.stats import rise_beyond
    >>> rise_beyond([2.0, 3.1, 4.0], [1.0, 2.0, 3.0])[0]
    True
    >>> rise_beyond([1.1, 1.9, 3.0], [1.0, 2.0, 3.0])[0]   # a mean rise of 0 within noise
    False
    """
    curve, reference = _samples(curve, 0), _samples(reference, 0)
    if reference.ndim < curve.ndim or reference.shape[1:] != curve.shape[1:]:
        reference = np.broadcast_to(reference.reshape(len(reference), *[1] * (curve.ndim - 1))
                                    if reference.ndim == 1 else reference, curve.shape)
    difference = paired_difference(curve, reference)
    return bool(np.all(beyond_noise(difference, n_stderr))), difference
