"""FlightPref's config: its schema, its validation and its resource estimate."""

from __future__ import annotations

from typing import Annotated

from pydantic import AfterValidator, Field

from pipelines.framework import Base, Beta, Resources, Schema, distinct, validator

FIGURE = "flightpref"
READINGS = ("action", "reward", "mixed", "regression")
FEATURES = ("arrival", "american", "delta", "jetblue", "southwest", "longest_stop", "stops",
            "price")
PAPER = {"mixed": 0.591, "reward": 0.578, "action": 0.528}
"""The paper's held-out accuracy: full (action + reward), reward-only, action-only."""
TIE = 1e-9
"""Option values within this of the best count as tied (the first of them is picked)."""


class Grounding(Schema):
    min_count: int = Field(ge=1)          # a word or word pair kept if in this many train rounds
    l2_listener: float = Field(ge=0)      # the action listener's ridge penalty (mean loss)
    l2_speaker: float = Field(ge=0)       # the reward speaker's ridge penalty (mean loss)
    ridge: float = Field(gt=0)            # the regression baseline's ridge penalty
    max_iterations: int = Field(ge=1)     # L-BFGS iterations of each fit
    normaliser_utterances: int = Field(ge=2)  # train utterances in the speaker's normaliser


class Config(Base):
    data: str = Field(min_length=1)       # the data folder, relative to the repository
    grounding: Grounding
    beta_action: Beta                     # pi(a | r, C): the speaker's choice among the options
    beta_reward: Annotated[Beta, Field(gt=0)]  # Eq. 1's beta over utterances (1: fitted scale)
    mixture: float = Field(ge=0, le=1)    # lambda: the action reading's weight (nearsightedness)
    levels: Annotated[list[float], Field(min_length=2), AfterValidator(distinct)]
    games: int | None = Field(default=None, ge=1)  # the first eval games (None: all)
    validation: bool = False              # true: train minus a validation split, scored on it
    validation_share: float = Field(default=0.2, gt=0, lt=1)


validate = validator(Config)


def estimate(config: Config) -> Resources:
    """Peak memory and work: the grid's rewards and the normaliser over it."""
    n = len(config.levels) ** len(FEATURES)
    m = config.grounding.normaliser_utterances
    return Resources(8.0 * n * (len(FEATURES) + 8) + 4.0 * 20_000 * m, n * m * 4,
                     ("levels", "grounding.normaliser_utterances"))
