"""Choosing the next query among candidates of any feedback kind (Appendix C).

A query is an unanswered :class:`rrc.feedback.Feedback`. The package is layered, each module
importing only the ones above it in this list:

1. :mod:`rrc.selection.kernels`: Eq. 1 turned into remaining counts (hard constraints) and
   information gains (soft beliefs), on ``values[reward, ..., choice]`` arrays;
2. :mod:`rrc.selection.query_batch`: :class:`QueryBatch`, many queries of one kind over one
   table of groundings (a compact container of unanswered Feedback);
3. :mod:`rrc.selection.scorers`: the :class:`Scorer` protocol and :class:`HardVolumeRemoval`,
   :class:`InformationGain`, :class:`SoftVolumeRemoval`, :class:`RandomScorer`, and the
   decision-aware :class:`ExpectedRegretReduction` (the expected reduction in the regret of the
   robot's plan) and :class:`OptimalPlanInformation` (the information gain about its optimal
   plans), over the plan sets the robot chooses in (higher is better for every one);
4. :mod:`rrc.selection.candidates`: where candidates come from, :func:`candidate_queries` over
   trajectory sets and environments that ground more kinds;
5. :mod:`rrc.selection.generators`: candidate generators, called at every step,
   ``generator(belief, rng) -> candidates``: :class:`FixedCandidates` (today's sets),
   :class:`SampledCandidates` (fresh samples), :class:`OptimizedCandidates` (the cross-entropy
   method over a continuous parameter space);
6. :mod:`rrc.selection.best`: :func:`best_query`, the best candidate and its score, with an
   optional cost per kind;
7. :mod:`rrc.selection.best_batch`: :func:`best_queries`, k queries at once (greedy
   conditional information gain, or a determinantal point process).

Examples
--------
>>> import numpy as np
>>> import rrc
>>> rewards = rrc.fibonacci_sphere(300)
>>> trajectories = np.random.default_rng(0).uniform(size=(10, 3))
>>> candidates = [rrc.QueryBatch.comparisons(trajectories, beta=5.0),
...               rrc.QueryBatch.demonstration(trajectories, beta=5.0)]
>>> query, gain = rrc.best_query(candidates, rrc.GridBelief.uniform(rewards), rrc.InformationGain())
>>> query.kind, query.answer is None, gain > 0
('demonstration', True, True)
"""

from rrc.selection.best import COST_MODES, ScoredQuery, best_query
from rrc.selection.best_batch import (
    SELECTION_METHODS,
    batch_information_gain,
    best_queries,
    query_similarity,
)
from rrc.selection.candidates import (
    TRAJECTORY_KINDS,
    QuerySet,
    candidate_pool,
    candidate_queries,
    comparison_candidates,
)
from rrc.selection.generators import (
    CandidateGenerator,
    FixedCandidates,
    OptimizedCandidates,
    SampledCandidates,
)
from rrc.selection.kernels import (
    comparison_counts,
    comparison_gain_bounds,
    comparison_gains,
    expected_regret_reduction,
    improvement_remaining_counts,
    information_gain,
    optimal_indicator,
    optimal_plan_information,
    pair_indices,
    pair_remaining_counts,
    plan_table,
    query_gains,
    remaining_counts,
)
from rrc.selection.query_batch import QueryBatch
from rrc.selection.scorers import (
    ExpectedRegretReduction,
    HardVolumeRemoval,
    InformationGain,
    OptimalPlanInformation,
    RandomScorer,
    Scorer,
    ScorerBase,
    SoftVolumeRemoval,
    first_best_improvements,
)

__all__ = [
    "COST_MODES",
    "SELECTION_METHODS",
    "TRAJECTORY_KINDS",
    "CandidateGenerator",
    "ExpectedRegretReduction",
    "FixedCandidates",
    "HardVolumeRemoval",
    "InformationGain",
    "OptimalPlanInformation",
    "OptimizedCandidates",
    "QueryBatch",
    "QuerySet",
    "RandomScorer",
    "SampledCandidates",
    "ScoredQuery",
    "Scorer",
    "ScorerBase",
    "SoftVolumeRemoval",
    "batch_information_gain",
    "best_queries",
    "best_query",
    "candidate_pool",
    "candidate_queries",
    "comparison_candidates",
    "comparison_counts",
    "comparison_gains",
    "comparison_gain_bounds",
    "expected_regret_reduction",
    "first_best_improvements",
    "improvement_remaining_counts",
    "information_gain",
    "optimal_indicator",
    "optimal_plan_information",
    "pair_indices",
    "pair_remaining_counts",
    "plan_table",
    "query_gains",
    "query_similarity",
    "remaining_counts",
]
