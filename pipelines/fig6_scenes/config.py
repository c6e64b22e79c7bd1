"""Figure 6 across scenes: its config, its validation and its resource estimate."""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import AfterValidator, Field, model_validator

from pipelines.framework import (
    Base,
    Beta,
    ConfigError,
    Resources,
    Schema,
    at_most,
    distinct,
    ordered,
    validator,
)
from pipelines.groups import RewardSpace2D
from pipelines.lava_scenes import Beta0Grid, Lava, lava_resources
from rrc.envs.gridworld import lava
from rrc.misspecification import DECISION_RULES

FIGURE = "fig6_scenes"


class Robot(Schema):
    beta0_grid: Beta0Grid
    decision_rules: Annotated[list[Literal[DECISION_RULES]], Field(min_length=1),
                              AfterValidator(distinct)]


class Human(Schema):
    beta0_star: Beta  # the column this figure studies (0)
    beta_off: Beta
    beta_correction: Beta


class Sizes(Schema):
    """An inclusive range of grid sizes (``random_scene``'s ``rows`` or ``cols``)."""

    low: int
    high: int

    order = ordered("low", "high")


class Generator(Schema):
    """``rrc.envs.gridworld.lava.random_scene``'s arguments: the library checks their values
    (the smallest sizes, the spur probability, each number of corrections against the smallest
    grid), so that its ranges are not written here again."""

    n_scenes: int = Field(ge=1)
    corrections: int | Annotated[list[int], Field(min_length=1)]  # one job, or all
    rows: Sizes
    cols: Sizes
    spur_probability: float

    @model_validator(mode="after")
    def _fits(self):
        listed = isinstance(self.corrections, list)
        for index, count in enumerate(self.corrections if listed else [self.corrections]):
            key = f"corrections[{index}]" if listed else "corrections"
            try:
                lava.random_scene(np.random.default_rng(0), count, rows=(self.rows.low,) * 2,
                                  cols=(self.cols.low,) * 2,
                                  spur_probability=self.spur_probability)
            except ValueError as error:
                raise ConfigError(_generator_key(str(error), key)) from None
        return self


def _generator_key(message: str, corrections: str) -> str:
    """``random_scene``'s error, its argument named by the generator's key (``corrections``:
    the key of the number of corrections it was called with)."""
    argument, _, rest = message.partition(": ")
    if argument == "n_corrections":
        return f"{corrections}: {rest}"
    if argument == "random_scene" and rest.startswith("rows, cols: "):
        return rest
    return message if argument == "spur_probability" else f"{corrections}: {message}"


class Config(Base):
    env: Lava
    reward_space: RewardSpace2D  # the lava world's goal and lava features (D-10)
    human: Human
    robot: Robot
    generator: Generator
    n_ground_truths: int = Field(ge=1)

    sizes = at_most(("n_ground_truths", "reward_space.n"))


validate = validator(Config)


def correction_counts(config: Config) -> list[int]:
    """``generator.corrections`` as a list: a number (one multirun job) or a list (one run)."""
    value = config.generator.corrections
    return [int(v) for v in (value if isinstance(value, list) else [value])]


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): every random scene's KL and
    expected regret for every rule, r* and beta_0."""
    generator, n = config.generator, config.reward_space.n
    memory, work = lava_resources(config, config.n_ground_truths)
    scenes = generator.n_scenes * len(correction_counts(config))
    cells = generator.rows.high * generator.cols.high
    curves = scenes * len(config.robot.decision_rules) * config.n_ground_truths * (
        config.robot.beta0_grid.num * n * 8 + config.env.horizon * cells * n)
    return Resources(memory * max(1, config.n_jobs), work + curves, (
        "generator.n_scenes", "reward_space.n", "robot.beta0_grid.num", "env.horizon",
        "n_ground_truths", "generator.rows.high", "generator.cols.high"))
