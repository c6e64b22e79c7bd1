"""Soft beliefs (Appendix C): the information gain of a query.

The information gain of a query is the mutual information between the reward and the answer,

    I(r; c) = sum_r b(r) sum_c p(c | r) log( p(c | r) / sum_r' b(r') p(c | r') ),

with ``p(c | r)`` from Eq. 1: :func:`information_gain` from log-probabilities, and the fused
kernel :func:`query_gains` (any choice count) from the values, finite for every finite beta.
The gains of every pair of a candidate set at once are in :mod:`rrc.selection.kernels.pair_gains`.
"""

from __future__ import annotations

import numpy as np

from rrc.choice import log_choice_probabilities
from rrc.selection.kernels._common import _check_weights, _entropy_terms

__all__ = [
    "information_gain",
    "query_gains",
]


_GAIN_BLOCK_ELEMENTS = 2**15  # reward x query (x choice) entries per block of the gain kernels
_EXPONENT_FLOOR = -800.0  # exp() of anything below is 0: exponents are clipped here, never -inf


def information_gain(log_probabilities: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Mutual information ``I(r; c)`` (Appendix C) for a batch of queries, in nats.

    Parameters
    ----------
    log_probabilities : ndarray, shape (rewards, ..., choices)
        ``log p(c | r)`` of each query (leading query axes after the reward axis).
    weights : ndarray, shape (rewards,)
        The belief ``b(r)``, summing to one.

    Returns
    -------
    ndarray, shape (...)
        ``H(sum_r b(r) p(. | r)) - sum_r b(r) H(p(. | r))``, >= 0.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import log_choice_probabilities
    >>> from rrc.selection import information_gain
    >>> values = np.array([[1.0, 0.0], [0.0, 1.0]])             # values[reward, choice]
    >>> weights = np.array([0.5, 0.5])
    >>> round(float(information_gain(log_choice_probabilities(values, np.inf), weights)), 6)
    0.693147
    >>> abs(float(information_gain(log_choice_probabilities(values, 0.0), weights))) < 1e-12
    True
    """
    weights = _check_weights(weights, log_probabilities)
    probabilities = np.exp(log_probabilities)
    marginal = np.tensordot(weights, probabilities, axes=1)
    # -inf log-probabilities (impossible choices) have p = 0 and add 0, not 0 * -inf = nan.
    joint_terms = probabilities * np.maximum(log_probabilities, np.finfo(float).min)
    conditional_entropy = -np.tensordot(weights, joint_terms.sum(axis=-1), axes=1)
    gain = -_entropy_terms(marginal).sum(axis=-1) - conditional_entropy
    return np.maximum(gain, 0.0)


def _fast_gain_applies(values: np.ndarray, beta) -> bool:
    """The fused kernels need one finite beta and finite values; the rest (beta = +/-inf,
    unreachable choices, a beta per reward) goes through Eq. 1's general path."""
    return np.ndim(beta) == 0 and bool(np.isfinite(beta)) and bool(np.isfinite(values).all())


def _rows_per_block(row_elements: int) -> int:
    return max(1, _GAIN_BLOCK_ELEMENTS // max(1, row_elements))


def _binary_gain_sums(
    differences: np.ndarray, weights: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Weighted sums over the rows of ``differences[reward, pair] = beta (v_first - v_second)``.

    Returns ``(sum_r w_r H(p_r), sum_r w_r (p_r - 1/2))`` with ``p_r`` the probability of the
    first option (a sigmoid of the difference) and ``H`` the binary entropy, both computed from
    ``e = exp(-|d|)`` alone: ``p_worse = e / (1 + e)`` and ``H = log(1 + e) + |d| p_worse``,
    finite for every difference (``|d|`` is clipped where ``e`` is already 0).
    """
    magnitude = np.abs(differences)
    np.minimum(magnitude, -_EXPONENT_FLOOR, out=magnitude)
    worse = np.negative(magnitude)
    np.exp(worse, out=worse)
    log_normalizer = worse + 1.0
    np.divide(worse, log_normalizer, out=worse)
    np.log(log_normalizer, out=log_normalizer)
    magnitude *= worse
    magnitude += log_normalizer
    # p_first - 1/2 = sign(d) (1/2 - p_worse); at d = 0 both are 0.
    np.subtract(0.5, worse, out=worse)
    np.copysign(worse, differences, out=worse)
    return weights @ magnitude, weights @ worse


def _binary_gains(
    conditional_entropy: np.ndarray, first_excess: np.ndarray, total_weight: float
) -> np.ndarray:
    """``H(marginal) - E_r H(p_r)`` from the sums of :func:`_binary_gain_sums`."""
    half = 0.5 * total_weight
    marginal_entropy = -(
        _entropy_terms(half + first_excess) + _entropy_terms(half - first_excess)
    )
    return np.maximum(marginal_entropy - conditional_entropy, 0.0)


def _pair_query_gains(values: np.ndarray, weights: np.ndarray, beta: float) -> np.ndarray:
    """Gains of 2-option queries, ``values[reward, query, 2]`` flattened to (reward, query)."""
    n_rewards = values.shape[0]
    flat = values.reshape(n_rewards, -1, 2)
    entropy = np.zeros(flat.shape[1])
    excess = np.zeros(flat.shape[1])
    rows = _rows_per_block(flat.shape[1])
    for start in range(0, n_rewards, rows):
        block = flat[start : start + rows]
        differences = np.subtract(block[..., 0], block[..., 1])
        with np.errstate(over="ignore"):  # an infinite difference is clipped below
            differences *= beta
        block_entropy, block_excess = _binary_gain_sums(differences, weights[start : start + rows])
        entropy += block_entropy
        excess += block_excess
    return _binary_gains(entropy, excess, weights.sum()).reshape(values.shape[1:-1])


def _softmax_query_gains(values: np.ndarray, weights: np.ndarray, beta: float) -> np.ndarray:
    """Gains of k-option queries, ``values[reward, ..., choice]``, Eq. 1 fused with the gain.

    Per row: ``z = beta (v - v_ref) <= 0`` (``v_ref`` the max for beta >= 0, the min else),
    ``e = exp(z)``, ``Z = sum_c e_c`` and ``H = log Z - (sum_c e_c z_c) / Z``; the marginal is
    ``sum_r (w_r / Z_r) e_r``, so the probabilities are never normalized element by element.
    """
    gains = _softmax_gains_unclipped(values, weights, beta, clip=False)
    if not np.isfinite(gains).all():
        # beta * (v - v_ref) overflowed to -inf somewhere (0 * -inf = nan): clip the exponents
        gains = _softmax_gains_unclipped(values, weights, beta, clip=True)
    return gains


def _softmax_gains_unclipped(values, weights, beta: float, clip: bool) -> np.ndarray:
    n_rewards, n_choices = values.shape[0], values.shape[-1]
    flat = values.reshape(n_rewards, -1, n_choices)
    conditional_entropy = np.zeros(flat.shape[1])
    marginal = np.zeros(flat.shape[1:])
    rows = _rows_per_block(flat.shape[1] * n_choices)
    for start in range(0, n_rewards, rows):
        block = flat[start : start + rows]
        reference = block.max(axis=-1, keepdims=True) if beta >= 0 else block.min(
            axis=-1, keepdims=True
        )
        exponents = np.subtract(block, reference)
        with np.errstate(over="ignore", invalid="ignore"):
            exponents *= beta
            if clip:
                np.maximum(exponents, _EXPONENT_FLOOR, out=exponents)
            exponentials = np.exp(exponents)
            normalizer = exponentials.sum(axis=-1)
            weighted_exponents = np.einsum("rqc,rqc->rq", exponentials, exponents)
        row_entropy = np.log(normalizer) - weighted_exponents / normalizer
        block_weights = weights[start : start + rows]
        conditional_entropy += block_weights @ row_entropy
        marginal += np.einsum("rq,rqc->qc", block_weights[:, None] / normalizer, exponentials)
    gain = -_entropy_terms(marginal).sum(axis=-1) - conditional_entropy
    return np.maximum(gain, 0.0).reshape(values.shape[1:-1])


def query_gains(values: np.ndarray, weights: np.ndarray, beta: float) -> np.ndarray:
    """Information gain ``I(r; c)`` of Boltzmann queries, from the values of their choices.

    The same quantity as ``information_gain(log_choice_probabilities(values, beta), weights)``
    (to rounding), computed without materializing the log-probabilities: 2-option queries
    (comparisons) through the log-sigmoid of the value difference, larger choice sets through
    Eq. 1 fused with the gain, in blocks of rewards. Finite for every finite beta and finite
    values (no overflow, no warning); beta = +/-inf and ``-inf`` values (unreachable choices)
    go through :func:`rrc.choice.log_choice_probabilities`.

    Parameters
    ----------
    values : ndarray, shape (rewards, ..., choices)
        ``values[r, ..., c]``: the return of choice c of each query under reward r.
    weights : ndarray, shape (rewards,)
        The belief ``b(r)``, summing to one.
    beta : float
        The rationality of the human's answers.

    Returns
    -------
    ndarray, shape values.shape[1:-1]
    """
    values = np.asarray(values, dtype=float)
    if values.ndim < 2 or values.shape[-1] == 0:
        raise ValueError(
            f"values: got shape {values.shape}; allowed: (rewards, ..., choices) with at least "
            "one choice"
        )
    weights = _check_weights(weights, values)
    if not _fast_gain_applies(values, beta):
        return information_gain(log_choice_probabilities(values, beta), weights)
    if values.shape[-1] == 2:
        return _pair_query_gains(values, weights, float(beta))
    return _softmax_query_gains(values, weights, float(beta))
