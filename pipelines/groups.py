"""The config groups that mirror ``rrc/``: their schemas and how their objects are built.

Each option of ``conf/reward_space/``, ``conf/env/``, ``conf/selection/`` and ``conf/human/``
has a ``_target_`` (an ``rrc`` function or class) built by ``hydra.utils.instantiate``; what
the library needs at run time and a config cannot hold (a seeded generator, the reward r*)
the pipeline passes in, the option being ``_partial_``. Each option has a schema here (a
:class:`~pipelines.framework.validation.Group`) whose ``_target_`` field names the targets it
accepts and whose fields are the option's keys and types; their values are the library's to check
(its argument check, or building the object when that is cheap, with stand-ins for what the
run passes in), so a rule is written once, in the library, and its error names the key; a key's
default is the library's, read from its signature (:func:`pipelines.framework.library_default`),
not written again here. A pipeline's schema names the options it takes as a union of them
(``RewardSpace3D``, ``Scorer``, ``Human``, ...), told apart by ``_target_``. A pipeline never
imports another pipeline: what two of them share lives here.
"""

from __future__ import annotations

import functools
import inspect
from typing import Annotated, Literal

import numpy as np
from hydra.errors import InstantiationException
from hydra.utils import instantiate
from pydantic import AfterValidator, Field

from pipelines.framework import Beta, Group, Schema, exactly, library_checked, library_default
from rrc import metrics, reward_space, selection
from rrc.envs import gridworld
from rrc.envs.gridworld.feedback import GridFeedbackEnvironment
from rrc.envs.gridworld.planning import check_trajectory_set

# --- reward_space ------------------------------------------------------------------------------


class Sphere(Group):
    """A fixed 3-D space: conf/reward_space/sphere.yaml or octant.yaml."""

    target: Literal["rrc.reward_space.fibonacci_sphere", "rrc.reward_space.octant"] = Field(
        alias="_target_")
    n: int

    def library_check(self) -> None:
        reward_space.check_count(self.n)


class Circle(Sphere):
    """conf/reward_space/circle.yaml (2-D)."""

    target: Literal["rrc.reward_space.circle"] = Field(alias="_target_")


class Sampled3(Sphere):
    """conf/reward_space/sampled.yaml with ``dimension=3``."""

    target: Literal["rrc.reward_space.sphere_samples"] = Field(alias="_target_")
    partial: bool = Field(True, alias="_partial_")
    dimension: Literal[3] = 3


class Sampled2(Sampled3):
    """conf/reward_space/sampled.yaml with ``dimension=2``."""

    dimension: Literal[2] = 2


RewardSpace3D = Annotated[Sphere | Sampled3, Field(discriminator="target")]
"""A ``reward_space`` option of three features (sphere, octant, sampled with dimension=3)."""
RewardSpace2D = Annotated[Circle | Sampled2, Field(discriminator="target")]
"""A ``reward_space`` option of two features (circle, sampled with dimension=2)."""


def build_reward_space(config) -> np.ndarray:
    """``rewards[reward, feature]`` of ``config.reward_space``; a sampled space draws from its
    own stream of the run's seed (``SeedSequence([seed, 1])``)."""
    space = instantiate(config.reward_space.node())
    if isinstance(space, functools.partial):
        space = space(rng=np.random.default_rng(np.random.SeedSequence([int(config.seed), 1])))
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

_STAND_IN_RNG = np.random.default_rng(0)  # what a run passes in, for building options to check


class _Built(Group):
    """An option the library checks by building it (cheap), with stand-ins for what the
    pipeline passes at run time (``stand_ins``)."""

    def stand_ins(self) -> dict:
        return {}

    def library_check(self) -> None:
        try:
            built = instantiate(self.node())
            if isinstance(built, functools.partial):
                _with_rng(built, _STAND_IN_RNG, **self.stand_ins())
        except InstantiationException as error:  # Hydra's wrapper around the library's error
            if isinstance(error.__cause__, ValueError | TypeError):
                raise error.__cause__ from None
            raise


class HardVolumeRemoval(_Built):
    target: Literal["rrc.selection.HardVolumeRemoval"] = Field(alias="_target_")
    worst_case_kinds: list[str] = library_default("worst_case_kinds", selection.HardVolumeRemoval)


class SoftScorer(_Built):
    target: Literal["rrc.selection.InformationGain", "rrc.selection.SoftVolumeRemoval"] = Field(
        alias="_target_")
    min_weight: float = library_default("min_weight", selection.InformationGain,
                                        selection.SoftVolumeRemoval)


class RandomScorer(_Built):
    target: Literal["rrc.selection.RandomScorer"] = Field(alias="_target_")
    partial: bool = Field(True, alias="_partial_")
    per: str = library_default("per", selection.RandomScorer)


Scorer = Annotated[HardVolumeRemoval | SoftScorer | RandomScorer, Field(discriminator="target")]
"""A ``selection`` option (conf/selection/)."""


