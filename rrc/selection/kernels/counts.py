"""Hard constraints (beta = +inf, the constraint interpretation): the remaining counts.

A perfectly rational human with reward r answers its first best choice (ties within
:data:`rrc.choice.TIE_TOLERANCE` shared, the rule of :func:`rrc.choice.log_choice_probabilities`).
After answer c the rewards for which c is among the best are kept, so a query's remaining count
is ``remaining(c) = |{r : c among r's best}|``:

- :func:`remaining_counts`: the expected remaining count over the rewards answering, or the
  worst case over the answers, ``[query]``;
- :func:`comparison_counts`: ``counts[i, j] = |{r : r(xi_i) >= r(xi_j)}|``, from which every
  pair's remaining counts follow (:func:`pair_remaining_counts`), without a ``[reward, pair]``
  array;
- :func:`improvement_remaining_counts`: the same for improvements of each trajectory, given
  each reward's improvement.
"""

from __future__ import annotations

import numpy as np

from rrc.choice import TIE_TOLERANCE, best_choices
from rrc.selection.kernels._common import pair_indices

__all__ = [
    "optimal_indicator",
    "comparison_counts",
    "remaining_counts",
    "answer_remaining_counts",
    "pair_remaining_counts",
    "improvement_remaining_counts",
]


_BLOCK_ELEMENTS = 2**20  # reward x pair entries held at once by comparison_counts


def optimal_indicator(values: np.ndarray) -> np.ndarray:
    """``optimal[reward, trajectory]``: the trajectory is among the reward's best (ties shared)."""
    return best_choices(values)


