"""Active selection of the next query: demonstrations, comparisons, or the better of the two.

A query set is one (environment, start, goal) with its trajectory set Xi; its matrix
``values[reward, trajectory] = r(xi)`` scores every trajectory under every reward of the
discretized space. A selection function takes a list of such matrices (one per query set, all
over the same rewards) and the current belief, and returns a :class:`Query`.

Hard constraints (the paper's Figure 4)
---------------------------------------
The belief is a feasible mask ``mask[reward]``. The simulated human is perfectly rational
(Eq. 1 with beta = +inf, ties within :data:`rrc.choice.TIE_TOLERANCE` shared).

* A demonstration of ``xi_d`` in a query set keeps ``{r : r(xi_d) >= r(xi) for all xi}``, the
  rewards for which ``xi_d`` is among the best. A feasible reward ``r`` would demonstrate its
  own first best trajectory ``d(r)``, so the expected remaining count is
  ``V_demo = min_sets mean_{r feasible} |{r' feasible : d(r) optimal for r'}|``, computed from
  the boolean ``optimal[reward, trajectory]`` matrix by column sums.
* A comparison of ``(xi_i, xi_j)`` keeps the rewards agreeing with the answer (ties kept either
  way). With ``counts[i, j] = |{r feasible : r(xi_i) >= r(xi_j)}|`` the worst case over the two
  answers is ``max(counts[i, j], counts[j, i])`` and
  ``V_comp = min_sets min_{i != j} max(counts[i, j], counts[j, i])``.
  Candidates: to keep the ``reward x pair`` work small, at most ``max_candidates``
  trajectories per set take part, the ones optimal for the most feasible rewards first, then
  the remaining ones in their index order (shuffle the rows of Xi beforehand for a random
  fill). Trajectories optimal for no feasible reward split the set only when few are left.
* "Both" takes the type with the smaller volume; a tie goes to the comparison (when nothing
  can be learned, asking a comparison costs the human less).

Volumes are reward counts (the fraction times the size of the space), so the two types
compare on one scale.

Soft beliefs (Appendix C)
-------------------------
The belief is a :class:`rrc.belief.Belief` and the human is Boltzmann-rational with a finite
beta. The score of a query is the mutual information between the reward and the answer,

    I(r; c) = sum_r b(r) sum_c p(c | r) log( p(c | r) / sum_r' b(r') p(c | r') ),

with ``p(c | r)`` from Eq. 1 (:func:`rrc.choice.log_choice_probabilities`), computed exactly
over the choice set (every trajectory of Xi for a demonstration, the two shown for a
comparison). Greedy selection maximizes it over the same query sets and candidates.

Both selections are :func:`rrc.selection.best_query` over :func:`candidate_queries` (the
general selection over any kind of feedback); this module holds Figure 4's candidates and the
kernels the scorers use. The simulated humans and the update are those of the learning loop,
:mod:`rrc.learning`.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from rrc.belief import Belief, FeasibleSet
from rrc.choice import TIE_TOLERANCE, log_choice_probabilities
from rrc.feedback import Feedback

METHODS = ("demonstrations", "comparisons", "both")
_BLOCK_ELEMENTS = 2**20  # reward x pair entries held at once by comparison_counts
_GAIN_BLOCK_ELEMENTS = 2**15  # reward x query (x choice) entries per block of the gain kernels
_EXPONENT_FLOOR = -800.0  # exp() of anything below is 0: exponents are clipped here, never -inf
DEMONSTRATION = "demonstration"
COMPARISON = "comparison"


@dataclass(frozen=True)
class Query:
    """A chosen query.

    Attributes
    ----------
    kind : str
        ``"demonstration"`` or ``"comparison"``.
    query_set : int
        Index of the query set (environment, start, goal).
    shown : tuple of int
        The two trajectories of a comparison; empty for a demonstration (the choice set is Xi).
    score : float
        Expected (demonstration) or worst-case (comparison) remaining reward count for hard
        selection; information gain in nats for soft selection.
    feedback : Feedback or None
        The unanswered feedback the human is asked for (its choice set and beta), when the
        selection built it (see :func:`query_feedback`); the learning loop answers it.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Query, query_feedback
    >>> query = Query("comparison", query_set=0, shown=(0, 2), score=0.4)
    >>> query_feedback(query, [np.eye(3)]).feedback.choice_features.tolist()
    [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """

    kind: str
    query_set: int
    shown: tuple[int, ...] = ()
    score: float = np.nan
    feedback: Feedback | None = None


@functools.lru_cache(maxsize=256)
def pair_indices(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``numpy.triu_indices(n, k=1)``, every pair ``i < j`` of n items, computed once per n
    (read-only arrays)."""
    first, second = np.triu_indices(n, k=1)
    first.flags.writeable = False
    second.flags.writeable = False
    return first, second


def _check_method(method: str) -> None:
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}; got {method!r}")


