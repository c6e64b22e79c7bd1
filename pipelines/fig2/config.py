"""Figure 2's config: its schema, its validation and its resource estimate."""

from __future__ import annotations

from pydantic import Field, model_validator

from pipelines.framework import Base, ConfigError, Resources, Schema, validator
from pipelines.groups import ArmScene, Joints, RewardSpace3D, Vector3

FIGURE = "fig2"


class Optimizer(Schema):
    n_waypoints: int = Field(ge=3)
    pool_thetas: int = Field(ge=1)
    max_iterations: int = Field(ge=1)
    feature_tolerance: float = Field(gt=0.0)
    detours: list[Joints] = []  # joint offsets in radians


class Environments(Schema):
    """conf/env/arm/: at least one training and one test scene."""

    training: dict[str, ArmScene] = Field(min_length=1)
    test: dict[str, ArmScene] = Field(min_length=1)


class Config(Base):
    reward_space: RewardSpace3D  # the arm's three cost features
    environments: Environments
    proxy: Vector3
    optimizer: Optimizer

    @model_validator(mode="after")
    def _proxy(self):
        if min(self.proxy) < 0 or not any(self.proxy):
            raise ConfigError(f"proxy: got {self.proxy}; allowed: 3 non-negative weights, not "
                              "all 0")
        return self


validate = validator(Config)


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): the pools and the improvement
    queries' comparison of every pair of pooled trajectories under every theta (memory), the
    trajectory optimizations (work)."""
    optimizer = config.optimizer
    environments = len(config.environments.training) + len(config.environments.test)
    pool = optimizer.pool_thetas * (1 + len(optimizer.detours))  # at most one per optimization
    n = config.reward_space.n
    memory = n * pool * pool + 8.0 * (n * pool + environments * pool * pool)
    optimizations = environments * pool * optimizer.n_waypoints * optimizer.max_iterations * 7
    return Resources(memory, optimizations * 100 + n * pool * pool * environments, (
        "optimizer.pool_thetas", "optimizer.max_iterations", "optimizer.n_waypoints",
        "optimizer.detours", "reward_space.n"))
