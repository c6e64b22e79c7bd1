"""The kernels of query selection: Eq. 1 turned into counts and gains, on ``values`` arrays.

Everything here works on ``values[reward, ..., choice]`` (the return of each choice's grounding
under each reward of the belief's support) and, for the soft kernels, the belief's weights
``weights[reward]``. Nothing here knows about feedback kinds, beliefs or candidates: the
scorers (:mod:`rrc.selection.scorers`) call these kernels on the batches they are given.

One module per family, every name exported here as well:

- :mod:`rrc.selection.kernels.counts`: hard constraints (beta = +inf), the count of rewards an
  answer keeps (:func:`remaining_counts`, :func:`comparison_counts`,
  :func:`pair_remaining_counts`, :func:`improvement_remaining_counts`);
- :mod:`rrc.selection.kernels.gains`: soft beliefs (Appendix C), the information gain
  ``I(r; c)`` of a query (:func:`information_gain` from log-probabilities, :func:`query_gains`
  fused with Eq. 1);
- :mod:`rrc.selection.kernels.pair_gains`: the gains of every pair of a candidate set at once
  (:func:`comparison_gains`) and their bounds in single precision
  (:func:`comparison_gain_bounds`);
- :mod:`rrc.selection.kernels.decisions`: the robot's plans, the expected reduction of its
  regret (:func:`expected_regret_reduction`) and the information about its optimal plans
  (:func:`optimal_plan_information`), over the plan sets of :func:`plan_table`;
- :mod:`rrc.selection.kernels.leave_one_out`: the queries asked of every item of one sample at
  once, a correction answered from the sample without the shown item
  (:func:`leave_one_out_gains`) or by an item better than it (:func:`better_than_shown_gains`),
  and a set-valued label of every item (:func:`shown_or_rest_gains`).

:func:`pair_indices`, the order of the pairs ``i < j`` that the pair kernels return, is shared.
"""

from __future__ import annotations

from rrc.selection.kernels._common import pair_indices
from rrc.selection.kernels.counts import (
    answer_remaining_counts,
    comparison_counts,
    improvement_remaining_counts,
    optimal_indicator,
    pair_remaining_counts,
    remaining_counts,
)
from rrc.selection.kernels.decisions import (
    expected_regret_reduction,
    optimal_plan_information,
    plan_table,
)
from rrc.selection.kernels.gains import information_gain, query_gains
from rrc.selection.kernels.leave_one_out import (
    better_than_shown_gains,
    leave_one_out_choices,
    leave_one_out_gains,
    shown_items,
    shown_or_rest_gains,
)
from rrc.selection.kernels.pair_gains import (
    FACTORED_ENTRIES,
    FACTORED_RANGE,
    SINGLE_RANGE,
    comparison_gain_bounds,
    comparison_gains,
)

__all__ = [
    "pair_indices",
    "optimal_indicator",
    "comparison_counts",
    "remaining_counts",
    "answer_remaining_counts",
    "pair_remaining_counts",
    "improvement_remaining_counts",
    "information_gain",
    "query_gains",
    "comparison_gains",
    "comparison_gain_bounds",
    "plan_table",
    "expected_regret_reduction",
    "optimal_plan_information",
    "leave_one_out_choices",
    "shown_items",
    "leave_one_out_gains",
    "better_than_shown_gains",
    "shown_or_rest_gains",
    "FACTORED_ENTRIES",
    "FACTORED_RANGE",
    "SINGLE_RANGE",
]
