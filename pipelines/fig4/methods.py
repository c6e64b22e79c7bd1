"""Figure 4's methods: demonstrations, comparisons or both, chosen by a scorer over query sets.

A query set is one training (world, start, goal) with its trajectory set Xi,
``features[trajectory, feature]``. A method is a list of kinds
(:data:`pipelines.gridworlds.METHOD_KINDS`); its query is :func:`rrc.selection.best_query`
over :func:`rrc.selection.candidate_queries` of those kinds (every pair of each set's
``max_candidates`` most useful trajectories, then each set's demonstration), with the run's
scorer.

Hard constraints (the paper's Figure 4): the belief is a feasible set and the scorer greedy
volume removal, :class:`rrc.selection.HardVolumeRemoval`; V_demo (expected) and V_comp (worst
case) are minus its scores, and "both" takes the kind of the smaller one, a tie going to the
comparison (when nothing can be learned, a comparison costs the human less). Soft beliefs
(Appendix C): a Boltzmann belief, greedy information gain by default.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pipelines.gridworlds import METHOD_KINDS, METHODS
from rrc.belief import FeasibleSet, GridBelief
from rrc.selection import (
    HardVolumeRemoval,
    InformationGain,
    ScoredQuery,
    best_query,
    candidate_queries,
    optimal_indicator,
)

__all__ = ["hard_query_features", "select_hard", "select_soft", "reported_score"]


def _check_method(method: str) -> tuple[str, ...]:
    if method not in METHODS:
        raise ValueError(f"method: got {method!r}; allowed: {', '.join(METHODS)}")
    return METHOD_KINDS[method]


def hard_query_features(features: np.ndarray, rewards: np.ndarray, max_candidates: int):
    """The rows of Xi the hard selection needs, ``features[trajectory, feature]``.

    A trajectory that is optimal for no reward of the space is never optimal for a feasible
    one either, so it changes no demonstration's constraint nor its expected volume; keeping
    the ever-optimal trajectories is exact for demonstrations. Comparisons fill their
    candidates beyond the optimal ones in index order, so the first ``max_candidates`` other
    rows are all they can reach.
    """
    ever_optimal = optimal_indicator(rewards @ features.T).any(axis=0)
    others = np.flatnonzero(~ever_optimal)[:max_candidates]
    return features[np.concatenate([np.flatnonzero(ever_optimal), others])]


def select_hard(method: str, features_sets: Sequence[np.ndarray], feasible: FeasibleSet,
                max_candidates: int, scorer=None,
                pools: Sequence[np.ndarray] | None = None) -> ScoredQuery:
    """Greedy volume removal (or ``scorer``) for ``method`` on a feasible set; ``pools``
    (:func:`rrc.selection.candidate_pool` of each set over the whole space) count the
    comparison candidates on fewer columns, with the same result.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import FeasibleSet, circle
    >>> from pipelines.fig4.methods import select_hard
    >>> sets = [np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]),
    ...         np.array([[1.0, 1.0], [1.0, -1.0], [0.0, 0.0]])]
    >>> query, score = select_hard("both", sets, FeasibleSet.full(circle(8)), max_candidates=3)
    >>> query.kind in ("demonstration", "comparison"), 1 <= -score <= 8   # -score: remaining
    (True, True)
    """
    kinds = _check_method(method)
    candidates = candidate_queries(features_sets, kinds, feasible, beta=np.inf,
                                   max_candidates=max_candidates, pools=pools)
    return best_query(candidates, feasible, HardVolumeRemoval() if scorer is None else scorer)


def select_soft(method: str, features_sets: Sequence[np.ndarray], belief: GridBelief, beta: float,
                max_candidates: int, min_weight: float = 0.0,
                pools: Sequence[np.ndarray] | None = None, scorer=None) -> ScoredQuery:
    """Greedy information gain (or ``scorer``) for ``method`` on a soft belief, computed over
    the belief's support alone.

    The rewards lighter than ``min_weight`` are left out first (the gain then changes by at
    most about their total weight times the log of the choice count; 0 is exact): the
    candidates and scores are computed over the remaining rewards with their renormalized
    weights, so no ``values[reward, trajectory]`` of the whole space is held. ``pools``
    (:func:`rrc.selection.candidate_pool` of each set over the whole space) count the
    comparison candidates on fewer columns, with the same result.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import GridBelief, circle
    >>> from pipelines.fig4.methods import select_soft
    >>> sets = [np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])]
    >>> query, gain = select_soft("comparisons", sets, GridBelief.uniform(circle(8)), beta=5.0,
    ...                           max_candidates=3)
    >>> query.kind, len(query.shown), bool(gain > 0)
    ('comparison', 2, True)
    """
    kinds = _check_method(method)
    kept, weights = belief.support(min_weight)
    support = GridBelief.from_log_weights(np.log(weights), belief.rewards[kept])
    candidates = candidate_queries(features_sets, kinds, support, beta=beta,
                                   max_candidates=max_candidates, pools=pools)
    scorer = InformationGain(min_weight) if scorer is None else scorer
    return best_query(candidates, support, scorer)


def reported_score(score: float, scorer) -> float:
    """The score Figure 4 records: volume removal's as the remaining reward count (the paper's
    V_demo and V_comp, minus the scorer's), every other scorer's as it is."""
    return -score if isinstance(scorer, HardVolumeRemoval) else score