def comparison_counts(values: np.ndarray) -> np.ndarray:
    """``counts[i, j] = |{r : values[r, i] >= values[r, j]}|`` (ties counted both ways).

    A tie is a difference within ``TIE_TOLERANCE * max(|values[r, i]|, |values[r, j]|)``,
    the rule :func:`rrc.choice.log_choice_probabilities` applies to the pair, so the counts
    are exactly the sizes of the sets that :meth:`rrc.belief.FeasibleSet.update` leaves.

    Parameters
    ----------
    values : ndarray, shape (rewards, candidates)

    Returns
    -------
    ndarray of int, shape (candidates, candidates)
    """
    n_rewards, n_candidates = values.shape
    counts = np.zeros((n_candidates, n_candidates), dtype=np.int64)
    rows_per_block = max(1, _BLOCK_ELEMENTS // max(1, n_candidates * n_candidates))
    for first in range(0, n_rewards, rows_per_block):
        block = values[first : first + rows_per_block]
        counts += np.add.reduce(_prefers_first(block).view(np.uint8), axis=0, dtype=np.int32)
    return counts


def _prefers_first(block: np.ndarray) -> np.ndarray:
    """``prefers[r, i, j]``: ``(v_j - tol * max(|v_i|, |v_j|)) - v_i <= 0`` in floating point,
    ``block[r, candidate]``.

    Decided by the sign of ``v_j - v_i`` wherever that difference is beyond twice the row's
    tolerance band (rounding moves the rule's value by about 1e-16 of the row's largest
    magnitude, the band is 1e-9 of it): ``v_j <= v_i`` always prefers i (the rule subtracts
    a non-negative margin from ``v_j``, and rounding is monotone), ``v_j - v_i`` above the band
    never does. Only the rows with a difference inside the band take the rule itself.

    A row has a difference ``0 < v_j - v_i <= band`` exactly when two neighbours of its sorted
    values do: their difference is positive where the values differ, and never exceeds (in
    floating point too, rounding being monotone) that of any two values around them.
    """
    difference = block[:, None, :] - block[:, :, None]  # v_j - v_i
    prefers = difference <= 0
    band = 2.0 * TIE_TOLERANCE * np.abs(block).max(axis=1)
    gaps = np.diff(np.sort(block, axis=1), axis=1)
    rows = np.flatnonzero(((gaps > 0) & (gaps <= band[:, None])).any(axis=1))
    if rows.size:
        near_block = block[rows]
        magnitude = np.abs(near_block)
        margin = np.maximum(magnitude[:, :, None], magnitude[:, None, :])
        margin *= -TIE_TOLERANCE
        margin += near_block[:, None, :]
        margin -= near_block[:, :, None]
        prefers[rows] = margin <= 0
    return prefers


def remaining_counts(values: np.ndarray, choices: np.ndarray, worst: bool) -> np.ndarray:
    """Expected (or worst-case) count of rewards left after each query, ``[query]``.

    Parameters
    ----------
    values : ndarray, shape (reward, grounding)
        The rewards of the support (a feasible set), every grounding of a table.
    choices : ndarray of int, shape (query, choice)
        The groundings each query offers.
    worst : bool
        The worst case over the answers (``max_c remaining(c)``), else the expectation over
        the rewards, each answering its first best choice.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.selection import remaining_counts
    >>> values = np.array([[1.0, 0.0], [0.0, 1.0], [2.0, 0.0]])     # 3 rewards, 2 trajectories
    >>> remaining_counts(values, np.array([[0, 1]]), worst=True).tolist()      # answer 0 keeps 2
    [2.0]
    >>> round(float(remaining_counts(values, np.array([[0, 1]]), worst=False)[0]), 4)  # (2+1+2)/3
    1.6667
    """
    return answer_remaining_counts(best_choices(values[:, choices]), worst)


def answer_remaining_counts(consistent: np.ndarray, worst: bool) -> np.ndarray:
    """:func:`remaining_counts` for any answer model, ``[query]``.

    Parameters
    ----------
    consistent : ndarray of bool, shape (reward, query, answer)
        Whether each answer has positive probability under each reward at beta = +inf (the
        answers a perfectly rational human with that reward could give; the answer keeps the
        rewards it is consistent with).
    worst : bool
        The worst case over the answers, else the expectation over the rewards, each giving
        its first consistent answer.
    """
    kept = consistent.sum(axis=0)  # [q, a]
    if worst:
        return kept.max(axis=1).astype(float)
    answers = consistent.argmax(axis=2)  # [r, q]: each reward's first answer
    return kept[np.arange(kept.shape[0]), answers].mean(axis=0)


def pair_remaining_counts(values: np.ndarray, candidates: np.ndarray, worst: bool) -> np.ndarray:
    """:func:`remaining_counts` for every pair ``i < j`` of ``candidates`` (in the order of
    :func:`pair_indices`), through :func:`comparison_counts` (ties: kept either way, answered
    first)."""
    counts = comparison_counts(values[:, candidates])
    first, second = pair_indices(len(candidates))
    keep_first, keep_second = counts[first, second], counts[second, first]
    if worst:
        return np.maximum(keep_first, keep_second).astype(float)
    n = values.shape[0]
    return (keep_first * keep_first + (n - keep_first) * keep_second) / n


def improvement_remaining_counts(values: np.ndarray, robots: np.ndarray,
                                 improved: np.ndarray) -> np.ndarray:
    """Expected count of rewards left after an improvement of each robot trajectory.

    The human with reward r returns ``improved[r, query]``, a grounding it prefers to the
    robot's ``robots[query]`` (or the robot's own when none is better); the answer keeps the
    rewards that prefer it to the robot's (Table 1: ``C = {xi_improved, xi_R}``), so the
    expected count is ``mean_r counts[improved[r, q], robots[q]]`` with
    :func:`comparison_counts`.

    Parameters
    ----------
    values : ndarray, shape (reward, grounding)
    robots : ndarray of int, shape (query,)
    improved : ndarray of int, shape (reward, query)

    Returns
    -------
    ndarray, shape (query,)
    """
    counts = comparison_counts(values)
    return counts[improved.T, np.asarray(robots)[:, None]].mean(axis=1)
