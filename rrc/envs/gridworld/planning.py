"""Planning in the RGB gridworlds, batched over a whole reward space at once.

Dynamics and return (decision D-7)
----------------------------------
Moves are deterministic and 4-connected (up, down, left, right; a move off the grid is not
allowed). A trajectory for the pair (s, g) is a walk ``s = x_0, x_1, ..., x_T = g`` that reaches
the goal for the first time at step ``T <= horizon``, where
``horizon = manhattan(s, g) + detour``; the goal is absorbing and earns nothing after arrival,
and walks that have not reached the goal by the horizon are not trajectories. Its features are
the summed colours of the cells it enters,

    phi(xi) = sum_{k=1..T} colour(x_k),        r(xi) = r . phi(xi),

(the start cell is left out: it is shared by every trajectory of the pair, so it changes no
comparison). Every reward on the sphere has a finite, attained optimum: negative rewards take
short paths through dark cells, positive rewards spend the detour in bright cells, and the
walk set is finite.

Value iteration
---------------
With ``W_t(x)`` the best return from ``x`` with at most ``t`` moves left,

    W_t(g) = 0,   W_0(x) = -inf (x != g),   W_t(x) = max_{y in N(x)} r(y) + W_{t-1}(y),

computed for every reward at once on arrays ``values[row, column, reward]`` padded with a
``-inf`` border, so the four neighbours are four shifted slices of whole rows. Rollouts from
the start follow the greedy move for all rewards at once (a loop over time steps only); ties
go to the first move in the order up, down, left, right. Planning runs on the part of the grid a
trajectory can reach (:func:`reachable_region`), which is exact and often half the grid, and
each step of :func:`plan` on the cells a walk from the start can still read
(:func:`walk_boxes`), about half of those.
Noisy rollouts (decision D-9) add Gaussian
noise of standard deviation ``noise_scale`` (in units of one cell's reward, which lies in
[-sqrt(3), sqrt(3)]) to the four look-ahead values ``r(y) + W_{t-1}(y)`` at every step; a move
that can no longer reach the goal in time stays excluded.

Array conventions: ``rewards[reward, feature]``, ``cell_rewards[reward, cell]``,
``features[reward, feature]`` for rollouts and ``features[trajectory, feature]`` for
trajectory sets, ``paths[reward, step]`` (flat cells, ``-1`` after the goal is reached).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from rrc._checks import check_integer
from rrc.envs.gridworld.world import GridWorld

MOVE_NAMES = ("up", "down", "left", "right")
DEFAULT_CHUNK = 128
_CHUNKS_PER_BLOCK = 2  # plan() computes this many chunks at once (the noise stays per chunk)


def manhattan(world: GridWorld, start: int, goal: int) -> int:
    (row_s, col_s), (row_g, col_g) = world.coordinates(np.array([start, goal]))
    return int(abs(row_s - row_g) + abs(col_s - col_g))


def _padded(world: GridWorld, per_cell: np.ndarray, fill: float) -> np.ndarray:
    """``per_cell[..., cell]`` -> ``[..., padded_cell]`` on the grid with a one-cell border."""
    height, width = world.shape
    out = np.full(per_cell.shape[:-1] + (height + 2, width + 2), fill, dtype=float)
    out[..., 1:-1, 1:-1] = per_cell.reshape(per_cell.shape[:-1] + (height, width))
    return out.reshape(per_cell.shape[:-1] + (-1,))


def _to_padded_cell(world: GridWorld, cells: int | np.ndarray) -> np.ndarray:
    rows, columns = np.divmod(np.asarray(cells), world.shape[1])
    return (rows + 1) * (world.shape[1] + 2) + columns + 1


def _to_cell(world: GridWorld, padded_cells: np.ndarray) -> np.ndarray:
    rows, columns = np.divmod(np.asarray(padded_cells), world.shape[1] + 2)
    return (rows - 1) * world.shape[1] + columns - 1


def value_iteration(
    world: GridWorld,
    cell_rewards: np.ndarray,
    goal: int,
    horizon: int,
    out: np.ndarray | None = None,
):
    """``W_t`` for ``t = 0..horizon`` and every reward (module docstring), padded layout.

    The reward axis is the last one, so each of the four shifted neighbour slices is a run of
    whole padded rows (``width * rewards`` contiguous numbers) and every step is a handful of
    long vectorized operations.

    Parameters
    ----------
    cell_rewards : ndarray, shape (rewards, cells)
    goal : int
        Flat goal cell.
    horizon : int
        Largest number of moves, >= 0.
    out : ndarray, optional
        A flat float buffer of at least ``(horizon + 1) * padded_cells * rewards`` elements
        (e.g. returned by an earlier call, reshaped to 1-D); reusing it avoids faulting in a
        large fresh allocation for every chunk of rewards. Its content is overwritten.

    Returns
    -------
    values : ndarray, shape (horizon + 1, (height + 2) * (width + 2), rewards)
        ``values[t, padded_cell, reward]``; ``-inf`` on the border and where the goal cannot
        be reached in ``t`` moves.
    """
    height, width = world.shape
    n_rewards = cell_rewards.shape[0]
    shape = (horizon + 1, height + 2, width + 2, n_rewards)
    size = int(np.prod(shape))
    if out is None or out.size < size:
        out = np.empty(size)
    values = out[:size].reshape(shape)
    values[...] = -np.inf
    goal_row, goal_column = divmod(int(_to_padded_cell(world, goal)), width + 2)
    # every inner cell at every step: W_t exact everywhere
    boxes = [(1, height, 1, width)] * horizon
    _iterate(values, _padded_gain(world, cell_rewards), goal_row, goal_column, boxes)
    return values.reshape(shape[0], -1, n_rewards)


def _padded_gain(world: GridWorld, cell_rewards: np.ndarray) -> np.ndarray:
    """``gain[padded row, padded column, reward]``, -inf on the border."""
    height, width = world.shape
    return np.ascontiguousarray(
        _padded(world, cell_rewards, -np.inf)
        .reshape(cell_rewards.shape[0], height + 2, width + 2)
        .transpose(1, 2, 0)
    )


def _iterate(values, gain, goal_row: int, goal_column: int, boxes) -> None:
    """The recursion of the module docstring on ``values[t, row, column, reward]`` (padded,
    -inf wherever not yet written), step ``t`` on the padded rows and columns
    ``boxes[t - 1] = (top, bottom, left, right)`` (inclusive) only."""
    values[0, goal_row, goal_column] = 0.0
    for steps_left, (top, bottom, left, right) in enumerate(boxes, start=1):
        if top > bottom or left > right:
            continue
        ahead = gain[top - 1 : bottom + 2, left - 1 : right + 2]
        ahead = ahead + values[steps_left - 1, top - 1 : bottom + 2, left - 1 : right + 2]
        inner = values[steps_left, top : bottom + 1, left : right + 1]
        np.maximum(ahead[:-2, 1:-1], ahead[2:, 1:-1], out=inner)
        np.maximum(inner, ahead[1:-1, :-2], out=inner)
        np.maximum(inner, ahead[1:-1, 2:], out=inner)
        if top <= goal_row <= bottom and left <= goal_column <= right:
            values[steps_left, goal_row, goal_column] = 0.0


def walk_boxes(world: GridWorld, start: int, goal: int, horizon: int) -> list[tuple]:
    """For each ``t = 1..horizon``, the padded bounding box of the cells ``x`` a walk from
    ``start`` can read ``W_t`` at: ``d(x, goal) <= t`` (else ``W_t(x) = -inf``) and
    ``d(start, x) <= horizon - t`` (the walk is at most ``horizon - t`` moves from the start
    when it looks ``t`` moves ahead)."""
    height, width = world.shape
    (start_row, start_column), (goal_row, goal_column) = world.coordinates(
        np.array([start, goal])
    )
    boxes = []
    for t in range(1, horizon + 1):
        near_start = horizon - t
        top = max(0, goal_row - t, start_row - near_start)
        bottom = min(height - 1, goal_row + t, start_row + near_start)
        left = max(0, goal_column - t, start_column - near_start)
        right = min(width - 1, goal_column + t, start_column + near_start)
        boxes.append((int(top) + 1, int(bottom) + 1, int(left) + 1, int(right) + 1))
    return boxes


def _walk_values(world, cell_rewards, start, goal, horizon, buffers: dict) -> np.ndarray:
    """:func:`value_iteration` restricted to :func:`walk_boxes`: exact on every cell a walk
    from ``start`` reads (the other cells' values are unspecified), at about half the work.

    Cells outside the boxes are never written, so a buffer (kept in ``buffers`` per reward
    count) stays valid for every chunk of the same (world, start, goal, horizon).
    """
    height, width = world.shape
    n_rewards = cell_rewards.shape[0]
    shape = (horizon + 1, height + 2, width + 2, n_rewards)
    if n_rewards not in buffers:
        buffers[n_rewards] = np.full(shape, -np.inf)
    values = buffers[n_rewards]
    goal_row, goal_column = divmod(int(_to_padded_cell(world, goal)), width + 2)
    _iterate(values, _padded_gain(world, cell_rewards), goal_row, goal_column,
             walk_boxes(world, start, goal, horizon))
    return values.reshape(shape[0], -1, n_rewards)


def rollouts(
    world: GridWorld,
    cell_rewards: np.ndarray,
    values: np.ndarray,
    start: int,
    goal: int,
    *,
    noise_scale: float = 0.0,
    rng: np.random.Generator | None = None,
    noise: np.ndarray | None = None,
):
    """Greedy (or noisy-greedy) walks from ``start`` for every reward at once.

    Parameters
    ----------
    cell_rewards : ndarray, shape (rewards, cells)
    values : ndarray, shape (horizon + 1, padded_cells, rewards)
        From :func:`value_iteration`.
    noise_scale : float
        Standard deviation of the noise added to the look-ahead values (D-9); 0 is optimal.
    rng : numpy.random.Generator, required when ``noise_scale > 0`` and ``noise`` is None.
        It draws ``standard_normal((horizon, rewards, 4))``, the stream of one
        ``standard_normal((rewards, 4))`` a step.
    noise : ndarray, shape (horizon, rewards, 4), optional
        The standard normal draws of every step, given instead of ``rng``.

    Returns
    -------
    features : ndarray, shape (rewards, 3)
        Summed colours of the entered cells.
    paths : ndarray of int, shape (rewards, horizon + 1)
        Flat cells visited, ``-1`` after arrival.
    """
    if noise_scale < 0:
        raise ValueError(f"noise_scale: got {noise_scale}; allowed: a number >= 0")
    horizon, n_rewards = values.shape[0] - 1, values.shape[2]
    if noise_scale > 0 and noise is None and rng is None:
        raise ValueError("rng: got None; allowed: a numpy.random.Generator (or noise) when "
                         "noise_scale > 0")
    if not np.all(np.isfinite(values[horizon, _to_padded_cell(world, start)])):
        raise ValueError(f"goal {goal} is not reachable from start {start} within {horizon} moves")
    if noise_scale > 0 and noise is None and rng is not None:
        # every step's draws at once: the same stream as one standard_normal((rewards, 4)) a step
        noise = rng.standard_normal((horizon, n_rewards, 4))
    padded_width = world.shape[1] + 2
    offsets = np.array([-padded_width, padded_width, -1, 1])
    gain = _padded(world, cell_rewards, -np.inf)
    colours = _padded(world, world.cell_features.T, 0.0).T
    goal_padded = int(_to_padded_cell(world, goal))
    reward_index = np.arange(n_rewards)[:, None]
    position = np.full(n_rewards, int(_to_padded_cell(world, start)))
    arrived = position == goal_padded
    features = np.zeros((n_rewards, colours.shape[1]))
    paths = np.full((n_rewards, horizon + 1), -1)
    paths[:, 0] = start
    for step in range(horizon):
        candidates = position[:, None] + offsets
        look_ahead = gain[reward_index, candidates] + values[horizon - step - 1][
            candidates, reward_index
        ]
        if noise_scale > 0 and noise is not None:
            look_ahead = look_ahead + noise_scale * noise[step]
        chosen = candidates[np.arange(n_rewards), np.argmax(look_ahead, axis=1)]
        position = np.where(arrived, position, chosen)
        features += np.where(arrived[:, None], 0.0, colours[position])
        paths[:, step + 1] = np.where(arrived, -1, _to_cell(world, position))
        arrived = arrived | (position == goal_padded)
    return features, paths


def reachable_region(world: GridWorld, start: int, goal: int, horizon: int):
    """The world cropped to the cells a trajectory can visit, with start and goal re-indexed.

    A cell x is on some trajectory only if ``d(s, x) + d(x, g) <= horizon`` (Manhattan), which
    keeps it within ``(horizon - d(s, g)) // 2`` cells of the bounding box of s and g; the
    cropped grid has the same trajectories and features and costs less to plan on.
    """
    (row_s, col_s), (row_g, col_g) = world.coordinates(np.array([start, goal]))
    margin = (horizon - manhattan(world, start, goal)) // 2
    height, width = world.shape
    top, bottom = max(min(row_s, row_g) - margin, 0), min(max(row_s, row_g) + margin, height - 1)
    left, right = max(min(col_s, col_g) - margin, 0), min(max(col_s, col_g) + margin, width - 1)
    cropped = GridWorld(
        name=world.name,
        colours=world.colours[top : bottom + 1, left : right + 1],
        start_goal_pairs=np.zeros((0, 2), dtype=int),
    )
    crop_width = right - left + 1
    return (
        cropped,
        int((row_s - top) * crop_width + col_s - left),
        int((row_g - top) * crop_width + col_g - left),
    )


def plan(
    world: GridWorld,
    rewards: np.ndarray,
    start: int,
    goal: int,
    horizon: int,
    *,
    noise_scale: float = 0.0,
    n_noisy: int = 0,
    rng: np.random.Generator | None = None,
    chunk_size: int = DEFAULT_CHUNK,
    paths: bool = False,
):
    """Optimal (and ``n_noisy`` noisy) rollouts of every reward, in chunks of rewards, on the
    region of the world the trajectories can reach (:func:`reachable_region`).

    Returns
    -------
    optimal_features : ndarray, shape (rewards, 3)
    noisy_features : ndarray, shape (n_noisy * rewards, 3)
    optimal_paths, noisy_paths : ndarray of int, shape (rewards | n_noisy * rewards, horizon + 1)
        Only with ``paths=True``: the cells visited, in the cells of the reachable region
        (``reachable_region(world, start, goal, horizon)``), ``-1`` after arrival.
    """
    if horizon < manhattan(world, start, goal):
        raise ValueError(
            f"horizon {horizon} is shorter than the distance {manhattan(world, start, goal)} "
            "from start to goal; allowed: horizon >= distance"
        )
    if n_noisy > 0 and noise_scale > 0 and rng is None:
        raise ValueError("rng: got None; allowed: a numpy.random.Generator when n_noisy > 0 and "
                         "noise_scale > 0")
    world, start, goal = reachable_region(world, start, goal, horizon)
    optimal, noisy, optimal_paths, noisy_paths = [], [], [], []
    buffers: dict = {}
    block = chunk_size * _CHUNKS_PER_BLOCK
    for first in range(0, len(rewards), block):
        cell_rewards = rewards[first : first + block] @ world.cell_features.T
        values = _walk_values(world, cell_rewards, start, goal, horizon, buffers)
        walk_features, walk_paths = rollouts(world, cell_rewards, values, start, goal)
        optimal.append(walk_features)
        optimal_paths.append(walk_paths)
        if n_noisy == 0:
            continue
        # The noise is drawn as if each chunk of `chunk_size` rewards were planned on its own:
        # chunk after chunk, rollout after rollout, step after step.
        sizes = [len(cell_rewards[i : i + chunk_size]) for i in range(0, len(cell_rewards),
                                                                     chunk_size)]
        draws = [[rng.standard_normal((horizon, size, 4))
                  if noise_scale > 0 and rng is not None else None  # rng checked above
                  for _ in range(n_noisy)] for size in sizes]
        walks = [
            rollouts(world, cell_rewards, values, start, goal, noise_scale=noise_scale, rng=rng,
                     noise=None if noise_scale == 0 else np.concatenate(
                         [chunk[index] for chunk in draws], axis=1))
            for index in range(n_noisy)
        ]
        bounds = np.cumsum([0, *sizes])
        for chunk in range(len(sizes)):
            for walk_features, walk_paths in walks:
                noisy.append(walk_features[bounds[chunk] : bounds[chunk + 1]])
                noisy_paths.append(walk_paths[bounds[chunk] : bounds[chunk + 1]])
    noisy_features = np.concatenate(noisy) if noisy else np.zeros((0, rewards.shape[1]))
    if not paths:
        return np.concatenate(optimal), noisy_features
    noisy_cells = np.concatenate(noisy_paths) if noisy_paths else np.zeros((0, horizon + 1), int)
    return np.concatenate(optimal), noisy_features, np.concatenate(optimal_paths), noisy_cells


@dataclass(frozen=True)
class Walk:
    """A walk ``x_0, x_1, ..., x_T`` on the grid (flat cells of the library's world).

    ``len(walk)`` is its number of moves T; ``walk[i:j]`` is the stretch of moves ``i .. j-1``,
    the walk ``x_i, ..., x_j``. Its features are the summed colours of the entered cells
    ``x_1 .. x_T`` (D-7).
    """

    cells: tuple[int, ...]

    def __len__(self) -> int:
        return len(self.cells) - 1

    def __getitem__(self, index: slice) -> Walk:
        if not isinstance(index, slice) or index.step not in (None, 1):
            raise ValueError(f"index: got {index!r}; allowed: a slice of moves (walk[i:j]; a walk "
                             "is sliced by moves)")
        start, stop, _ = index.indices(len(self))
        return Walk(self.cells[start : max(start, stop) + 1])


@dataclass(frozen=True, eq=False)
class TrajectoryLibrary:
    """The paths of one query set, deduplicated by features.

    Attributes
    ----------
    world : GridWorld
        The region of the world the paths can reach (:func:`reachable_region`).
    start, goal : int
        Flat cells of ``world``.
    horizon : int
    paths : ndarray of int, shape (path, horizon + 1)
        ``-1`` after the goal is reached.
    features : ndarray, shape (path, 3)
    optimal : ndarray of int, shape (reward,), optional
        The row of each planned reward's optimal path (the rewards ``trajectory_library``
        planned).
    """

    world: GridWorld
    start: int
    goal: int
    horizon: int
    paths: np.ndarray
    features: np.ndarray
    optimal: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.features)

    @property
    def optimal_features(self) -> np.ndarray:
        """``[reward, feature]``: the features of each planned reward's optimal path."""
        if self.optimal is None:
            raise ValueError("optimal: this library records no planned rewards (optimal=None); "
                             "allowed: a library from trajectory_library, or one built with "
                             "optimal=rows")
        return self.features[self.optimal]

    def ordered_by_features(self, decimals: int = 9) -> TrajectoryLibrary:
        """The same paths, rows sorted lexicographically by their features rounded to
        ``decimals`` (a canonical order, independent of the order they were planned in)."""
        rounded = np.round(self.features, decimals)
        order = np.lexsort(rounded.T[::-1])
        position = np.argsort(order)
        optimal = None if self.optimal is None else position[self.optimal]
        return replace(self, paths=self.paths[order], features=self.features[order],
                       optimal=optimal)

    def walk(self, index: int) -> Walk:
        row = self.paths[index]
        return Walk(tuple(int(cell) for cell in row[row >= 0]))


def check_trajectory_set(detour: Any = 0, noise_scale: Any = 0.0, n_noisy: Any = 0
                         ) -> tuple[int, float, int]:
    """The arguments of :func:`trajectory_library` that shape a trajectory set Xi, checked:
    ``(detour, noise_scale, n_noisy)`` when ``detour`` and ``n_noisy`` are integers >= 0 and
    ``noise_scale`` a finite number >= 0; else a one-line ValueError naming the first that is not.

    Examples
    --------
    >>> from rrc.envs.gridworld.planning import check_trajectory_set
    >>> check_trajectory_set(detour=2, noise_scale=0.5, n_noisy=3)
    (2, 0.5, 3)
    >>> check_trajectory_set(noise_scale=-1)
    Traceback (most recent call last):
    ...
    ValueError: noise_scale: got -1; allowed: a finite number >= 0
    """
    detour = check_integer(detour, "detour", 0)
    if (isinstance(noise_scale, bool) or not isinstance(noise_scale, int | float | np.number)
            or not np.isfinite(noise_scale) or noise_scale < 0):
        raise ValueError(f"noise_scale: got {noise_scale!r}; allowed: a finite number >= 0")
    return detour, float(noise_scale), check_integer(n_noisy, "n_noisy", 0)


def trajectory_library(
    world: GridWorld,
    pair: int,
    rewards: np.ndarray,
    *,
    detour: int,
    noise_scale: float = 0.0,
    n_noisy: int = 0,
    rng: np.random.Generator | None = None,
    decimals: int = 9,
    chunk_size: int = DEFAULT_CHUNK,
) -> TrajectoryLibrary:
    """The trajectory set Xi of ``world.start_goal_pairs[pair]``: every reward's optimal path,
    then ``n_noisy`` noisy rollouts per reward (D-9), the first path of each feature vector
    (rounded to ``decimals``: paths with equal features are equal under every linear reward)
    kept, in that order.

    Parameters
    ----------
    rewards : ndarray, shape (reward, 3)
    detour : int
        Moves allowed beyond the Manhattan distance, >= 0.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.envs.gridworld import make_gridworlds
    >>> from rrc.envs.gridworld.planning import trajectory_library
    >>> from rrc.reward_space import fibonacci_sphere
    >>> (world, *_), _ = make_gridworlds(n_train=1, n_test=1, height=8, width=8, n_pairs=1,
    ...                                  min_pair_distance=5, seed=0)
    >>> library = trajectory_library(world, 0, fibonacci_sphere(50), detour=2)
    >>> walk = library.walk(0)
    >>> (walk.cells[0], walk.cells[-1]) == (library.start, library.goal)
    True
    """
    detour, noise_scale, n_noisy = check_trajectory_set(detour, noise_scale, n_noisy)
    start, goal = (int(cell) for cell in world.start_goal_pairs[pair])
    horizon = manhattan(world, start, goal) + detour
    region, region_start, region_goal = reachable_region(world, start, goal, horizon)
    optimal, noisy, optimal_paths, noisy_paths = plan(
        world, np.asarray(rewards, dtype=float), start, goal, horizon, noise_scale=noise_scale,
        n_noisy=n_noisy, rng=rng, chunk_size=chunk_size, paths=True)
    start, goal = region_start, region_goal
    features = np.concatenate([optimal, noisy])
    paths = np.concatenate([optimal_paths, noisy_paths])
    _, first, inverse = np.unique(np.round(features, decimals), axis=0, return_index=True,
                                  return_inverse=True)
    kept = np.sort(first)
    row_of_unique = np.empty(len(first), dtype=np.intp)
    row_of_unique[np.argsort(first)] = np.arange(len(first))
    optimal_rows = row_of_unique[inverse.reshape(-1)[: len(rewards)]]
    return TrajectoryLibrary(region, start, goal, horizon, paths[kept], features[kept],
                             optimal_rows)


