"""Which query to ask: :func:`best_query`, the best of candidates of any kinds (Appendix C)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from rrc.feedback import Feedback
from rrc.selection.query_batch import QueryBatch, batch_key, check_query
from rrc.selection.scorers import Scorer

__all__ = ["ScoredQuery", "best_query", "COST_MODES"]

COST_MODES = ("subtract", "per_cost")


class ScoredQuery(NamedTuple):
    """What :func:`best_query` returns: ``query, score = best_query(...)``.

    Attributes
    ----------
    query : Feedback
        The chosen query, unanswered (the candidate itself when it was given as a Feedback).
    score : float
        Its score by the scorer, higher is better (before any cost).
    """

    query: Feedback
    score: float


def _batches(candidates) -> list[tuple[QueryBatch, list[Feedback] | None]]:
    """The candidates as batches, in the order given: each QueryBatch as it is (with None),
    and each run of consecutive Feedback of the same kind, size, beta and source as one batch
    (with those Feedback), so a tie still goes to the earlier candidate."""
    if isinstance(candidates, QueryBatch | Feedback):
        candidates = [candidates]
    if isinstance(candidates, str | bytes) or not isinstance(candidates, Sequence):
        raise TypeError(f"candidates: got {type(candidates).__name__} {candidates!r:.60}; "
                        "allowed: a list of unanswered Feedback and QueryBatch")
    batches: list[tuple[QueryBatch, list[Feedback] | None]] = []
    run: list[Feedback] = []

    def flush() -> None:
        if run:
            (batch,) = QueryBatch.from_feedback(run)
            batches.append((batch, list(run)))
            run.clear()

    for index, candidate in enumerate(candidates):
        if isinstance(candidate, QueryBatch):
            flush()
            batches.append((candidate, None))
            continue
        query = check_query(candidate, f"candidates[{index}]")
        if run and batch_key(query) != batch_key(run[0]):
            flush()
        run.append(query)
    flush()
    return batches


def _check_scorer(scorer) -> None:
    if isinstance(scorer, type):
        raise TypeError(f"scorer: got the class {scorer.__name__}; allowed: an instance, e.g. "
                        f"{scorer.__name__}()")
    if not isinstance(scorer, Scorer):
        raise TypeError(f"scorer: got {type(scorer).__name__}; allowed: a Scorer (support, start, "
                        "__call__), e.g. rrc.InformationGain()")


def _cost(costs: Mapping[str, float] | None, kind: str) -> float:
    if costs is None:
        return 0.0
    cost = float(costs.get(kind, 0.0))
    if not np.isfinite(cost):
        raise ValueError(f"costs[{kind!r}]: got {cost}; allowed: a finite number")
    return cost


def _objective(scores: np.ndarray, cost: float, mode: str, scorer, kind: str) -> np.ndarray:
    if mode == "subtract":
        return scores - cost
    if not getattr(scorer, "non_negative", False):
        raise ValueError(
            f"cost_mode: 'per_cost' needs non-negative scores; {scorer.name} scores are not; "
            "allowed: 'subtract'"
        )
    if not cost > 0:
        raise ValueError(f"costs[{kind!r}]: got {cost} with cost_mode='per_cost'; allowed: > 0")
    return scores / cost


def _degenerate(values: np.ndarray, choices: np.ndarray) -> np.ndarray:
    """``[query]``: a single choice, or every choice with the same value under every reward."""
    if choices.shape[1] < 2:
        return np.ones(len(choices), dtype=bool)
    # One reward's values tell most queries apart; only the rest need every reward.
    first_row = values[0, choices]
    degenerate = np.all(first_row == first_row[:, :1], axis=1)
    if degenerate.any():
        rest = choices[degenerate]
        degenerate[degenerate] = np.all(values[:, rest] == values[:, rest[:, :1]], axis=(0, 2))
    return degenerate


def _first_informative(objective: np.ndarray, values: np.ndarray, choices: np.ndarray,
                       floor: float = -np.inf):
    """Index of the first query with the largest objective that is not degenerate, or None
    when none of those above ``floor`` is (one at or below it cannot beat the earlier batches'
    best, which keeps a tie).

    Only the queries tied at the top are checked (degenerate ones score lowest anyway), so the
    check costs little even on large batches.
    """
    copied = False
    while objective.size:
        top = objective.max()
        if not top > floor:
            return None
        tied = np.flatnonzero(objective == top)
        informative = tied[~_degenerate(values, choices[tied])]
        if informative.size:
            return int(informative[0])
        if not copied:  # the caller's scores stay as they are
            objective, copied = objective.copy(), True
        objective[tied] = -np.inf
    return None


def _best_of_batch(batch: QueryBatch, values: np.ndarray, weights: np.ndarray, scorer,
                   cost: float, cost_mode: str, floor: float) -> tuple[float, float, int] | None:
    """``(objective, score, index)`` of the batch's first best informative query, or None.

    Where the scorer bounds the scores (``scorer.bounds``), only the queries whose upper
    bound reaches both the largest lower bound and ``floor`` (the best objective of the
    earlier batches) are scored; the batch is scored whole when too many are left or none of
    them is informative.
    """
    bounds = getattr(scorer, "bounds", None)
    bounds = None if bounds is None else bounds(batch, values, weights)
    if bounds is not None:
        low, high = _checked_bounds(bounds, len(batch), scorer)
        low, high = (_objective(bound, cost, cost_mode, scorer, batch.kind)
                     for bound in (low, high))
        contenders = np.flatnonzero(high >= max(float(low.max()), floor))
        if not contenders.size:
            return None  # no query here can beat the earlier batches' best
        if contenders.size <= _MOST_CONTENDERS * len(batch):
            part = replace(batch, choices=batch.choices[contenders], pair_candidates=None)
            found = _scored_best(part, values, weights, scorer, cost, cost_mode)
            if found is not None:
                return found[0], found[1], int(contenders[found[2]])
    return _scored_best(batch, values, weights, scorer, cost, cost_mode, floor)


def _checked_bounds(bounds, n_queries: int, scorer) -> tuple[np.ndarray, np.ndarray]:
    """``scorer.bounds``' ``(low, high)`` as float arrays, or a one-line ValueError."""
    low: np.ndarray | None
    high: np.ndarray | None
    try:
        low, high = (np.asarray(bound, dtype=float) for bound in bounds)
    except (TypeError, ValueError):
        low = high = None
    if low is None or high is None or low.shape != (n_queries,) or high.shape != (n_queries,) or (
            np.isnan(low).any() or np.isnan(high).any() or (low > high).any()):
        raise ValueError(
            f"{scorer.name}.bounds: got {type(bounds).__name__} that is not two arrays of "
            f"{n_queries} numbers with low <= high; allowed: (low[query], high[query]) "
            "without nan, or None"
        )
    return low, high


