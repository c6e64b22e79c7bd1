"""Appendix A's config: its schema, its validation and its resource estimate."""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, model_validator

from pipelines.framework import Base, ConfigError, Resources, Schema, ordered, validator

FIGURE = "appendix_a"


class ValueRange(Schema):
    """A choice set whose values lie in [low, high]."""

    low: float
    high: float

    order = ordered("low", "high", strict=True)


class RandomSet(ValueRange):
    kind: Literal["random"]
    name: str | None = None
    count: int = Field(ge=2)


class LatticeSet(ValueRange):
    kind: Literal["lattice_paths"]
    name: str | None = None
    rows: int = Field(ge=2)
    cols: int = Field(ge=2)


class GridworldSet(Schema):
    kind: Literal["gridworld"]
    name: str | None = None
    height: int = Field(ge=2)
    width: int = Field(ge=2)
    n_regions: int = Field(ge=1)
    detour: int = Field(ge=0)
    reward_count: int = Field(ge=2)
    n_noisy: int = Field(ge=0)
    noise_scale: float = Field(ge=0.0, le=100.0)


class EpsilonGrid(Schema):
    count: int = Field(ge=3)
    log_points: int = Field(ge=0)
    log_min_fraction: float = Field(gt=0.0, lt=0.01)


class MaxentCheck(Schema):
    epsilon_count: int = Field(ge=1)
    low: float = Field(gt=0.0, lt=1.0)
    high: float = Field(gt=0.0, lt=1.0)
    starts: int = Field(ge=1)
    method: Literal["SLSQP", "trust-constr"]

    order = ordered("low", "high", strict=True)


class Tolerances(Schema):
    kl: float = Field(gt=0.0)
    entropy: float = Field(gt=0.0)
    feasibility: float = Field(gt=0.0)
    zero_beta: float = Field(gt=0.0)
    limit_threshold: float = Field(gt=0.0)
ChoiceSet = Annotated[RandomSet | LatticeSet | GridworldSet, Field(discriminator="kind")]


class Config(Base):
    choice_sets: list[ChoiceSet] = Field(min_length=1)
    epsilon_grid: EpsilonGrid
    maxent_check: MaxentCheck
    tolerances: Tolerances

    @model_validator(mode="after")
    def _distinct_names(self):
        names = [spec.name or f"{spec.kind}_{index}"
                 for index, spec in enumerate(self.choice_sets)]
        if len(set(names)) != len(names):
            raise ConfigError(f"choice_sets: names repeat ({names}); allowed: distinct names")
        return self


validate = validator(Config)


def _choice_count(spec) -> int:
    """The number of choices a choice set's builder makes (at most, for a gridworld)."""
    if spec.kind == "random":
        return spec.count
    if spec.kind == "lattice_paths":
        return math.comb(spec.rows + spec.cols - 2, spec.rows - 1)
    return spec.reward_count * (1 + spec.n_noisy)


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): the constrained optimizations of
    Theorem A.1's check, cubic in a choice set's size, and beta(eps) on the grid."""
    check, grid = config.maxent_check, config.epsilon_grid
    sizes = [_choice_count(spec) for spec in config.choice_sets]
    points = grid.count + 2 * grid.log_points
    memory = 8.0 * max(size * size for size in sizes)
    work = sum(check.epsilon_count * check.starts * size**3 + points * size * 60
               for size in sizes)
    return Resources(memory, work, ("choice_sets", "maxent_check.starts",
                                    "maxent_check.epsilon_count", "epsilon_grid.count"))
