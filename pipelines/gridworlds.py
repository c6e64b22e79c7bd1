"""What the RGB-gridworld figures (Figure 4 and fig4_kinds) share: Figure 4's methods as lists
of feedback kinds, and the held-out regret of every reward."""

from __future__ import annotations

import numpy as np

from rrc import metrics

METHODS = ("demonstrations", "comparisons", "both")
"""Figure 4's methods."""

METHOD_KINDS = {
    "demonstrations": ("demonstration",),
    "comparisons": ("comparison",),
    "both": ("comparison", "demonstration"),  # comparisons first: a tie goes to them
}
"""Figure 4's methods as the kinds :func:`rrc.selection.candidate_queries` builds."""


def held_out_regret(test_optimal: np.ndarray, rewards: np.ndarray, true_reward: int) -> np.ndarray:
    """``regret[reward, held-out set]`` of planning with each reward, under r*.

    ``test_optimal[set, reward, feature]``: the features of each reward's optimal trajectory in
    each held-out (world, start, goal); r* is ``rewards[true_reward]``.
    """
    best = test_optimal[:, true_reward][:, None, :]
    return metrics.regret(rewards[true_reward], test_optimal, best).T
