"""Hard query selection against straightforward loops, on Figure 4's trajectory sets.

``python -m benchmarks selection``. Inputs: the ten query sets of one 25x25 training world
(1000 rewards of the sphere, Xi with one noisy rollout per reward, reduced to the rows the
hard selection needs, as the Figure 4 pipeline does), all rewards feasible: the first
iteration, the most expensive one.

* Comparisons: :func:`rrc.active.select_comparison` (counts of every candidate pair from one
  broadcast comparison) against a loop over the pairs of the same candidates, each counting
  the rewards that prefer either trajectory.
* Demonstrations: :func:`rrc.active.select_demonstration` (column sums of the optimal-set
  indicator) against a loop over feasible rewards, each constraining with its own
  demonstration and counting what is left.
"""

from __future__ import annotations

import itertools

import numpy as np

from benchmarks._timing import compare
from pipelines.fig4 import hard_query_features
from rrc import active
from rrc.choice import TIE_TOLERANCE
from rrc.envs.gridworld import make_gridworlds
from rrc.envs.planning import trajectory_set
from rrc.reward_space import fibonacci_sphere

N_REWARDS = 1_000
MAX_CANDIDATES = 48


def query_sets(n_rewards: int) -> tuple[np.ndarray, list[np.ndarray]]:
    (world, *_), _ = make_gridworlds(
        n_train=1, n_test=1, height=25, width=25, n_pairs=10, min_pair_distance=10, seed=0
    )
    rewards = fibonacci_sphere(n_rewards)
    rng = np.random.default_rng(0)
    values_sets = []
    for pair in range(len(world.start_goal_pairs)):
        xi = trajectory_set(world, rewards, pair, detour=8, noise_scale=0.5, n_noisy=1, rng=rng)
        features = hard_query_features(xi.features, rewards, MAX_CANDIDATES)
        values_sets.append(rewards @ features.T)
    return rewards, values_sets


def prefers(values: np.ndarray, first: int, second: int) -> int:
    a, b = values[:, first], values[:, second]
    return int((a >= b - TIE_TOLERANCE * np.maximum(np.abs(a), np.abs(b))).sum())


def reference_comparison(values_sets: list[np.ndarray]) -> float:
    best = np.inf
    for values in values_sets:
        candidates = active.comparison_candidates(values, MAX_CANDIDATES)
        for i, j in itertools.combinations(candidates, 2):
            best = min(best, max(prefers(values, i, j), prefers(values, j, i)))
    return float(best)


def reference_demonstration(values_sets: list[np.ndarray]) -> float:
    best = np.inf
    for values in values_sets:
        optimal = active.optimal_indicator(values)
        remaining = [optimal[:, int(np.argmax(optimal[r]))].sum() for r in range(len(values))]
        best = min(best, float(np.mean(remaining)))
    return best


def main(n_rewards: int = N_REWARDS) -> dict:
    _, values_sets = query_sets(n_rewards)
    mask = np.ones(n_rewards, dtype=bool)
    sizes = f"{len(values_sets)} query sets, {n_rewards} feasible rewards"
    comparison = compare(
        f"comparison selection, {sizes}, {MAX_CANDIDATES} candidates per set",
        lambda: active.select_comparison(values_sets, mask, MAX_CANDIDATES).score,
        lambda: reference_comparison(values_sets),
    )
    demonstration = compare(
        f"demonstration selection, {sizes}",
        lambda: active.select_demonstration(values_sets, mask).score,
        lambda: reference_demonstration(values_sets),
    )
    return {"comparison": comparison, "demonstration": demonstration}


if __name__ == "__main__":
    main()
