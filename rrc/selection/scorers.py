"""How good a candidate query is: the :class:`Scorer` protocol and its implementations.

A scorer rates every query of a :class:`rrc.selection.QueryBatch` under the current belief;
**higher is always better**. :func:`rrc.selection.best_query` calls, for each call:

1. ``scorer.support(belief) -> (kept, weights)``: the rewards it scores on (a boolean mask over
   the belief's rewards) and their weights (summing to one);
2. ``scorer.start(batches)``: once, with every candidate batch, before any is scored (most
   scorers do nothing; the random scorer draws its kind order here);
3. ``scorer(batch, values, weights) -> scores[query]`` for each batch, with
   ``values[kept reward, grounding]`` of the batch's table.

A scorer may also offer ``scorer.bounds(batch, values, weights) -> (low, high)`` or None:
bounds ``low[query] <= score <= high[query]`` that cost less than the scores. Where it gives
them, ``best_query`` scores exactly only the queries whose ``high`` reaches the largest
``low`` (the others cannot be the best), and the choice is the one full scoring makes, up to
the last bits of near-ties. :class:`ScorerBase` offers none; :class:`InformationGain` bounds
large comparison batches in single precision
(:func:`rrc.selection.comparison_gain_bounds`).

The scorers:

- :class:`HardVolumeRemoval`, the constraint interpretation (Figure 4), on a feasible set: the
  feasible rewards, each answering as a perfectly rational human would, leave
  ``remaining(c) = |{r feasible : c among r's best}|`` after answer c. The score is *minus* the
  expected remaining count (or minus the worst case over the answers for the kinds in
  ``worst_case_kinds``, by default the comparisons, as in the paper's Figure 4).
- :class:`InformationGain`, the mutual information ``I(r; c)`` between the reward under the
  belief and the Boltzmann answer (Appendix C), in nats.
- :class:`SoftVolumeRemoval`, the expected volume removed by a soft update,
  ``1 - sum_c P(c)^2`` with ``P(c) = sum_r b(r) p(c | r)``: 0 for a query whose answer is
  certain, at most ``1 - 1/|C|``. (Some implementations maximize ``sum_c P(c)^2``, the expected
  volume *kept*, and so choose the most predictable query: the sign matters.)
- :class:`RandomScorer`, the baseline: a kind drawn uniformly among the candidates' kinds, then
  a query uniformly within it (or, ``per="query"``, a query uniformly among all).
- :class:`ExpectedRegretReduction` and :class:`OptimalPlanInformation`, decision-aware (below).

Decision-aware scorers
----------------------
Information gain values an answer by what it says about the reward as a whole. A robot that
learns a reward in order to act values it by what it changes in its actions: two rewards that
plan the same trajectories need not be told apart, and telling apart two that plan trajectories
of almost the same value is worth little. These scorers take the *plans* the robot will choose
among, in one or more *plan sets* (a plan set is one decision, e.g. one (world, start, goal) the
robot will be deployed in, its plans the candidate trajectories there), and score a query by
its answer's effect on those decisions:

- :class:`ExpectedRegretReduction` (the main one): the expected reduction in the regret of the
  robot's plan, the *expected value of sample information* of decision theory (Raiffa &
  Schlaifer, *Applied Statistical Decision Theory*, 1961; Howard, "Information value theory",
  IEEE Trans. Systems Science and Cybernetics, 1966), one step ahead (the knowledge gradient of
  Frazier, Powell & Dayanik, SIAM J. Control Optim., 2008). In preference elicitation the same
  myopic value of information selects queries (Chajewska, Koller & Parr, AAAI 2000; Viappiani &
  Boutilier, NeurIPS 2010).
- :class:`OptimalPlanInformation`: the mutual information between the answer and the robot's
  optimal plans (the tuple of every set's optimal plan) instead of the reward, as entropy search
  does for the location of an optimum (Hennig & Schuler, JMLR 2012). Wilde, Kulic & Smith
  ("Active preference learning using maximum regret", IROS 2020) and Lindner et al.
  ("Information directed reward learning for reinforcement learning", NeurIPS 2021) also select
  preference queries by the optimal solutions, or by the return differences of plausibly optimal
  policies, rather than by the reward's parameters.

The regret reduction is the main scorer because it is in the units the robot is judged in: it
weighs a confusion between two plans by what choosing the wrong one costs, where the information
about the optimal plans counts a near-tie as much as a blunder. Its weakness is that of every
myopic value of information: when no single answer can change a plan, every query scores 0 (the
tie goes to the earlier candidate), however much several answers together would change it.

The maths, with ``b`` the belief over the rewards of its support, ``p(a | r)`` the answer model
of a query (any model, through :meth:`rrc.selection.QueryBatch.log_probabilities`), ``X_s`` the
plans of set s and ``r(x)`` a plan's value:

- after answer a, the posterior ``b_a(r) = b(r) p(a | r) / P(a)``, ``P(a) = sum_r b(r) p(a | r)``;
- the robot plans ``x_a = argmax_{x in X_s} E_{b_a}[r(x)]`` and expects the regret
  ``R_s(b_a) = E_{b_a}[max_{x in X_s} r(x) - r(x_a)]``;
- the score is ``mean_s (R_s(b) - sum_a P(a) R_s(b_a))``, which simplifies to
  ``mean_s (sum_a max_x sum_r b(r) p(a | r) r(x) - max_x sum_r b(r) r(x))``
  (:func:`rrc.selection.expected_regret_reduction`).

The score is >= 0: since ``sum_a b(r) p(a | r) = b(r)``, the second term is the maximum of a sum
over answers, the first the sum of the maxima, and the maximum of a sum is at most the sum of
the maxima (the robot may still play the prior's plan after every answer). It is 0 exactly when
one plan is the best after every answer of positive probability in every set (the plan cannot
change), and at most ``mean_s R_s(b)``, reached when the answer names the reward.

Examples
--------
Two rewards, each with its own best plan: before any answer the robot's plan is wrong half the
time (an expected regret of 0.5); a comparison whose answer tells the rewards apart removes it:

>>> import numpy as np
>>> from rrc import GridBelief
>>> from rrc.selection import ExpectedRegretReduction, QueryBatch, best_query
>>> rewards = np.array([[1.0, 0.0], [0.0, 1.0]])
>>> plans = np.array([[1.0, 0.0], [0.0, 1.0]])      # one plan set of two plans
>>> batch = QueryBatch.comparisons(np.array([[1.0, 0.0], [0.0, 1.0]]), beta=np.inf)
>>> round(best_query([batch], GridBelief.uniform(rewards), ExpectedRegretReduction(plans)).score, 6)
0.5

To add a scorer, implement the protocol (subclassing :class:`ScorerBase` gives the default
``support`` and ``start``); see docs/howto/add-a-scorer.md.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from rrc._checks import check_integer
from rrc.answers import CHOICE, MAX_ANSWERS, Ranking
from rrc.feedback import KINDS
from rrc.kinds import kind_spec
from rrc.selection.kernels import (
    answer_remaining_counts,
    comparison_gain_bounds,
    comparison_gains,
    expected_regret_reduction,
    improvement_remaining_counts,
    information_gain,
    optimal_indicator,
    optimal_plan_information,
    pair_remaining_counts,
    plan_table,
    query_gains,
    remaining_counts,
)
from rrc.selection.query_batch import QueryBatch

__all__ = [
    "Scorer",
    "ScorerBase",
    "HardVolumeRemoval",
    "InformationGain",
    "SoftVolumeRemoval",
    "RandomScorer",
    "ExpectedRegretReduction",
    "OptimalPlanInformation",
]


@runtime_checkable
class Scorer(Protocol):
    """What :func:`rrc.selection.best_query` needs of a scorer (see the module docstring).

    Attributes
    ----------
    name : str
        A short name (reported in errors).
    non_negative : bool
        Whether every score is >= 0 (``cost_mode="per_cost"`` needs it).
    """

    name: str
    non_negative: bool

    def support(self, belief) -> tuple[np.ndarray, np.ndarray]:
        """``(kept[reward], weights[kept reward])`` of ``belief``."""

    def start(self, batches: Sequence[QueryBatch]) -> None:
        """Called once per selection with every candidate batch, before any is scored."""

    def __call__(self, batch: QueryBatch, values: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """``scores[query]`` of ``batch`` from ``values[kept reward, grounding]``."""


class ScorerBase:
    """Defaults for a scorer: the belief's whole support, exact (``min_weight = 0``), and no
    preparation before scoring."""

    name = "scorer"
    non_negative = False
    min_weight = 0.0

    def support(self, belief) -> tuple[np.ndarray, np.ndarray]:
        return belief.support(self.min_weight)

    def start(self, batches: Sequence[QueryBatch]) -> None:
        return None

    def bounds(self, batch: QueryBatch, values: np.ndarray,
               weights: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """``(low[query], high[query])`` around the scores, cheaper than them, or None (then
        every query is scored)."""
        return None

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


def first_best_improvements(batch: QueryBatch, values: np.ndarray) -> np.ndarray:
    """A perfectly rational human's improvement of every trajectory of a table: its first best
    trajectory, ``improved[reward, trajectory]`` (the same for every robot trajectory)."""
    best = optimal_indicator(values).argmax(axis=1)
    return np.broadcast_to(best[:, None], values.shape)


class HardVolumeRemoval(ScorerBase):
    """Volume removal in the constraint interpretation (see the module docstring).

    Parameters
    ----------
    worst_case_kinds : sequence of str
        Kinds scored by minus the worst case over answers; the others by minus the expectation
        over the feasible rewards answering. Default: comparisons (Figure 4).
    improvement : callable, optional
        The human's improvements, ``improvement(batch, values[reward, trajectory]) ->
        improved[reward, trajectory]``: the trajectory each reward returns as the improvement of
        each robot trajectory of an improvement batch (``batch.groundings``' rows). Default: a
        perfectly rational human returns its first best trajectory
        (:func:`first_best_improvements`); Figure 2's human makes the smallest edit instead.

    Raises
    ------
    ValueError
        From ``support``, when the belief is not a feasible set (``belief.hard`` is False): on
        a soft belief every reward keeps some weight, the counts never fall and the same query
        would be asked forever. Use :class:`InformationGain` or :class:`SoftVolumeRemoval`.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import FeasibleSet, circle
    >>> from rrc.selection import HardVolumeRemoval, QueryBatch, best_query
    >>> rewards = circle(8)
    >>> batch = QueryBatch.comparisons(np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]))
    >>> query, score = best_query([batch], FeasibleSet.full(rewards), HardVolumeRemoval())
    >>> query.kind, query.shown, score        # keeps at most 5 of the 8 rewards
    ('comparison', (0, 1), -5.0)
    """

    name = "hard_volume_removal"

    def __init__(self, worst_case_kinds: Sequence[str] = ("comparison",),
                 improvement: Callable[[QueryBatch, np.ndarray], np.ndarray] | None = None):
        if isinstance(worst_case_kinds, str):
            raise TypeError(f"worst_case_kinds: got the string {worst_case_kinds!r}; allowed: a "
                            f"list of kinds, e.g. [{worst_case_kinds!r}]")
        unknown = [kind for kind in worst_case_kinds if kind not in KINDS]
        if unknown:
            raise ValueError(f"worst_case_kinds: unknown kinds {unknown}; allowed: "
                             f"{', '.join(KINDS)}")
        self.worst_case_kinds = tuple(worst_case_kinds)
        if improvement is not None and not callable(improvement):
            raise TypeError(f"improvement: got {type(improvement).__name__}; allowed: a callable "
                            "(batch, values) -> improved[reward, trajectory]")
        self.improvement = first_best_improvements if improvement is None else improvement

    def support(self, belief) -> tuple[np.ndarray, np.ndarray]:
        if not getattr(belief, "hard", False):
            raise ValueError(
                f"belief: HardVolumeRemoval scores a feasible set (hard constraints); got a "
                f"{type(belief).__name__}, whose rewards all keep some weight, so the counts "
                "never fall; allowed: a FeasibleSet, or InformationGain / SoftVolumeRemoval for "
                "a soft belief"
            )
        return belief.support(0.0)

    def __call__(self, batch: QueryBatch, values: np.ndarray, weights) -> np.ndarray:
        worst = batch.kind in self.worst_case_kinds
        if batch.model != CHOICE:  # another answer model: its constraint limit, answer by answer
            consistent = batch.log_probabilities(values, np.inf) > -np.inf
            remaining = answer_remaining_counts(consistent, worst)
        elif kind_spec(batch.kind).answered_as_pair:
            improved = np.asarray(self.improvement(batch, values))[:, batch.robots]
            remaining = improvement_remaining_counts(values, batch.robots, improved)
        elif batch.pair_candidates is not None:
            remaining = pair_remaining_counts(values, batch.pair_candidates, worst)
        else:
            remaining = remaining_counts(values, batch.choices, worst)
        return -remaining

    def __repr__(self) -> str:
        return f"HardVolumeRemoval(worst_case_kinds={list(self.worst_case_kinds)})"


class _SoftScorer(ScorerBase):
    non_negative = True

    def __init__(self, min_weight: float = 0.0):
        if isinstance(min_weight, bool) or not isinstance(min_weight, int | float | np.floating):
            raise TypeError(f"min_weight: got {min_weight!r}; allowed: a number in [0, 1)")
        if not 0.0 <= min_weight < 1.0:
            raise ValueError(f"min_weight: got {min_weight!r}; allowed: a number in [0, 1)")
        self.min_weight = float(min_weight)

    def _check(self, batch: QueryBatch) -> None:
        if kind_spec(batch.kind).answered_as_pair and batch.model == CHOICE:
            raise ValueError(
                f"{self.name}: improvement queries are not scored softly (their answer's "
                "choice set {xi_improved, xi_R} exists only once answered); allowed: "
                "HardVolumeRemoval, or improvements given as answered Feedback"
            )

    def __repr__(self) -> str:
        return f"{type(self).__name__}(min_weight={self.min_weight})"


class InformationGain(_SoftScorer):
    """Mutual information between the reward and the answer (Appendix C), in nats.

    ``min_weight`` > 0 leaves out rewards lighter than it (faster; the gain changes by at most
    about their total weight times the log of the choice count); 0 is exact. On a feasible set
    the weights are uniform over the feasible rewards.

    A ranking query whose orderings are too many to list (more than
    :data:`rrc.answers.MAX_ANSWERS`) is scored by ``samples`` sampled (reward, ordering) pairs
    drawn from ``rng`` (:meth:`rrc.answers.Ranking.sampled_information`, unbiased, standard
    error about ``1 / sqrt(samples)`` of the answer's entropy); every other query exactly.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import GridBelief, Feedback, circle
    >>> from rrc.selection import InformationGain, best_query
    >>> candidates = [Feedback("comparison", np.array([[1.0, 0.0], [0.0, 1.0]]), beta=5.0),
    ...               Feedback("off", np.array([[0.0, 0.0], [0.0, 0.0]]), beta=5.0)]
    >>> query, gain = best_query(candidates, GridBelief.uniform(circle(8)), InformationGain())
    >>> query.kind, bool(0 < gain <= np.log(2))                 # at most one bit
    ('comparison', True)
    """

    name = "information_gain"

    def __init__(self, min_weight: float = 0.0, rng: np.random.Generator | None = None,
                 samples: int = 1000):
        super().__init__(min_weight)
        if rng is not None and not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng: got {type(rng).__name__}; allowed: a numpy.random.Generator, "
                            "or None")
        check_integer(samples, "samples", 1)
        self.rng, self.samples = rng, int(samples)

    def __call__(self, batch: QueryBatch, values: np.ndarray, weights: np.ndarray) -> np.ndarray:
        self._check(batch)
        n_choices = batch.choices.shape[1]
        if isinstance(batch.model, Ranking) and not batch.model.enumerable(n_choices):
            if self.rng is None:
                raise ValueError(f"rng: got None for a {batch.kind} query of "
                                 f"{batch.model.n_answers(n_choices)} orderings; allowed: a "
                                 "numpy.random.Generator, InformationGain(rng=...), to sample "
                                 f"orderings past {MAX_ANSWERS}")
            return batch.model.sampled_information(values[:, batch.choices], weights,
                                                   batch.beta, self.rng, self.samples)
        if batch.model != CHOICE:  # the fused kernels are Eq. 1's; others by their answers
            return information_gain(batch.log_probabilities(values), weights)
        if batch.pair_candidates is not None:
            return comparison_gains(values, weights, batch.beta, batch.pair_candidates)[0]
        return query_gains(values[:, batch.choices], weights, batch.beta)

    def bounds(self, batch: QueryBatch, values: np.ndarray,
               weights: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Single-precision bounds on the gains of a large batch of every pair of candidates
        (:func:`rrc.selection.comparison_gain_bounds`); None for every other batch."""
        if batch.model != CHOICE or batch.pair_candidates is None:
            return None
        return comparison_gain_bounds(values, weights, batch.beta, batch.pair_candidates)


class SoftVolumeRemoval(_SoftScorer):
    """Expected volume removed by a soft update, ``1 - sum_c P(c)^2`` (higher is better).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import GridBelief, circle
    >>> from rrc.selection import QueryBatch, SoftVolumeRemoval, best_query
    >>> batch = QueryBatch.comparisons(np.array([[1.0, 0.0], [0.0, 1.0]]), beta=np.inf)
    >>> score = best_query([batch], GridBelief.uniform(circle(8)), SoftVolumeRemoval()).score
    >>> round(score, 6)                                  # P = 1/2
    0.5
    """

    name = "soft_volume_removal"

    def __call__(self, batch: QueryBatch, values: np.ndarray, weights: np.ndarray) -> np.ndarray:
        self._check(batch)
        probabilities = np.exp(batch.log_probabilities(values))  # [reward, query, answer]
        marginal = np.tensordot(weights, probabilities, axes=1)  # [query, answer]
        return 1.0 - np.square(marginal).sum(axis=-1)


RANDOM_MODES = ("kind", "query")


class RandomScorer(ScorerBase):
    """The baseline: a random query, seeded by ``rng``.

    ``per="kind"`` (the default) draws a kind uniformly among the kinds of the candidates, then
    a query uniformly among that kind's: the score is the kind's random rank (0 .. kinds - 1)
    plus a uniform draw in [0, 1), so the largest is a uniform query of a uniform kind (a
    candidate that can teach nothing is passed over for the next). ``per="query"`` scores every
    query with a uniform draw in [0, 1): then a kind with many candidates (every pair of a
    large set) is asked almost always, a biased baseline among kinds.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import GridBelief, Feedback, QueryBatch, RandomScorer, best_query, circle
    >>> pairs = QueryBatch.comparisons(np.random.default_rng(0).normal(size=(50, 2)))  # 1225
    >>> off = Feedback("off", np.array([[0.0, 0.0], [1.0, 0.0]]))
    >>> scorer = RandomScorer(np.random.default_rng(0))
    >>> kinds = [best_query([pairs, off], GridBelief.uniform(circle(8)), scorer).query.kind
    ...          for _ in range(200)]
    >>> 0.35 < kinds.count("off") / 200 < 0.65                  # about half, not 1 in 1226
    True
    """

    name = "random"
    non_negative = True

    def __init__(self, rng: np.random.Generator, per: str = "kind"):
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng: got {type(rng).__name__}; allowed: a numpy.random.Generator "
                            "(numpy.random.default_rng(seed))")
        if per not in RANDOM_MODES:
            raise ValueError(f"per: got {per!r}; allowed: {', '.join(RANDOM_MODES)}")
        self.rng = rng
        self.per = per
        self._ranks: Mapping[str, int] = {}

    def support(self, belief) -> tuple[np.ndarray, np.ndarray]:
        return belief.support(0.0)

    def start(self, batches: Sequence[QueryBatch]) -> None:
        if self.per == "kind":
            kinds = list(dict.fromkeys(batch.kind for batch in batches if len(batch)))
            self._ranks = dict(zip(kinds, self.rng.permutation(len(kinds)).tolist(),
                                   strict=True))

    def __call__(self, batch: QueryBatch, values: np.ndarray, weights) -> np.ndarray:
        draws = self.rng.random(len(batch))
        if self.per == "kind":
            draws += self._ranks[batch.kind]
        return draws

    def __repr__(self) -> str:
        return f"RandomScorer(per={self.per!r})"


