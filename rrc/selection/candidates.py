"""Where candidate queries come from: trajectory sets, and environments that ground more kinds.

One builder, :func:`candidate_queries`, turns a list of *query sets* into the batches
:func:`rrc.selection.best_query` scores. A query set is

- an array ``features[trajectory, feature]``: a trajectory set Xi, which grounds comparisons
  (every pair of its ``max_candidates`` most useful trajectories) and a demonstration (the
  whole set); or
- any object with such a ``features`` array and a method ``queries(kind, belief, beta)``
  returning the candidate queries (``Feedback`` or ``QueryBatch``) of the other kinds it
  grounds (:class:`QuerySet`; the gridworlds'
  :class:`rrc.envs.gridworld.feedback.GridFeedbackEnvironment` grounds corrections, off, language
  and more).

Candidates come kind by kind in the order of ``kinds``, each kind set by set, so a tie in
``best_query`` goes to the earlier kind; every query's ``source`` is its set's index.

Comparison candidates: to keep the ``reward x pair`` work small, at most ``max_candidates``
trajectories per set take part, the ones optimal for the most rewards of the belief's support
first, then the others in their index order (shuffle the rows beforehand for a random fill).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Protocol, runtime_checkable

import numpy as np

from rrc._checks import check_integer
from rrc.selection.kernels import optimal_indicator
from rrc.selection.query_batch import QueryBatch

__all__ = [
    "QuerySet",
    "TRAJECTORY_KINDS",
    "candidate_pool",
    "comparison_candidates",
    "candidate_queries",
]

TRAJECTORY_KINDS = ("comparison", "demonstration")
"""The kinds every trajectory set grounds."""


@runtime_checkable
class QuerySet(Protocol):
    """A query set that grounds more kinds than comparisons and demonstrations.

    Attributes
    ----------
    features : ndarray, shape (trajectory, feature)
        Its trajectory set (comparisons and demonstrations are built from it).
    """

    features: np.ndarray

    def queries(self, kind: str, belief, beta: float) -> list:
        """The candidate queries of ``kind`` under ``belief`` (Feedback or QueryBatch)."""


def candidate_pool(values: np.ndarray) -> np.ndarray:
    """The columns of ``values[reward, trajectory]`` that decide :func:`comparison_candidates`
    for every subset of its rows: those among the best for some reward, and each reward's
    worst (the tie band of :func:`rrc.selection.optimal_indicator` is set by a row's best and
    worst values).

    Every other column is among the best for no row of any subset, so its count is 0 there.

    Returns
    -------
    ndarray of int, sorted column indices
    """
    pool = np.asarray(optimal_indicator(values).any(axis=0))
    pool[np.asarray(values).argmin(axis=1)] = True
    return np.flatnonzero(pool)


def comparison_candidates(
    values: np.ndarray, max_candidates: int, pool: np.ndarray | None = None
) -> np.ndarray:
    """Indices of at most ``max_candidates`` trajectories of ``values[reward, trajectory]``:
    the most often optimal first, then the rest in index order (stable), sorted.

    ``pool``, from :func:`candidate_pool` on a superset of the rows (e.g. the whole reward
    space), restricts the counting to those columns with the same result, at a fraction of
    the work when few trajectories are ever optimal.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.selection import comparison_candidates
    >>> values = np.array([[0.0, 3.0, 1.0, 2.0], [0.0, 1.0, 3.0, 2.0]])   # [reward, trajectory]
    >>> comparison_candidates(values, 2).tolist()          # optimal once each: 1 and 2
    [1, 2]
    """
    check_integer(max_candidates, "max_candidates", 2)
    if pool is None:
        popularity = optimal_indicator(values).sum(axis=0)
    else:
        popularity = np.zeros(values.shape[1], dtype=np.int64)
        popularity[pool] = optimal_indicator(values[:, pool]).sum(axis=0)
    return np.sort(np.argsort(-popularity, kind="stable")[:max_candidates])


def _features_of(query_set, index: int, n_features: int) -> np.ndarray:
    features = query_set if isinstance(query_set, np.ndarray) else getattr(query_set, "features",
                                                                            None)
    if features is None:
        raise TypeError(f"query_sets[{index}]: got a {type(query_set).__name__}; allowed: a "
                        "features array (trajectory, feature) or a QuerySet")
    features = np.asarray(features, dtype=float)
    if features.ndim != 2 or features.shape[1] != n_features or len(features) == 0:
        raise ValueError(f"query_sets[{index}]: features of shape {features.shape}; allowed: "
                         f"(trajectory >= 1, {n_features}), the belief's features")
    return features


def candidate_queries(
    query_sets: Sequence,
    kinds: Sequence[str],
    belief,
    *,
    beta: float,
    max_candidates: int,
    min_weight: float = 0.0,
    pools: Sequence[np.ndarray] | None = None,
) -> list:
    """The candidate queries of ``kinds`` over every query set (see the module docstring).

    Parameters
    ----------
    query_sets : sequence of ndarray (trajectory, feature) or QuerySet
    kinds : sequence of str
        Comparisons and demonstrations, and any kind the query sets ground.
    belief : a belief (:class:`rrc.belief.BeliefProtocol`)
        Its support (weights above ``min_weight``) counts the comparison candidates; query
        sets may ground other kinds from it (the robot's plan).
    beta : float
        The rationality the answers are read with.
    max_candidates : int
        Trajectories per set whose every pair is a comparison candidate, >= 2.
    pools : sequence of ndarray of int, optional
        :func:`candidate_pool` of each set over the belief's rewards, computed once for a run:
        the same candidates, counted on those columns only.

    Returns
    -------
    list of QueryBatch and unanswered Feedback

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import GridBelief, circle
    >>> from rrc.selection import candidate_queries
    >>> sets = [np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]), np.eye(2)]
    >>> batches = candidate_queries(sets, ["comparison", "demonstration"],
    ...                             GridBelief.uniform(circle(8)), beta=5.0, max_candidates=3)
    >>> [(batch.kind, batch.source, len(batch)) for batch in batches]
    [('comparison', 0, 3), ('comparison', 1, 1), ('demonstration', 0, 1), ('demonstration', 1, 1)]
    """
    if len(query_sets) == 0:
        raise ValueError("query_sets: got none; allowed: at least one query set")
    if pools is not None and len(pools) != len(query_sets):
        raise ValueError(f"pools: got {len(pools)}; allowed: one per query set "
                         f"({len(query_sets)})")
    rewards = belief.rewards
    kept, _ = belief.support(min_weight)
    features = [_features_of(query_set, index, rewards.shape[1])
                for index, query_set in enumerate(query_sets)]
    support = rewards[kept]
    candidates: list = []
    for kind in kinds:
        for index, query_set in enumerate(query_sets):
            table = features[index]
            if kind == "comparison":
                if len(table) >= 2:
                    chosen = comparison_candidates(support @ table.T, max_candidates,
                                                   None if pools is None else pools[index])
                    candidates.append(QueryBatch.comparisons(table, chosen, beta=beta,
                                                             source=index))
            elif kind == "demonstration":
                candidates.append(QueryBatch.demonstration(table, beta=beta, source=index))
            elif isinstance(query_set, QuerySet):
                candidates += [replace(query, source=index)
                               for query in query_set.queries(kind, belief, beta)]
            else:
                raise ValueError(
                    f"kinds: {kind!r} is not grounded by a features array; allowed: "
                    f"{', '.join(TRAJECTORY_KINDS)}, or query sets that ground it (QuerySet)"
                )
    if not candidates:
        raise ValueError(f"kinds {list(kinds)}: no candidate query in any set (a comparison "
                         "needs a set of >= 2 trajectories)")
    return candidates
