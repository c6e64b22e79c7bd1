"""Hard query selection against straightforward loops, on Figure 4's trajectory sets.

``python -m benchmarks selection``. Inputs: the ten query sets of one 25x25 training world
(1000 rewards of the sphere, Xi with one noisy rollout per reward, reduced to the rows the
hard selection needs, as the Figure 4 pipeline does), all rewards feasible: the first
iteration, the most expensive one.

* Comparisons: Figure 4's :func:`pipelines.fig4.methods.select_hard` with ``"comparisons"``
  (:func:`rrc.selection.best_query` with :class:`rrc.selection.HardVolumeRemoval`: counts of
  every candidate pair from one broadcast comparison) against a loop over the pairs of the
  same candidates, each counting the rewards that prefer either trajectory.
* Demonstrations: ``select_hard`` with ``"demonstrations"`` (column sums of the optimal-set
  indicator) against a loop over feasible rewards, each constraining with its own
  demonstration and counting what is left.

Both compare the remaining count (V_comp, V_demo: minus the scorer's score).
"""

from __future__ import annotations

import itertools

import numpy as np

from benchmarks._timing import compare
from pipelines.fig4.methods import hard_query_features, select_hard
from rrc.belief import FeasibleSet
from rrc.choice import TIE_TOLERANCE
from rrc.envs.gridworld import make_gridworlds
from rrc.envs.gridworld.planning import trajectory_library
from rrc.reward_space import fibonacci_sphere
from rrc.selection import comparison_candidates, optimal_indicator

N_REWARDS = 1_000
MAX_CANDIDATES = 48


def query_sets(n_rewards: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """The rewards and the hard query sets ``features[trajectory, feature]`` of the world."""
    (world, *_), _ = make_gridworlds(
        n_train=1, n_test=1, height=25, width=25, n_pairs=10, min_pair_distance=10, seed=0
    )
    rewards = fibonacci_sphere(n_rewards)
    rng = np.random.default_rng(0)
    features_sets = []
    for pair in range(len(world.start_goal_pairs)):
        xi = trajectory_library(world, pair, rewards, detour=8, noise_scale=0.5, n_noisy=1,
                                rng=rng).ordered_by_features()
        features_sets.append(hard_query_features(xi.features, rewards, MAX_CANDIDATES))
    return rewards, features_sets


def prefers(values: np.ndarray, first: int, second: int) -> int:
    a, b = values[:, first], values[:, second]
    return int((a >= b - TIE_TOLERANCE * np.maximum(np.abs(a), np.abs(b))).sum())


def reference_comparison(values_sets: list[np.ndarray]) -> float:
    best = np.inf
    for values in values_sets:
        candidates = comparison_candidates(values, MAX_CANDIDATES)
        for i, j in itertools.combinations(candidates, 2):
            best = min(best, max(prefers(values, i, j), prefers(values, j, i)))
    return float(best)


def reference_demonstration(values_sets: list[np.ndarray]) -> float:
    best = np.inf
    for values in values_sets:
        optimal = optimal_indicator(values)
        remaining = [optimal[:, int(np.argmax(optimal[r]))].sum() for r in range(len(values))]
        best = min(best, float(np.mean(remaining)))
    return best


def remaining(method: str, features_sets: list[np.ndarray], feasible: FeasibleSet) -> float:
    """The remaining count of Figure 4's hard query for ``method`` (minus its score)."""
    return -select_hard(method, features_sets, feasible, MAX_CANDIDATES).score


def main(n_rewards: int = N_REWARDS) -> dict:
    rewards, features_sets = query_sets(n_rewards)
    feasible = FeasibleSet.full(rewards)
    sizes = f"{len(features_sets)} query sets, {n_rewards} feasible rewards"
    comparison = compare(
        f"comparison selection, {sizes}, {MAX_CANDIDATES} candidates per set",
        lambda: remaining("comparisons", features_sets, feasible),
        lambda: reference_comparison([rewards @ features.T for features in features_sets]),
    )
    demonstration = compare(
        f"demonstration selection, {sizes}",
        lambda: remaining("demonstrations", features_sets, feasible),
        lambda: reference_demonstration([rewards @ features.T for features in features_sets]),
    )
    return {"comparison": comparison, "demonstration": demonstration}


if __name__ == "__main__":
    main()