def _check_sets(values_sets: Sequence[np.ndarray], n_rewards: int) -> None:
    if len(values_sets) == 0:
        raise ValueError("values_sets must hold at least one query set")
    for index, values in enumerate(values_sets):
        if values.ndim != 2 or values.shape[0] != n_rewards or values.shape[1] == 0:
            raise ValueError(
                f"values_sets[{index}] has shape {values.shape}; allowed: (rewards={n_rewards}, "
                "trajectories >= 1)"
            )


def optimal_indicator(values: np.ndarray) -> np.ndarray:
    """``optimal[reward, trajectory]``: the trajectory is among the reward's best (ties shared)."""
    return log_choice_probabilities(values, np.inf) > -np.inf


# --- hard constraints: volume removal ---------------------------------------------------------


def expected_demonstration_volume(values: np.ndarray) -> float:
    """Expected remaining count after a demonstration, over ``values[feasible, trajectory]``.

    Each feasible reward (equally likely) demonstrates its first best trajectory; the count left
    is the number of feasible rewards for which that trajectory is among the best (the score of
    :class:`rrc.selection.HardVolumeRemoval`, negated).
    """
    from rrc.selection import _remaining

    return float(_remaining(values, np.arange(values.shape[1])[None], worst=False)[0])


def comparison_counts(values: np.ndarray) -> np.ndarray:
    """``counts[i, j] = |{r : values[r, i] >= values[r, j]}|`` (ties counted both ways).

    A tie is a difference within ``TIE_TOLERANCE * max(|values[r, i]|, |values[r, j]|)``,
    the rule :func:`rrc.choice.log_choice_probabilities` applies to the pair, so the counts
    are exactly the sizes of the sets that :func:`constrain` leaves.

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
        magnitude = np.abs(block)
        # In place: v_j - tol * max(|v_i|, |v_j|) - v_i <= 0 says r prefers i (or ties).
        margin = np.maximum(magnitude[:, :, None], magnitude[:, None, :])
        margin *= -TIE_TOLERANCE
        margin += block[:, None, :]
        margin -= block[:, :, None]
        prefers_first = margin <= 0
        counts += np.add.reduce(prefers_first.view(np.uint8), axis=0, dtype=np.int32)
    return counts


def candidate_pool(values: np.ndarray) -> np.ndarray:
    """The columns of ``values[reward, trajectory]`` that decide :func:`comparison_candidates`
    for every subset of its rows: those among the best for some reward, and each reward's
    worst (the tie band of :func:`optimal_indicator` is set by a row's best and worst values).

    Every other column is among the best for no row of any subset, so its count is 0 there.

    Returns
    -------
    ndarray of int, sorted column indices
    """
    pool = optimal_indicator(values).any(axis=0)
    pool[np.asarray(values).argmin(axis=1)] = True
    return np.flatnonzero(pool)


def comparison_candidates(
    values: np.ndarray, max_candidates: int, pool: np.ndarray | None = None
) -> np.ndarray:
    """Indices of at most ``max_candidates`` trajectories of ``values[feasible, trajectory]``:
    the most often optimal first, then the rest in index order (stable).

    ``pool``, from :func:`candidate_pool` on a superset of the rows (e.g. the whole reward
    space), restricts the counting to those columns with the same result, at a fraction of
    the work when few trajectories are ever optimal.
    """
    if max_candidates < 2:
        raise ValueError(f"max_candidates must be >= 2; got {max_candidates}")
    if pool is None:
        return _popular_first(optimal_indicator(values).sum(axis=0), max_candidates)
    popularity = np.zeros(values.shape[1], dtype=np.int64)
    popularity[pool] = optimal_indicator(values[:, pool]).sum(axis=0)
    return _popular_first(popularity, max_candidates)


def _popular_first(popularity: np.ndarray, max_candidates: int) -> np.ndarray:
    """:func:`comparison_candidates` from each column's count of rewards it is optimal for."""
    if max_candidates < 2:
        raise ValueError(f"max_candidates must be >= 2; got {max_candidates}")
    return np.sort(np.argsort(-popularity, kind="stable")[:max_candidates])


def select_demonstration(values_sets: Sequence[np.ndarray], mask: np.ndarray) -> Query:
    """The query set minimizing the expected remaining count of a demonstration (V_demo):
    :func:`select_query` with ``"demonstrations"``."""
    return select_query("demonstrations", values_sets, mask, 2)


def select_comparison(
    values_sets: Sequence[np.ndarray], mask: np.ndarray, max_candidates: int
) -> Query:
    """The query set and pair minimizing the worst-case remaining count (V_comp):
    :func:`select_query` with ``"comparisons"``.

    Sets with fewer than two trajectories are never chosen; when no set offers a comparison
    the query has ``shown == (-1, -1)`` and score ``inf``.
    """
    _check_sets(values_sets, len(mask))
    if all(values.shape[1] < 2 for values in values_sets):
        return Query(COMPARISON, 0, (-1, -1), np.inf)
    return select_query("comparisons", values_sets, mask, max_candidates)


METHOD_KINDS = {
    "demonstrations": ("demonstration",),
    "comparisons": ("comparison",),
    "both": ("comparison", "demonstration"),  # comparisons first: a tie goes to them
}
"""Figure 4's methods as lists of kinds for :func:`rrc.selection.best_query`."""


def candidate_queries(
    kinds: Sequence[str],
    values_sets: Sequence[np.ndarray],
    kept: np.ndarray,
    max_candidates: int,
    beta: float = np.inf,
) -> list:
    """Figure 4's candidates as :class:`rrc.selection.QueryBatch` es, over ``values_sets``.

    Every pair of the :func:`comparison_candidates` of each set with >= 2 trajectories (chosen
    on the rewards ``kept``), then one demonstration per set, for the kinds asked.
    """
    return _candidate_batches(kinds, values_sets, lambda index: values_sets[index][kept],
                              "values", max_candidates, beta)


def _candidate_batches(kinds, tables, kept_values, table_key, max_candidates, beta, pools=None):
    """:func:`candidate_queries` over ``tables`` (``values_sets``, or the features of each
    set when ``table_key`` is ``"groundings"``); ``kept_values(index)`` gives set ``index``'s
    ``values[kept reward, trajectory]``, computed only where comparisons need it."""
    from rrc.selection import QueryBatch

    unknown = [kind for kind in kinds if kind not in (DEMONSTRATION, COMPARISON)]
    if unknown:
        raise ValueError(f"kinds: {unknown} not grounded by query sets; allowed: "
                         f"{DEMONSTRATION}, {COMPARISON}")
    batches = []
    if COMPARISON in kinds:
        for index, table in enumerate(tables):
            if (table.shape[1] if table_key == "values" else len(table)) >= 2:
                pool = None if pools is None else pools[index]
                candidates = comparison_candidates(kept_values(index), max_candidates, pool)
                batches.append(QueryBatch.comparisons(
                    candidates=candidates, beta=beta, query_set=index, **{table_key: table}))
        if not batches and DEMONSTRATION not in kinds:
            raise ValueError(
                "comparisons: no query set has two trajectories to compare; allowed: at least "
                "one set with >= 2 trajectories"
            )
    if DEMONSTRATION in kinds:
        batches += [QueryBatch.demonstration(beta=beta, query_set=index, **{table_key: table})
                    for index, table in enumerate(tables)]
    return batches


def select_query(
    method: str, values_sets: Sequence[np.ndarray], mask: np.ndarray, max_candidates: int
) -> Query:
    """Greedy volume removal for ``method`` in demonstrations, comparisons, both.

    :func:`rrc.selection.best_query` with :class:`rrc.selection.HardVolumeRemoval` over
    :func:`candidate_queries`; the query's score is the remaining reward count (expected for a
    demonstration, worst case for a comparison).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import circle, select_query
    >>> rewards = circle(8)
    >>> features = [np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]),
    ...             np.array([[1.0, 1.0], [1.0, -1.0], [0.0, 0.0]])]
    >>> values_sets = [rewards @ f.T for f in features]         # values[reward, trajectory]
    >>> query = select_query("both", values_sets, np.ones(8, dtype=bool), max_candidates=3)
    >>> query.kind in ("demonstration", "comparison"), 1 <= query.score <= 8
    (True, True)
    """
    from rrc.selection import HardVolumeRemoval, best_query

    _check_method(method)
    mask = np.asarray(mask, dtype=bool)
    _check_sets(values_sets, len(mask))
    candidates = candidate_queries(METHOD_KINDS[method], values_sets, mask, max_candidates)
    selection = best_query(candidates, FeasibleSet(mask), None, HardVolumeRemoval())
    query = selection.as_query()
    return replace(query, score=-query.score)


def query_feedback(
    query: Query, features_sets: Sequence[np.ndarray], beta: float = np.inf
) -> Query:
    """The query with its unanswered :class:`rrc.feedback.Feedback` attached.

    Parameters
    ----------
    query : Query
        A demonstration (choice set: every trajectory of its query set) or a comparison (the
        trajectories ``shown``).
    features_sets : sequence of ndarray, each shape (trajectory, feature)
        The trajectory features of every query set, in the order the query indexes them.
    beta : float
        The rationality the feedback is read with (+inf: the constraint).

    Returns
    -------
    Query
        ``query`` with ``feedback`` set; its choices are in the order of ``shown``.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Query, query_feedback
    >>> features = [np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])]
    >>> query = query_feedback(Query("comparison", 0, (2, 0)), features, beta=5.0)
    >>> query.feedback.choice_features.tolist(), query.feedback.beta
    ([[-1.0, 0.0], [1.0, 0.0]], 5.0)
    """
    features = np.asarray(features_sets[query.query_set], dtype=float)
    if query.kind == COMPARISON:
        if min(query.shown, default=-1) < 0:
            raise ValueError("a comparison query needs two shown trajectories")
        features = features[list(query.shown)]
    return replace(query, feedback=Feedback(query.kind, features, beta=beta))


# --- soft beliefs: information gain -----------------------------------------------------------


def _entropy_terms(probabilities: np.ndarray) -> np.ndarray:
    """``p log p`` elementwise, 0 where ``p <= 0`` (no warning, no nan)."""
    return probabilities * np.log(np.maximum(probabilities, np.finfo(float).tiny))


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
    >>> from rrc import information_gain, log_choice_probabilities
    >>> values = np.array([[1.0, 0.0], [0.0, 1.0]])             # values[reward, choice]
    >>> weights = np.array([0.5, 0.5])
    >>> round(float(information_gain(log_choice_probabilities(values, np.inf), weights)), 6)
    0.693147
    >>> float(information_gain(log_choice_probabilities(values, 0.0), weights))   # random answer
    0.0
    """
    weights = _check_weights(weights, log_probabilities)
    probabilities = np.exp(log_probabilities)
    marginal = np.tensordot(weights, probabilities, axes=1)
    # -inf log-probabilities (impossible choices) have p = 0 and add 0, not 0 * -inf = nan.
    joint_terms = probabilities * np.maximum(log_probabilities, np.finfo(float).min)
    conditional_entropy = -np.tensordot(weights, joint_terms.sum(axis=-1), axes=1)
    gain = -_entropy_terms(marginal).sum(axis=-1) - conditional_entropy
    return np.maximum(gain, 0.0)


def _check_weights(weights: np.ndarray, values: np.ndarray) -> np.ndarray:
    weights = np.asarray(weights, dtype=float)
    if values.shape[:1] != weights.shape:
        raise ValueError(
            f"weights {weights.shape} must match the reward axis of log_probabilities "
            f"{values.shape}"
        )
    return weights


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
            f"values must be (rewards, ..., choices) with at least one choice; got shape "
            f"{values.shape}"
        )
    weights = _check_weights(weights, values)
    if not _fast_gain_applies(values, beta):
        return information_gain(log_choice_probabilities(values, beta), weights)
    if values.shape[-1] == 2:
        return _pair_query_gains(values, weights, float(beta))
    return _softmax_query_gains(values, weights, float(beta))


def _support(belief: Belief, min_weight: float) -> tuple[np.ndarray, np.ndarray]:
    """Rewards carrying weight above ``min_weight`` and their renormalized weights.

    Raises when no reward is above it: the gains over an empty support are all 0, and the
    "selection" would silently be the first query.
    """
    probabilities = belief.probabilities
    kept = probabilities > min_weight
    if not kept.any():
        raise ValueError(
            f"min_weight={min_weight} leaves out every reward of the belief (largest weight "
            f"{probabilities.max():.3g}); allowed: below the largest weight, e.g. 0 (exact)"
        )
    weights = probabilities[kept]
    return kept, weights / weights.sum()


def demonstration_gain(values: np.ndarray, weights: np.ndarray, beta: float) -> float:
    """Information gain of a Boltzmann demonstration over ``values[reward, trajectory]``."""
    return float(query_gains(values, weights, beta))


def comparison_gains(
    values: np.ndarray, weights: np.ndarray, beta: float, candidates: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Information gains of every pair ``i < j`` of ``candidates``.

    The pairs are taken a candidate at a time (``i`` against every later ``j``) from the
    candidates' columns, in blocks of rewards; see :func:`query_gains`.

    Returns
    -------
    gains : ndarray, shape (pairs,)
    pairs : ndarray of int, shape (pairs, 2), trajectory indices into ``values``' columns
    """
    candidates = np.asarray(candidates)
    first, second = pair_indices(len(candidates))
    pairs = np.stack([candidates[first], candidates[second]], axis=1)
    chosen = np.asarray(values, dtype=float)[:, candidates]
    weights = _check_weights(weights, chosen)
    if not _fast_gain_applies(chosen, beta):
        pair_values = chosen[:, np.stack([first, second], axis=1)]
        return information_gain(log_choice_probabilities(pair_values, beta), weights), pairs
    n_rewards, n_candidates = chosen.shape
    entropy = np.zeros(len(pairs))
    excess = np.zeros(len(pairs))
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
    return _binary_gains(entropy, excess, weights.sum()), pairs


def select_query_soft(
    method: str,
    values_sets: Sequence[np.ndarray],
    belief: Belief,
    beta: float,
    max_candidates: int,
    min_weight: float = 0.0,
) -> Query:
    """Greedy information gain (Appendix C) for ``method``; "both" takes the larger gain.

    :func:`rrc.selection.best_query` with :class:`rrc.selection.InformationGain` over
    :func:`candidate_queries`. ``min_weight`` > 0 leaves out rewards lighter than it (the gain
    then changes by at most about their total weight times log of the choice count); 0 is
    exact. A ``min_weight`` at or above every reward's weight (e.g. 1e-3 on a uniform belief
    over more than 1000 rewards) is a ValueError.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Belief, circle, select_query_soft
    >>> rewards = circle(8)
    >>> values_sets = [rewards @ np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]).T]
    >>> query = select_query_soft("comparisons", values_sets, Belief.uniform(8), beta=5.0,
    ...                           max_candidates=3)
    >>> query.kind, len(query.shown), bool(query.score > 0)
    ('comparison', 2, True)
    """
    from rrc.selection import InformationGain, best_query

    _check_method(method)
    _check_sets(values_sets, len(belief))
    scorer = InformationGain(min_weight)
    kept, _ = scorer.support(belief)
    candidates = candidate_queries(METHOD_KINDS[method], values_sets, kept, max_candidates, beta)
    return best_query(candidates, belief, None, scorer).as_query()


def select_query_soft_features(
    method: str,
    features_sets: Sequence[np.ndarray],
    rewards: np.ndarray,
    belief: Belief,
    beta: float,
    max_candidates: int,
    min_weight: float = 0.0,
    pools: Sequence[np.ndarray] | None = None,
    scorer=None,
) -> Query:
    """:func:`select_query_soft` for linear rewards, from trajectory features.

    The candidates are batches over each set's features (groundings), scored by
    :func:`rrc.selection.best_query` one query set at a time, so no ``values[reward,
    trajectory]`` matrix of every set is ever held: memory is one set's values.

    Parameters
    ----------
    features_sets : sequence of ndarray, each shape (trajectory, feature)
    rewards : ndarray, shape (reward, feature)
        The reward space of ``belief``.
    pools : sequence of ndarray of int, optional
        :func:`candidate_pool` of each set over ``rewards``, computed once for a run: the same
        query, with the comparison candidates counted on those columns only.
    scorer : a scorer of :mod:`rrc.selection`, optional
        Default: ``InformationGain(min_weight)``, as :func:`select_query_soft`.
    """
    from rrc.selection import InformationGain, best_query

    _check_method(method)
    rewards = np.asarray(rewards, dtype=float)
    if rewards.ndim != 2 or rewards.shape[0] != len(belief):
        raise ValueError(
            f"rewards must be (reward, feature) with one row per belief entry ({len(belief)}); "
            f"got shape {rewards.shape}"
        )
    if len(features_sets) == 0:
        raise ValueError("features_sets must hold at least one query set")
    if pools is not None and len(pools) != len(features_sets):
        raise ValueError(
            f"pools has {len(pools)} entries; allowed: one per query set ({len(features_sets)})"
        )
    for index, features in enumerate(features_sets):
        if features.ndim != 2 or features.shape[1] != rewards.shape[1] or len(features) == 0:
            raise ValueError(
                f"features_sets[{index}] has shape {features.shape}; allowed: (trajectories "
                f">= 1, features={rewards.shape[1]})"
            )
    kept, weights = _support(belief, min_weight)
    support = rewards[kept]
    candidates = _candidate_batches(
        METHOD_KINDS[method], features_sets, lambda index: support @ features_sets[index].T,
        "groundings", max_candidates, beta, pools,
    )
    # Scored over the support alone: best_query then computes each batch's values for the
    # kept rewards only (the belief over them keeps every one: its weights only grew).
    support_belief = Belief.from_log_weights(np.log(weights))
    scorer = InformationGain(min_weight) if scorer is None else scorer
    return best_query(candidates, support_belief, support, scorer).as_query()