_MOST_CONTENDERS = 0.25  # the share of a bounded batch beyond which it is scored whole


def _scored_best(batch: QueryBatch, values: np.ndarray, weights: np.ndarray, scorer,
                 cost: float, cost_mode: str, floor: float = -np.inf):
    """:func:`_best_of_batch` from every query's score (None when no informative query scores
    above ``floor``)."""
    scores = np.asarray(scorer(batch, values, weights), dtype=float)
    objective = _objective(scores, cost, cost_mode, scorer, batch.kind)
    top = _first_informative(objective, values, batch.choices, floor)
    return None if top is None else (float(objective[top]), float(scores[top]), top)


def best_query(
    candidates,
    belief,
    scorer: Scorer,
    *,
    costs: Mapping[str, float] | None = None,
    cost_mode: str = "subtract",
) -> ScoredQuery:
    """The candidate query with the best (largest) objective under ``belief``.

    Parameters
    ----------
    candidates : sequence of Feedback or QueryBatch
        Unanswered queries of any kinds, one by one or in batches (the order breaks ties: the
        earlier wins).
    belief : a belief (:class:`rrc.belief.BeliefProtocol`)
        Holds its rewards ``belief.rewards[reward, feature]``; every candidate's groundings
        must have that many features.
    scorer : a :class:`rrc.selection.Scorer` instance
    costs : mapping kind -> float, optional
        The cost of asking each kind (0 when absent): the objective is ``score - cost``
        (``cost_mode="subtract"``, any scorer) or ``score / cost`` (``"per_cost"``, for
        scorers whose scores are non-negative: information gain, soft volume removal, random).
    cost_mode : {"subtract", "per_cost"}

    Returns
    -------
    ScoredQuery
        ``(query, score)``: the chosen unanswered Feedback and its score. A candidate with a
        single choice, or whose choices all have the same value under every reward of the
        belief's support, can teach nothing and is never chosen.

    Examples
    --------
    Choose between a comparison and a demonstration of three trajectories, at a cost:

    >>> import numpy as np
    >>> from rrc import GridBelief, fibonacci_sphere
    >>> from rrc.selection import InformationGain, QueryBatch, best_query
    >>> trajectories = np.eye(3)
    >>> candidates = [QueryBatch.comparisons(trajectories, beta=5.0),
    ...               QueryBatch.demonstration(trajectories, beta=5.0)]
    >>> belief = GridBelief.uniform(fibonacci_sphere(200))
    >>> query, gain = best_query(candidates, belief, InformationGain())
    >>> query.kind, query.answer, bool(0 < gain <= np.log(3))
    ('demonstration', None, True)
    >>> best_query(candidates, belief, InformationGain(), costs={"demonstration": 1.0}).query.kind
    'comparison'
    """
    if cost_mode not in COST_MODES:
        raise ValueError(f"cost_mode: got {cost_mode!r}; allowed: {', '.join(COST_MODES)}")
    _check_scorer(scorer)
    rewards = getattr(belief, "rewards", None)
    if rewards is None:
        raise ValueError(
            f"belief: the {type(belief).__name__} holds no rewards to score queries on; "
            "allowed: a belief built over rewards, e.g. GridBelief.uniform(rewards)"
        )
    batches = _batches(candidates)
    if not batches:
        raise ValueError("candidates: got none; allowed: at least one Feedback or QueryBatch")
    for index, (batch, _) in enumerate(batches):
        if batch.n_features != rewards.shape[1]:
            raise ValueError(
                f"candidates: the {batch.kind} candidates (batch {index}) have "
                f"{batch.n_features} features; allowed: {rewards.shape[1]}, the belief's rewards'"
            )
    kept, weights = scorer.support(belief)
    support = rewards[kept]
    scorer.start([batch for batch, _ in batches])
    # (objective, score, batch, members, query)
    best: tuple[float, float, QueryBatch, list[Feedback] | None, int] | None = None
    # batches over one table (a query set's comparisons and its demonstration) share its values
    values_of: dict[int, np.ndarray] = {}
    for batch, members in batches:
        if len(batch) == 0:
            continue
        if id(batch.groundings) not in values_of:
            values_of[id(batch.groundings)] = batch.values(support)
        values = values_of[id(batch.groundings)]
        found = _best_of_batch(batch, values, weights, scorer, _cost(costs, batch.kind),
                               cost_mode, -np.inf if best is None else best[0])
        if found is not None and (best is None or found[0] > best[0]):
            best = (found[0], found[1], batch, members, found[2])
    if best is None:
        raise ValueError(
            "candidates: none is informative (each has a single choice or choices of the same "
            "value under every reward); allowed: at least one query with two different choices"
        )
    _, score, batch, members, top = best
    return ScoredQuery(batch[top] if members is None else members[top], score)
