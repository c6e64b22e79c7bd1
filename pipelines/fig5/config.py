"""Figure 5's config: its schema, its validation and its resource estimate."""

from __future__ import annotations

from pydantic import Field, model_validator

from pipelines.framework import Base, Beta, ConfigError, Resources, Schema
from pipelines.framework import validator as schema_validator
from pipelines.groups import RewardSpace2D
from pipelines.lava_scenes import Lava, Robot, lava_resources

FIGURE = "fig5"


class LavaHuman(Schema):
    beta_off: Beta            # D-12
    beta_correction: Beta     # D-12


class BeliefPanel(Schema):
    beta0: Beta
    true_angle_deg: float


class Claims(Schema):
    tolerance: float = Field(gt=0.0)


class Config(Base):
    env: Lava
    reward_space: RewardSpace2D  # the lava world's goal and lava features (D-10)
    human: LavaHuman
    robot: Robot
    ground_truth_angles_deg: list[float] | None = Field(None, min_length=1)  # null: every r
    ground_truths_per_task: int = Field(ge=1)
    belief: BeliefPanel
    claims: Claims

    @model_validator(mode="after")
    def _grid_from_zero(self):
        if self.robot.beta0_grid.start != 0:
            raise ConfigError(f"robot.beta0_grid.start: got {self.robot.beta0_grid.start!r}; "
                              "allowed: 0 (the claims compare the two robots at beta_0 = 0)")
        return self


validate = schema_validator(Config)


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): planning, both robots'
    posteriors after every answer, and the expected regret of every r* (every reward without
    angles)."""
    truths = len(config.ground_truth_angles_deg or []) or config.reward_space.n
    memory, work = lava_resources(config, truths)
    regret = config.robot.beta0_grid.num * truths * config.reward_space.n * 8 * 2
    return Resources(memory * max(1, config.n_jobs), work + regret, (
        "reward_space.n", "robot.beta0_grid.num", "env.horizon", "ground_truth_angles_deg"))