class RationalHuman(_Built):
    target: Literal["rrc.learning.RationalHuman"] = Field(alias="_target_")
    partial: bool = Field(True, alias="_partial_")

    def stand_ins(self) -> dict:
        return {"reward": np.zeros(1)}


class BoltzmannHuman(RationalHuman):
    target: Literal["rrc.learning.BoltzmannHuman"] = Field(alias="_target_")
    beta: Beta


Human = Annotated[RationalHuman | BoltzmannHuman, Field(discriminator="target")]
"""A ``human`` option (conf/human/)."""


def _with_rng(built, rng: np.random.Generator, **keywords):
    """Call a ``_partial_`` object with ``keywords``, and ``rng`` when its target takes one."""
    if not isinstance(built, functools.partial):
        return built
    if "rng" in inspect.signature(built.func).parameters:
        keywords["rng"] = rng
    return built(**keywords)


def _node(option):
    """The option as ``instantiate`` takes it: a validated option's node, or a mapping."""
    return option.node() if isinstance(option, Group) else option


def build_scorer(option, rng: np.random.Generator):
    """The scorer of a ``selection`` option (validated, or a node; a random scorer draws from
    ``rng``)."""
    return _with_rng(instantiate(_node(option)), rng)


def build_human(option, reward: np.ndarray, rng: np.random.Generator):
    """The simulated human of a ``human`` option (validated, or a node), with reward weights r*
    (``reward``)."""
    return _with_rng(instantiate(_node(option)), rng, reward=reward)


MaxCandidates = Annotated[int, AfterValidator(library_checked(
    lambda count: selection.comparison_candidates(np.zeros((1, 1)), count)))]
"""Trajectories per query set whose every pair is a comparison candidate: the range of
``rrc.selection.comparison_candidates``' ``max_candidates``."""
CredibleMass = Annotated[float, AfterValidator(library_checked(
    lambda mass: metrics.credible_set(np.ones(1), mass)))]
"""The mass of a belief's credible set, whose rewards the metrics are taken on: the range of
``rrc.metrics.credible_set``'s ``mass``."""


def _grounding_accepts(argument: str):
    """The library's check of one of ``GridFeedbackEnvironment``'s arguments, on an empty
    stand-in trajectory library (the check comes first; an empty library walks nothing)."""
    return library_checked(lambda value: GridFeedbackEnvironment((), **{argument: value}))


class Grounding(Schema):
    """The RGB worlds' groundings of the kinds (D-21): ``GridFeedbackEnvironment``'s
    ``n_corrections`` and ``segment_length`` (their ranges the library's), and how many proxy
    rewards are drawn for its ``proxies``."""

    n_corrections: Annotated[int, AfterValidator(_grounding_accepts("n_corrections"))]
    segment_length: Annotated[int, AfterValidator(_grounding_accepts("segment_length"))]
    proxy_count: int = Field(ge=1)


def _trajectory_set_accepts(argument: str):
    """The library's check of one of ``trajectory_library``'s arguments (the others at their
    defaults)."""
    return library_checked(lambda value: check_trajectory_set(**{argument: value}))


class Trajectories(Schema):
    """The trajectory sets of the RGB worlds (Figure 4 and fig4_kinds; D-7, D-9): the arguments
    of ``rrc.envs.gridworld.planning.trajectory_library``, their ranges the library's
    (``check_trajectory_set``; ``noisy_per_reward`` is its ``n_noisy``)."""

    detour: Annotated[int, AfterValidator(_trajectory_set_accepts("detour"))]
    noise_scale: Annotated[float, AfterValidator(_trajectory_set_accepts("noise_scale"))]
    noisy_per_reward: Annotated[int, AfterValidator(_trajectory_set_accepts("n_noisy"))]


# --- env: the RGB worlds (Figures 3 and 4) and the arm scenes (Figure 2) ------------------------


class RGBWorlds(Group):
    """conf/env/rgb_worlds.yaml; the values are ``rrc.envs.gridworld.world.check_gridworlds``'."""

    target: Literal["rrc.envs.gridworld.world.make_gridworlds"] = Field(alias="_target_")
    height: int
    width: int
    n_train: int
    n_test: int
    n_pairs: int
    min_pair_distance: int
    colouring: str
    n_regions: int
    smoothness: float
    seed: int

    def library_check(self) -> None:
        gridworld.check_gridworlds(**self.model_dump(exclude={"target"}))


Vector3 = Annotated[list[float], AfterValidator(exactly(3))]
Joints = Annotated[list[float], AfterValidator(exactly(7))]
"""Seven joint angles (or offsets) of the Franka Panda, in radians."""


class ArmScene(_Built):
    """An option of conf/env/arm/ (the library checks the joint limits and the axis)."""

    target: Literal["rrc.envs.arm.features.ArmEnvironment"] = Field(alias="_target_")
    name: str
    table_height: float
    human_position: Vector3
    human_axis: Vector3
    start: Joints
    goal: Joints


def build_worlds(env: RGBWorlds):
    """Training and held-out worlds of the ``env`` option (``gridworld.make_gridworlds``)."""
    return instantiate(env.node())
