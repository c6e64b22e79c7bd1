"""The study's config schema (``conf/study.yaml``) and the digest that names a study design.

The groups are the figures' (``env``, ``reward_space``, ``selection``, ``human``) plus
``belief`` (``conf/belief/``: the grid of the reward space, or particles). What goes with each
``env`` option (the lava world's 2-D reward space and kinds, smaller RGB worlds) is in
``conf/study_env/<env>.yaml``, chosen by the ``env`` option itself.
"""

from __future__ import annotations

import hashlib
import json
import re
from typing import Annotated, Literal

from pydantic import AfterValidator, Field, model_validator

from pipelines.framework import (
    Base,
    Beta,
    ConfigError,
    Group,
    Resources,
    Schema,
    checked_by,
    distinct,
    validator,
)
from pipelines.groups import (
    Circle,
    Human,
    MaxCandidates,
    RGBWorlds,
    Sampled3,
    Scorer,
    Sphere,
    Trajectories,
)
from pipelines.groups import Grounding as RGBGrounding
from pipelines.lava_scenes import Lava
from pipelines.study.flight import FLIGHT_KINDS, Flights
from pipelines.study.worlds import GridStudyWorld
from rrc.kinds import kinds_where
from rrc.selection import COST_MODES, TRAJECTORY_KINDS, InformationGain

PARTICIPANT_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$"
"""A participant id: letters, digits, ``_`` and ``-`` (it names the session's folder)."""
PARTICIPANT_RULE = "1 to 64 letters, digits, _ or -, the first a letter or digit"


def valid_participant(value) -> bool:
    """Whether ``value`` is a participant id (the whole string matches, ``re.fullmatch``)."""
    return isinstance(value, str) and re.fullmatch(PARTICIPANT_PATTERN, value) is not None


def participant_id(value: str) -> str:
    """A field's check: :data:`PARTICIPANT_PATTERN`, the whole value (the id names a folder: no
    ``/``, and no end of line, which ``$`` alone would let through)."""
    if not valid_participant(value):
        raise ConfigError(f"got {value!r}; allowed: {PARTICIPANT_RULE}")
    return value


LAVA_SCENE_KINDS = ("correction", "off")
"""The kinds a lava scene grounds itself (:func:`rrc.envs.gridworld.lava.feedback_types`,
Figure 5)."""
LAVA_KINDS = kinds_where(lambda spec: spec.name in (*TRAJECTORY_KINDS, *LAVA_SCENE_KINDS))
"""The kinds the lava world grounds (its scenes' off and correction, Figure 5; comparisons and
demonstrations among the paths its rewards plan), in the order of :data:`rrc.feedback.KINDS`."""
RGB_KINDS = GridStudyWorld.kinds
"""The kinds the RGB worlds ground that the page has a form for: Table 1's eight and ranking,
rating, binary, weak comparison and scale (D-29); set-valued has no form."""
SCHEDULES = ("balanced", "best", "round_robin")
"""``balanced``: each participant's own order of the kinds (``design.order``) in a fixed mix
(``design.mix``), each query the best of its kind; ``best``: the best query among every
offered kind; ``round_robin``: query t is the best one of kind ``kinds[(t - 1) mod
len(kinds)]`` (one fixed order for everyone)."""
ORDERS = ("latin_square", "random")
"""``latin_square``: participant i (in the order sessions start) takes row ``i mod k`` of a
balanced Latin square of the k kinds; ``random``: a seeded shuffle per participant."""
RUNTIME_KEYS = frozenset({"port", "host", "allowed_hosts", "participant", "study_dir", "paths",
                          "n_jobs", "progress"})
"""Keys that say where and for whom a study runs, not what it is: left out of its hash."""


class SampledSpace(Sampled3):
    """conf/reward_space/sampled.yaml in any dimension (the env decides which fits)."""

    dimension: int = Field(ge=1)


