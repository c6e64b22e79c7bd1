"""The config groups that mirror ``rrc/``: their schemas and how their objects are built.

Each option of ``conf/reward_space/``, ``conf/env/``, ``conf/selection/`` and ``conf/human/``
has a ``_target_`` (an ``rrc`` function or class) built by ``hydra.utils.instantiate``; what
the library needs at run time and a config cannot hold (a seeded generator, the reward r*)
the pipeline passes in, the option being ``_partial_``. Each option has a schema here (a
:class:`~pipelines._validation.Schema`) whose ``_target_`` field names the targets it accepts; a
pipeline's schema names the options it takes as a union of them (``RewardSpace3D``,
``Scorer``, ``Human``, ...), told apart by ``_target_``. A pipeline never imports another
pipeline: what two of them share lives here.
"""

from __future__ import annotations

import functools
import inspect
from typing import Annotated, Literal

import numpy as np
from hydra.utils import instantiate
from pydantic import AfterValidator, Field, model_validator

from pipelines._tasks import lookup
from pipelines._validation import ConfigError, Schema, exactly
from rrc.envs.arm_kinematics import within_joint_limits
from rrc.envs.gridworld import COLOURINGS

# --- reward_space ------------------------------------------------------------------------------


class Sphere(Schema):
    """A fixed 3-D space: conf/reward_space/sphere.yaml or octant.yaml."""

    target: Literal["rrc.reward_space.fibonacci_sphere", "rrc.reward_space.octant"] = Field(
        alias="_target_")
    n: int = Field(ge=3)


class Circle(Sphere):
    """conf/reward_space/circle.yaml (2-D)."""

    target: Literal["rrc.reward_space.circle"] = Field(alias="_target_")


class Sampled3(Schema):
    """conf/reward_space/sampled.yaml with ``dimension=3``."""

    target: Literal["rrc.reward_space.sphere_samples"] = Field(alias="_target_")
    partial: bool = Field(True, alias="_partial_")
    n: int = Field(ge=3)
    dimension: Literal[3] = 3


class Sampled2(Sampled3):
    """conf/reward_space/sampled.yaml with ``dimension=2``."""

    dimension: Literal[2] = 2


RewardSpace3D = Annotated[Sphere | Sampled3, Field(discriminator="target")]
"""A ``reward_space`` option of three features (sphere, octant, sampled with dimension=3)."""
RewardSpace2D = Annotated[Circle | Sampled2, Field(discriminator="target")]
"""A ``reward_space`` option of two features (circle, sampled with dimension=2)."""


def build_reward_space(cfg) -> np.ndarray:
    """``rewards[reward, feature]`` of ``cfg.reward_space``; a sampled space draws from its own
    stream of the run's seed (``SeedSequence([seed, 1])``)."""
    space = instantiate(lookup(cfg, "reward_space", plain=False))
    if isinstance(space, functools.partial):
        space = space(rng=np.random.default_rng(np.random.SeedSequence([int(cfg.seed), 1])))
    return np.asarray(space, dtype=float)


def draw_ground_truths(n_rewards: int, count: int, seed: int, *, stream: int | None = None,
                       sort: bool = False) -> np.ndarray:
    """The ground-truth rewards r*: ``count`` distinct indices of a space of ``n_rewards``.

    The one way every figure draws them: without replacement from
    ``default_rng(SeedSequence(seed))``, or from the child stream ``SeedSequence([seed,
    stream])`` when ``stream`` is given; in the order drawn, or sorted. The RGB-gridworld
    figures use stream 4 in the order drawn (the Fibonacci sphere is ordered by height, so the
    first few of a sorted list, the soft runs' r*, would all lie near one pole); the lava
    figures use the root stream, sorted (the tasks use the root's spawned children, and every
    job of a sweep over beta_0* shares the r*). Both are kept so that every published table
    stays the same.
    """
    entropy = int(seed) if stream is None else [int(seed), int(stream)]
    rng = np.random.default_rng(np.random.SeedSequence(entropy))
    indices = rng.choice(int(n_rewards), size=int(count), replace=False)
    return np.sort(indices) if sort else indices


# --- selection and human -------------------------------------------------------------------------


class HardVolumeRemoval(Schema):
    target: Literal["rrc.selection.HardVolumeRemoval"] = Field(alias="_target_")
    worst_case_kinds: list[str] = ["comparison"]


class SoftScorer(Schema):
    target: Literal["rrc.selection.InformationGain", "rrc.selection.SoftVolumeRemoval"] = Field(
        alias="_target_")
    min_weight: float = Field(0.0, ge=0.0, le=1e-3)


class RandomScorer(Schema):
    target: Literal["rrc.selection.RandomScorer"] = Field(alias="_target_")
    partial: bool = Field(True, alias="_partial_")


