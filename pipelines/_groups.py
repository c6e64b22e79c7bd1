"""The config groups that mirror ``rrc/``: their schemas and how their objects are built.

Each option of ``conf/reward_space/``, ``conf/env/``, ``conf/selection/`` and ``conf/human/``
has a ``_target_`` (an ``rrc`` function or class) built by ``hydra.utils.instantiate``; what
the library needs at run time and a config cannot hold (a seeded generator, the reward r*)
the pipeline passes in, the option being ``_partial_``. A pipeline's schema names the options it
accepts with ``pipelines._validation.options``, which checks the chosen option against the
schema of its ``_target_``. A pipeline never imports another pipeline: what two of them
share lives here.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect

import numpy as np
from hydra.utils import instantiate
from omegaconf import MISSING

from pipelines._validation import ConfigError, at_least, lookup, number, numbers, one_of
from rrc.envs.gridworld import COLOURINGS

# --- reward_space ------------------------------------------------------------------------------


@dataclasses.dataclass
class RewardSpace:
    _target_: str = MISSING
    n: int = at_least(3)


@dataclasses.dataclass
class SampledSpace(RewardSpace):
    _partial_: bool = True
    dimension: int = at_least(2)


REWARD_SPACES = {
    "rrc.reward_space.fibonacci_sphere": RewardSpace,
    "rrc.reward_space.octant": RewardSpace,
    "rrc.reward_space.circle": RewardSpace,
    "rrc.reward_space.sphere_samples": SampledSpace,
}
_DIMENSION = {"rrc.reward_space.fibonacci_sphere": 3, "rrc.reward_space.octant": 3,
              "rrc.reward_space.circle": 2}


def reward_dimension(cfg) -> int:
    """The dimension of the configured reward space (its feature count)."""
    node = lookup(cfg, "reward_space")
    return _DIMENSION.get(node["_target_"]) or node["dimension"]


def build_reward_space(cfg) -> np.ndarray:
    """``rewards[reward, feature]`` of ``cfg.reward_space``; a sampled space draws from its own
    stream of the run's seed (``SeedSequence([seed, 1])``)."""
    space = instantiate(lookup(cfg, "reward_space", plain=False))
    if isinstance(space, functools.partial):
        space = space(rng=np.random.default_rng(np.random.SeedSequence([int(cfg.seed), 1])))
    return np.asarray(space, dtype=float)


# --- selection and human -------------------------------------------------------------------------


@dataclasses.dataclass
class HardVolumeRemoval:
    _target_: str = MISSING
    worst_case_kinds: list[str] = dataclasses.field(default_factory=lambda: ["comparison"])


@dataclasses.dataclass
class SoftScorer:
    _target_: str = MISSING
    min_weight: float = number(0.0, 1e-3, default=0.0)


@dataclasses.dataclass
class RandomScorer:
    _target_: str = MISSING
    _partial_: bool = True


SCORERS = {
    "rrc.selection.HardVolumeRemoval": HardVolumeRemoval,
    "rrc.selection.InformationGain": SoftScorer,
    "rrc.selection.SoftVolumeRemoval": SoftScorer,
    "rrc.selection.RandomScorer": RandomScorer,
}


@dataclasses.dataclass
class RationalHuman:
    _target_: str = MISSING
    _partial_: bool = True


@dataclasses.dataclass
class BoltzmannHuman(RationalHuman):
    beta: float = number(0.0, open=True)


HUMANS = {"rrc.learning.RationalHuman": RationalHuman,
          "rrc.learning.BoltzmannHuman": BoltzmannHuman}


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


@dataclasses.dataclass
class Trajectories:
    """The trajectory sets of the RGB worlds (Figure 4 and fig4_kinds; D-7, D-9)."""

    detour: int = at_least(0)
    noise_scale: float = number(0.0)
    noisy_per_reward: int = at_least(0)


# --- env: the RGB worlds (Figures 3 and 4) and the arm scenes (Figure 2) ------------------------


@dataclasses.dataclass
class RGBWorlds:
    _target_: str = MISSING
    height: int = at_least(2)
    width: int = at_least(2)
    n_train: int = at_least(1)
    n_test: int = at_least(1)
    n_pairs: int = at_least(1)
    min_pair_distance: int = at_least(0)
    colouring: str = one_of(*COLOURINGS)
    n_regions: int = at_least(1)
    smoothness: float = number(0.0)
    seed: int = at_least(0)


ENVS = {"rrc.envs.gridworld.make_gridworlds": RGBWorlds}


@dataclasses.dataclass
class ArmScene:
    _target_: str = MISSING
    name: str = MISSING
    table_height: float = number()
    human_position: list[float] = numbers(3)
    human_axis: list[float] = numbers(3)
    start: list[float] = numbers(7)
    goal: list[float] = numbers(7)


ARM_SCENES = {"rrc.envs.arm_features.ArmEnvironment": ArmScene}


def validate_worlds(cfg) -> None:
    """What the ``env`` schema cannot say: the start-goal pairs fit the grid."""
    env = lookup(cfg, "env")
    distance = env["min_pair_distance"]
    if distance > env["height"] + env["width"] - 2:
        raise ConfigError(f"env.min_pair_distance: got {distance}; allowed: at most "
                          "height + width - 2")
    pairs = _pair_at_least(env["height"], env["width"], distance)
    if env["n_pairs"] > pairs:
        raise ConfigError(f"env.n_pairs: got {env['n_pairs']}; allowed: at most {pairs}, the "
                          "start-goal pairs at distance >= env.min_pair_distance on the grid")


def _pair_at_least(height: int, width: int, min_distance: int) -> int:
    """Ordered (start, goal) cell pairs at Manhattan distance >= ``min_distance``."""
    row_gaps = np.abs(np.arange(height)[:, None] - np.arange(height)[None, :]).ravel()
    column_gaps = np.abs(np.arange(width)[:, None] - np.arange(width)[None, :]).ravel()
    return int(np.count_nonzero(row_gaps[:, None] + column_gaps[None, :] >= min_distance))


def build_worlds(env):
    """Training and held-out worlds of the ``env`` node (``rrc.envs.gridworld.make_gridworlds``)."""
    return instantiate(env)
