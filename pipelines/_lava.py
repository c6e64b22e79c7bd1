"""What the lava figures (fig5, fig6, fig6_adaptive, fig6_scenes) share: the ``lava`` config
group, the robots' beta_0 grid, the ground truths r* and the tasks' shared context.

Not a pipeline: the pipelines import it, so that none imports another. The scenes and layouts
themselves are built by the library (``rrc.envs.lava.scenes_from_specs``,
``layouts_from_maps``) from the config's plain values.
"""

from __future__ import annotations

import numpy as np

from pipelines._framework import (
    ConfigError,
    lookup,
    require_keys,
    require_non_empty,
    require_number,
    require_numbers,
    require_one_of,
    require_positive,
    require_positive_int,
    require_range,
)
from rrc.envs import lava
from rrc.misspecification import DECISION_RULES
from rrc.reward_space import circle

PAPER_BETA0_STAR = (0.0, 2.5, 5.0, 7.5)
"""The four columns beta_0* of Figure 6."""
TOP_KEYS = (
    "seed", "n_jobs", "progress", "paths", "lava", "reward_space", "human", "robot", "scenes",
    "n_true_rewards",
)
"""The top-level keys fig6 and fig6_adaptive share."""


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
    """The ``lava`` config group: keys, and every map and path builds."""
    fields = ["horizon", "goal_scale", "scenes", "held_out"]
    require_keys(cfg, "lava", fields, required=fields)
    require_positive_int(cfg, "lava.horizon")
    require_positive(cfg, "lava.goal_scale")
    for name in require_non_empty(cfg, "lava.scenes"):
        key = f"lava.scenes.{name}"
        require_keys(cfg, key, list(lava.SCENE_FIELDS), required=list(lava.SCENE_FIELDS))
        require_non_empty(cfg, f"{key}.corrections")
    require_non_empty(cfg, "lava.held_out")
    try:
        build_scenes(cfg)
        build_held_out(cfg)
    except ValueError as error:
        message = str(error)
        if "; allowed:" not in message:
            message += ("; allowed: maps, paths and corrections that fit the grid and the "
                        "horizon (conf/lava/paper.yaml)")
        raise ConfigError(f"lava: {message}") from None


def validate_decision_rule(cfg, key: str = "decision_rule") -> str:
    """How the robots act on their belief: one of ``rrc.misspecification.DECISION_RULES``."""
    return require_one_of(cfg, key, list(DECISION_RULES))


# --- Figure 6's experiment ---------------------------------------------------------------------


def beta0_star_values(cfg) -> list[float]:
    """``human.beta0_star`` as a list: a number (one multirun job) or a list (one run)."""
    value = lookup(cfg, "human.beta0_star")
    if isinstance(value, int | float) and not isinstance(value, bool):
        return [require_number(cfg, "human.beta0_star")]
    return require_numbers(cfg, "human.beta0_star")


def beta0_grid(cfg) -> np.ndarray:
    """The robots' beta_0: ``numpy.linspace(start, stop, num)`` of ``robot.beta0_grid``."""
    spec = lookup(cfg, "robot.beta0_grid")
    return np.linspace(float(spec["start"]), float(spec["stop"]), int(spec["num"]))


def validate_beta0_grid(cfg) -> None:
    require_keys(cfg, "robot.beta0_grid", ["start", "stop", "num"],
                 required=["start", "stop", "num"])
    start = require_number(cfg, "robot.beta0_grid.start")
    require_range(cfg, "robot.beta0_grid.stop", start, float("inf"))
    num = require_positive_int(cfg, "robot.beta0_grid.num")
    if num < 2:
        raise ConfigError(f"robot.beta0_grid.num: got {num}; allowed: an integer >= 2")


def validate_human(cfg) -> None:
    require_keys(cfg, "human", ["beta0_star", "beta_off", "beta_correction"],
                 required=["beta0_star", "beta_off", "beta_correction"])
    for value in beta0_star_values(cfg):
        if value < 0:
            raise ConfigError(f"human.beta0_star: got {value}; allowed: numbers >= 0")
    require_number(cfg, "human.beta_off")
    require_number(cfg, "human.beta_correction")


def validate_lava_experiment(cfg) -> None:
    """The keys fig6 and fig6_adaptive share: reward space, human, robot grid, scenes, r*."""
    n_rewards = require_positive_int(cfg, "reward_space.n")
    require_keys(cfg, "reward_space", ["n"], required=["n"])
    validate_human(cfg)
    require_keys(cfg, "robot", ["beta0_grid", "decision_rule"], required=["beta0_grid"])
    validate_beta0_grid(cfg)
    validate_lava(cfg)
    known = list(lookup(cfg, "lava.scenes"))
    scenes = require_non_empty(cfg, "scenes")
    for index, name in enumerate(scenes):
        if name not in known:
            raise ConfigError(
                f"scenes[{index}]: got {name!r}; allowed: one of {', '.join(known)} (lava.scenes)"
            )
    n_true = require_positive_int(cfg, "n_true_rewards")
    if n_true > n_rewards:
        raise ConfigError(
            f"n_true_rewards: got {n_true}; allowed: at most reward_space.n = {n_rewards}"
        )


def true_reward_indices(cfg) -> np.ndarray:
    """Indices of the ground truths r*: the same for every job of a sweep over beta_0*.

    Drawn from the root ``SeedSequence(seed)`` (the tasks use its spawned children), so a
    multirun's jobs share the r* and each column of the figure averages over the same rewards.
    """
    rng = np.random.default_rng(np.random.SeedSequence(int(cfg.seed)))
    indices = rng.choice(int(cfg.reward_space.n), size=int(cfg.n_true_rewards), replace=False)
    return np.sort(indices)


def lava_context(cfg) -> dict:
    """Everything the tasks share, derived from the config alone: rewards, each scene's
    feedback types, the held-out regret matrix rows of the ground truths, the beta_0 grid."""
    rewards = circle(int(cfg.reward_space.n))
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