StudyRewardSpace = Annotated[Sphere | Circle | SampledSpace, Field(discriminator="target")]


class GridBelief(Group):
    """conf/belief/grid.yaml: ``rrc.GridBelief.uniform`` over the reward space (its former
    name ``rrc.belief.Belief.uniform`` too, for a release)."""

    target: Literal["rrc.belief.GridBelief.uniform", "rrc.belief.Belief.uniform"] = Field(
        alias="_target_")
    partial: Literal[True] = Field(True, alias="_partial_")


class ParticlesBelief(Group):
    """conf/belief/particles.yaml: ``rrc.ParticleBelief.uniform``, checked by building one."""

    target: Literal["rrc.particles.ParticleBelief.uniform"] = Field(alias="_target_")
    partial: Literal[True] = Field(True, alias="_partial_")
    n: int = Field(ge=1)
    ess_threshold: float
    mh_steps: int

    def library_check(self) -> None:
        import numpy as np

        from rrc.particles import ParticleBelief

        ParticleBelief.uniform(1, 2, np.random.default_rng(0),
                               ess_threshold=self.ess_threshold, mh_steps=self.mh_steps)


StudyBelief = Annotated[GridBelief | ParticlesBelief, Field(discriminator="target")]


class Grounding(RGBGrounding):
    """The RGB worlds' groundings (D-21), as in fig4_kinds, with at least two proxies."""

    proxy_count: int = Field(ge=2)


Kinds = Annotated[list[Literal[RGB_KINDS]], Field(min_length=1), AfterValidator(distinct)]


class Design(Schema):
    """How each participant's queries are laid out (``schedule=balanced`` orders and mixes the
    kinds; the rest holds for every schedule)."""

    order: Literal[ORDERS] = "latin_square"
    mix: dict[Literal[RGB_KINDS], Annotated[int, Field(ge=0)]] = {}  # {}: an even split
    repeat: bool = False  # true: a query may be asked again; false: never the same one twice
    attention_checks: int = Field(0, ge=0)  # queries whose answer the page says (flagged)


class Question(Schema):
    """One question of the closing questionnaire: ``options`` to pick from, or [] free text."""

    id: Annotated[str, AfterValidator(participant_id)]
    text: str = Field(min_length=1)
    options: list[Annotated[str, Field(min_length=1)]] = []


class Pages(Schema):
    """What the participant reads around the queries (plain language, the study's own)."""

    task: str = Field(min_length=1)  # the instructions: what to prefer, what the cells mean
    consent: str | None = Field(None, min_length=1)  # what agreeing means (None: no consent)
    practice: bool = True  # a practice comparison first (recorded as practice, not learned)
    questionnaire: list[Question] = []
    debrief: str = Field(min_length=1)  # shown with the completion code at the end
    show_internals: bool = False  # the belief, the learning curve, scores and world names


