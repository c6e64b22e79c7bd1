"""Gridworlds: the RGB worlds of Figure 3 and the lava gridworld of Figures 5 and 6.

- :mod:`rrc.envs.gridworld.world`: the RGB worlds, cells coloured from a seed, start-goal pairs;
- :mod:`rrc.envs.gridworld.planning`: value iteration over a whole reward space at once and the
  trajectory set of a query set, :class:`TrajectoryLibrary`;
- :mod:`rrc.envs.gridworld.feedback`: :class:`GridFeedbackEnvironment`, every kind of feedback
  an RGB query set grounds;
- :mod:`rrc.envs.gridworld.lava`: the lava gridworld, its scenes, feedback types, planning and
  regret.

The package imports the public names of the RGB worlds (``from rrc.envs.gridworld import
make_gridworlds``), of the library of trajectories and of the feedback environment; the lava
gridworld is its own module (``from rrc.envs.gridworld import lava``).
"""

from rrc.envs.gridworld.feedback import GROUNDED_KINDS, GridFeedbackEnvironment
from rrc.envs.gridworld.planning import TrajectoryLibrary, Walk, trajectory_library
from rrc.envs.gridworld.world import (
    GridWorld,
    check_gridworlds,
    colour_field,
    colour_regions,
    make_gridworld,
    make_gridworlds,
    sample_start_goal_pairs,
    start_goal_pair_count,
)

__all__ = [
    "GROUNDED_KINDS",
    "GridFeedbackEnvironment",
    "GridWorld",
    "TrajectoryLibrary",
    "Walk",
    "check_gridworlds",
    "colour_field",
    "colour_regions",
    "make_gridworld",
    "make_gridworlds",
    "sample_start_goal_pairs",
    "start_goal_pair_count",
    "trajectory_library",
]
