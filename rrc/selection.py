"""Choosing the next query among candidates of any feedback kind (Appendix C).

A query is any unanswered :class:`rrc.feedback.Feedback`: a choice set grounded in features,
of any kind of the paper's Table 1. Candidates come one by one (a list of ``Feedback``) or, for
speed, as a :class:`QueryBatch`: many queries of one kind whose choices index one table of
groundings (every pair of a trajectory set, say). A *scorer* rates every candidate under the
current belief, higher is better, and :func:`best_query` returns the best one, its kind and
its score, optionally after a cost per kind.

Scorers (each ``scorer(batch_values, choices, belief, beta) -> scores[query]``):

- :class:`HardVolumeRemoval`, the constraint interpretation (Figure 4): the feasible rewards,
  each answering as a perfectly rational human would (its first best choice; ties within
  :data:`rrc.choice.TIE_TOLERANCE`), leave ``remaining(c) = |{r feasible : c among r's best}|``
  after answer c. The score is ``-E_r[remaining(answer(r))]`` (the expected remaining count),
  or ``-max_c remaining(c)`` (the worst case) for the kinds in ``worst_case_kinds``, by default
  the comparisons, as in the paper's Figure 4. Scores are negative counts: exact, and the
  largest is the query that leaves the fewest rewards.
- :class:`InformationGain`, the mutual information ``I(r; c)`` between the reward under the
  belief and the Boltzmann answer (Appendix C), in nats.
- :class:`SoftVolumeRemoval`, the expected volume removed by a soft update,
  ``1 - sum_c P(c)^2`` with ``P(c) = sum_r b(r) p(c | r)``: 0 for a query whose answer is
  certain, at most ``1 - 1/|C|``. (Some implementations maximize ``sum_c P(c)^2``, the
  expected volume *kept*, and so choose the most predictable query: the sign matters.)
- :class:`RandomScorer`, a uniform random score: the baseline.

Costs: ``costs={kind: cost}`` turns the score into an objective, ``score - cost``
(``cost_mode="subtract"``, the default, for any scorer) or ``score / cost``
(``cost_mode="per_cost"``, for scorers whose scores are non-negative: information gain, soft
volume removal, random).

Ties go to the earlier candidate (in the order given; within a batch, in its query order). A
candidate with a single choice, or whose choices all have the same grounding, can teach
nothing and is never chosen.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from rrc.active import (
    Query,
    _support,
    comparison_counts,
    comparison_gains,
    pair_indices,
    query_gains,
)
from rrc.belief import Belief, FeasibleSet
from rrc.choice import log_choice_probabilities
from rrc.feedback import KINDS, Feedback

__all__ = [
    "QueryBatch",
    "Selection",
    "HardVolumeRemoval",
    "InformationGain",
    "SoftVolumeRemoval",
    "RandomScorer",
    "SCORERS",
    "best_query",
]

COST_MODES = ("subtract", "per_cost")


@dataclass(frozen=True, eq=False)
class QueryBatch:
    """Candidate queries of one kind, each a choice set indexing a shared table of groundings.

    Attributes
    ----------
    kind : str
        One of :data:`rrc.feedback.KINDS`.
    choices : ndarray of int, shape (query, choice)
        ``choices[q]``: the rows of ``groundings`` (or columns of ``values``) query q offers.
    groundings : ndarray, shape (grounding, feature), optional
        The feature vector of every grounding (``phi(psi(c))`` or its expectation).
    values : ndarray, shape (reward, grounding), optional
        Precomputed ``r(psi(c))`` for every reward of the space, instead of ``groundings``.
    beta : float
        The rationality the answers are read with (the scorers' human model).
    query_set : int
        Where the queries come from (an environment, a start-goal pair...); reported back.
    pair_candidates : ndarray of int, shape (candidate,), optional
        Set when ``choices`` are every pair ``i < j`` of these candidates (in the order of
        ``numpy.triu_indices``), so the scorers can use the pairwise kernels.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import QueryBatch
    >>> batch = QueryBatch.comparisons(np.eye(3), beta=2.0)          # every pair of 3 trajectories
    >>> len(batch), batch.feedback(0).choice_features.tolist()
    (3, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    """

    kind: str
    choices: np.ndarray
    groundings: np.ndarray | None = None
    values: np.ndarray | None = None
    beta: float = 1.0
    query_set: int = 0
    pair_candidates: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown feedback kind {self.kind!r}; allowed: {', '.join(KINDS)}")
        if (self.groundings is None) == (self.values is None):
            raise ValueError(f"{self.kind} batch: give exactly one of groundings and values")
        table = self.groundings if self.values is None else self.values.T
        table = np.asarray(table, dtype=float)
        choices = np.asarray(self.choices)
        if choices.ndim != 2 or choices.shape[1] == 0 or choices.dtype.kind not in "iu" or (
            choices.size and (choices.min() < 0 or choices.max() >= len(table))
        ):
            raise ValueError(
                f"{self.kind} batch: choices must be an integer (query, choice) array indexing "
                f"the {len(table)} groundings; got shape {choices.shape}"
            )
        object.__setattr__(self, "choices", choices.astype(np.intp))
        if np.isnan(self.beta):
            raise ValueError(f"{self.kind} batch: beta must be a number in [-inf, +inf]; got nan")

    def __len__(self) -> int:
        return self.choices.shape[0]

    def values_over(self, rewards: np.ndarray | None, n_rewards: int) -> np.ndarray:
        """``values[reward, grounding]`` over ``rewards[reward, feature]`` (or the given ones)."""
        if self.values is not None:
            values = np.asarray(self.values, dtype=float)
            if values.shape[0] != n_rewards:
                raise ValueError(
                    f"{self.kind} batch: values cover {values.shape[0]} rewards; the belief "
                    f"is over {n_rewards}"
                )
            return values
        if rewards is None:
            raise ValueError(f"{self.kind} batch has groundings: rewards are needed to score it")
        return np.asarray(rewards, dtype=float) @ np.asarray(self.groundings, dtype=float).T

    def feedback(self, index: int) -> Feedback | None:
        """Query ``index`` as an unanswered :class:`Feedback` (None for a values-only batch)."""
        if self.groundings is None:
            return None
        features = np.asarray(self.groundings, dtype=float)[self.choices[index]]
        return Feedback(self.kind, features, beta=self.beta)

    @classmethod
    def comparisons(
        cls,
        groundings: np.ndarray | None = None,
        candidates: np.ndarray | None = None,
        size: int = 2,
        beta: float = 1.0,
        query_set: int = 0,
        values: np.ndarray | None = None,
    ) -> QueryBatch:
        """Every comparison of ``size`` (K >= 2) trajectories among ``candidates`` (default all).

        Examples
        --------
        >>> import numpy as np
        >>> from rrc.selection import QueryBatch
        >>> batch = QueryBatch.comparisons(np.eye(3), size=2)
        >>> batch.choices.tolist()
        [[0, 1], [0, 2], [1, 2]]
        """
        table = groundings if values is None else np.asarray(values).T
        count = len(table)
        candidates = np.arange(count) if candidates is None else np.asarray(candidates)
        if isinstance(size, bool) or not isinstance(size, int | np.integer) or size < 2:
            raise ValueError(f"comparison: size must be an integer >= 2; got {size!r}")
        if size == 2:
            first, second = pair_indices(len(candidates))
            choices = np.stack([candidates[first], candidates[second]], axis=1)
            pairs = candidates
        else:
            choices = np.array(list(combinations(candidates, size)), dtype=np.intp)
            pairs = None
        choices = choices.reshape(-1, size).astype(np.intp)
        return cls("comparison", choices, groundings, values, beta, query_set, pairs)

    @classmethod
    def demonstration(
        cls, groundings: np.ndarray | None = None, beta: float = 1.0, query_set: int = 0,
        values: np.ndarray | None = None,
    ) -> QueryBatch:
        """One demonstration query: the choice set is every trajectory of the table."""
        count = len(groundings) if values is None else np.asarray(values).shape[1]
        return cls("demonstration", np.arange(count)[None], groundings, values, beta, query_set)

    @classmethod
    def from_feedback(cls, queries: Sequence[Feedback], query_set: int = 0) -> list[QueryBatch]:
        """Group unanswered feedback of the same kind, size and beta into batches (order kept
        within each batch; batches in the order of their first query)."""
        groups: dict[tuple, list[int]] = {}
        for index, query in enumerate(queries):
            if not isinstance(query, Feedback):
                raise ValueError(
                    f"candidate {index} is a {type(query).__name__}; allowed: Feedback or "
                    "QueryBatch"
                )
            key = (query.kind, query.n_choices, query.choice_features.shape[1], query.beta)
            groups.setdefault(key, []).append(index)
        batches = []
        for (kind, n_choices, _, beta), members in groups.items():
            groundings = np.concatenate([queries[i].choice_features for i in members])
            choices = np.arange(len(groundings)).reshape(len(members), n_choices)
            batches.append(cls(kind, choices, groundings=groundings, beta=beta,
                               query_set=query_set))
        return batches


@dataclass(frozen=True, eq=False)
class Selection:
    """The chosen query.

    Attributes
    ----------
    kind : str
    score : float
        The scorer's score (higher is better; hard volume removal: minus the remaining count).
    objective : float
        The score after the kind's cost (equal to ``score`` without costs).
    query_set : int
    shown : tuple of int
        The query's choices (indices into its batch's groundings).
    feedback : Feedback or None
        The query as an unanswered Feedback (None when the batch had values only).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Belief, InformationGain, QueryBatch, best_query, circle
    >>> batch = QueryBatch.comparisons(np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]), beta=3.0)
    >>> selection = best_query([batch], Belief.uniform(8), circle(8), InformationGain())
    >>> query = selection.as_query()                     # for the learning loop
    >>> query.kind, query.shown == selection.shown, query.feedback.n_choices
    ('comparison', True, 2)
    """

    kind: str
    score: float
    objective: float
    query_set: int
    shown: tuple[int, ...]
    feedback: Feedback | None

    def as_query(self) -> Query:
        """The selection as a :class:`rrc.active.Query` (``shown`` empty for a demonstration,
        whose choice set is the whole trajectory set)."""
        shown = () if self.kind == "demonstration" else self.shown
        return Query(self.kind, self.query_set, shown, self.score, self.feedback)


# --- scorers -----------------------------------------------------------------------------------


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


class HardVolumeRemoval:
    """Volume removal in the constraint interpretation (see the module docstring).

    Parameters
    ----------
    worst_case_kinds : sequence of str
        Kinds scored by the worst case over answers; the others by the expectation over the
        feasible rewards answering. Default: comparisons (Figure 4).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import FeasibleSet, circle
    >>> from rrc.selection import HardVolumeRemoval, QueryBatch, best_query
    >>> rewards = circle(8)
    >>> batch = QueryBatch.comparisons(np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]))
    >>> choice = best_query([batch], FeasibleSet.full(8), rewards, HardVolumeRemoval())
    >>> choice.kind, choice.shown, choice.score      # keeps at most 5 of the 8 rewards
    ('comparison', (0, 1), -5.0)
    """

    name = "hard_volume_removal"
    non_negative = False

    def __init__(self, worst_case_kinds: Sequence[str] = ("comparison",)):
        unknown = [kind for kind in worst_case_kinds if kind not in KINDS]
        if unknown:
            raise ValueError(f"worst_case_kinds: unknown kinds {unknown}; allowed: {KINDS}")
        self.worst_case_kinds = tuple(worst_case_kinds)

    def support(self, belief) -> tuple[np.ndarray, np.ndarray | None]:
        mask = belief.mask if isinstance(belief, FeasibleSet) else belief.probabilities > 0
        if not mask.any():
            raise ValueError("the feasible set is empty: no reward is left to remove")
        return mask, None

    def __call__(self, batch: QueryBatch, values: np.ndarray, weights) -> np.ndarray:
        worst = batch.kind in self.worst_case_kinds
        if batch.pair_candidates is not None:
            remaining = _pair_remaining(values, batch.pair_candidates, worst)
        else:
            remaining = _remaining(values, batch.choices, worst)
        return -remaining


def _remaining(values: np.ndarray, choices: np.ndarray, worst: bool) -> np.ndarray:
    """Expected (or worst-case) count of feasible rewards left, ``[query]``."""
    optimal = log_choice_probabilities(values[:, choices], np.inf) > -np.inf  # [r, q, c]
    kept = optimal.sum(axis=0)  # [q, c]
    if worst:
        return kept.max(axis=1).astype(float)
    answers = optimal.argmax(axis=2)  # [r, q]: each reward's first best choice
    return kept[np.arange(kept.shape[0]), answers].mean(axis=0)


def _pair_remaining(values: np.ndarray, candidates: np.ndarray, worst: bool) -> np.ndarray:
    """:func:`_remaining` for every pair ``i < j`` of ``candidates``, through the pairwise
    counts of :func:`rrc.active.comparison_counts` (ties: kept either way, answered first)."""
    counts = comparison_counts(values[:, candidates])
    first, second = pair_indices(len(candidates))
    keep_first, keep_second = counts[first, second], counts[second, first]
    if worst:
        return np.maximum(keep_first, keep_second).astype(float)
    n = values.shape[0]
    return (keep_first * keep_first + (n - keep_first) * keep_second) / n


class _SoftScorer:
    non_negative = True

    def __init__(self, min_weight: float = 0.0):
        if not 0.0 <= min_weight < 1.0:
            raise ValueError(f"min_weight must be in [0, 1); got {min_weight!r}")
        self.min_weight = float(min_weight)

    def support(self, belief) -> tuple[np.ndarray, np.ndarray]:
        belief = belief.as_belief() if isinstance(belief, FeasibleSet) else belief
        return _support(belief, self.min_weight)


class InformationGain(_SoftScorer):
    """Mutual information between the reward and the answer (Appendix C), in nats.

    ``min_weight`` > 0 leaves out rewards lighter than it (faster; 0 is exact).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Belief, Feedback, circle
    >>> from rrc.selection import InformationGain, best_query
    >>> rewards = circle(8)
    >>> candidates = [Feedback("comparison", np.array([[1.0, 0.0], [0.0, 1.0]]), beta=5.0),
    ...               Feedback("off", np.array([[0.0, 0.0], [0.0, 0.0]]), beta=5.0)]
    >>> best_query(candidates, Belief.uniform(8), rewards, InformationGain()).kind
    'comparison'
    """

    name = "information_gain"

    def __call__(self, batch: QueryBatch, values: np.ndarray, weights: np.ndarray) -> np.ndarray:
        if batch.pair_candidates is not None:
            return comparison_gains(values, weights, batch.beta, batch.pair_candidates)[0]
        return query_gains(values[:, batch.choices], weights, batch.beta)


class SoftVolumeRemoval(_SoftScorer):
    """Expected volume removed by a soft update, ``1 - sum_c P(c)^2`` (higher is better).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Belief, circle
    >>> from rrc.selection import QueryBatch, SoftVolumeRemoval, best_query
    >>> batch = QueryBatch.comparisons(np.array([[1.0, 0.0], [0.0, 1.0]]), beta=np.inf)
    >>> best_query([batch], Belief.uniform(8), circle(8), SoftVolumeRemoval()).score   # P = 1/2
    0.5
    """

    name = "soft_volume_removal"

    def __call__(self, batch: QueryBatch, values: np.ndarray, weights: np.ndarray) -> np.ndarray:
        probabilities = np.exp(log_choice_probabilities(values[:, batch.choices], batch.beta))
        marginal = np.tensordot(weights, probabilities, axes=1)  # [query, choice]
        return 1.0 - np.square(marginal).sum(axis=-1)


class RandomScorer:
    """A uniform random score in [0, 1) per candidate: the baseline (seeded by ``rng``).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Belief, QueryBatch, RandomScorer, best_query, circle
    >>> batch = QueryBatch.comparisons(np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]))
    >>> scorer = RandomScorer(np.random.default_rng(0))
    >>> choice = best_query([batch], Belief.uniform(8), circle(8), scorer)
    >>> 0.0 <= choice.score < 1.0
    True
    """

    name = "random"
    non_negative = True

    def __init__(self, rng: np.random.Generator):
        self.rng = rng

    def support(self, belief) -> tuple[np.ndarray, None]:
        mask = belief.mask if isinstance(belief, FeasibleSet) else belief.probabilities > 0
        return mask, None

    def __call__(self, batch: QueryBatch, values: np.ndarray, weights) -> np.ndarray:
        return self.rng.random(len(batch))


SCORERS = {
    "hard_volume_removal": HardVolumeRemoval,
    "information_gain": InformationGain,
    "soft_volume_removal": SoftVolumeRemoval,
    "random": RandomScorer,
}
"""The scorers by name (their constructors)."""


# --- selection ---------------------------------------------------------------------------------


def _batches(candidates) -> list[QueryBatch]:
    if isinstance(candidates, QueryBatch | Feedback):
        candidates = [candidates]
    batches, loose = [], []
    for candidate in candidates:
        if isinstance(candidate, QueryBatch):
            if loose:
                batches += QueryBatch.from_feedback(loose, query_set=-1)
                loose = []
            batches.append(candidate)
        else:
            loose.append(candidate)
    if loose:
        batches += QueryBatch.from_feedback(loose, query_set=-1)
    return batches


def _cost(costs: Mapping[str, float] | None, kind: str) -> float:
    if costs is None:
        return 0.0
    cost = float(costs.get(kind, 0.0))
    if not np.isfinite(cost):
        raise ValueError(f"costs[{kind!r}] must be finite; got {cost}")
    return cost


def _objective(scores: np.ndarray, cost: float, mode: str, scorer, kind: str) -> np.ndarray:
    if mode == "subtract":
        return scores - cost
    if not getattr(scorer, "non_negative", False):
        raise ValueError(
            f"cost_mode='per_cost' needs non-negative scores; {scorer.name} scores are not "
            "(use cost_mode='subtract')"
        )
    if not cost > 0:
        raise ValueError(f"cost_mode='per_cost': costs[{kind!r}] must be > 0; got {cost}")
    return scores / cost


def _first_informative(objective: np.ndarray, values: np.ndarray, choices: np.ndarray):
    """Index of the first query with the largest objective that is not degenerate, or None.

    Only the queries tied at the top are checked (degenerate ones score lowest anyway), so the
    check costs little even on large batches.
    """
    objective = objective.copy()
    while objective.size and objective.max() > -np.inf:
        tied = np.flatnonzero(objective == objective.max())
        informative = tied[~_degenerate(values, choices[tied])]
        if informative.size:
            return int(informative[0])
        objective[tied] = -np.inf
    return None


def best_query(
    candidates,
    belief: Belief | FeasibleSet,
    rewards: np.ndarray,
    scorer,
    costs: Mapping[str, float] | None = None,
    cost_mode: str = "subtract",
) -> Selection:
    """The candidate query with the best (largest) objective under ``belief``.

    Parameters
    ----------
    candidates : sequence of Feedback or QueryBatch
        Unanswered queries of any kinds, one by one or in batches.
    belief : Belief or FeasibleSet
        Over the rows of ``rewards``.
    rewards : ndarray, shape (reward, feature), or None
        The reward space; None when every batch carries its ``values``.
    scorer : a scorer (:data:`SCORERS`)
    costs : mapping kind -> float, optional
        The cost of asking each kind (0 when absent); see the module docstring.
    cost_mode : {"subtract", "per_cost"}

    Returns
    -------
    Selection

    Examples
    --------
    Choose between a comparison and a demonstration of three trajectories, at a cost:

    >>> import numpy as np
    >>> from rrc import Belief, fibonacci_sphere
    >>> from rrc.selection import InformationGain, QueryBatch, best_query
    >>> rewards, trajectories = fibonacci_sphere(200), np.eye(3)
    >>> candidates = [QueryBatch.comparisons(trajectories, beta=5.0),
    ...               QueryBatch.demonstration(trajectories, beta=5.0)]
    >>> belief = Belief.uniform(200)
    >>> best_query(candidates, belief, rewards, InformationGain()).kind
    'demonstration'
    >>> best_query(candidates, belief, rewards, InformationGain(),
    ...            costs={"demonstration": 1.0}).kind
    'comparison'
    """
    if cost_mode not in COST_MODES:
        raise ValueError(f"cost_mode must be one of {', '.join(COST_MODES)}; got {cost_mode!r}")
    if rewards is not None:
        rewards = np.asarray(rewards, dtype=float)
        if rewards.ndim != 2 or rewards.shape[0] != len(belief):
            raise ValueError(
                f"rewards must be (reward, feature) with one row per belief entry "
                f"({len(belief)}); got shape {rewards.shape}"
            )
    batches = _batches(candidates)
    if not batches:
        raise ValueError("no candidate queries given; allowed: at least one Feedback or batch")
    kept, weights = scorer.support(belief)
    best = None  # (objective, score, batch, query)
    for batch in batches:
        if len(batch) == 0:
            continue
        all_values = batch.values_over(rewards, len(belief))
        scores = np.asarray(scorer(batch, all_values[kept], weights), dtype=float)
        objective = _objective(scores, _cost(costs, batch.kind), cost_mode, scorer, batch.kind)
        top = _first_informative(objective, all_values, batch.choices)
        if top is not None and (best is None or objective[top] > best[0]):
            best = (float(objective[top]), float(scores[top]), batch, top)
    if best is None:
        raise ValueError(
            "no informative candidate: every query has a single choice or choices with the same "
            "grounding; allowed: at least one query with two different choices"
        )
    objective, score, batch, top = best
    return Selection(batch.kind, score, objective, batch.query_set,
                     tuple(int(c) for c in batch.choices[top]), batch.feedback(top))
