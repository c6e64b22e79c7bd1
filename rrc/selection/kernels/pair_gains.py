"""Soft beliefs (Appendix C): the information gains of every pair of a candidate set.

:func:`comparison_gains` scores every pair ``i < j`` of the candidates (the comparisons a
candidate set offers) without a ``[reward, pair]`` array of probabilities, and
:func:`comparison_gain_bounds` bounds those gains from one pass in single precision, so that
:func:`rrc.selection.best_query` scores exactly only the pairs that can be the best. Both give
the gains of :func:`rrc.selection.kernels.gains.query_gains` on 2-option queries.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from rrc.choice import log_choice_probabilities
from rrc.selection.kernels._common import _check_weights, _entropy_terms, pair_indices
from rrc.selection.kernels.gains import (
    _binary_gain_sums,
    _binary_gains,
    _fast_gain_applies,
    _rows_per_block,
    information_gain,
)

__all__ = [
    "comparison_gains",
    "comparison_gain_bounds",
    "FACTORED_ENTRIES",
    "FACTORED_RANGE",
    "SINGLE_RANGE",
]


def comparison_gains(
    values: np.ndarray, weights: np.ndarray, beta: float, candidates: np.ndarray, *,
    threads: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Information gains of every pair ``i < j`` of ``candidates``.

    With ``x = beta v - max_c beta v`` per reward (so ``x <= 0``), ``e = exp(x)`` and
    ``z = e x``, a pair's answer probability and entropy factor through the candidates:
    ``p_first = e_i / s`` and ``H = log s - (z_i + z_j) / s`` with ``s = e_i + e_j``, so

        sum_r w_r p_first = (w e_i) . (1 / s),
        sum_r w_r H = w . log s - (w z_i) . (1 / s) - sum_r w_r z_j / s,

    one logarithm and one reciprocal per (reward, pair) and the sums as matrix products.
    It is exact (no cancellation beyond ``|x| eps``) while every ``e`` is a normal float; a
    reward whose ``beta`` times the range of values exceeds :data:`FACTORED_RANGE` sends
    the call to the sigmoid form of :func:`query_gains` (``exp(-|d|)`` of each difference),
    and so do problems of fewer than :data:`FACTORED_ENTRIES` (reward, pair) entries (the
    sigmoid form is then the same to the last bit as a batch of the pairs scored by
    :class:`rrc.selection.InformationGain`).

    Parameters
    ----------
    values : ndarray, shape (reward, trajectory)
    weights : ndarray, shape (reward,)
    beta : float
    candidates : ndarray of int, shape (candidate,)
        Columns of ``values`` whose every pair is scored.
    threads : int, optional
        Threads the pairs are split over (NumPy releases the GIL in its loops); the result
        does not depend on it. Default: 2 when at least two CPUs are available and there are
        at least ``2**23`` (reward, pair) entries, else 1.

    Returns
    -------
    gains : ndarray, shape (pairs,)
    pairs : ndarray of int, shape (pairs, 2), trajectory indices into ``values``' columns

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.selection import comparison_gains
    >>> values = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])     # values[reward, trajectory]
    >>> gains, pairs = comparison_gains(values, np.array([0.5, 0.5]), 50.0, np.arange(3))
    >>> pairs.tolist(), gains.round(3).tolist()    # (0, 1) tells the rewards apart: log 2
    ([[0, 1], [0, 2], [1, 2]], [0.693, 0.216, 0.216])
    """
    candidates = np.asarray(candidates)
    first, second = pair_indices(len(candidates))
    pairs = np.stack([candidates[first], candidates[second]], axis=1)
    chosen = np.asarray(values, dtype=float)[:, candidates]
    weights = _check_weights(weights, chosen)
    if not _fast_gain_applies(chosen, beta):
        pair_values = chosen[:, np.stack([first, second], axis=1)]
        return information_gain(log_choice_probabilities(pair_values, beta), weights), pairs
    entries = len(chosen) * len(pairs)
    n_threads = _pair_threads(threads, entries)
    exponents = _shifted_exponents(chosen, beta) if entries >= FACTORED_ENTRIES else None
    if exponents is None:
        entropy, excess = _sigmoid_pair_sums(chosen, weights, beta, len(pairs))
        return _binary_gains(entropy, excess, weights.sum()), pairs
    total = weights.sum()
    first_mass, entropy = _factored_pair_sums(exponents, weights, n_threads)
    return _binary_gains(entropy, first_mass - 0.5 * total, total), pairs


