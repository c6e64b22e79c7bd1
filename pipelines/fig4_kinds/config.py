"""fig4_kinds' config: its schema, its validation and its resource estimate."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AfterValidator, Field

from pipelines.framework import (
    Base,
    Beta,
    Resources,
    at_most,
    checked_by,
    distinct,
    validator,
)
from pipelines.groups import (
    CredibleMass,
    Grounding,
    MaxCandidates,
    RewardSpace3D,
    RGBWorlds,
    Trajectories,
)
from rrc.envs.gridworld.feedback import GROUNDED_KINDS
from rrc.selection import InformationGain

FIGURE = "fig4_kinds"
DECISION = "all_kinds_decision"
"""The decision-aware method (D-30): all kinds, by the expected reduction in plan regret."""
METHODS = ("demonstrations", "comparisons", "both", "all_kinds", DECISION)
ALL_KINDS_METHODS = ("all_kinds", DECISION)
"""The methods that ask among every kind of ``all_kinds``."""
DECISION_PLANS = ("held_out", "training")
METRICS = ("volume", "max_regret", "avg_regret", "entropy")


Methods = Annotated[list[Literal[METHODS]], Field(min_length=1), AfterValidator(distinct)]
Kinds = Annotated[list[Literal[GROUNDED_KINDS]], Field(min_length=1), AfterValidator(distinct)]


class Config(Base):
    env: RGBWorlds
    reward_space: RewardSpace3D  # the gridworld's RGB features
    trajectories: Trajectories
    query_sets_per_world: int = Field(ge=1)
    held_out_sets_per_world: int = Field(ge=1)
    n_ground_truths: int = Field(ge=1)
    iterations: int = Field(ge=1)
    beta: Beta
    methods: Methods
    all_kinds: Kinds
    costs: dict[Literal[GROUNDED_KINDS], Annotated[float, Field(ge=0.0)]] = {}
    max_candidates: MaxCandidates
    min_weight: float
    credible_mass: CredibleMass
    decision_plans: Literal[DECISION_PLANS]
    grounding: Grounding

    min_weight_range = checked_by("min_weight", InformationGain)
    sizes = at_most(("query_sets_per_world", "env.n_pairs"),
                    ("held_out_sets_per_world", "env.n_pairs"),
                    ("n_ground_truths", "reward_space.n"),
                    ("grounding.proxy_count", "reward_space.n"))


validate = validator(Config)


PLANS_PER_SET_SHARE = 0.1
"""Distinct optimal trajectories of a plan set per reward of the space, roughly (for the
estimate)."""


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): the trajectory libraries with
    their paths and the values of a query set (memory), planning and every kind's candidates over
    every query set at every iteration (work)."""
    n, env, sizes = config.reward_space.n, config.env, config.trajectories
    horizon = env.height + env.width + sizes.detour
    cells = (env.height + 2) * (env.width + 2)
    trajectories = n * (1 + sizes.noisy_per_reward)
    query_sets = config.query_sets_per_world * env.n_train
    memory = 8.0 * (query_sets * trajectories * (horizon + 4) + n * trajectories
                    + 256 * (horizon + 1) * cells)
    planning = (query_sets + config.held_out_sets_per_world * env.n_test) * n * horizon * cells
    answers = trajectories + config.max_candidates**2 + trajectories * horizon
    selection = len(config.methods) * config.n_ground_truths * config.iterations * query_sets * (
        n * answers)
    # the decision-aware method: every answer's posterior against every plan of every plan set
    # (the distinct optimal trajectories of a set, PLANS_PER_SET_SHARE of the rewards' count)
    plan_sets = (config.held_out_sets_per_world * env.n_test if config.decision_plans ==
                 "held_out" else query_sets)
    decision = config.methods.count(DECISION) * config.n_ground_truths * config.iterations * (
        query_sets * n * answers * plan_sets * max(1.0, PLANS_PER_SET_SHARE * n))
    return Resources(memory * max(1, config.n_jobs), planning + selection + decision, (
        "reward_space.n", "iterations", "max_candidates", "n_ground_truths",
        "query_sets_per_world", "trajectories.noisy_per_reward", "env.height", "env.width"))