class _PlanScorer(_SoftScorer):
    """A soft scorer of the plans' values: ``support(belief)`` computes the values of the plans
    under the rewards it keeps, which the next calls score with (``best_query`` calls
    ``support`` once, then the scorer once per batch)."""

    def __init__(self, plans, min_weight: float = 0.0):
        super().__init__(min_weight)
        self.plans = plan_table(plans)
        self._plan_values: np.ndarray | None = None

    def support(self, belief) -> tuple[np.ndarray, np.ndarray]:
        kept, weights = super().support(belief)
        rewards = np.asarray(belief.rewards, dtype=float)[kept]
        n_sets, n_plans, n_features = self.plans.shape
        if rewards.shape[1] != n_features:
            raise ValueError(f"plans: {n_features} features; allowed: {rewards.shape[1]}, the "
                             "belief's rewards'")
        flat = rewards @ self.plans.reshape(-1, n_features).T
        self._plan_values = flat.reshape(len(rewards), n_sets, n_plans)
        return kept, weights

    def _values_for(self, values: np.ndarray) -> np.ndarray:
        if self._plan_values is None or len(self._plan_values) != len(values):
            raise ValueError(f"{self.name}: values: got values before support(belief); allowed: "
                             "support(belief) first, with the belief whose kept rewards the "
                             "values are of (best_query calls it)")
        return self._plan_values

    def __repr__(self) -> str:
        n_sets, n_plans, _ = self.plans.shape
        return (f"{type(self).__name__}(plans of {n_sets} sets x {n_plans}, "
                f"min_weight={self.min_weight})")