Scorer = Annotated[HardVolumeRemoval | SoftScorer | RandomScorer, Field(discriminator="target")]
"""A ``selection`` option (conf/selection/)."""


class RationalHuman(Schema):
    target: Literal["rrc.learning.RationalHuman"] = Field(alias="_target_")
    partial: bool = Field(True, alias="_partial_")


class BoltzmannHuman(RationalHuman):
    target: Literal["rrc.learning.BoltzmannHuman"] = Field(alias="_target_")
    beta: float = Field(gt=0.0)


Human = Annotated[RationalHuman | BoltzmannHuman, Field(discriminator="target")]
"""A ``human`` option (conf/human/)."""


def _with_rng(built, rng: np.random.Generator, **keywords):
    """Call a ``_partial_`` object with ``keywords``, and ``rng`` when its target takes one."""
    if not isinstance(built, functools.partial):
        return built
    if "rng" in inspect.signature(built.func).parameters:
        keywords["rng"] = rng
    return built(**keywords)


def build_scorer(node, rng: np.random.Generator):
    """The scorer of a ``selection`` option (a random scorer draws from ``rng``)."""
    return _with_rng(instantiate(node), rng)


def build_human(node, reward: np.ndarray, rng: np.random.Generator):
    """The simulated human of a ``human`` option, with reward weights r* (``reward``)."""
    return _with_rng(instantiate(node), rng, reward=reward)


class Trajectories(Schema):
    """The trajectory sets of the RGB worlds (Figure 4 and fig4_kinds; D-7, D-9)."""

    detour: int = Field(ge=0)
    noise_scale: float = Field(ge=0.0)
    noisy_per_reward: int = Field(ge=0)


# --- env: the RGB worlds (Figures 3 and 4) and the arm scenes (Figure 2) ------------------------


class RGBWorlds(Schema):
    """conf/env/rgb_worlds.yaml."""

    target: Literal["rrc.envs.gridworld.make_gridworlds"] = Field(alias="_target_")
    height: int = Field(ge=2)
    width: int = Field(ge=2)
    n_train: int = Field(ge=1)
    n_test: int = Field(ge=1)
    n_pairs: int = Field(ge=1)
    min_pair_distance: int = Field(ge=0)
    colouring: Literal[COLOURINGS]
    n_regions: int = Field(ge=1)
    smoothness: float = Field(ge=0.0)
    seed: int = Field(ge=0)

    @model_validator(mode="after")
    def _pairs_fit(self):
        if self.min_pair_distance > self.height + self.width - 2:
            raise ConfigError(f"min_pair_distance: got {self.min_pair_distance}; allowed: at "
                              "most height + width - 2")
        pairs = _pair_at_least(self.height, self.width, self.min_pair_distance)
        if self.n_pairs > pairs:
            raise ConfigError(f"n_pairs: got {self.n_pairs}; allowed: at most {pairs}, the "
                              "start-goal pairs at distance >= min_pair_distance on the grid")
        return self


Vector3 = Annotated[list[float], AfterValidator(exactly(3))]
Joints = Annotated[list[float], AfterValidator(exactly(7))]
"""Seven joint angles (or offsets) of the Franka Panda, in radians."""


def _direction(axis: list[float]) -> list[float]:
    if not np.linalg.norm(axis) > 0:
        raise ConfigError(f"got {axis}; allowed: a direction (not the zero vector)")
    return axis


def _within_limits(joints: list[float]) -> list[float]:
    if not within_joint_limits(np.array(joints)):
        raise ConfigError(f"got {joints}; allowed: a configuration within the Franka Panda joint "
                          "limits (rrc.envs.arm_kinematics.JOINT_LOWER/UPPER)")
    return joints


class ArmScene(Schema):
    """An option of conf/env/arm/."""

    target: Literal["rrc.envs.arm_features.ArmEnvironment"] = Field(alias="_target_")
    name: str
    table_height: float
    human_position: Vector3
    human_axis: Annotated[Vector3, AfterValidator(_direction)]
    start: Annotated[Joints, AfterValidator(_within_limits)]
    goal: Annotated[Joints, AfterValidator(_within_limits)]


def _pair_at_least(height: int, width: int, min_distance: int) -> int:
    """Ordered (start, goal) cell pairs at Manhattan distance >= ``min_distance``."""
    row_gaps = np.abs(np.arange(height)[:, None] - np.arange(height)[None, :]).ravel()
    column_gaps = np.abs(np.arange(width)[:, None] - np.arange(width)[None, :]).ravel()
    return int(np.count_nonzero(row_gaps[:, None] + column_gaps[None, :] >= min_distance))


def build_worlds(env):
    """Training and held-out worlds of the ``env`` node (``rrc.envs.gridworld.make_gridworlds``)."""
    return instantiate(env)
