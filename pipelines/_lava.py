"""What the lava figures (fig5, fig6, fig6_adaptive, fig6_scenes) share: the ``lava`` config
group, the robots' beta_0 grid, the ground truths r* and the tasks' shared context.

Not a pipeline: the pipelines import it, so that none imports another. The scenes and layouts
themselves are built by the library (``rrc.envs.lava.scenes_from_specs``,
``layouts_from_maps``) from the config's plain values.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from omegaconf import MISSING

from pipelines._framework import (
    Base,
    ConfigError,
    at_least,
    lookup,
    number,
    one_of,
    options,
)
from pipelines._groups import REWARD_SPACES, build_reward_space, reward_dimension
from rrc.envs import lava
from rrc.misspecification import DECISION_RULES

PAPER_BETA0_STAR = (0.0, 2.5, 5.0, 7.5)
"""The four columns beta_0* of Figure 6."""


# --- schemas ----------------------------------------------------------------------------------


@dataclasses.dataclass
class LavaScene:
    map: list[str] = dataclasses.field(default_factory=list)
    robot: list[Any] = dataclasses.field(default_factory=list)
    stop_step: int = at_least(0)
    corrections: list[Any] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class Lava:
    """The ``lava`` group (conf/lava/)."""

    horizon: int = at_least(1)
    goal_scale: float = number(0.0, open=True)
    scenes: dict[str, LavaScene] = dataclasses.field(default_factory=dict)
    held_out: dict[str, list[str]] = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class Beta0Grid:
    start: float = number()
    stop: float = number(0.0, open=True)
    num: int = at_least(2)


@dataclasses.dataclass
class Robot:
    beta0_grid: Beta0Grid = dataclasses.field(default_factory=Beta0Grid)
    decision_rule: str = one_of(*DECISION_RULES, default="posterior")


@dataclasses.dataclass
class Human:
    beta0_star: Any = MISSING               # a number or a list (beta0_star_values)
    beta_off: float = number()               # D-12
    beta_correction: float = number()        # D-12


@dataclasses.dataclass
class LavaExperiment(Base):
    """The keys fig6 and fig6_adaptive share: reward space, human, robot grid, scenes, r*."""

    lava: Lava = dataclasses.field(default_factory=Lava)
    reward_space: Any = options(REWARD_SPACES)
    human: Human = dataclasses.field(default_factory=Human)
    robot: Robot = dataclasses.field(default_factory=Robot)
    scenes: list[str] = dataclasses.field(default_factory=list)
    n_ground_truths: int = at_least(1)


# --- the lava config group ---------------------------------------------------------------------


def goal_scale(cfg) -> float:
    """``lava.goal_scale``: the factor on the goal-progress feature (1 in the paper's scenes)."""
    return float(lookup(cfg, "lava.goal_scale"))


def build_scenes(cfg) -> dict[str, lava.Scene]:
    """The scenes of ``lava.scenes``, keyed by name."""
    return lava.scenes_from_specs(lookup(cfg, "lava.scenes"), lookup(cfg, "lava.horizon"),
                                  goal_scale(cfg))


def build_held_out(cfg) -> list[lava.LavaLayout]:
    """The layouts of ``lava.held_out``, on which regret is measured."""
    return lava.layouts_from_maps(lookup(cfg, "lava.held_out"), lookup(cfg, "lava.horizon"),
                                  goal_scale(cfg))


def validate_lava(cfg) -> None:
    """What the schemas cannot say about the lava world: a 2-D reward space, scenes and
    corrections present, every map and path builds."""
    if reward_dimension(cfg) != 2:
        raise ConfigError(f"reward_space: {reward_dimension(cfg)}-D; allowed: a 2-D space (the "
                          "lava world's goal and lava features): circle, or sampled with "
                          "dimension=2 (D-10)")
    for key in ("lava.scenes", "lava.held_out"):
        if not lookup(cfg, key):
            raise ConfigError(f"{key}: got {{}}; allowed: at least one (conf/lava/paper.yaml)")
    for name, spec in lookup(cfg, "lava.scenes").items():
        if not spec["corrections"]:
            raise ConfigError(f"lava.scenes.{name}.corrections: got []; allowed: a non-empty "
                              "list")
    try:
        build_scenes(cfg)
        build_held_out(cfg)
    except ValueError as error:
        message = str(error)
        if "; allowed:" not in message:
            message += ("; allowed: maps, paths and corrections that fit the grid and the "
                        "horizon (conf/lava/paper.yaml)")
        raise ConfigError(f"lava: {message}") from None


# --- Figure 6's experiment ---------------------------------------------------------------------


def beta0_star_values(cfg) -> list[float]:
    """``human.beta0_star`` as a list: a number (one multirun job) or a list (one run)."""
    value = lookup(cfg, "human.beta0_star")
    values = value if isinstance(value, list) else [value]
    if not values or not all(isinstance(v, int | float) and not isinstance(v, bool)
                             and 0 <= v < np.inf for v in values):
        raise ConfigError(f"human.beta0_star: got {value!r}; allowed: a number >= 0 or a "
                          "non-empty list of them")
    return [float(v) for v in values]


def beta0_grid(cfg) -> np.ndarray:
    """The robots' beta_0: ``numpy.linspace(start, stop, num)`` of ``robot.beta0_grid``."""
    spec = lookup(cfg, "robot.beta0_grid")
    return np.linspace(float(spec["start"]), float(spec["stop"]), int(spec["num"]))


def validate_beta0_grid(cfg) -> None:
    start, stop = lookup(cfg, "robot.beta0_grid.start"), lookup(cfg, "robot.beta0_grid.stop")
    if stop < start:
        raise ConfigError(f"robot.beta0_grid.stop: got {stop}; allowed: >= start ({start})")


def validate_ground_truths(cfg) -> None:
    n_rewards, n_true = lookup(cfg, "reward_space.n"), lookup(cfg, "n_ground_truths")
    if n_true > n_rewards:
        raise ConfigError(
            f"n_ground_truths: got {n_true}; allowed: at most reward_space.n = {n_rewards}"
        )


def validate_lava_experiment(cfg) -> None:
    """What the schema cannot say: beta_0* values, the grid's ends, scenes, r* against the space."""
    beta0_star_values(cfg)
    validate_beta0_grid(cfg)
    validate_lava(cfg)
    known = list(lookup(cfg, "lava.scenes"))
    scenes = lookup(cfg, "scenes")
    if not scenes:
        raise ConfigError("scenes: got []; allowed: a non-empty list of lava.scenes")
    for index, name in enumerate(scenes):
        if name not in known:
            raise ConfigError(
                f"scenes[{index}]: got {name!r}; allowed: one of {', '.join(known)} (lava.scenes)"
            )
    validate_ground_truths(cfg)


def true_reward_indices(cfg) -> np.ndarray:
    """Indices of the ground truths r*: the same for every job of a sweep over beta_0*.

    Drawn from the root ``SeedSequence(seed)`` (the tasks use its spawned children), so a
    multirun's jobs share the r* and each column of the figure averages over the same rewards.
    """
    rng = np.random.default_rng(np.random.SeedSequence(int(cfg.seed)))
    indices = rng.choice(int(cfg.reward_space.n), size=int(cfg.n_ground_truths), replace=False)
    return np.sort(indices)


def lava_context(cfg) -> dict:
    """Everything the tasks share, derived from the config alone: rewards, each scene's
    feedback types, the held-out regret matrix rows of the ground truths, the beta_0 grid."""
    rewards = build_reward_space(cfg)
    scenes = build_scenes(cfg)
    types = {
        name: lava.feedback_types(
            scenes[name], float(cfg.human.beta_off), float(cfg.human.beta_correction)
        )
        for name in cfg.scenes
    }
    indices = true_reward_indices(cfg)
    regret = lava.regret_matrix(build_held_out(cfg), rewards)
    return {
        "rewards": rewards,
        "types": types,
        "true_indices": indices,
        "regret": regret[indices],
        "beta0_grid": beta0_grid(cfg),
    }
