"""What the lava figures (fig5, fig6, fig6_adaptive, fig6_scenes) share: the schema of their
``env`` option (conf/env/lava_paper.yaml), the robots' beta_0 grid, the ground truths r* and the
tasks' shared context, and Figure 5's scenes and held-out layouts as constants
(:func:`figure5_scenes`, :func:`held_out_layouts`, the same as conf/env/lava_paper.yaml's).

Not a pipeline: the pipelines import it, so that none imports another. The scenes and layouts
themselves are built by the library: ``instantiate`` of the ``env`` node calls
``rrc.envs.gridworld.lava.make_lava`` on the config's plain values.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from hydra.utils import instantiate
from pydantic import Field, model_validator

from pipelines.framework import (
    Base,
    Beta,
    ConfigError,
    Group,
    Schema,
    at_most,
    library_default,
    ordered,
)
from pipelines.groups import RewardSpace2D, build_reward_space, draw_ground_truths
from rrc.envs.gridworld import lava
from rrc.misspecification import (
    DECISION_RULES,
    event_sequence_curves,
    expected_regret_under_rule,
    misspecification_curves,
)

PAPER_BETA0_STAR = (0.0, 2.5, 5.0, 7.5)
"""The four columns beta_0* of Figure 6."""


# --- schemas ----------------------------------------------------------------------------------


Waypoints = list[Annotated[list[int], Field(min_length=2, max_length=2)]]
"""(row, col) cells joined by straight row or column segments."""


class LavaScene(Schema):
    map: list[str] = Field(min_length=1)
    robot: Waypoints
    stop_step: int = Field(ge=0)
    corrections: list[Waypoints] = Field(min_length=1)


class Lava(Group):
    """The lava world, an ``env`` option (conf/env/lava_paper.yaml): every map and path builds."""

    target: Literal["rrc.envs.gridworld.lava.make_lava"] = Field(alias="_target_")
    horizon: int = Field(ge=1)
    goal_scale: float = Field(gt=0.0)
    scenes: dict[str, LavaScene] = Field(min_length=1)
    held_out: dict[str, list[str]] = Field(min_length=1)

    @model_validator(mode="after")
    def _builds(self):
        try:
            lava.make_lava(**self.model_dump(exclude={"target"}))
        except ValueError as error:
            message = str(error)
            if "; allowed:" not in message:
                message += ("; allowed: maps, paths and corrections that fit the grid and the "
                            "horizon (conf/env/lava_paper.yaml)")
            raise ConfigError(message) from None
        return self


class Beta0Grid(Schema):
    """``numpy.linspace(start, stop, num)``, within +/- BETA_MAX."""

    start: Beta
    stop: Beta = Field(gt=0.0)
    num: int = Field(ge=2)

    order = ordered("start", "stop")


class Robot(Schema):
    beta0_grid: Beta0Grid
    decision_rule: Literal[DECISION_RULES] = library_default(  # how the robot acts (D-18)
        "rule", expected_regret_under_rule, misspecification_curves, event_sequence_curves)


class Human(Schema):
    beta0_star: Beta | Annotated[list[Beta], Field(min_length=1)]  # one job, or all
    beta_off: Beta                 # D-12
    beta_correction: Beta          # D-12


class LavaExperiment(Base):
    """The keys fig6 and fig6_adaptive share: reward space, human, robot grid, scenes, r*."""

    env: Lava
    reward_space: RewardSpace2D  # the lava world's goal and lava features (D-10)
    human: Human
    robot: Robot
    scenes: list[str] = Field(min_length=1)
    n_ground_truths: int = Field(ge=1)

    sizes = at_most(("n_ground_truths", "reward_space.n"))

    @model_validator(mode="after")
    def _known_scenes(self):
        for index, name in enumerate(self.scenes):
            if name not in self.env.scenes:
                raise ConfigError(f"scenes[{index}]: got {name!r}; allowed: one of "
                                  f"{', '.join(self.env.scenes)} (env.scenes)")
        return self


# --- Figure 5's scenes and held-out layouts --------------------------------------------------


_FIGURE5_MAPS = {
    "every_correction_crosses_lava": (
        "...L...",
        "..LLL..",
        "S.LLL.G",
        "..LLL..",
        "...L...",
    ),
    "a_correction_avoids_lava": (
        ".......",
        "..LLL..",
        "S.LLL.G",
        "..LLL..",
        ".......",
    ),
}
FIGURE5_ROBOT = ((2, 0), (2, 6))
FIGURE5_STOP_STEP = 1
FIGURE5_CORRECTIONS = (
    ((2, 0), (2, 1), (0, 1), (0, 5), (2, 5), (2, 6)),  # over the top row
    ((2, 0), (2, 1), (4, 1), (4, 5), (2, 5), (2, 6)),  # along the bottom row
    ((2, 0), (2, 1), (1, 1), (1, 5), (2, 5), (2, 6)),  # a tight detour through the block's edge
)
FIGURE5_HORIZON = 12

_HELD_OUT_MAPS = {
    "wall_of_one": ("...L...", "...L...", "S..L..G", "...L...", "...L..."),
    "wall_of_two": ("..LL...", "..LL...", "S.LL..G", "..LL...", "..LL..."),
    "gap_beyond_horizon": ("S..L..G", "...L...", "...L...", "...L...", "......."),
    "avoidable_block": (".......", "S.LL...", "..LL...", "..LL..G", "......."),
}


def figure5_scenes() -> dict[str, lava.Scene]:
    """The two scenes of Figure 5, keyed by name (conf/env/lava_paper.yaml holds the same).

    They share a 5 x 7 grid, the start on the left and the goal on the right, the robot driving
    straight through a 3 x 3 lava block (3 lava steps) and stopping, when turned off, one cell
    after the start (progress 1/6, no lava):

    - ``every_correction_crosses_lava``: the block has spurs to the top and bottom rows, so the
      detours over the top and bottom rows cross one lava cell and the tight detour crosses
      three. Off beats the best correction exactly when ``-w_lava > 5/6 w_goal``: for a human
      who dislikes lava this strongly, turning the robot off is the rational meta-choice.
    - ``a_correction_avoids_lava``: no spurs, so the top and bottom detours are lava-free and
      reach the goal; correcting is the rational meta-choice for every reward with
      ``w_goal > 0`` and ``w_lava < 0``.
    """
    return {
        name: lava.scene_from_spec(
            name, rows, FIGURE5_HORIZON, FIGURE5_ROBOT, FIGURE5_STOP_STEP, FIGURE5_CORRECTIONS
        )
        for name, rows in _FIGURE5_MAPS.items()
    }


def held_out_layouts() -> list[lava.LavaLayout]:
    """The held-out layouts on which Figures 5 and 6 measure regret (conf/env/lava_paper.yaml
    holds the same): lava walls of thickness one and two, a wall whose gap lies beyond the
    horizon, and an avoidable block. Each puts the "cross or stop short" threshold of
    ``-w_lava / w_goal`` elsewhere, so the regret depends on how well the feedback pinned down
    that ratio."""
    return [
        lava.layout_from_rows(name, rows, FIGURE5_HORIZON) for name, rows in _HELD_OUT_MAPS.items()
    ]


# --- the lava config group ---------------------------------------------------------------------


def build_lava(config) -> tuple[dict[str, lava.Scene], list[lava.LavaLayout]]:
    """The scenes of ``env.scenes`` (keyed by name) and the layouts of ``env.held_out``, on
    which regret is measured: ``instantiate`` of the ``env`` option."""
    return instantiate(config.env.node(), _convert_="all")


# --- Figure 6's experiment ---------------------------------------------------------------------


def beta0_star_values(config) -> list[float]:
    """``human.beta0_star`` as a list: a number (one multirun job) or a list (one run)."""
    value = config.human.beta0_star
    return [float(v) for v in (value if isinstance(value, list) else [value])]


def beta0_grid(config) -> np.ndarray:
    """The robots' beta_0: ``numpy.linspace(start, stop, num)`` of ``robot.beta0_grid``."""
    spec = config.robot.beta0_grid
    return np.linspace(float(spec.start), float(spec.stop), int(spec.num))