class Config(Base):
    env: Annotated[RGBWorlds | Lava | Flights, Field(discriminator="target")]
    reward_space: StudyRewardSpace
    belief: StudyBelief
    selection: Scorer
    human: Human | None = None  # None: a person answers; else this simulated human
    participant: Annotated[str, AfterValidator(participant_id)]
    port: int = Field(ge=0, le=65535)  # 0: a free port the system picks
    host: str = Field("127.0.0.1", min_length=1)  # the address listened on
    allowed_hosts: list[str] = []  # Host header names accepted besides host (a proxy's name)
    study_dir: str = Field(min_length=1)
    kinds: Kinds
    schedule: Literal[SCHEDULES] = "balanced"
    design: Design = Design()
    pages: Pages
    costs: dict[Literal[RGB_KINDS], Annotated[float, Field(ge=0.0)]] = {}
    cost_mode: Literal[COST_MODES] = "subtract"
    n_queries: int = Field(ge=1)
    beta: Beta
    max_candidates: MaxCandidates
    min_weight: float
    true_reward: int | None = Field(None, ge=0)  # an index of the reward space; None: drawn
    query_sets_per_world: int = Field(ge=1)  # env=rgb_worlds: the first pairs of each world
    scenes: list[str] = []  # env=lava_paper: the scenes asked about ([]: every scene)
    trajectories: Trajectories
    grounding: Grounding

    min_weight_range = checked_by("min_weight", InformationGain)

    @model_validator(mode="after")
    def _soft_scorer(self):
        if self.selection.target == "rrc.selection.HardVolumeRemoval":
            raise ConfigError("selection._target_: got 'rrc.selection.HardVolumeRemoval' (it "
                              "scores feasible sets); allowed: a scorer of the study's soft "
                              "beliefs, selection=information_gain, soft_volume_removal or "
                              "random")
        return self

    @model_validator(mode="after")
    def _fits_the_design(self):
        for kind in self.design.mix:
            if kind not in self.kinds:
                raise ConfigError(f"design.mix.{kind}: not an offered kind; allowed: the kinds "
                                  f"of kinds, {', '.join(self.kinds)}")
        slots = self.n_queries - self.design.attention_checks
        if slots < 1:
            raise ConfigError(f"design.attention_checks: got {self.design.attention_checks}; "
                              f"allowed: at most n_queries - 1 = {self.n_queries - 1}")
        if self.design.mix and sum(self.design.mix.values()) != slots:
            raise ConfigError(f"design.mix: got {sum(self.design.mix.values())} queries; "
                              f"allowed: n_queries - design.attention_checks = {slots}")
        ids = [question.id for question in self.pages.questionnaire]
        if len(set(ids)) < len(ids):
            raise ConfigError(f"pages.questionnaire: got the ids {ids}; allowed: each id once")
        return self

    @model_validator(mode="after")
    def _fits_the_flights(self):
        if isinstance(self.env, Flights):
            check_flights(self)
        return self

    @model_validator(mode="after")
    def _fits_the_env(self):
        if isinstance(self.env, Flights):
            return self
        lava = isinstance(self.env, Lava)
        features = 2 if lava else 3
        dimension = 2 if isinstance(self.reward_space, Circle) else getattr(
            self.reward_space, "dimension", 3)
        if dimension != features:
            options = ("reward_space=circle, or reward_space=sampled with dimension=2" if lava
                       else "reward_space=sphere, octant, or sampled with dimension=3")
            raise ConfigError(f"reward_space: {dimension} features; allowed: {features} for "
                              f"this env ({options})")
        grounded = LAVA_KINDS if lava else RGB_KINDS
        for index, kind in enumerate(self.kinds):
            if kind not in grounded:
                raise ConfigError(f"kinds[{index}]: got '{kind}'; allowed: the kinds this env "
                                  f"grounds, {', '.join(grounded)}")
        for index, name in enumerate(self.scenes):
            if not lava or name not in self.env.scenes:
                allowed = ", ".join(self.env.scenes) if lava else "[] (scenes are the lava "
                raise ConfigError(f"scenes[{index}]: got '{name}'; allowed: "
                                  + (f"one of {allowed}" if lava else allowed + "world's)"))
        if not lava and self.query_sets_per_world > self.env.n_pairs:
            raise ConfigError(f"query_sets_per_world: got {self.query_sets_per_world}; allowed: "
                              f"at most env.n_pairs = {self.env.n_pairs}")
        if self.true_reward is not None and self.true_reward >= self.reward_space.n:
            raise ConfigError(f"true_reward: got {self.true_reward}; allowed: an index of the "
                              f"reward space, 0..{self.reward_space.n - 1}, or null")
        if self.grounding.proxy_count > self.reward_space.n:
            raise ConfigError(f"grounding.proxy_count: got {self.grounding.proxy_count}; "
                              f"allowed: at most reward_space.n = {self.reward_space.n}")
        return self


