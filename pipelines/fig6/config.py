"""Figure 6's config: its schema, its validation and its resource estimate."""

from __future__ import annotations

from typing import Literal

from pipelines.framework import Resources, validator
from pipelines.lava_scenes import LavaExperiment, beta0_star_values, lava_resources

FIGURE = "fig6"
EVENTS = ("each_scene", "all_scenes")
"""``events``: one feedback event per scene, each its own experiment (the formula of Appendix
D.3, the default), or one human who gives one event in every scene, combined by Eq. 6."""


class Config(LavaExperiment):
    events: Literal[EVENTS]


validate = validator(Config)


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): planning, the posteriors on the
    beta_0 grid, and the KL and expected regret of every r* at every beta_0* and scene."""
    memory, work = lava_resources(config, config.n_ground_truths)
    columns = len(beta0_star_values(config)) * len(config.scenes)
    curves = columns * config.n_ground_truths * config.robot.beta0_grid.num * (
        config.reward_space.n * 8)
    return Resources(memory * max(1, config.n_jobs), work + curves, (
        "reward_space.n", "robot.beta0_grid.num", "env.horizon", "n_ground_truths",
        "human.beta0_star", "scenes"))