def true_reward_indices(config) -> np.ndarray:
    """Indices of the ground truths r*: the same for every job of a sweep over beta_0*.

    Drawn from the root ``SeedSequence(seed)`` (the tasks use its spawned children), so a
    multirun's jobs share the r* and each column of the figure averages over the same rewards.
    """
    return draw_ground_truths(config.reward_space.n, config.n_ground_truths, config.seed,
                              sort=True)


@dataclass(frozen=True, eq=False)
class LavaContext:
    """What the tasks of a lava figure share, derived from the config alone.

    Attributes
    ----------
    rewards : ndarray, shape (reward, 2)
    types : dict of str -> list of Feedback
        Each scene's feedback types (off and correction, unanswered).
    true_indices : ndarray of int, shape (true,)
        The ground truths r*.
    regret : ndarray, shape (true, reward)
        The held-out regret rows of the ground truths.
    beta0_grid : ndarray, shape (beta0,)
    """

    rewards: np.ndarray
    types: dict
    true_indices: np.ndarray
    regret: np.ndarray
    beta0_grid: np.ndarray


def lava_resources(config, n_truths: int, answers: int = 8) -> tuple[float, float]:
    """``(memory, work)`` of what every lava figure computes: planning every reward in every
    held-out layout (a policy per step, cell and reward) and the posteriors after every answer
    on the beta_0 grid, for the r* (:mod:`pipelines.framework.resources`)."""
    n, grid, env = config.reward_space.n, config.robot.beta0_grid.num, config.env
    cells = max(len(rows) * len(rows[0]) for rows in env.held_out.values())
    planning = env.horizon * cells * n * 5
    posteriors = grid * n * answers
    memory = 8.0 * (env.horizon * cells * n + n * n + 3 * posteriors + grid * n_truths * answers)
    return memory, len(env.held_out) * planning + posteriors * n_truths


def lava_context(config) -> LavaContext:
    """Everything the tasks share, derived from the config alone: rewards, each scene's
    feedback types, the held-out regret matrix rows of the ground truths, the beta_0 grid."""
    rewards = build_reward_space(config)
    scenes, held_out = build_lava(config)
    types = {
        name: lava.feedback_types(
            scenes[name], float(config.human.beta_off), float(config.human.beta_correction)
        )
        for name in config.scenes
    }
    indices = true_reward_indices(config)
    regret = lava.regret_matrix(held_out, rewards)
    return LavaContext(rewards=rewards, types=types, true_indices=indices,
                       regret=regret[indices], beta0_grid=beta0_grid(config))
