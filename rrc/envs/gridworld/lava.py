"""The lava gridworld of Figure 5: a robot drives from a start to a goal past lava.

The world
---------
A grid of ``n_rows x n_cols`` cells, some of them lava, with a start and a goal cell. Moves are
deterministic and 4-connected, plus "stay"; a move off the grid stays in place. Every trajectory
lasts exactly ``horizon`` steps: a shorter path is held at its last cell for the remaining steps.

Features of a trajectory ``xi`` (cells ``s_0 .. s_T``, ``T = horizon``), in this order:

- ``goal``: progress towards the goal at the end, ``1 - d(s_T, goal) / d(start, goal)`` with the
  Manhattan distance ``d``: 1 when the trajectory ends on the goal, 0 when it ends as far away as
  the start, negative further away.
- ``lava``: the number of steps ``t = 1 .. T`` spent on a lava cell (so crossing three lava cells
  counts 3, and sitting in lava counts every step).

A reward is linear, ``r(xi) = w_goal * goal(xi) + w_lava * lava(xi)``, with ``w`` on the unit
circle (D-10: ``rrc.reward_space.circle(n)``, uniform prior). Rewards with ``w_goal > 0`` and
``w_lava < 0`` trade progress against lava; the ratio ``-w_lava / w_goal`` decides when crossing
lava is worth it.

Feedback (Figure 5)
-------------------
A ``Scene`` is a layout with the robot's trajectory ``xi_R`` (through the lava), a stop point and a
fixed set of corrections (D-12: deformations of ``xi_R``, given as waypoints). Its two feedback
types (``feedback_types``) are:

- ``off`` with choice set ``{off, continue}`` (D-11, Table 1): off grounds to ``xi_R`` stopped at
  the stop point and held there, continue to ``xi_R``. The naive robot learns from it too.
- ``correction`` with the corrections as choices, each grounding to itself.

Within-type betas are fixed and configurable (D-12, default 1).

The scenes of Figures 5 and 6 and the layouts they measure regret on are the configuration's
(conf/env/lava_paper.yaml, built by :func:`make_lava`); :func:`random_scene` draws others.

Array conventions
-----------------
``lava[row, col]`` (bool); a path is ``path[step, 2]`` of ``(row, col)`` cells;
``features[..., feature]`` with features ``(goal, lava)``; ``rewards[reward, feature]``;
``regret_matrix[true_reward, reward]``. Planning (``plan``) is exact finite-horizon value
iteration, vectorized over rewards (the only Python loop runs over the ``horizon`` time steps).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from rrc.feedback import Feedback

FEATURES = ("goal", "lava")
"""Names of the feature axis, in order."""

# stay, up, down, left, right; stay first so that ties favour doing nothing.
MOVES = np.array([(0, 0), (-1, 0), (1, 0), (0, -1), (0, 1)])

_MAP_SYMBOLS = {".": "free", "L": "lava", "S": "start", "G": "goal"}


@dataclass(frozen=True)
class LavaLayout:
    """One grid: lava cells, start, goal and horizon (build with ``layout_from_rows``)."""

    name: str
    lava: np.ndarray
    start: tuple[int, int]
    goal: tuple[int, int]
    horizon: int
    goal_scale: float = 1.0

    @property
    def shape(self) -> tuple[int, int]:
        return self.lava.shape

    def progress(self) -> np.ndarray:
        """The goal feature of ending in each cell: ``progress[row, col]``,
        ``goal_scale * (1 - d(cell, goal) / d(start, goal))``."""
        rows, cols = np.indices(self.shape)
        distance = np.abs(rows - self.goal[0]) + np.abs(cols - self.goal[1])
        start_distance = abs(self.start[0] - self.goal[0]) + abs(self.start[1] - self.goal[1])
        progress = 1.0 - distance / start_distance
        return progress if self.goal_scale == 1.0 else self.goal_scale * progress


def layout_from_rows(
    name: str, rows: Sequence[str], horizon: int, goal_scale: float = 1.0
) -> LavaLayout:
    """Parse a text map: ``.`` free, ``L`` lava, ``S`` start, ``G`` goal (one each), one string
    per grid row. ``goal_scale`` multiplies the goal feature (1: progress 1 on the goal).

    Raises
    ------
    ValueError
        On ragged rows, unknown symbols, not exactly one start and one goal, a horizon < 1 or
        a goal_scale that is not a positive number.
    """
    if isinstance(goal_scale, bool) or not np.isfinite(goal_scale) or goal_scale <= 0:
        raise ValueError(f"layout {name!r}: goal_scale: got {goal_scale!r}; allowed: a positive "
                         "number")
    if len(rows) == 0 or len({len(row) for row in rows}) != 1 or len(rows[0]) == 0:
        raise ValueError(f"layout {name!r}: rows: got {len(rows)} rows of lengths "
                         f"{sorted({len(row) for row in rows})}; allowed: non-empty strings of "
                         "equal length")
    grid = np.array([list(row) for row in rows])
    unknown = set(np.unique(grid)) - set(_MAP_SYMBOLS)
    if unknown:
        raise ValueError(
            f"layout {name!r}: unknown map symbols {sorted(unknown)}; allowed: "
            + ", ".join(f"{symbol!r} ({meaning})" for symbol, meaning in _MAP_SYMBOLS.items())
        )
    for symbol in "SG":
        if (grid == symbol).sum() != 1:
            raise ValueError(f"layout {name!r}: the map needs exactly one {symbol!r}")
    if isinstance(horizon, bool) or int(horizon) != horizon or horizon < 1:
        raise ValueError(f"layout {name!r}: horizon: got {horizon!r}; allowed: an integer >= 1")
    start = _cell(np.argwhere(grid == "S")[0])
    goal = _cell(np.argwhere(grid == "G")[0])
    if start == goal:
        raise ValueError(f"layout {name!r}: goal: got the start's cell; allowed: a goal apart from "
                         "the start")
    lava = grid == "L"
    lava.setflags(write=False)
    return LavaLayout(name=name, lava=lava, start=start, goal=goal, horizon=int(horizon),
                      goal_scale=float(goal_scale))


def path_from_waypoints(waypoints: Sequence[Sequence[int]]) -> np.ndarray:
    """The cells of a path through waypoints joined by straight row or column segments.

    Returns
    -------
    ndarray of int, shape (step, 2)

    Raises
    ------
    ValueError
        When two consecutive waypoints share neither a row nor a column.
    """
    points = np.asarray(waypoints, dtype=int)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) == 0:
        raise ValueError(f"waypoints: got shape {points.shape}; allowed: a list of (row, col) "
                         "pairs")
    cells = [points[0]]
    for here, there in zip(points[:-1], points[1:], strict=True):
        if here[0] != there[0] and here[1] != there[1]:
            raise ValueError(
                f"waypoints {here.tolist()} -> {there.tolist()} share neither a row nor a "
                "column; allowed: straight row or column segments"
            )
        length = int(np.abs(there - here).sum())
        step = np.sign(there - here)
        cells.extend(here + step * k for k in range(1, length + 1))
    return np.array(cells, dtype=int)


def _cell(row_column: np.ndarray) -> tuple[int, int]:
    """A cell ``(row, column)`` of a grid as a tuple of two ints, from an array of shape (2,)."""
    row, column = row_column
    return int(row), int(column)


def _check_path(layout: LavaLayout, path: np.ndarray) -> np.ndarray:
    path = np.asarray(path, dtype=int)
    if path.ndim != 2 or path.shape[1] != 2 or len(path) == 0:
        raise ValueError(f"path: got shape {path.shape}; allowed: a (step, 2) array of cells")
    inside = (path >= 0).all() and (path < np.array(layout.shape)).all()
    if not inside:
        raise ValueError(f"layout {layout.name!r}: path leaves the {layout.shape} grid")
    if tuple(path[0]) != layout.start:
        raise ValueError(f"layout {layout.name!r}: path: got a path from "
                         f"{tuple(map(int, path[0]))}; allowed: a path from the start "
                         f"{layout.start}")
    if len(path) - 1 > layout.horizon:
        raise ValueError(
            f"layout {layout.name!r}: a path of {len(path) - 1} steps exceeds the horizon "
            f"{layout.horizon}"
        )
    if (np.abs(np.diff(path, axis=0)).sum(axis=1) > 1).any():
        raise ValueError(f"layout {layout.name!r}: path: got a jump; allowed: moves of one cell at "
                         "a time")
    return path


def held_path(layout: LavaLayout, path: np.ndarray) -> np.ndarray:
    """The path padded to ``horizon + 1`` cells by holding its last cell."""
    path = _check_path(layout, path)
    padding = np.repeat(path[-1:], layout.horizon + 1 - len(path), axis=0)
    return np.concatenate([path, padding])


def trajectory_features(layout: LavaLayout, path: np.ndarray) -> np.ndarray:
    """``(goal, lava)`` features of one path, held at its end until the horizon.

    Returns
    -------
    ndarray, shape (feature,)
    """
    cells = held_path(layout, path)
    lava_steps = layout.lava[cells[1:, 0], cells[1:, 1]].sum()
    return np.array([layout.progress()[tuple(cells[-1])], float(lava_steps)])


@dataclass(frozen=True)
class Scene:
    """A layout with the robot's trajectory, its stop point and the corrections on offer.

    ``robot_path[step, 2]``; ``stop_step`` indexes the cell where off holds the robot;
    ``corrections`` is a tuple of paths (D-12: a fixed set of deformations of the robot's path).
    """

    layout: LavaLayout
    robot_path: np.ndarray
    stop_step: int
    corrections: tuple[np.ndarray, ...]

    def __post_init__(self):
        _check_path(self.layout, self.robot_path)
        if not 0 <= self.stop_step < len(self.robot_path):
            raise ValueError(
                f"scene {self.layout.name!r}: stop_step {self.stop_step} out of range; "
                f"allowed: 0..{len(self.robot_path) - 1}"
            )
        if len(self.corrections) == 0:
            raise ValueError(f"scene {self.layout.name!r}: at least one correction is needed")
        for correction in self.corrections:
            _check_path(self.layout, correction)

    @property
    def off_path(self) -> np.ndarray:
        """Off's grounding: the robot's path stopped at ``stop_step`` (held there)."""
        return self.robot_path[: self.stop_step + 1]

    @property
    def stop_cell(self) -> tuple[int, int]:
        return _cell(self.robot_path[self.stop_step])


def scene_from_spec(
    name: str, rows: Sequence[str], horizon: int, robot: Sequence, stop_step: int,
    corrections: Sequence[Sequence], goal_scale: float = 1.0,
) -> Scene:
    """Build a ``Scene`` from plain values (a text map and waypoint lists), e.g. from a config."""
    layout = layout_from_rows(name, rows, horizon, goal_scale)
    return Scene(
        layout=layout,
        robot_path=path_from_waypoints(robot),
        stop_step=int(stop_step),
        corrections=tuple(path_from_waypoints(waypoints) for waypoints in corrections),
    )


SCENE_FIELDS = ("map", "robot", "stop_step", "corrections")
"""The keys of one scene's plain description (``scenes_from_specs``)."""


def scenes_from_specs(
    specs: Mapping[str, Mapping], horizon: int, goal_scale: float = 1.0
) -> dict[str, Scene]:
    """The scenes of a plain description, keyed by name (Figures 5 and 6 build theirs here).

    Parameters
    ----------
    specs : mapping of name -> mapping with keys ``SCENE_FIELDS``
        ``map`` a list of text rows, ``robot`` the robot's waypoints, ``stop_step`` off's stop
        cell on the robot's path, ``corrections`` a list of waypoint lists.
    horizon : int
    goal_scale : float

    Raises
    ------
    ValueError
        When a scene lacks a field or a map or path does not fit (the message names the scene).
    """
    scenes = {}
    for name, spec in specs.items():
        missing = [field for field in SCENE_FIELDS if field not in spec]
        if missing:
            raise ValueError(f"scene {name!r}: missing {', '.join(missing)}; allowed: a mapping "
                             f"with the keys {', '.join(SCENE_FIELDS)}")
        scenes[str(name)] = scene_from_spec(
            str(name), list(spec["map"]), horizon, spec["robot"], spec["stop_step"],
            spec["corrections"], goal_scale,
        )
    return scenes


def layouts_from_maps(
    maps: Mapping[str, Sequence[str]], horizon: int, goal_scale: float = 1.0
) -> list[LavaLayout]:
    """Layouts from ``name -> text rows`` (the held-out layouts on which regret is measured)."""
    return [layout_from_rows(str(name), list(rows), horizon, goal_scale)
            for name, rows in maps.items()]


def make_lava(
    *, horizon: int, scenes: Mapping[str, Mapping], held_out: Mapping[str, Sequence[str]],
    goal_scale: float = 1.0,
) -> tuple[dict[str, Scene], list[LavaLayout]]:
    """The lava world of one plain description (``conf/env/lava_paper.yaml``): its feedback
    scenes (:func:`scenes_from_specs`) and its held-out layouts (:func:`layouts_from_maps`).

    Returns
    -------
    scenes : dict of name -> Scene
    held_out : list of LavaLayout
        The layouts on which regret is measured.

    Examples
    --------
    >>> from rrc.envs.gridworld.lava import make_lava
    >>> scenes, held_out = make_lava(
    ...     horizon=6,
    ...     scenes={"tiny": {"map": ["S.LG", "...."], "robot": [[0, 0], [0, 3]], "stop_step": 1,
    ...                      "corrections": [[[0, 0], [1, 0], [1, 3], [0, 3]]]}},
    ...     held_out={"wall": ["S.LG"]})
    >>> list(scenes), [layout.name for layout in held_out]
    (['tiny'], ['wall'])
    """
    return (scenes_from_specs(scenes, horizon, goal_scale),
            layouts_from_maps(held_out, horizon, goal_scale))


def random_scene(
    rng: np.random.Generator,
    n_corrections: int,
    name: str = "random",
    rows: tuple[int, int] = (5, 7),
    cols: tuple[int, int] = (7, 9),
    spur_probability: float = 0.3,
    goal_scale: float = 1.0,
) -> Scene:
    """A random scene in the spirit of Figure 5's, drawn from ``rng``.

    The grid has ``rows[0]..rows[1]`` rows and ``cols[0]..cols[1]`` columns (inclusive). The
    start is on the left edge, the goal on the right edge of the same row ``r0`` (never the top
    or bottom row); a rectangle of lava covering row ``r0`` lies between them, at least two
    columns from the start and from the goal, and each of its columns extends as a spur to the
    top edge, and independently to the bottom edge, with ``spur_probability``. The robot drives
    straight along row ``r0``, through the lava; off stops it on a free cell before the lava
    (``stop_step`` drawn from 1 .. the last cell before it). The ``n_corrections`` corrections
    are distinct deformations of the robot's path: leave row ``r0`` at a column before the
    lava, follow another row past it, and come back to the goal; a detour row that meets lava
    goes through it, one that does not goes around. The horizon is the longest path's length.

    Returns
    -------
    Scene

    Raises
    ------
    ValueError
        On sizes too small for the construction or more corrections than the grid offers.
    """
    if isinstance(n_corrections, bool) or int(n_corrections) != n_corrections or n_corrections < 1:
        raise ValueError(f"n_corrections: got {n_corrections!r}; allowed: an integer >= 1")
    if rows[0] < 3 or rows[1] < rows[0] or cols[0] < 6 or cols[1] < cols[0]:
        raise ValueError(f"random_scene: rows, cols: got {rows} and {cols}; allowed: (low, high) "
                         "with at least 3 rows and 6 columns, e.g. rows=(5, 7), cols=(7, 9)")
    if not 0.0 <= spur_probability <= 1.0:
        raise ValueError(f"spur_probability: got {spur_probability!r}; allowed: a number in [0, 1]")
    n_rows = int(rng.integers(rows[0], rows[1] + 1))
    n_cols = int(rng.integers(cols[0], cols[1] + 1))
    r0 = int(rng.integers(1, n_rows - 1))
    first, last = sorted(int(c) for c in rng.integers(2, n_cols - 2, size=2))
    top = int(rng.integers(0, r0 + 1))
    bottom = int(rng.integers(r0, n_rows))
    lava = np.zeros((n_rows, n_cols), dtype=bool)
    lava[top : bottom + 1, first : last + 1] = True
    for col in range(first, last + 1):
        if rng.random() < spur_probability:
            lava[:top, col] = True
        if rng.random() < spur_probability:
            lava[bottom + 1 :, col] = True
    grid = np.where(lava, "L", ".")
    grid[r0, 0], grid[r0, n_cols - 1] = "S", "G"
    candidates = [
        (leave, row, back)
        for leave in range(0, first)
        for row in range(n_rows) if row != r0
        for back in range(last + 1, n_cols)
    ]
    if n_corrections > len(candidates):
        raise ValueError(f"random_scene: {n_corrections} corrections asked, the grid offers "
                         f"{len(candidates)}; allowed: at most {len(candidates)}")
    chosen = rng.choice(len(candidates), size=int(n_corrections), replace=False)
    end = n_cols - 1
    corrections = [
        [(r0, 0), (r0, leave), (row, leave), (row, back), (r0, back), (r0, end)]
        for leave, row, back in (candidates[i] for i in sorted(chosen))
    ]
    paths = [path_from_waypoints(waypoints) for waypoints in corrections]
    horizon = max(len(path) - 1 for path in paths)
    return scene_from_spec(
        name, ["".join(row) for row in grid], horizon, [(r0, 0), (r0, end)],
        int(rng.integers(1, first)), corrections, goal_scale,
    )


def feedback_types(scene: Scene, beta_off: float = 1.0, beta_correction: float = 1.0):
    """The two feedback types of the scene, for ``rrc.meta``: ``[off, correction]``.

    ``off`` has choices ``(off, continue)`` (D-11); ``correction`` one choice per correction.
    """
    layout = scene.layout
    off_features = [trajectory_features(layout, p) for p in (scene.off_path, scene.robot_path)]
    correction_features = [trajectory_features(layout, p) for p in scene.corrections]
    return [
        Feedback("off", np.array(off_features), beta=beta_off, labels=("off", "continue")),
        Feedback(
            "correction",
            np.array(correction_features),
            beta=beta_correction,
            labels=tuple(f"correction {k + 1}" for k in range(len(scene.corrections))),
        ),
    ]


def _transitions(layout: LavaLayout) -> np.ndarray:
    """``next_cell[cell, move]`` over flat cell indices (moves off the grid stay put)."""
    n_rows, n_cols = layout.shape
    rows, cols = np.divmod(np.arange(n_rows * n_cols), n_cols)
    target_rows = np.clip(rows[:, None] + MOVES[None, :, 0], 0, n_rows - 1)
    target_cols = np.clip(cols[:, None] + MOVES[None, :, 1], 0, n_cols - 1)
    return target_rows * n_cols + target_cols


def plan(layout: LavaLayout, rewards: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Optimal horizon-``T`` trajectory of every reward, by exact value iteration.

    ``V_T(s) = w_goal * progress(s)``; ``Q_t(s, a) = w_lava * lava(s') + V_{t+1}(s')`` with
    ``s'`` the cell reached by move ``a``; ``V_t = max_a Q_t``. Ties go to the first move of
    ``MOVES`` (stay, up, down, left, right).

    Parameters
    ----------
    rewards : ndarray, shape (reward, 2)

    Returns
    -------
    features : ndarray, shape (reward, 2)
        ``(goal, lava)`` of each reward's optimal trajectory.
    paths : ndarray of int, shape (reward, horizon + 1, 2)
    """
    rewards = np.asarray(rewards, dtype=float)
    if rewards.ndim != 2 or rewards.shape[1] != len(FEATURES):
        raise ValueError(f"rewards: got shape {rewards.shape}; allowed: (reward, 2)")
    next_cell = _transitions(layout)
    lava = layout.lava.ravel().astype(float)
    goal_weight, lava_weight = rewards[:, :1], rewards[:, 1:]
    step_reward = lava_weight[:, :, None] * lava[next_cell][None]  # [reward, cell, move]
    value = goal_weight * layout.progress().ravel()[None]  # [reward, cell]
    policies = []
    for _ in range(layout.horizon):
        q_values = step_reward + value[:, next_cell]
        policies.append(q_values.argmax(axis=-1))
        value = q_values.max(axis=-1)
    policies.reverse()
    return _roll_out(layout, next_cell, lava, policies)


def _roll_out(layout, next_cell, lava, policies):
    n_rewards = policies[0].shape[0]
    everyone = np.arange(n_rewards)
    cell = np.full(n_rewards, layout.start[0] * layout.shape[1] + layout.start[1])
    cells, lava_steps = [cell], np.zeros(n_rewards)
    for policy in policies:
        cell = next_cell[cell, policy[everyone, cell]]
        lava_steps += lava[cell]
        cells.append(cell)
    flat_paths = np.stack(cells, axis=1)
    paths = np.stack(np.divmod(flat_paths, layout.shape[1]), axis=-1)
    features = np.stack([layout.progress().ravel()[cell], lava_steps], axis=-1)
    return features, paths


def regret_matrix(layouts: Sequence[LavaLayout], rewards: np.ndarray) -> np.ndarray:
    """Regret of acting on each reward when another is true, averaged over layouts.

    ``regret[t, r] = mean_e [r_t(xi_e(r_t)) - r_t(xi_e(r))]`` with ``xi_e(r)`` the optimal
    trajectory of ``r`` in layout ``e`` (``plan``). Non-negative, zero on the diagonal.

    Returns
    -------
    ndarray, shape (true_reward, reward)
    """
    if len(layouts) == 0:
        raise ValueError("layouts: got none; allowed: at least one layout")
    rewards = np.asarray(rewards, dtype=float)
    total = np.zeros((len(rewards), len(rewards)))
    for layout in layouts:
        features, _ = plan(layout, rewards)
        returns = rewards @ features.T  # [true_reward, planned_for]
        total += np.diag(returns)[:, None] - returns
    # Planning is exact, so any negative entry is rounding in equal-return ties.
    return np.clip(total / len(layouts), 0.0, None)
