"""Every kind of feedback of Table 1 that an RGB gridworld query set grounds (Figure 3's worlds).

A query set is one (world, start, goal). Its :class:`TrajectoryLibrary` keeps the *paths* of
the optimal and noisy rollouts of a set of rewards (:mod:`rrc.envs.planning`, D-7 and D-9),
deduplicated by features (the first path of each feature vector is kept), so that feedback
that looks inside a trajectory (a correction, turning the robot off, a segment) has cells to
work on. :class:`GridFeedbackEnvironment` is a :class:`rrc.feedback.FeedbackEnvironment` over
one library; the groundings are decision D-21 (docs/DECISIONS.md):

- comparison: two library paths, psi = identity;
- demonstration: C = the whole library, psi = identity;
- correction: C = the robot's path and the ``n_corrections - 1`` library paths nearest to it
  (fewest cells visited by one path and not the other), psi = identity;
- off: C = {off, continue}; psi(off) = the robot's path stopped after ``time`` moves and held
  in that cell until the path's end (the held cell's colour counts at every held step),
  psi(continue) = the robot's path;
- reward/punishment: C = {+1, -1}; psi(+1) = the robot's path, psi(-1) = uniform over the
  library (the human expected some path of it);
- credit assignment: C = every stretch of ``segment_length`` consecutive moves of the robot's
  path, psi = the stretch (its entered cells' colours);
- language: C = the utterances "through k" and "avoid k" for every distinct colour k of the
  region (at least one entered cell of colour k, or none), psi uniform over the library paths
  consistent with the utterance; utterances consistent with no path or with every path are
  left out;
- proxy reward: C = given proxy rewards, psi(r~) = the library path optimal for r~.

Initial state is not grounded: every path of a query set starts in the same cell.

The robot's path in a query set is its plan under the current belief: the library path that
is best under the posterior-mean reward (:meth:`GridFeedbackEnvironment.robot_trajectory`).
:func:`candidate_queries` builds every candidate query of the asked kinds over several query
sets for :func:`rrc.selection.best_query`.

Array conventions: ``paths[path, step]`` (flat cells of the library's world, ``-1`` after the
goal is reached), ``features[path, feature]``, ``rewards[reward, feature]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from rrc.active import comparison_candidates
from rrc.belief import Belief
from rrc.envs.gridworld import GridWorld
from rrc.envs.planning import DEFAULT_CHUNK, manhattan, plan, reachable_region
from rrc.feedback import Feedback
from rrc.selection import QueryBatch

__all__ = [
    "GROUNDED_KINDS",
    "Walk",
    "TrajectoryLibrary",
    "trajectory_library",
    "GridFeedbackEnvironment",
    "candidate_queries",
]

GROUNDED_KINDS = (
    "comparison",
    "demonstration",
    "correction",
    "off",
    "reward_punishment",
    "credit_assignment",
    "language",
    "proxy_reward",
)
"""The kinds of Table 1 a query set grounds (D-21), in the order candidates are built."""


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
            raise ValueError(f"a walk is sliced by moves (walk[i:j]); got {index!r}")
        start, stop, _ = index.indices(len(self))
        return Walk(self.cells[start : max(start, stop) + 1])


@dataclass(frozen=True, eq=False)
class TrajectoryLibrary:
    """The paths of one query set, deduplicated by features.

    Attributes
    ----------
    world : GridWorld
        The region of the world the paths can reach (:func:`rrc.envs.planning.reachable_region`).
    start, goal : int
        Flat cells of ``world``.
    horizon : int
    paths : ndarray of int, shape (path, horizon + 1)
        ``-1`` after the goal is reached.
    features : ndarray, shape (path, 3)
    """

    world: GridWorld
    start: int
    goal: int
    horizon: int
    paths: np.ndarray
    features: np.ndarray

    def __len__(self) -> int:
        return len(self.features)

    def walk(self, index: int) -> Walk:
        row = self.paths[index]
        return Walk(tuple(int(cell) for cell in row[row >= 0]))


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
    """The library of ``world.start_goal_pairs[pair]``: every reward's optimal path, then
    ``n_noisy`` noisy rollouts per reward (D-9), the first path of each feature vector (rounded
    to ``decimals``) kept, in that order.

    Parameters
    ----------
    rewards : ndarray, shape (reward, 3)
    detour : int
        Moves allowed beyond the Manhattan distance, >= 0.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.envs.gridworld import make_gridworlds
    >>> from rrc.envs.grid_feedback import trajectory_library
    >>> from rrc.reward_space import fibonacci_sphere
    >>> (world, *_), _ = make_gridworlds(n_train=1, n_test=1, height=8, width=8, n_pairs=1,
    ...                                  min_pair_distance=5, seed=0)
    >>> library = trajectory_library(world, 0, fibonacci_sphere(50), detour=2)
    >>> walk = library.walk(0)
    >>> (walk.cells[0], walk.cells[-1]) == (library.start, library.goal)
    True
    """
    if detour < 0 or n_noisy < 0:
        raise ValueError(f"detour and n_noisy must be >= 0; got {detour} and {n_noisy}")
    start, goal = (int(cell) for cell in world.start_goal_pairs[pair])
    horizon = manhattan(world, start, goal) + detour
    region, region_start, region_goal = reachable_region(world, start, goal, horizon)
    optimal, noisy, optimal_paths, noisy_paths = plan(
        world, np.asarray(rewards, dtype=float), start, goal, horizon, noise_scale=noise_scale,
        n_noisy=n_noisy, rng=rng, chunk_size=chunk_size, paths=True)
    start, goal = region_start, region_goal
    features = np.concatenate([optimal, noisy])
    paths = np.concatenate([optimal_paths, noisy_paths])
    _, first = np.unique(np.round(features, decimals), axis=0, return_index=True)
    kept = np.sort(first)
    return TrajectoryLibrary(region, start, goal, horizon, paths[kept], features[kept])


class GridFeedbackEnvironment:
    """A :class:`rrc.feedback.FeedbackEnvironment` over one :class:`TrajectoryLibrary` (D-21).

    Parameters
    ----------
    library : TrajectoryLibrary
    n_corrections : int
        Size of a correction's choice set (the robot's path included), >= 2.
    segment_length : int
        Moves per stretch of a credit assignment, >= 1 (shortened to the robot's path).
    """

    def __init__(self, library: TrajectoryLibrary, n_corrections: int = 8,
                 segment_length: int = 4):
        if n_corrections < 2 or segment_length < 1:
            raise ValueError(
                f"n_corrections must be >= 2 and segment_length >= 1; got {n_corrections} and "
                f"{segment_length}"
            )
        self.library = library
        self.n_corrections = int(n_corrections)
        self.segment_length = int(segment_length)
        self._walks = tuple(library.walk(index) for index in range(len(library)))
        self._known = {walk.cells: index for index, walk in enumerate(self._walks)}

    # -- the FeedbackEnvironment protocol --

    def trajectory_features(self, trajectory: Walk) -> np.ndarray:
        index = self._known.get(trajectory.cells)
        if index is not None:
            return self.library.features[index]
        return self.library.world.cell_features[list(trajectory.cells[1:])].sum(axis=0)

    def all_trajectories(self) -> Sequence[Walk]:
        return self._walks

    def deformations(self, trajectory: Walk) -> list[Walk]:
        """The robot's walk, then the library paths nearest to it, ``n_corrections`` in all."""
        visited = np.zeros(self._visits.shape[1], dtype=bool)
        visited[list(trajectory.cells)] = True
        distance = np.count_nonzero(self._visits != visited, axis=1)
        others = [index for index in np.argsort(distance, kind="stable")
                  if self._walks[index].cells != trajectory.cells]
        return [trajectory, *(self._walks[i] for i in others[: self.n_corrections - 1])]

    def stopped(self, trajectory: Walk, time: int) -> Walk:
        if not 0 <= time <= len(trajectory):
            raise ValueError(f"off: stop time must be in 0..{len(trajectory)}; got {time}")
        held = trajectory.cells[time]
        return Walk(trajectory.cells[: time + 1] + (held,) * (len(trajectory) - time))

    def trajectories_for(self, utterance: str) -> list[Walk]:
        return [self._walks[index] for index in self._utterances[utterance]]

    def optimal_trajectory(self, reward: np.ndarray) -> Walk:
        """The library path best under ``reward`` (the first of ties)."""
        return self._walks[int(np.argmax(self.library.features @ np.asarray(reward, float)))]

    # -- what the queries need besides --

    def robot_trajectory(self, rewards: np.ndarray, belief: Belief) -> Walk:
        """The robot's plan: the library path best under the posterior-mean reward."""
        return self.optimal_trajectory(belief.probabilities @ rewards)

    def utterances(self) -> list[str]:
        """The utterances of the language kind (see the module docstring), in a fixed order."""
        return list(self._utterances)

    @cached_property
    def _visits(self) -> np.ndarray:
        """``visits[path, cell]``: the path visits the cell (start included)."""
        paths = self.library.paths
        visits = np.zeros((len(paths), self.library.world.cell_features.shape[0]), dtype=bool)
        rows, steps = np.nonzero(paths >= 0)
        visits[rows, paths[rows, steps]] = True
        return visits

    @cached_property
    def _utterances(self) -> dict[str, np.ndarray]:
        colours = np.round(self.library.world.cell_features, 9)
        _, colour_of_cell = np.unique(colours, axis=0, return_inverse=True)
        colour_of_cell = colour_of_cell.reshape(-1)
        entered = self._visits.copy()
        entered[:, self.library.start] = False  # the start is not entered (D-7)
        goes_through = np.stack(
            [entered[:, colour_of_cell == k].any(axis=1) for k in range(colour_of_cell.max() + 1)],
            axis=1,
        )
        utterances = {}
        for k in range(goes_through.shape[1]):
            for name, consistent in ((f"through {k}", goes_through[:, k]),
                                     (f"avoid {k}", ~goes_through[:, k])):
                if 0 < consistent.sum() < len(consistent):
                    utterances[name] = np.flatnonzero(consistent)
        return utterances

    @cached_property
    def language_query(self) -> Feedback | None:
        """The unanswered language query (None when no utterance tells paths apart)."""
        utterances = self.utterances()
        return Feedback.language(self, utterances) if utterances else None


def _kind_queries(kind: str, env: GridFeedbackEnvironment, robot: Walk, beta: float,
                  proxies: np.ndarray | None) -> list:
    """The candidate queries of one kind besides comparisons and demonstrations.

    Off, reward/punishment and credit assignment are built from the robot's cumulative
    colours at once; they equal :meth:`rrc.feedback.Feedback.off`, ``.reward_punishment`` and
    ``.credit_assignment`` on ``env`` (tests check it).
    """
    if kind == "correction":
        return [Feedback.correction(env, robot, beta=beta)]
    if kind == "language":
        query = env.language_query
        return [] if query is None else [Feedback(kind, query.choice_features, beta=beta,
                                                  labels=query.labels)]
    if kind == "proxy_reward":
        if proxies is None:
            raise ValueError("proxy_reward candidates need proxies (proxy, feature)")
        return [Feedback.proxy_reward(env, proxies, beta=beta)]
    colours = env.library.world.cell_features[list(robot.cells)]  # [step, feature]
    colours[0] = 0.0  # the start is not entered
    so_far = np.cumsum(colours, axis=0)  # [moves made, feature]
    moves = len(robot)
    if kind == "reward_punishment":
        expected = env.library.features.mean(axis=0)
        return [Feedback(kind, np.stack([so_far[-1], expected]), beta=beta, labels=("+1", "-1"))]
    if kind == "credit_assignment":
        length = min(env.segment_length, moves)
        segments = so_far[length:] - so_far[: moves - length + 1]
        return [Feedback(kind, segments, beta=beta)]
    # off: choice 0 stops after `time` moves and holds, choice 1 continues (table row 0)
    times = np.arange(1, moves)
    if times.size == 0:
        return []
    held = so_far[times] + (moves - times)[:, None] * colours[times]
    choices = np.stack([times, np.zeros_like(times)], axis=1)
    return [QueryBatch(kind, choices, groundings=np.concatenate([so_far[-1:], held]), beta=beta)]


def candidate_queries(
    environments: Sequence[GridFeedbackEnvironment],
    kinds: Sequence[str],
    rewards: np.ndarray,
    belief: Belief,
    *,
    beta: float,
    max_candidates: int = 12,
    kept: np.ndarray | None = None,
    proxies: np.ndarray | None = None,
) -> list[QueryBatch]:
    """The candidate queries of ``kinds`` over every query set, as batches for
    :func:`rrc.selection.best_query` (``query_set`` = the set's index in ``environments``).

    Parameters
    ----------
    environments : sequence of GridFeedbackEnvironment
        One per query set.
    kinds : sequence of str
        Among :data:`GROUNDED_KINDS`; candidates come kind by kind in this order (a tie in
        :func:`rrc.selection.best_query` goes to the earlier).
    rewards : ndarray, shape (reward, feature)
        The reward space ``belief`` is over.
    belief : Belief
        Gives the robot's path (the plan of the posterior-mean reward).
    beta : float
        The rationality the answers are read with.
    max_candidates : int
        Comparisons: every pair of the ``max_candidates`` paths of a set optimal for the most
        rewards of ``kept`` (:func:`rrc.active.comparison_candidates`).
    kept : ndarray of bool, shape (reward,), optional
        The rewards the comparison candidates are chosen on (default: every reward).
    proxies : ndarray, shape (proxy, feature), optional
        The proxy rewards of a proxy-reward query (required for that kind).

    Returns
    -------
    list of QueryBatch
    """
    unknown = [kind for kind in kinds if kind not in GROUNDED_KINDS]
    if unknown:
        raise ValueError(f"kinds {unknown} are not grounded by a query set; allowed: "
                         f"{', '.join(GROUNDED_KINDS)}")
    rewards = np.asarray(rewards, dtype=float)
    kept = np.ones(len(rewards), dtype=bool) if kept is None else np.asarray(kept, dtype=bool)
    robots = [env.robot_trajectory(rewards, belief) for env in environments]
    batches = []
    for kind in kinds:
        for index, env in enumerate(environments):
            features = env.library.features
            if kind == "comparison":
                if len(features) >= 2:
                    candidates = comparison_candidates(rewards[kept] @ features.T, max_candidates)
                    batches.append(QueryBatch.comparisons(
                        features, candidates, beta=beta, query_set=index))
            elif kind == "demonstration":
                batches.append(QueryBatch.demonstration(features, beta=beta, query_set=index))
            else:
                for query in _kind_queries(kind, env, robots[index], beta, proxies):
                    batches += ([replace(query, query_set=index)] if isinstance(query, QueryBatch)
                                else QueryBatch.from_feedback([query], query_set=index))
    return batches
