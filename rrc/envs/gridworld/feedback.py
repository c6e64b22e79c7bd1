"""Every kind of feedback of Table 1 that an RGB gridworld query set grounds (Figure 3's worlds).

A query set is one (world, start, goal). Its :class:`rrc.envs.gridworld.planning.TrajectoryLibrary`
keeps the *paths* of the optimal and noisy rollouts of a set of rewards (D-7 and D-9),
deduplicated by features, so that feedback that looks inside a trajectory (a correction,
turning the robot off, a segment) has cells to work on. :class:`GridFeedbackEnvironment` is a
:class:`rrc.feedback.FeedbackEnvironment` over one library, and a
:class:`rrc.selection.QuerySet`: :func:`rrc.selection.candidate_queries` builds every candidate
of the asked kinds from it. The groundings are decision D-21 (docs/DECISIONS.md):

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

Beyond Table 1 (D-29), each over the robot's path and the library:

- ranking: the robot's path and the ``n_ranked - 1`` library paths nearest to it, ranked
  (Plackett-Luce);
- rating and binary: the robot's path rated against the library's paths as references, on
  ``rating_quantiles`` (five levels by default) or good above the ``binary_quantile``;
- weak comparison and scale: the robot's path against the library path nearest to it, with
  ``margin`` (about equal) or ``scale_margins`` (how much better), in reward units;
- set-valued: "is the robot's path the one you want?", answered yes or "one of the others"
  (the library's other paths).

Initial state is not grounded: every path of a query set starts in the same cell.

The robot's path in a query set is its plan under the current belief: the library path that
is best under the posterior-mean reward (:meth:`GridFeedbackEnvironment.robot_trajectory`).

Array conventions: ``paths[path, step]`` (flat cells of the library's world, ``-1`` after the
goal is reached), ``features[path, feature]``, ``rewards[reward, feature]``.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from functools import cached_property

import numpy as np

from rrc._checks import check_integer
from rrc.envs.gridworld.planning import TrajectoryLibrary, Walk
from rrc.feedback import Feedback
from rrc.kinds import TABLE_1, gridworld_kinds, kind_constructor
from rrc.selection import QueryBatch

__all__ = ["GROUNDED_KINDS", "GridFeedbackEnvironment"]

GROUNDED_KINDS = gridworld_kinds()
"""The kinds a query set grounds (D-21; beyond Table 1, D-29), in the order candidates are
built: those of :mod:`rrc.kinds` with a ``gridworld`` place in :class:`rrc.kinds.KindSpec`."""


class GridFeedbackEnvironment:
    """A :class:`rrc.feedback.FeedbackEnvironment` over one :class:`TrajectoryLibrary` (D-21),
    but for initial states (not grounded: ``trajectories_ending_in`` is missing).

    Parameters
    ----------
    library : TrajectoryLibrary
    n_corrections : int
        Size of a correction's choice set (the robot's path included), >= 2.
    n_ranked, rating_quantiles, binary_quantile, margin, scale_margins
        The kinds beyond Table 1 (the module docstring, D-29).
    segment_length : int
        Moves per stretch of a credit assignment, >= 1 (shortened to the robot's path).
    proxies : ndarray, shape (proxy, feature), optional
        The proxy rewards of a proxy-reward query (needed for that kind only).

    Examples
    --------
    >>> import numpy as np
    >>> import rrc
    >>> from rrc.envs.gridworld import make_gridworlds
    >>> from rrc.envs.gridworld.feedback import GridFeedbackEnvironment
    >>> from rrc.envs.gridworld.planning import trajectory_library
    >>> (world, *_), _ = make_gridworlds(n_train=1, n_test=1, height=8, width=8, n_pairs=1,
    ...                                  min_pair_distance=5, seed=0)
    >>> rewards = rrc.fibonacci_sphere(100)
    >>> env = GridFeedbackEnvironment(trajectory_library(world, 0, rewards, detour=2))
    >>> candidates = rrc.candidate_queries([env], ["comparison", "correction", "off"],
    ...                                    rrc.GridBelief.uniform(rewards), beta=5.0,
    ...                                    max_candidates=6)
    >>> query, gain = rrc.best_query(candidates, rrc.GridBelief.uniform(rewards),
    ...                              rrc.InformationGain())
    >>> query.kind in ("comparison", "correction", "off"), query.source, gain > 0
    (True, 0, True)
    """

    def __init__(self, library: TrajectoryLibrary, n_corrections: int = 8,
                 segment_length: int = 4, proxies: np.ndarray | None = None, n_ranked: int = 4,
                 rating_quantiles: Sequence[float] = (0.2, 0.4, 0.6, 0.8),
                 binary_quantile: float = 0.75, margin: float = 1.0,
                 scale_margins: Sequence[float] = (1.0, 3.0)):
        for name, value, least in (("n_corrections", n_corrections, 2),
                                   ("segment_length", segment_length, 1),
                                   ("n_ranked", n_ranked, 2)):
            check_integer(value, name, least)
        self.library = library
        self.n_corrections = int(n_corrections)
        self.segment_length = int(segment_length)
        self.proxies = None if proxies is None else np.asarray(proxies, dtype=float)
        self.n_ranked = int(n_ranked)
        self.rating_quantiles = tuple(rating_quantiles)
        self.binary_quantile = float(binary_quantile)
        self.margin = float(margin)
        self.scale_margins = tuple(scale_margins)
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
            raise ValueError(f"off: time: got {time}; allowed: a stop time in 0..{len(trajectory)}")
        held = trajectory.cells[time]
        return Walk(trajectory.cells[: time + 1] + (held,) * (len(trajectory) - time))

    def trajectories_for(self, utterance: Hashable) -> list[Walk]:
        if not isinstance(utterance, str) or utterance not in self._utterances:
            raise ValueError(f"utterance: got {utterance!r}; allowed: one of {self.utterances()}")
        return [self._walks[index] for index in self._utterances[utterance]]

    def optimal_trajectory(self, reward: np.ndarray) -> Walk:
        """The library path best under ``reward`` (the first of ties)."""
        return self._walks[int(np.argmax(self.library.features @ np.asarray(reward, float)))]

    # -- the QuerySet protocol --

    @property
    def features(self) -> np.ndarray:
        """The library's trajectory features (comparisons and demonstrations)."""
        return self.library.features

    def queries(self, kind: str, belief, beta: float) -> list:
        """The candidate queries of ``kind`` (besides comparisons and demonstrations) under
        ``belief`` (whose posterior-mean reward plans the robot's path)."""
        if kind not in GROUNDED_KINDS:
            raise ValueError(f"kinds: {kind!r} is not grounded by a gridworld query set; "
                             f"allowed: {', '.join(GROUNDED_KINDS)}")
        return _kind_queries(kind, self, self.robot_trajectory(belief), beta, self.proxies)

    # -- what the queries need besides --

    def robot_trajectory(self, belief) -> Walk:
        """The robot's plan: the library path best under the posterior-mean reward."""
        return self.optimal_trajectory(belief.mean())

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
    """The candidate queries of one kind besides comparisons and demonstrations: the kind's
    :class:`rrc.feedback.Feedback` constructor (:func:`rrc.kinds.kind_constructor`) over
    ``env``, called with the arguments this query set gives it (:func:`_arguments`).

    One exception: the language query is the environment's (its utterances' groundings
    computed once), read with ``beta``. Off's constructor is called at every stop time and the
    queries are held as one batch (:func:`_off_queries`; D-40).
    """
    if kind == "off":
        return _off_queries(env, robot, beta)
    if kind == "language":
        query = env.language_query
        return [] if query is None else [Feedback(kind, query.choice_features, beta=beta,
                                                  labels=query.labels)]
    if kind == "proxy_reward" and proxies is None:
        raise ValueError("proxies: proxy_reward candidates need proxy rewards; allowed: "
                         "GridFeedbackEnvironment(..., proxies=array (proxy, feature))")
    constructor = kind_constructor(kind)
    assert constructor is not None  # every kind of GROUNDED_KINDS is a built-in one
    build = getattr(Feedback, constructor)
    return [build(env, *arguments, beta=beta, **options)
            for arguments, options in _arguments(kind, env, robot, proxies)]


BEYOND_TABLE_1 = tuple(kind for kind in GROUNDED_KINDS if kind not in TABLE_1)
"""The kinds beyond the paper's Table 1 a query set grounds (D-29; :mod:`rrc.kinds`)."""


def _off_queries(env: GridFeedbackEnvironment, robot: Walk, beta: float) -> list:
    """:meth:`rrc.feedback.Feedback.off` at every stop time 1 .. moves - 1, as one batch over
    one table: row 0 the robot's path (continue), row ``time`` the path stopped after ``time``
    moves and held, so that query ``time``'s choices are ``(time, 0)`` (what a reader of the
    batch's ``shown`` takes for the stop time)."""
    queries = [Feedback.off(env, robot, time, beta=beta) for time in range(1, len(robot))]
    if not queries:
        return []
    times = np.arange(1, len(robot))
    groundings = np.stack([queries[0].choice_features[1],
                           *(query.choice_features[0] for query in queries)])
    return [QueryBatch("off", np.stack([times, np.zeros_like(times)], axis=1), groundings,
                       beta=beta)]


def _arguments(kind: str, env: GridFeedbackEnvironment, robot: Walk,
               proxies: np.ndarray | None) -> list[tuple[tuple, dict]]:
    """``(arguments, options)`` of each query of ``kind`` over the robot's path (D-21; beyond
    Table 1, D-29 and the module docstring): what its constructor takes besides ``env``."""
    if kind == "correction":
        return [((robot,), {})]
    if kind == "proxy_reward":
        return [((proxies,), {})]
    if kind == "credit_assignment":  # stretches of segment_length moves (or the whole path)
        return [((robot, min(env.segment_length, len(robot))), {})]
    if kind == "reward_punishment":  # against the whole library
        return [((robot, env.all_trajectories()), {})]
    nearest = env.deformations(robot)  # the robot's path, then the library paths nearest to it
    others = [walk for walk in env.all_trajectories() if walk.cells != robot.cells]
    if not others:
        return []
    settings: dict[str, dict] = {"rating": {"quantiles": env.rating_quantiles},
                                 "binary": {"quantile": env.binary_quantile},
                                 "weak_comparison": {"margin": env.margin},
                                 "scale": {"margins": env.scale_margins}}
    options = settings.get(kind, {})
    if kind == "ranking":
        arguments: tuple = (nearest[: env.n_ranked],)
    elif kind in ("rating", "binary"):
        arguments = (robot, others)
    elif kind in ("weak_comparison", "scale"):
        arguments = (nearest[:2],)
    else:  # set_valued: the robot's path, or one of the others
        arguments = ([robot, *others], [[0], list(range(1, len(others) + 1))])
    return [(arguments, options)]
