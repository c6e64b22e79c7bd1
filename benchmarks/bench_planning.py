"""Planning batched over the reward space against a loop over rewards, on a Figure 3 world.

``python -m benchmarks planning``. The fast kernel is
:func:`rrc.envs.gridworld.planning.plan`: value iteration for a chunk of rewards at once on
padded arrays (the four neighbours as shifted slices), on the region the trajectories can
reach, and rollouts of all rewards in lock-step. The reference plans one reward at a time the
way one writes it for a single reward: finite-horizon value iteration over a neighbour table of
the whole grid (vectorized over cells), then a greedy walk from the start. Both use the same
dynamics and return (D-7); they agree on every reward's optimal return.
"""

from __future__ import annotations

import numpy as np

from benchmarks._timing import compare
from rrc.envs.gridworld import make_gridworlds
from rrc.envs.gridworld.planning import manhattan, plan
from rrc.reward_space import fibonacci_sphere

N_REWARDS = 1_000
DETOUR = 8


def neighbour_table(height: int, width: int) -> np.ndarray:
    """``neighbours[cell, move]`` in the order up, down, left, right; ``cells`` (an extra
    cell whose value is always -inf) where a move leaves the grid."""
    rows, columns = np.divmod(np.arange(height * width), width)
    table = np.full((height * width, 4), height * width)
    for move, (d_row, d_column) in enumerate(((-1, 0), (1, 0), (0, -1), (0, 1))):
        r, c = rows + d_row, columns + d_column
        inside = (0 <= r) & (r < height) & (0 <= c) & (c < width)
        table[inside, move] = (r * width + c)[inside]
    return table


def plan_one_reward(cell_reward, neighbours, start, goal, horizon) -> float:
    """Optimal return of one reward: W_t(x) = max_y r(y) + W_{t-1}(y), W_t(goal) = 0, each
    step vectorized over the cells of the grid."""
    gain = np.append(cell_reward, -np.inf)
    values = [np.full(len(gain), -np.inf)]
    values[0][goal] = 0.0
    for _ in range(horizon):
        current = (gain + values[-1])[neighbours].max(axis=1)
        current = np.append(current, -np.inf)
        current[goal] = 0.0
        values.append(current)
    position, total = start, 0.0
    for steps_left in range(horizon, 0, -1):
        if position == goal:
            break
        choices = neighbours[position]
        position = choices[int(np.argmax(gain[choices] + values[steps_left - 1][choices]))]
        total += gain[position]
    return total


def reference(world, rewards, start, goal, horizon) -> np.ndarray:
    neighbours = neighbour_table(*world.shape)
    cell_rewards = rewards @ world.cell_features.T
    return np.array([plan_one_reward(r, neighbours, start, goal, horizon) for r in cell_rewards])


def main(n_rewards: int = N_REWARDS) -> dict:
    (world, *_), _ = make_gridworlds(
        n_train=1, n_test=1, height=25, width=25, n_pairs=10, min_pair_distance=10, seed=0
    )
    rewards = fibonacci_sphere(n_rewards)
    start, goal = (int(c) for c in world.start_goal_pairs[0])
    horizon = manhattan(world, start, goal) + DETOUR

    def fast():
        optimal, _ = plan(world, rewards, start, goal, horizon)
        return np.einsum("rf,rf->r", rewards, optimal)

    return compare(
        f"planning, {n_rewards} rewards, 25x25 world, horizon {horizon}",
        fast,
        lambda: reference(world, rewards, start, goal, horizon),
        repeats=2,
    )


if __name__ == "__main__":
    main()
