"""The beta-per-kind figure's config: its schema, its validation and its resource estimate."""

from __future__ import annotations

from pydantic import Field

from pipelines.framework import Base, Beta, Resources, Schema, at_most, ordered, validator
from pipelines.groups import RewardSpace3D

FIGURE = "beta_per_kind"


class KindSetting(Schema):
    choices: int = Field(ge=2)  # trajectories per choice set
    beta: Beta                  # the human's true rationality for this kind


class Kinds(Schema):
    comparison: KindSetting
    demonstration: KindSetting


KINDS = tuple(Kinds.model_fields)
"""The kinds compared: the fields of :class:`Kinds`, in their order."""


class BetaGrid(Schema):
    """``numpy.linspace(start, stop, num)``: the robot's betas of every kind."""

    start: Beta
    stop: Beta
    num: int = Field(ge=2)

    order = ordered("start", "stop", strict=True)


class Config(Base):
    reward_space: RewardSpace3D
    n_ground_truths: int = Field(ge=1)
    events_per_kind: int = Field(ge=1)
    kinds: Kinds
    beta_grid: BetaGrid

    sizes = at_most(("n_ground_truths", "reward_space.n"))


validate = validator(Config)


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): the per-kind tables over
    (reward, beta) and each event's likelihood on the grid."""
    n, grid = config.reward_space.n, config.beta_grid.num
    choices = config.kinds.comparison.choices + config.kinds.demonstration.choices
    events = 2 * config.events_per_kind
    return Resources(8.0 * n * grid * (len(KINDS) + choices),
                     config.n_ground_truths * events * n * grid * choices,
                     ("reward_space.n", "beta_grid.num", "events_per_kind", "n_ground_truths"))
