"""Evaluation metrics: regret of planned trajectories, volume and diameter of feasible sets.

Array conventions: ``features[..., feature]`` for trajectory features (the last axis is the
feature axis, every leading axis a batch axis), ``mask[..., reward]`` for feasible sets over a
discretized reward space, ``points[reward, dim]`` for the reward space itself.

Rewards are linear in features, ``r(xi) = w . phi(xi)``. Where features are costs (the robot arm,
decision D-2) the caller passes the reward weights ``w = -theta``.
"""

from __future__ import annotations

import numpy as np

_DIAMETER_BLOCK_ELEMENTS = 2**22
"""Pairwise differences held in memory at once by :func:`diameter` (32 MiB of float64)."""


def regret(
    true_reward: np.ndarray, planned_features: np.ndarray, optimal_features: np.ndarray
) -> np.ndarray:
    """Regret of planned trajectories under the true reward.

    ``regret = r*(xi*) - r*(xi_planned) = w* . phi(xi*) - w* . phi(xi_planned)``, >= 0 when xi*
    is optimal for w*.

    Parameters
    ----------
    true_reward : array, shape (feature,)
        Weights w* of the true reward.
    planned_features : array, shape (..., feature)
        Features of the planned trajectories (any leading batch axes).
    optimal_features : array, shape (feature,) or broadcastable with planned_features
        Features of the trajectory optimal for w*.

    Returns
    -------
    array, shape (...)

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.metrics import regret
    >>> planned = np.array([[1.0, 0.0], [0.0, 1.0]])     # two planned trajectories' features
    >>> regret(np.array([1.0, 0.0]), planned, np.array([1.0, 0.0])).tolist()
    [0.0, 1.0]
    """
    true_reward = np.asarray(true_reward, dtype=float)
    planned_features = np.asarray(planned_features, dtype=float)
    optimal_features = np.asarray(optimal_features, dtype=float)
    if true_reward.ndim != 1:
        raise ValueError(f"true_reward: got shape {true_reward.shape}; allowed: 1-D (feature,)")
    if planned_features.shape[-1:] != true_reward.shape or optimal_features.shape[-1:] != (
        true_reward.shape
    ):
        raise ValueError(
            f"feature axes differ: true_reward {true_reward.shape}, planned_features "
            f"{planned_features.shape}, optimal_features {optimal_features.shape}"
        )
    # Subtracting features first makes the regret of a trajectory identical to the optimum
    # exactly 0, whatever order the dot products would have been rounded in.
    return (optimal_features - planned_features) @ true_reward


def expected_regret(
    probabilities: np.ndarray,
    true_reward: np.ndarray,
    planned_features: np.ndarray,
    optimal_features: np.ndarray,
) -> np.ndarray:
    """Expected regret under a belief: ``sum_r P(r) regret(w*, phi(xi_r), phi(xi*))``.

    Parameters
    ----------
    probabilities : array, shape (reward,)
        Belief over the reward space (sums to one).
    true_reward : array, shape (feature,)
    planned_features : array, shape (reward, ..., feature)
        ``planned_features[r]``: features of the trajectories planned with reward r.
    optimal_features : array, shape (feature,) or broadcastable with planned_features[0]

    Returns
    -------
    array, shape (...)

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.metrics import expected_regret
    >>> planned = np.array([[1.0, 0.0], [0.0, 1.0]])     # planned[reward, feature]
    >>> float(expected_regret(np.array([0.75, 0.25]), np.array([1.0, 0.0]), planned,
    ...                       np.array([1.0, 0.0])))
    0.25
    """
    probabilities = np.asarray(probabilities, dtype=float)
    planned_features = np.asarray(planned_features, dtype=float)
    if probabilities.ndim != 1 or planned_features.shape[:1] != probabilities.shape:
        raise ValueError(
            f"probabilities, planned_features: got shapes {probabilities.shape} and "
            f"{planned_features.shape}; allowed: probabilities (reward,) along planned_features' "
            "first axis"
        )
    per_reward = regret(true_reward, planned_features, optimal_features)
    return np.tensordot(probabilities, per_reward, axes=1)


def volume(mask: np.ndarray) -> np.ndarray | float:
    """Volume of a feasible set as the fraction of reward points kept.

    Parameters
    ----------
    mask : bool array, shape (..., reward)

    Returns
    -------
    float or array of shape (...), in [0, 1]

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.metrics import volume
    >>> volume(np.array([True, False, False, True]))
    0.5
    """
    mask = np.asarray(mask)
    if mask.dtype != bool or mask.ndim < 1 or mask.shape[-1] == 0:
        raise ValueError(
            f"mask: got dtype {mask.dtype}, shape {mask.shape}; allowed: a boolean array with a "
            "non-empty reward axis"
        )
    fraction = mask.mean(axis=-1)
    return float(fraction) if np.ndim(fraction) == 0 else fraction


def diameter(points: np.ndarray, mask: np.ndarray) -> float:
    """Largest Euclidean distance between two kept reward points (0 for fewer than two).

    Parameters
    ----------
    points : array, shape (reward, dim)
    mask : bool array, shape (reward,)

    Returns
    -------
    float

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import circle
    >>> from rrc.metrics import diameter
    >>> round(diameter(circle(4), np.array([True, True, False, False])), 6)   # 90 degrees apart
    1.414214
    """
    points = np.asarray(points, dtype=float)
    mask = np.asarray(mask)
    if points.ndim != 2 or mask.dtype != bool or mask.shape != points.shape[:1]:
        raise ValueError(
            f"points, mask: got shapes {points.shape} and {mask.shape} (dtype {mask.dtype}); "
            "allowed: points (reward, dim) and a boolean mask (reward,)"
        )
    kept = points[mask]
    if len(kept) < 2:
        return 0.0
    # Differences, not the Gram identity |a|^2 + |b|^2 - 2ab, which cancels for close points.
    block_rows = max(1, _DIAMETER_BLOCK_ELEMENTS // (len(kept) * kept.shape[1]))
    largest = 0.0
    for start in range(0, len(kept), block_rows):
        differences = kept[start : start + block_rows, None, :] - kept[None, :, :]
        largest = max(largest, float(np.einsum("ijk,ijk->ij", differences, differences).max()))
    return float(np.sqrt(largest))


def credible_set(probabilities: np.ndarray, mass: float) -> np.ndarray:
    """Mask of the smallest set of rewards whose probabilities add up to at least ``mass``.

    Parameters
    ----------
    probabilities : array, shape (reward,)
        A belief over the reward space (summing to one).
    mass : float
        In (0, 1).

    Returns
    -------
    ndarray of bool, shape (reward,)
        The heaviest rewards first (ties: the earlier reward). A running sum within 1e-12 of
        ``mass`` counts as reaching it, so rounding in the sum never adds a reward.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.metrics import credible_set
    >>> credible_set(np.array([0.1, 0.6, 0.3]), 0.8).tolist()
    [False, True, True]
    >>> int(credible_set(np.full(120, 1 / 120), 0.95).sum())   # 114 / 120 = 0.95 exactly
    114
    """
    if not 0.0 < mass < 1.0:
        raise ValueError(f"mass: got {mass!r}; allowed: a number in (0, 1)")
    probabilities = np.asarray(probabilities, dtype=float)
    order = np.argsort(-probabilities, kind="stable")
    needed = int(np.searchsorted(np.cumsum(probabilities[order]), mass - 1e-12)) + 1
    mask = np.zeros(len(probabilities), dtype=bool)
    mask[order[: min(needed, len(order))]] = True
    return mask
