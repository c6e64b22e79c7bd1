"""The adaptive robot's config: its schema, its validation and its resource estimate."""

from __future__ import annotations

from pydantic import Field

from pipelines.framework import Resources, validator
from pipelines.lava_scenes import LavaExperiment, beta0_star_values, lava_resources

FIGURE = "fig6_adaptive"


class Config(LavaExperiment):
    feedback_rounds: int = Field(ge=1)
    concentration_rounds: int = Field(ge=1)
    n_sequences: int = Field(ge=1)


validate = validator(Config)


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): every sequence's joint posterior
    over (beta_0, reward) after every event, for every (beta_0*, r*)."""
    memory, work = lava_resources(config, config.n_ground_truths)
    events = len(config.scenes) * max(config.feedback_rounds, config.concentration_rounds)
    grid, n = config.robot.beta0_grid.num, config.reward_space.n
    joint = config.n_sequences * grid * n
    memory += 8.0 * (3 * joint + config.n_sequences * events * grid)
    tasks = len(beta0_star_values(config)) * config.n_ground_truths
    return Resources(memory * max(1, config.n_jobs), work + tasks * events * joint, (
        "n_sequences", "reward_space.n", "robot.beta0_grid.num", "env.horizon",
        "n_ground_truths", "feedback_rounds", "concentration_rounds", "human.beta0_star"))
