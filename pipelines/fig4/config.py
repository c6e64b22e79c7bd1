"""Figure 4's config: its schema, its validation and its resource estimate."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AfterValidator, Field

from pipelines.framework import (
    Base,
    Beta,
    Resources,
    Schema,
    at_most,
    checked_by,
    distinct,
    validator,
)
from pipelines.gridworlds import METHODS
from pipelines.groups import (
    CredibleMass,
    Human,
    MaxCandidates,
    RationalHuman,
    RewardSpace3D,
    RGBWorlds,
    Scorer,
    Trajectories,
)
from rrc.selection import InformationGain

FIGURE = "fig4"
METRICS = ("volume", "diameter", "max_regret", "avg_regret")


class Soft(Schema):
    """conf/soft/appendix_c.yaml (``soft=none`` leaves ``soft`` empty: no soft runs)."""

    beta: Beta
    min_weight: float
    selection: Scorer
    human: Human
    n_ground_truths: int = Field(ge=1)
    max_candidates: MaxCandidates
    credible_mass: CredibleMass

    min_weight_range = checked_by("min_weight", InformationGain)


class Config(Base):
    env: RGBWorlds
    reward_space: RewardSpace3D  # the gridworld's RGB features
    selection: Scorer
    human: RationalHuman  # the hard runs' constraint update assumes a perfectly rational human
    soft: Soft | Annotated[dict, Field(max_length=0)] | None = None  # soft=none: an empty node
    trajectories: Trajectories
    n_ground_truths: int = Field(ge=1)
    iterations: int = Field(ge=1)
    methods: Annotated[list[Literal[METHODS]], Field(min_length=1),
                       AfterValidator(distinct)]
    max_candidates: MaxCandidates

    sizes = at_most(("n_ground_truths", "reward_space.n"),
                    ("soft.n_ground_truths", "n_ground_truths"))


validate = validator(Config)


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): the trajectory sets and the
    values of a set over the rewards (memory), planning and the selections over every query set at
    every iteration of every task (work)."""
    n, env, sizes = config.reward_space.n, config.env, config.trajectories
    horizon = env.height + env.width + sizes.detour
    cells = (env.height + 2) * (env.width + 2)
    trajectories = n * (1 + sizes.noisy_per_reward)  # at most one per rollout
    query_sets = env.n_pairs * env.n_train
    soft_runs = config.soft.n_ground_truths if config.soft else 0
    tasks = len(config.methods) * (config.n_ground_truths + soft_runs)
    memory = 8.0 * (trajectories * (horizon + 4) + n * trajectories + 256 * (horizon + 1) * cells)
    planning = env.n_pairs * (env.n_train + env.n_test) * n * horizon * cells
    selection = tasks * config.iterations * query_sets * n * (
        trajectories + config.max_candidates**2)
    return Resources(memory * max(1, config.n_jobs), planning + selection, (
        "reward_space.n", "iterations", "max_candidates", "n_ground_truths",
        "trajectories.noisy_per_reward", "trajectories.detour", "env.height", "env.width",
        "env.n_pairs"))