def check_flights(config: Config) -> None:
    """env=flights (pipelines.study.flight): its kinds, an exact belief, 8 features."""
    for index, kind in enumerate(config.kinds):
        if kind not in FLIGHT_KINDS:
            raise ConfigError(f"kinds[{index}]: got '{kind}'; allowed: the kinds this env "
                              f"grounds, {', '.join(FLIGHT_KINDS)}")
    if "comparison" not in config.kinds:
        raise ConfigError("kinds: got no comparison; allowed: comparison, and language (words "
                          "answer the same query) in the flight world")
    if not config.design.repeat and config.n_queries > config.env.option_sets:
        raise ConfigError(f"n_queries: got {config.n_queries}; allowed: at most "
                          f"env.option_sets = {config.env.option_sets} (a flight set is asked "
                          "once; design.repeat=true asks them again)")
    if not isinstance(config.belief, GridBelief):
        raise ConfigError("belief: got particles; allowed: belief=grid (the flight world's "
                          "belief is exact over its reward grid)")
    if getattr(config.reward_space, "dimension", None) != 8 or config.reward_space.n != 5**8:
        raise ConfigError(f"reward_space: got {config.reward_space.n} rewards of "
                          f"{getattr(config.reward_space, 'dimension', '?')} features; allowed: "
                          "390625 of 8, the flight world's grid {-1, -0.5, 0, 0.5, 1}^8 "
                          "(conf/study_env/flights.yaml)")


validate = validator(Config)


def design(config: Config) -> dict:
    """The config without its runtime keys (:data:`RUNTIME_KEYS`): what makes two sessions
    sessions of the same study, as JSON."""
    return config.model_dump(mode="json", by_alias=True, exclude=set(RUNTIME_KEYS))


def config_hash(config: Config) -> str:
    """The first 16 hex digits of the sha256 of :func:`design` (sorted keys)."""
    text = json.dumps(design(config), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


PARTICLE_ARRAYS = 8
"""Arrays of a particle belief's size alive at once in an update (particles, log-weights, the
resampled and moved copies, the likelihoods), roughly (for the estimate)."""


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`) of a server of ``config``: the
    reward space and the query sets' trajectory libraries (planned once), a session's beliefs
    (one per answer, kept for its learning curve) and each query's candidates scored against
    the belief's rewards (memory), the planning and every query's selection (work)."""
    n = config.reward_space.n
    if isinstance(config.env, Flights):  # the grid's beliefs, and each option set's scores
        per_belief = 8.0 * n * 2
        return Resources(8.0 * n * 8 + per_belief * (config.n_queries + 4)
                         + 8.0 * n * 3 * config.env.option_sets,
                         config.n_queries * config.env.option_sets * n * 3 * 10,
                         ("n_queries", "env.option_sets"))
    lava = isinstance(config.env, Lava)
    if lava:
        horizon, cells = config.env.horizon, 100
        query_sets = len(config.scenes or config.env.scenes)
        trajectories = n
    else:
        env, sizes = config.env, config.trajectories
        horizon = env.height + env.width + sizes.detour
        cells = (env.height + 2) * (env.width + 2)
        query_sets = config.query_sets_per_world * env.n_train
        trajectories = n * (1 + sizes.noisy_per_reward)
    features = 2 if lava else 3
    points = getattr(config.belief, "n", n)  # particles, or the grid's rewards
    belief = 8.0 * points * (features + 1) * (PARTICLE_ARRAYS if points != n else 2)
    answers = trajectories + config.max_candidates**2
    memory = 8.0 * (query_sets * trajectories * (horizon + 4) + n * features
                    + answers * points) + belief * (config.n_queries + 1)
    planning = query_sets * n * horizon * cells
    selection = config.n_queries * query_sets * len(config.kinds) * answers * points
    return Resources(memory, planning + selection, (
        "reward_space.n", "belief.n", "n_queries", "max_candidates", "query_sets_per_world",
        "trajectories.noisy_per_reward", "env.height", "env.width"))
