"""Soft beliefs (Appendix C): the gains of a correction of every shown item of one set at once.

The query family: a set of ``n`` items (a sample of trajectories), one item ``x`` shown, the
answer another item of the set. Scoring the query of every shown item one by one costs ``n``
separate softmaxes over ``n - 1`` choices; these kernels score all ``n`` from the one table
``values[reward, item]``:

- :func:`leave_one_out_gains`: the answer ``y != x`` by Eq. 1 over the set without ``x``,
  ``p(y | r, x) = e_ry / (Z_r - e_rx)`` with ``e = exp(beta v)`` and ``Z_r`` the sum over the
  set, so the conditional entropies come from the sums over the whole set less the shown
  item's term, and the marginals ``P(y | x) = sum_r b(r) e_ry / (Z_r - e_rx)`` are one matrix
  product, ``(b / (Z - e)).T @ e``: ``O(rewards n^2)`` multiply-adds and ``O(rewards n)``
  transcendentals, where the queries one by one take ``O(rewards n^2)`` of both;
- :func:`shown_or_rest_gains`: the set-valued label "this one" or "one of the others" of each
  shown ``x``, ``P(x | r) = e_rx / Z_r`` by Eq. 1 over the whole set (INQUIRE's binary
  reading), from the same sums, ``O(rewards n)`` in all;
- :func:`better_than_shown_gains`: the answer ``y`` (any item, ``x`` included) with
  probability ``s(beta (v_y - v_x)) / sum_y' s(beta (v_y' - v_x))``, ``s`` the logistic
  function ("better than the shown one"); no sum factors through the set here, so every
  (reward, shown, answer) entry takes an exponential and a logarithm, in blocks of shown items
  (no ``[reward, query, choice]`` gather of the values, no log-probabilities materialised).

Both return ``gains[x]`` equal (to rounding) to :func:`rrc.selection.kernels.gains.query_gains`,
or :func:`rrc.selection.kernels.gains.information_gain` of the model's log-probabilities, on
the query of each shown ``x``. :func:`leave_one_out_choices` is that family's choice table and
:func:`shown_items` recognises it in a batch's ``choices``.

Array conventions: ``values[reward, item]``, ``weights[reward]`` (the belief, summing to one),
``gains[item]`` (the query that shows that item).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rrc.choice import log_choice_probabilities
from rrc.selection.kernels._common import _check_weights, _entropy_terms
from rrc.selection.kernels.gains import (
    _EXPONENT_FLOOR,
    _fast_gain_applies,
    information_gain,
    query_gains,
)

__all__ = [
    "leave_one_out_gains",
    "shown_or_rest_gains",
    "better_than_shown_gains",
    "leave_one_out_choices",
    "shown_items",
]

_BLOCK_ELEMENTS = 2**20
"""(reward, shown, answer) entries per block of :func:`better_than_shown_gains`."""
_FACTORED_RANGE = 1200.0
"""The largest ``beta (max - min)`` of a reward's values for which
:func:`better_than_shown_gains` takes the factored form (every ``exp(a)`` of the centred
exponents within ``exp(+/-600)``, normal floats); beyond it, the logistic form."""
_WORSE_CLIP = 690.0
"""``-d`` above it is clipped: ``s(d) < 1e-299`` there, and ``exp`` stays finite."""


def _checked(values: np.ndarray, weights: np.ndarray, least: int) -> tuple[np.ndarray, np.ndarray]:
    values = np.asarray(values, dtype=float)
    if values.ndim != 2 or values.shape[1] < least:
        raise ValueError(f"values: got shape {values.shape}; allowed: (reward, item) with at "
                         f"least {least} items")
    return values, _check_weights(weights, values)


def leave_one_out_choices(n_items: int, shown: np.ndarray | None = None) -> np.ndarray:
    """``choices[q]``: the items ``0 .. n_items - 1`` but ``shown[q]``, in order (default: every
    item shown once, ``shown = arange(n_items)``), ``[query, n_items - 1]``.

    Examples
    --------
    >>> from rrc.selection.kernels.leave_one_out import leave_one_out_choices
    >>> leave_one_out_choices(3).tolist()
    [[1, 2], [0, 2], [0, 1]]
    """
    shown = np.arange(n_items) if shown is None else np.asarray(shown, dtype=np.intp)
    columns = np.arange(n_items - 1)
    return columns + (columns >= shown[:, None])


def shown_items(choices: np.ndarray, n_items: int, shown_first: bool = False
                ) -> np.ndarray | None:
    """The shown item of each row of ``choices[query, choice]`` when every row is the items
    ``0 .. n_items - 1`` but one, in order (:func:`leave_one_out_choices`), or with
    ``shown_first`` that row after the shown item itself; None when ``choices`` is not so.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.selection.kernels.leave_one_out import shown_items
    >>> shown_items(np.array([[0, 2], [0, 1]]), 3).tolist()
    [1, 2]
    >>> shown_items(np.array([[1, 0, 2]]), 3, shown_first=True).tolist()
    [1]
    >>> shown_items(np.array([[2, 0]]), 3) is None
    True
    """
    choices = np.asarray(choices)
    if choices.ndim != 2 or choices.shape[1] != n_items - 1 + shown_first or n_items < 2:
        return None
    rest = choices[:, 1:] if shown_first else choices
    shown = n_items * (n_items - 1) // 2 - rest.sum(axis=1)
    if ((shown < 0) | (shown >= n_items)).any():
        return None
    if not np.array_equal(rest, leave_one_out_choices(n_items, shown)):
        return None
    if shown_first and not np.array_equal(choices[:, 0], shown):
        return None
    return shown.astype(np.intp)


def leave_one_out_gains(values: np.ndarray, weights: np.ndarray, beta: float) -> np.ndarray:
    """Information gain of the query of every shown item ``x``: Eq. 1 over the set without x.

    ``gains[x] = query_gains(values[:, leave_one_out_choices(n)], weights, beta)[x]`` (to
    rounding) without the ``[reward, item, item - 1]`` table. Per reward the exponents are
    ``beta (v - v_ref) <= 0`` with ``v_ref`` the best value (the worst for beta < 0), as in
    :func:`query_gains`; the shown item that is the reward's best is scored from the second
    best, so no sum ever loses its leading term to cancellation.

    Parameters
    ----------
    values : ndarray, shape (reward, item), at least 3 items
    weights : ndarray, shape (reward,)
    beta : float

    Returns
    -------
    gains : ndarray, shape (item,), >= 0

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.selection.kernels import query_gains
    >>> from rrc.selection.kernels.leave_one_out import leave_one_out_choices, leave_one_out_gains
    >>> rng = np.random.default_rng(0)
    >>> values, weights = rng.normal(size=(5, 6)), np.full(5, 0.2)  # values[reward, item]
    >>> gains = leave_one_out_gains(values, weights, 3.0)
    >>> one_by_one = query_gains(values[:, leave_one_out_choices(6)], weights, 3.0)
    >>> gains.shape, bool(np.allclose(gains, one_by_one, rtol=1e-10, atol=1e-13))
    ((6,), True)
    """
    values, weights = _checked(values, weights, 3)
    n_rewards, n = values.shape
    if not _fast_gain_applies(values, beta):  # beta = +/-inf: Eq. 1's general path, by blocks
        table = leave_one_out_choices(n)
        rows = max(1, _BLOCK_ELEMENTS // (n_rewards * n))
        return np.concatenate([query_gains(values[:, table[start:start + rows]], weights, beta)
                               for start in range(0, n, rows)])
    sums = _sums_without_shown(values, float(beta))
    rows, best, rest = np.arange(n_rewards), sums.best, sums.rest
    own = np.log(rest) - (sums.weighted[:, None] - sums.e * sums.exponents) / rest
    own[rows, best] = np.log(sums.top_rest) - sums.top_weighted / sums.top_rest
    scale = weights[:, None] / rest                               # b(r) / (Z_r - e_rx)
    scale[rows, best] = 0.0
    marginal = scale.T @ sums.e                                   # [shown, answer]
    np.add.at(marginal, best, (weights / sums.top_rest)[:, None] * sums.top_e)
    np.fill_diagonal(marginal, 0.0)                               # the shown item is no answer
    gains = -_entropy_terms(marginal).sum(axis=1) - weights @ own
    return np.maximum(gains, 0.0)


class _Sums(NamedTuple):
    """Per reward, Eq. 1's terms over the whole set (``exponents``, ``e``: ``[reward, item]``,
    ``total``, ``weighted = sum e x``: ``[reward]``) from its best item ``best[reward]``, the
    sum without each shown item ``rest = total - e`` (``[reward, shown]``, 1 in the best's
    place), and the sums over the set without the best from the second best (``top_*``)."""

    exponents: np.ndarray
    e: np.ndarray
    total: np.ndarray
    weighted: np.ndarray
    rest: np.ndarray
    best: np.ndarray
    second: np.ndarray
    top_e: np.ndarray
    top_rest: np.ndarray
    top_weighted: np.ndarray


def _sums_without_shown(values: np.ndarray, beta: float) -> _Sums:
    """:class:`_Sums` of ``values[reward, item]``: the exponents ``beta (v - v_ref) <= 0``,
    ``v_ref`` the best value (the worst for beta < 0), as :func:`query_gains` takes them; the
    set without a shown ``x`` sums to ``total - e_x``, except without the best, whose sums
    come from the second best (no sum loses its leading term to cancellation)."""
    order = np.argsort(-values if beta >= 0 else values, axis=1, kind="stable")[:, :2]
    rows = np.arange(len(values))
    best, second = order[:, 0], order[:, 1]
    exponents, e, total, weighted = _exponentials(values, values[rows, best], beta)
    _, top_e, top_rest, top_weighted = _exponentials(values, values[rows, second], beta,
                                                     leave_out=best)
    rest = total[:, None] - e
    rest[rows, best] = 1.0  # the best's sums are the top_* ones
    return _Sums(exponents, e, total, weighted, rest, best, second, top_e, top_rest,
                 top_weighted)


def shown_or_rest_gains(values: np.ndarray, weights: np.ndarray, beta: float) -> np.ndarray:
    """Information gain of the set-valued label of every shown item ``x``: "x" with Eq. 1's
    ``P(x | r) = e_rx / Z_r`` over the whole set, or "one of the others".

    ``gains[x]`` is the gain of the query ``[x, the other items]`` with the model
    ``rrc.answers.SetValued.first_or_rest(n)`` (to rounding): ``log P(x) = x_rx - log Z_r`` and
    ``log P(others) = log(Z_r - e_rx) - log Z_r``, the best item's from the second best.

    Parameters
    ----------
    values : ndarray, shape (reward, item), at least 2 items
    weights : ndarray, shape (reward,)
    beta : float

    Returns
    -------
    gains : ndarray, shape (item,), >= 0

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.selection.kernels.leave_one_out import shown_or_rest_gains
    >>> values = np.array([[3.0, 0.0, 0.0], [0.0, 3.0, 0.0]])    # values[reward, item]
    >>> gains = shown_or_rest_gains(values, np.array([0.5, 0.5]), 10.0)
    >>> bool(gains[0] > gains[2]), bool(np.isclose(gains[0], gains[1]))
    (True, True)
    """
    values, weights = _checked(values, weights, 2)
    if not _fast_gain_applies(values, beta):
        choices = np.column_stack([np.arange(values.shape[1]),
                                   leave_one_out_choices(values.shape[1])])
        log_p = log_choice_probabilities(values[:, choices], beta)
        first = log_p[..., 0]
        with np.errstate(divide="ignore"):
            others = np.log(np.exp(log_p[..., 1:]).sum(axis=-1))
        return information_gain(np.stack([first, others], axis=-1), weights)
    beta = float(beta)
    sums = _sums_without_shown(values, beta)
    rows, best = np.arange(len(values)), sums.best
    log_total = np.log(sums.total)
    log_others = np.log(sums.rest)
    log_others[rows, best] = np.log(sums.top_rest) + beta * (values[rows, sums.second]
                                                             - values[rows, best])
    log_p = np.stack([sums.exponents, log_others], axis=-1) - log_total[:, None, None]
    return information_gain(log_p, weights)


def _exponentials(values: np.ndarray, reference: np.ndarray, beta: float,
                  leave_out: np.ndarray | None = None):
    """``(x, e, sum e, sum e x)`` per reward, ``x = beta (v - reference) >= floor``; with
    ``leave_out[reward]``, that item of each reward out of them all (``e = 0``)."""
    exponents = np.subtract(values, reference[:, None])
    with np.errstate(over="ignore", invalid="ignore"):
        exponents *= beta
    np.maximum(exponents, _EXPONENT_FLOOR, out=exponents)
    if leave_out is not None:
        exponents[np.arange(len(values)), leave_out] = -np.inf
        e = np.exp(exponents)
        exponents[np.arange(len(values)), leave_out] = 0.0
        return exponents, e, e.sum(axis=1), np.einsum("rc,rc->r", e, exponents)
    e = np.exp(exponents)
    return exponents, e, e.sum(axis=1), np.einsum("rc,rc->r", e, exponents)


def better_than_shown_gains(values: np.ndarray, weights: np.ndarray, beta: float) -> np.ndarray:
    """Information gain of the query of every shown item ``x``, answered "better than x".

    The answer ``y`` is any item of the set (``x`` included, ``s(0) = 1/2``) with probability
    ``s(beta (v_y - v_x)) / sum_y' s(beta (v_y' - v_x))``, ``s`` the logistic function; the
    same as :func:`information_gain` of those log-probabilities on the query of each ``x``
    (to rounding). With ``a = beta v - c_r`` (``c_r`` the middle of the reward's range) and
    ``e = exp(a)``, ``s = e_y / (e_x + e_y)`` and ``-log s = log(e_x + e_y) - a_y``: one
    logarithm and one division per entry, no exponential. Where a reward's ``beta`` times
    the range of its values exceeds 1200 (an ``e`` would leave the normal floats), every entry
    from ``t = exp(-d)`` of its difference ``d``: ``s = 1 / (1 + t)``, ``-log s = log(1 + t)``,
    ``-d`` clipped at 690 (where ``s`` is below 1e-299, its terms nothing). Finite for every
    finite beta.

    Parameters
    ----------
    values : ndarray, shape (reward, item), at least 2 items
    weights : ndarray, shape (reward,)
    beta : float

    Returns
    -------
    gains : ndarray, shape (item,), >= 0

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.selection.kernels.leave_one_out import better_than_shown_gains
    >>> values = np.array([[0.0, 1.0, 2.0], [2.0, 1.0, 0.0]])    # values[reward, item]
    >>> gains = better_than_shown_gains(values, np.array([0.5, 0.5]), 5.0)
    >>> bool(gains[1] > gains[0]), bool(np.isclose(gains[0], gains[2]))  # the middle one tells most
    (True, True)
    """
    values, weights = _checked(values, weights, 2)
    n_rewards, n = values.shape
    beta = float(beta)
    if not (np.isfinite(beta) and np.isfinite(values).all()):
        raise ValueError(f"beta, values: got beta {beta!r} and values with "
                         f"{int((~np.isfinite(values)).sum())} not finite; allowed: finite "
                         "numbers (the logistic model has no limit form here)")
    gains = np.empty(n)
    scaled = beta * values
    # centred exponents a = beta v - c_r: with every e = exp(a) a normal float, each entry
    # takes no exponential (s = e_y / (e_x + e_y), -log s = log(e_x + e_y) - a_y)
    low, high = scaled.min(axis=1), scaled.max(axis=1)
    factored = bool((high - low).max() <= _FACTORED_RANGE)
    if factored:
        exponents = scaled - (0.5 * (low + high))[:, None]
        e = np.exp(exponents)
    step = max(1, _BLOCK_ELEMENTS // (n_rewards * n))
    for start in range(0, n, step):
        if factored:
            sums = e[:, start:start + step, None] + e[:, None, :]   # [reward, shown, answer]
            better = np.divide(e[:, None, :], sums)                 # s(d)
            log_sums = np.log(sums, out=sums)
            log_sums *= better
            total = better.sum(axis=2)                                # [reward, shown]
            weighted = log_sums.sum(axis=2) - np.einsum("rsa,ra->rs", better, exponents)
        else:
            # d = beta (v_y - v_x); t = exp(-d), clipped where s(d) is already below 1e-299
            # (its terms add nothing), s = 1 / (1 + t), -log s = log(1 + t)
            worse = scaled[:, start:start + step, None] - scaled[:, None, :]
            np.minimum(worse, _WORSE_CLIP, out=worse)
            np.exp(worse, out=worse)
            worse += 1.0
            better = np.reciprocal(worse)                             # s(d)
            log_worse = np.log(worse, out=worse)                      # -log s(d)
            total = better.sum(axis=2)                                # [reward, shown]
            log_worse *= better
            weighted = log_worse.sum(axis=2)                          # sum -s log s
        own = np.log(total) + weighted / total                       # H of each (reward, shown)
        marginal = np.einsum("rs,rsa->sa", weights[:, None] / total, better)
        gains[start:start + step] = -_entropy_terms(marginal).sum(axis=1) - weights @ own
    return np.maximum(gains, 0.0)
