"""Appendix A's choice sets: a builder ``(spec, rng) -> values[choice]`` per kind
(:data:`CHOICE_SET_KINDS`), each kind's schema in the union ``config.ChoiceSet``."""

from __future__ import annotations

from itertools import combinations

import numpy as np


def random_values(spec: dict, rng: np.random.Generator) -> np.ndarray:
    """``spec["count"]`` choice values drawn uniformly from [low, high]; shape (choice,)."""
    return rng.uniform(spec["low"], spec["high"], size=spec["count"])


def lattice_path_values(spec: dict, rng: np.random.Generator) -> np.ndarray:
    """Returns of every monotone (right/down) path from the top-left to the bottom-right cell
    of a ``rows x cols`` grid whose cell rewards are uniform in [low, high]: a real trajectory
    choice set (a demonstration's C). Shape (choice,), C(rows + cols - 2, rows - 1) paths."""
    rows, cols = spec["rows"], spec["cols"]
    cell_rewards = rng.uniform(spec["low"], spec["high"], size=(rows, cols))
    n_steps = rows + cols - 2
    down_steps = np.array(list(combinations(range(n_steps), rows - 1)), dtype=int)
    is_down = np.zeros((len(down_steps), n_steps), dtype=int)
    np.put_along_axis(is_down, down_steps, 1, axis=1)
    row = np.concatenate([np.zeros((len(is_down), 1), int), np.cumsum(is_down, axis=1)], axis=1)
    col = np.arange(n_steps + 1)[None, :] - row
    return cell_rewards[row, col].sum(axis=1)


def gridworld_values(spec: dict, rng: np.random.Generator) -> np.ndarray:
    """Returns, under one random reward on the sphere, of a seeded RGB gridworld's trajectory
    set for one start-goal pair: the optimal trajectory of each of ``reward_count`` Fibonacci
    rewards plus ``n_noisy`` noisy rollouts each (as in Figure 4's Xi), deduplicated.
    Shape (choice,)."""
    from rrc.envs.gridworld import make_gridworld
    from rrc.envs.gridworld.planning import trajectory_library
    from rrc.reward_space import fibonacci_sphere

    height, width = spec["height"], spec["width"]
    world = make_gridworld(
        "appendix_a", height=height, width=width, n_pairs=1,
        min_pair_distance=(height + width) // 2, rng=rng, n_regions=spec["n_regions"],
    )
    trajectories = trajectory_library(
        world, 0, fibonacci_sphere(spec["reward_count"]), detour=spec["detour"],
        noise_scale=spec["noise_scale"], n_noisy=spec["n_noisy"], rng=rng,
    ).ordered_by_features()
    reward = rng.normal(size=trajectories.features.shape[1])
    return trajectories.features @ (reward / np.linalg.norm(reward))


# A further kind is one more entry: a builder (spec, rng) -> values[choice] here, and its schema
# in the union ChoiceSet of pipelines.appendix_a.config.
CHOICE_SET_KINDS = {
    "random": random_values,
    "lattice_paths": lattice_path_values,
    "gridworld": gridworld_values,
}