class ExpectedRegretReduction(_PlanScorer):
    """The expected reduction in the regret of the robot's plan (the module docstring's
    "Decision-aware scorers").

    Parameters
    ----------
    plans : array_like (plan, feature) or (set, plan, feature), or a sequence of (plan, feature)
        The plan sets the robot chooses in (:func:`plan_table`); the score averages over sets.
    min_weight : float
        Rewards lighter than it leave the sums (0 is exact).

    Notes
    -----
    Scores are in the units of the rewards' values (not nats): a cost per kind given to
    :func:`rrc.selection.best_query` with this scorer is a regret. Per batch, the cost is that
    of :func:`expected_regret_reduction` plus the batch's answer model.

    Examples
    --------
    A demonstration among three trajectories, or a comparison: for a robot whose two plans
    differ in the first feature only, a comparison with the first trajectory is worth more:

    >>> import numpy as np
    >>> from rrc import GridBelief, fibonacci_sphere
    >>> from rrc.selection import ExpectedRegretReduction, InformationGain, QueryBatch, best_query
    >>> rewards = fibonacci_sphere(200)
    >>> candidates = [QueryBatch.comparisons(np.eye(3), beta=5.0),
    ...               QueryBatch.demonstration(np.eye(3), beta=5.0)]
    >>> plans = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    >>> belief = GridBelief.uniform(rewards)
    >>> best_query(candidates, belief, InformationGain()).query.kind
    'demonstration'
    >>> query, score = best_query(candidates, belief, ExpectedRegretReduction(plans))
    >>> query.kind, 0 in query.shown, bool(score > 0)
    ('comparison', True, True)
    """

    name = "expected_regret_reduction"

    def __call__(self, batch: QueryBatch, values: np.ndarray, weights: np.ndarray) -> np.ndarray:
        self._check(batch)
        return expected_regret_reduction(batch.log_probabilities(values), weights,
                                         self._values_for(values))


class OptimalPlanInformation(_PlanScorer):
    """The information gain about the robot's optimal plans, in nats
    (:func:`optimal_plan_information`; parameters as :class:`ExpectedRegretReduction`'s).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import GridBelief, fibonacci_sphere
    >>> from rrc.selection import OptimalPlanInformation, QueryBatch, best_query
    >>> plans = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    >>> candidates = [QueryBatch.comparisons(np.eye(3), beta=5.0)]
    >>> query, gain = best_query(candidates, GridBelief.uniform(fibonacci_sphere(200)),
    ...                          OptimalPlanInformation(plans))
    >>> query.shown, bool(0 < gain <= np.log(2))
    ((0, 1), True)
    """

    name = "optimal_plan_information"

    def __call__(self, batch: QueryBatch, values: np.ndarray, weights: np.ndarray) -> np.ndarray:
        self._check(batch)
        return optimal_plan_information(batch.log_probabilities(values), weights,
                                        self._values_for(values))
