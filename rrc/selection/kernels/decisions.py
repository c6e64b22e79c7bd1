"""Decisions (the robot's plans): how much an answer improves the plan the robot chooses.

With ``plan_values[reward, set, plan]``, the values of the plans the robot chooses among in each
plan set (:func:`plan_table`), and ``b_a`` the posterior after answer a (``P(a)`` its
probability), the robot plans ``x_a = argmax_x E_{b_a}[r(x)]`` in each set s and expects the
regret ``R_s(b_a) = E_{b_a}[max_x r(x) - r(x_a)]``:

- :func:`expected_regret_reduction`: ``mean_s (R_s(b) - sum_a P(a) R_s(b_a))``, which is
  ``mean_s (sum_a max_x sum_r b(r) p(a | r) r(x) - max_x sum_r b(r) r(x))``, >= 0;
- :func:`optimal_plan_information`: the mutual information between the answer and the tuple of
  every set's optimal plan, ``I(z; a)``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rrc.selection.kernels._common import _check_weights, _entropy_terms

__all__ = [
    "plan_table",
    "expected_regret_reduction",
    "optimal_plan_information",
]


_PLAN_BLOCK_ELEMENTS = 2**21  # query x answer x set x plan entries per block (16 MB)


def plan_table(plans) -> np.ndarray:
    """The plan sets as one array ``[set, plan, feature]``: each set without repeated plans,
    padded to the largest set by repeating its first plan (a repeated plan changes neither a
    set's best value nor its best plan's value).

    Parameters
    ----------
    plans : array_like (plan, feature) or (set, plan, feature), or a sequence of (plan, feature)
        One plan set, several of one size, or several of any sizes.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.selection import plan_table
    >>> table = plan_table([np.eye(2), np.array([[1.0, 1.0], [1.0, 1.0], [0.0, 2.0]])])
    >>> table.shape, table[1].tolist()
    ((2, 2, 2), [[0.0, 2.0], [1.0, 1.0]])
    """
    if isinstance(plans, np.ndarray) and plans.ndim == 2:
        plans = [plans]
    if isinstance(plans, str | bytes) or not isinstance(plans, Sequence | np.ndarray):
        raise TypeError(f"plans: got {type(plans).__name__}; allowed: an array (plan, feature) "
                        "or (set, plan, feature), or a list of (plan, feature) arrays")
    sets = [np.asarray(one, dtype=float) for one in plans]
    if not sets:
        raise ValueError("plans: got no plan set; allowed: at least one set of >= 1 plan")
    for index, one in enumerate(sets):
        if one.ndim != 2 or len(one) == 0 or one.shape[1] != sets[0].shape[1] or (
            not np.isfinite(one).all()
        ):
            raise ValueError(f"plans[{index}]: got shape {one.shape}; allowed: finite "
                             f"(plan >= 1, {sets[0].shape[-1]}) features, as every set's")
    distinct = [np.unique(one, axis=0) for one in sets]
    size = max(len(one) for one in distinct)
    return np.stack([np.concatenate([one, np.repeat(one[:1], size - len(one), axis=0)])
                     for one in distinct])


def _check_plan_values(log_probabilities: np.ndarray, plan_values: np.ndarray) -> np.ndarray:
    plan_values = np.asarray(plan_values, dtype=float)
    if plan_values.ndim != 3 or plan_values.shape[0] != log_probabilities.shape[0] or (
        0 in plan_values.shape[1:]
    ):
        raise ValueError(f"plan_values: got shape {plan_values.shape}; allowed: (reward, set >= 1, "
                         f"plan >= 1) with the {log_probabilities.shape[0]} rewards of "
                         "log_probabilities")
    return plan_values


def _joint(log_probabilities: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """``b(r) p(a | r)``, ``[reward, query, answer]``."""
    if log_probabilities.ndim != 3:
        raise ValueError(f"log_probabilities: got shape {log_probabilities.shape}; allowed: "
                         "(reward, query, answer)")
    weights = _check_weights(weights, log_probabilities)
    return weights[:, None, None] * np.exp(log_probabilities)


def expected_regret_reduction(log_probabilities: np.ndarray, weights: np.ndarray,
                              plan_values: np.ndarray) -> np.ndarray:
    """The expected reduction in the regret of the robot's plan (the module docstring's
    "Decisions"; :class:`rrc.selection.ExpectedRegretReduction`).

    Parameters
    ----------
    log_probabilities : ndarray, shape (reward, query, answer)
        ``log p(a | r)`` of every query's answers (any answer model).
    weights : ndarray, shape (reward,)
        The belief ``b(r)``, summing to one.
    plan_values : ndarray, shape (reward, set, plan)
        Every plan's value under every reward.

    Returns
    -------
    ndarray, shape (query,)
        ``mean_s (R_s(b) - sum_a P(a) R_s(b_a))``, in the units of the values, >= 0 (rounding
        below 0 is clipped).

    Notes
    -----
    One matrix product ``[query x answer, reward] @ [reward, set x plan]``: about
    ``reward x query x answer x set x plan`` multiply-adds and ``query x answer x set x plan``
    floats of memory, in chunks of queries of at most 2**21 entries (16 MB). The
    values enter as regrets (each reward's best plan of a set at 0), so that no large common
    value cancels in the difference.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.selection import expected_regret_reduction
    >>> plan_values = np.array([[[1.0, 0.0]], [[0.0, 1.0]]])     # [reward, set, plan]
    >>> certain = np.array([[[0.0, -np.inf]], [[-np.inf, 0.0]]])    # the answer names the reward
    >>> noise = np.log(np.full((2, 1, 2), 0.5))                     # the answer says nothing
    >>> weights = np.array([0.5, 0.5])
    >>> reduction = expected_regret_reduction(np.concatenate([certain, noise], axis=1), weights,
    ...                                       plan_values)
    >>> bool(np.allclose(reduction, [0.5, 0.0]))        # the certain answer halves the regret
    True
    """
    log_probabilities = np.asarray(log_probabilities, dtype=float)
    joint = _joint(log_probabilities, weights)
    plan_values = _check_plan_values(log_probabilities, plan_values)
    n_rewards, n_queries, n_answers = joint.shape
    _, n_sets, n_plans = plan_values.shape
    regrets = (plan_values.max(axis=2, keepdims=True) - plan_values).reshape(n_rewards, -1)
    before = (np.asarray(weights, float) @ regrets).reshape(n_sets, n_plans).min(axis=1)
    scores = np.empty(n_queries)
    step = max(1, _PLAN_BLOCK_ELEMENTS // (n_answers * n_sets * n_plans))
    for start in range(0, n_queries, step):
        part = joint[:, start:start + step].reshape(n_rewards, -1)  # [reward, query x answer]
        after = (part.T @ regrets).reshape(-1, n_answers, n_sets, n_plans)
        expected_after = after.min(axis=3).sum(axis=1)  # [query, set]: sum_a P(a) R_s(b_a)
        scores[start:start + step] = (before - expected_after).mean(axis=1)
    return np.maximum(scores, 0.0)


def optimal_plan_information(log_probabilities: np.ndarray, weights: np.ndarray,
                             plan_values: np.ndarray) -> np.ndarray:
    """Mutual information between the answer and the optimal plans, in nats.

    The optimal plans of a reward are the tuple of its best plan in every set (the first of
    tied plans); rewards with the same tuple form one outcome ``z`` of weight ``b(z)``, and
    ``I(z; a) = H(a) - H(a | z)``, with ``P(z, a) = sum_{r in z} b(r) p(a | r)``. As a function
    of the reward, it is at most the information gain about the reward, and equal to it when no
    two rewards of the support share their optimal plans.

    Parameters
    ----------
    log_probabilities : ndarray, shape (reward, query, answer)
    weights : ndarray, shape (reward,)
    plan_values : ndarray, shape (reward, set, plan)

    Returns
    -------
    ndarray, shape (query,)
        >= 0. Cost: ``reward x query x answer`` (a sum over the rewards of each outcome).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.selection import optimal_plan_information
    >>> plan_values = np.array([[[1.0, 0.0]], [[0.9, 0.1]], [[0.0, 1.0]]])   # plans 0, 0, 1
    >>> names_reward = np.where(np.eye(3) > 0, 0.0, -np.inf)[:, None, :]   # names the reward
    >>> weights = np.full(3, 1 / 3)
    >>> optimal_plan_information(names_reward, weights, plan_values).round(4).tolist()  # H(z)
    [0.6365]
    """
    log_probabilities = np.asarray(log_probabilities, dtype=float)
    joint = _joint(log_probabilities, weights)
    plan_values = _check_plan_values(log_probabilities, plan_values)
    weights = np.asarray(weights, dtype=float)
    _, outcome = np.unique(plan_values.argmax(axis=2), axis=0, return_inverse=True)
    order = np.argsort(outcome.reshape(-1), kind="stable")
    sorted_outcomes = outcome.reshape(-1)[order]
    starts = np.flatnonzero(np.r_[True, sorted_outcomes[1:] != sorted_outcomes[:-1]])
    outcome_joint = np.add.reduceat(joint[order], starts, axis=0)  # [outcome, query, answer]
    outcome_weights = np.add.reduceat(weights[order], starts)  # [outcome]
    answer_entropy = -_entropy_terms(joint.sum(axis=0)).sum(axis=-1)
    conditional_entropy = (_entropy_terms(outcome_weights).sum()
                           - _entropy_terms(outcome_joint).sum(axis=(0, 2)))
    return np.maximum(answer_entropy - conditional_entropy, 0.0)