def comparison_gain_bounds(
    values: np.ndarray, weights: np.ndarray, beta: float, candidates: np.ndarray, *,
    threads: int | None = None,
) -> tuple[np.ndarray, np.ndarray] | None:
    """Bounds ``low <= gain <= high`` on :func:`comparison_gains` of every pair, from one pass
    in single precision, or None where that pass does not apply.

    The factored form of :func:`comparison_gains` runs in float32, each reward's exponentials
    centred (``e' = exp(x + c_r)``, ``c_r`` half the reward's range, which changes neither
    ``p_first`` nor ``H``), and the sums ``s'`` of up to 16 rewards of one weight multiplied
    before one logarithm (``w log a + w log b = w log ab``; as many as keep the product
    within float32's normal range): the logarithm costs ten times a division. Its rounding
    error is bounded, not estimated: each sum over the ``n`` rewards is within
    ``gamma = (n + 32) u / (1 - (n + 32) u)`` (``u = 2**-24``; Higham, *Accuracy and
    Stability of Numerical Algorithms*, 2002, ch. 3-4, with 32 roundings to spare for the
    terms) of its exact value, relative to the sum of its terms' magnitudes: the first-choice
    mass and the z terms are sums of terms of one sign, and the logarithms' magnitudes are
    summed beside them; a product of ``k`` sums is within ``3k u`` relative, an absolute
    error of its logarithm that ``gamma 2 W log 2`` covers. The bounds take twice that error,
    plus ``2**-150`` absolute per subnormal term times the largest reciprocal ``exp(range)``
    and 1e-12 for the float64 steps, the marginal's entropy at both ends of its mass's
    interval (the entropy is concave); they are clipped at 0 below, as the gains are, and
    above at the marginal's largest entropy (a conditional entropy is >= 0).

    :func:`rrc.selection.best_query` scores exactly only the pairs whose ``high`` reaches the
    largest ``low`` (:meth:`rrc.selection.InformationGain.bounds`).

    Parameters
    ----------
    values, weights, beta, candidates, threads
        As for :func:`comparison_gains`.

    Returns
    -------
    low, high : ndarray, shape (pairs,)
        In the order of :func:`comparison_gains`' pairs (:func:`pair_indices`).
    None
        Instead of the two, when there are fewer than :data:`FACTORED_ENTRIES` (reward, pair)
        entries (the exact gains cost about as little), a reward's ``beta`` times its range of
        values exceeds :data:`SINGLE_RANGE`, or beta or a value is not finite.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.selection import comparison_gain_bounds, comparison_gains
    >>> rng = np.random.default_rng(0)
    >>> values = rng.normal(size=(2000, 70))                          # values[reward, trajectory]
    >>> weights = np.full(2000, 1 / 2000)
    >>> low, high = comparison_gain_bounds(values, weights, 1.0, np.arange(70))
    >>> gains, pairs = comparison_gains(values, weights, 1.0, np.arange(70))
    >>> bool(np.all((low <= gains) & (gains <= high))), bool((high - low).max() < 0.01)
    (True, True)
    >>> contenders = high >= low.max()          # the only pairs that can be the best
    >>> bool(contenders[gains.argmax()]), bool(contenders.sum() < 0.01 * len(pairs))
    (True, True)
    """
    candidates = np.asarray(candidates)
    n_rewards, n_candidates = np.shape(values)[0], len(candidates)
    entries = n_rewards * (n_candidates * (n_candidates - 1) // 2)
    n_threads = _pair_threads(threads, entries)
    if entries < FACTORED_ENTRIES:  # declined before any copy: small batches pay nothing
        return None
    chosen = np.asarray(values, dtype=float)[:, candidates]
    weights = _check_weights(weights, chosen)
    if not _fast_gain_applies(chosen, beta):
        return None
    exponents = _shifted_exponents(chosen, beta, SINGLE_RANGE)
    if exponents is None:
        return None
    mass, entropy, z_terms, logs = _single_pair_sums(exponents, weights, n_threads)
    total = float(weights.sum())
    roundings = (n_rewards + 32) * 2.0**-24
    error = 2 * roundings / (1 - roundings)
    # A subnormal float32 (a light weight times a small exponential) is rounded to within
    # 2**-150 absolute, not u relative, and a reciprocal 1 / s <= exp(range) amplifies that.
    widest = float(-exponents.min())
    subnormal = n_rewards * 2.0**-147 * np.exp(widest) * (1.0 + widest) + 1e-12
    entropy_error = error * (2 * total * np.log(2.0) + logs + np.abs(z_terms)) + subnormal
    mass_error = error * np.abs(mass) + subnormal
    lowest = np.clip(mass - mass_error, 0.0, total)
    highest = np.clip(mass + mass_error, 0.0, total)
    at_ends = _mass_entropy(lowest, total), _mass_entropy(highest, total)
    half = 0.5 * total
    most = _mass_entropy(np.array(half), total)
    peak = np.where((lowest <= half) & (half <= highest), most, np.maximum(*at_ends))
    low = np.maximum(np.minimum(*at_ends) - entropy - entropy_error, 0.0)
    high = np.clip(peak - entropy + entropy_error, 0.0, most)
    return low, high


def _mass_entropy(mass: np.ndarray, total: float) -> np.ndarray:
    """The entropy of a two-answer marginal whose first answer has ``mass`` of ``total``."""
    return -(_entropy_terms(mass) + _entropy_terms(total - mass))


FACTORED_ENTRIES = 2**22
"""The (reward, pair) entries from which :func:`comparison_gains` takes the factored form.
Below it, the sigmoid form of every difference (the per-pair path of
:func:`query_gains`, to the last bit); the factored form agrees with it to about 1e-15 and
pays off on large problems (``python -m benchmarks generators``)."""

FACTORED_RANGE = 600.0
"""The largest ``beta (max_c v - min_c v)`` of a reward that :func:`comparison_gains`
factors (``exp(-600)`` is still a normal float, far from underflow)."""

SINGLE_RANGE = 80.0
"""The largest ``beta (max_c v - min_c v)`` of a reward that :func:`comparison_gain_bounds`
bounds in float32 (``exp(-80)`` and its reciprocal are still normal float32 numbers)."""

_PAIR_BLOCK_ELEMENTS = 2**15  # (pair, reward) entries per block of the factored pair kernel
_SINGLE_BLOCK_ELEMENTS = 2**18  # the same in float32 (python -m benchmarks generators)
_THREADED_ENTRIES = 2**23  # (reward, pair) entries from which the pairs are split over threads


def _shifted_exponents(chosen: np.ndarray, beta: float,
                       limit: float = FACTORED_RANGE) -> np.ndarray | None:
    """``beta v - max_c beta v`` per reward, or None when a reward's range exceeds ``limit``
    (or overflows)."""
    with np.errstate(over="ignore", invalid="ignore"):
        exponents = beta * chosen
        exponents -= exponents.max(axis=1, keepdims=True)
    if not exponents.size or not np.isfinite(exponents).all() or exponents.min() < -limit:
        return None if exponents.size else exponents
    return exponents


def _pair_threads(threads: int | None, entries: int) -> int:
    if threads is not None:
        if isinstance(threads, bool) or not isinstance(threads, int | np.integer) or threads < 1:
            raise ValueError(f"threads: got {threads!r}; allowed: an integer >= 1, or None")
        return int(threads)
    return min(2, len(os.sched_getaffinity(0))) if entries >= _THREADED_ENTRIES else 1


def _factored_pair_sums(exponents: np.ndarray, weights: np.ndarray,
                        threads: int) -> tuple[np.ndarray, np.ndarray]:
    """``(sum_r w_r p_first, sum_r w_r H)`` of every pair ``i < j`` of the columns (see
    :func:`comparison_gains`), in blocks of second candidates split over ``threads`` threads
    by pair count."""
    exponentials = np.exp(exponents)
    table = np.ascontiguousarray(exponentials.T)  # e, [candidate, reward]
    # w_r z_c(r), [candidate, reward]
    weighted = np.ascontiguousarray((exponentials * exponents * weights[:, None]).T)
    starts, blocks, spans = _pair_spans(exponents.shape, _PAIR_BLOCK_ELEMENTS, threads)
    sums = (np.empty(starts[-1]), np.empty(starts[-1]))
    _run_spans(_factored_blocks, (table, weighted, weights, starts, sums, blocks), spans)
    return sums


def _pair_spans(shape: tuple[int, int], block_elements: int, threads: int):
    """``(starts, blocks, spans)`` for ``values[reward, candidate]`` of ``shape``: the index of
    each first candidate's first pair (:func:`pair_indices`' order), the bounds of blocks of
    second candidates of about ``block_elements`` (candidate, reward) entries (a block stays in
    cache while every first candidate passes it), and the blocks split into ``threads`` runs of
    about as many pairs."""
    n_rewards, n_candidates = shape
    starts = np.concatenate([[0], np.cumsum(np.arange(n_candidates - 1, 0, -1))])
    width = max(8, block_elements // max(1, n_rewards))
    blocks = np.arange(1, n_candidates + width, width).clip(max=n_candidates)
    pairs_before = blocks * (blocks - 1) // 2  # pairs whose second candidate is below each
    cuts = np.searchsorted(pairs_before, np.linspace(0, starts[-1], threads + 1)[1:-1])
    spans = [span for span in np.split(np.arange(len(blocks) - 1), cuts) if len(span)]
    return starts, blocks, spans


def _run_spans(function, work: tuple, spans: list) -> None:
    """``function(*work, span)`` for every span, on as many threads as spans."""
    if len(spans) <= 1:
        for span in spans:
            function(*work, span)
        return
    with ThreadPoolExecutor(len(spans)) as pool:
        for done in [pool.submit(function, *work, span) for span in spans]:
            done.result()


def _factored_blocks(table, weighted, weights, starts, sums, blocks, span) -> None:
    """Fill the sums of the pairs whose second candidate is in the blocks ``span``."""
    n_rewards, dtype = table.shape[1], table.dtype
    first_mass, entropy = sums
    width = int(np.diff(blocks).max(initial=1))
    total = np.empty((width, n_rewards), dtype)
    reciprocal = np.empty((width, n_rewards), dtype)
    first_weights = np.empty((n_rewards, 2), dtype)
    log_weights = weights * dtype.type(np.log(2.0))  # log2 is faster: ln s = ln 2 log2 s
    for block in span:
        low, high = int(blocks[block]), int(blocks[block + 1])
        for i in range(high - 1):
            start = max(low, i + 1)
            np.multiply(weights, table[i], out=first_weights[:, 0])
            first_weights[:, 1] = weighted[i]
            s, inverse = total[: high - start], reciprocal[: high - start]
            np.add(table[start:high], table[i], out=s)
            np.divide(1.0, s, out=inverse)
            products = inverse @ first_weights  # [pair, (first mass, first z term)]
            second = np.einsum("jr,jr->j", weighted[start:high], inverse)
            np.log2(s, out=s)
            rows = slice(starts[i] + start - i - 1, starts[i] + high - i - 1)
            first_mass[rows] = products[:, 0]
            entropy[rows] = s @ log_weights - products[:, 1] - second


_GROUP_LOG_RANGE = 86.0  # the largest |log| of a product of sums: float32's normal range


def _log_groups(weights: np.ndarray, widest: float) -> tuple[np.ndarray, int, int]:
    """``(order, size, n_groups)``: the rewards reordered so that the logarithms of
    :func:`_single_blocks` are taken of products of ``size`` sums at once.

    A product's members are rewards of one weight (``w log a + w log b = w log ab``), member m
    of group g at ``order[m * n_groups + g]``; the rest follow, one logarithm each. ``size``
    is the largest power of two up to 16 whose products of centred sums (each
    ``|log s'| <= widest / 2 + log 2``) stay within float32's normal range.
    """
    size = 1
    while size < 16 and 2 * size * (widest / 2 + np.log(2.0)) <= _GROUP_LOG_RANGE:
        size *= 2
    by_weight = np.argsort(weights, kind="stable")
    sorted_weights = weights[by_weight]
    run_starts = np.flatnonzero(np.r_[True, sorted_weights[1:] != sorted_weights[:-1]])
    run_ends = np.r_[run_starts[1:], len(weights)]
    grouped, rest = [], []
    for first, end in zip(run_starts, run_ends, strict=True):
        stop = first + (end - first) // size * size
        grouped.append(by_weight[first:stop].reshape(-1, size))
        rest.append(by_weight[stop:end])
    groups = np.concatenate(grouped) if grouped else np.empty((0, size), dtype=np.intp)
    order = np.concatenate([groups.T.reshape(-1), *rest])
    return order, size, len(groups)


def _single_pair_sums(exponents: np.ndarray, weights: np.ndarray,
                      threads: int) -> tuple[np.ndarray, ...]:
    """The sums of :func:`comparison_gain_bounds` in float32 (returned as float64):
    ``(sum_r w_r p_first, sum_r w_r H, sum_r w_r (z_i + z_j) / s, logs)``, the z terms <= 0
    and ``logs`` the sum of the magnitudes of the logarithms the entropy adds.

    Each reward's exponentials are centred, ``e' = exp(x + c_r)`` with ``c_r`` half its range
    (``H`` and ``p_first`` do not change; ``log s = log s' - c_r``), so that ``|log s'|`` is
    at most half the range plus ``log 2`` and the sums of several rewards of one weight can be
    multiplied before one logarithm (:func:`_log_groups`): the logarithm costs ten times a
    division in float32.
    """
    centres = -0.5 * exponents.min(axis=1)
    order, size, n_groups = _log_groups(weights, float(2 * centres.max(initial=0.0)))
    exponents, weights, centres = exponents[order], weights[order], centres[order]
    centred = np.exp(exponents + centres[:, None])
    table = np.ascontiguousarray(centred.T, dtype=np.float32)  # e', [candidate, reward]
    weighted = np.ascontiguousarray((centred * exponents * weights[:, None]).T,
                                    dtype=np.float32)  # w_r e'_c(r) x_c(r) <= 0
    # a group's weight is its members' (member 0 of each group first)
    log_weights = np.concatenate([weights[:n_groups],
                                  weights[size * n_groups :]]).astype(np.float32)
    starts, blocks, spans = _pair_spans(exponents.shape, _SINGLE_BLOCK_ELEMENTS, threads)
    sums = tuple(np.empty(starts[-1]) for _ in range(4))
    work = (table, weighted, weights.astype(np.float32), log_weights, size * n_groups,
            n_groups, starts, sums, blocks)
    _run_spans(_single_blocks, work, spans)
    sums[1][:] -= float(weights @ centres)  # log s = log s' - c_r
    return sums


def _single_blocks(table, weighted, weights, log_weights, n_grouped, n_groups, starts, sums,
                   blocks, span) -> None:
    """:func:`_factored_blocks` in float32 for :func:`_single_pair_sums`: the sums of the pairs
    whose second candidate is in the blocks ``span``."""
    n_rewards = table.shape[1]
    first_mass, entropy, z_terms, log_magnitude = sums
    width = int(np.diff(blocks).max(initial=1))
    total = np.empty((width, n_rewards), np.float32)
    reciprocal = np.empty((width, n_rewards), np.float32)
    first_weights = np.empty(n_rewards, np.float32)
    # each halving of the grouped columns into a buffer of its own: numpy copies an input
    # that shares a buffer with the output (other than as the same elements) first
    levels = [np.empty((width, n_grouped >> level), np.float32)
              for level in range(1, int(n_grouped // max(n_groups, 1)).bit_length())]
    singles = np.empty((width, n_rewards - n_grouped), np.float32)
    group_weights, single_weights = log_weights[:n_groups], log_weights[n_groups:]
    for block in span:
        low, high = int(blocks[block]), int(blocks[block + 1])
        for i in range(high - 1):
            start = max(low, i + 1)
            rows = high - start
            np.multiply(weights, table[i], out=first_weights)
            s, inverse = total[:rows], reciprocal[:rows]
            np.add(table[start:high], table[i], out=s)
            np.divide(1.0, s, out=inverse)
            mass = inverse @ first_weights
            z_sum = inverse @ weighted[i]
            z_sum += np.vecdot(weighted[start:high], inverse)
            grouped = s[:, :n_grouped]
            for level in levels:  # the products of each group's sums
                half = grouped.shape[1] // 2
                np.multiply(grouped[:, :half], grouped[:, half:], out=level[:rows])
                grouped = level[:rows]
            np.log(grouped, out=grouped)
            logs = grouped @ group_weights
            if singles.shape[1]:
                single = singles[:rows]
                np.log(s[:, n_grouped:], out=single)
                logs += single @ single_weights
            pairs = slice(starts[i] + start - i - 1, starts[i] + high - i - 1)
            first_mass[pairs] = mass
            entropy[pairs] = logs - z_sum
            z_terms[pairs] = z_sum
            magnitude = np.abs(grouped, out=grouped) @ group_weights
            if singles.shape[1]:
                magnitude += np.abs(single, out=single) @ single_weights
            log_magnitude[pairs] = magnitude


def _sigmoid_pair_sums(chosen: np.ndarray, weights: np.ndarray, beta: float,
                       n_pairs: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_binary_gain_sums` of every pair ``i < j`` of the columns, a first candidate
    at a time, in blocks of rewards (for value ranges too wide to factor)."""
    n_rewards, n_candidates = chosen.shape
    entropy = np.zeros(n_pairs)
    excess = np.zeros(n_pairs)
    rows = _rows_per_block(max(1, n_candidates - 1))
    with np.errstate(over="ignore"):  # an infinite beta * difference is clipped in the sums
        for start in range(0, n_rewards, rows):
            block = chosen[start : start + rows]
            block_weights = weights[start : start + rows]
            offset = 0
            for i in range(n_candidates - 1):
                differences = np.subtract(block[:, i : i + 1], block[:, i + 1 :])
                differences *= beta
                stop = offset + n_candidates - 1 - i
                block_entropy, block_excess = _binary_gain_sums(differences, block_weights)
                entropy[offset:stop] += block_entropy
                excess[offset:stop] += block_excess
                offset = stop
    return entropy, excess
