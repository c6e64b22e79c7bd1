"""Beyond the paper: a peer's own benchmark, INQUIRE's linear_combo protocol (D-32).

The protocol is INQUIRE's (docs/linear_domain.md, :mod:`pipelines.linear_domain.domain`): 8
features, the true reward a normalised Gaussian draw of ``default_rng(42)`` (and, for the mean over
true rewards, the next draws of the same generator, INQUIRE's ``--tasks``), runs of 20 queries, a
fresh sample of 1000 trajectories for each query, INQUIRE's deterministic ``OptimalTeacher``, beta
20 for every kind in the learner's model, 100 weight samples, and the distance
``arccos(cos(w_hat, w*)) / pi`` (with the normalised performance).

The draws are INQUIRE's: run ``r`` of true reward ``t`` starts from INQUIRE's initial weight
samples of that run (block ``t * 10 + r`` of its one ``RandomState(0)`` stream), and its query
samples are the ones INQUIRE's ``pref-only`` and ``corr-only`` agents draw (their stream,
``RandomState(0)`` per true reward, runs in sequence, 8000 uniforms and 800 restart normals a
query). The learner is rrc's: a :class:`rrc.ParticleBelief` over the 100 samples (uniform
weights), updated with each answered :class:`rrc.Feedback`; its particle moves use the task's own
stream.

Each query, the candidates are built fresh from the sample, one batch per kind (D-32):

- **preferences**: every pair of the sample's first ``candidates.pairs`` trajectories (Eq. 1 on
  the pair);
- **binary**: each of the sample's first ``candidates.binary`` trajectories, labelled good or bad;
  read as the teacher's own rule (``binary: threshold``, a two-level rating against the 0.75
  quantile of the sample's values, D-25) or as INQUIRE's learner reads it (``binary:
  set_valued``, "yes, this one" or "one of the others", D-27);
- **corrections**: the sample's second trajectory (index 1) is shown (the query's choices are
  trajectories 1 to n - 1, the first of them shown); the teacher's correction, made up from
  its own pool, is a composed answer normalised over the sample's other trajectories (D-28; in
  selection, Eq. 1 over them).

Methods: each kind alone (information gain), all kinds by information gain (``best_query`` with
:class:`rrc.InformationGain`), all kinds by the decision-aware
:class:`rrc.ExpectedRegretReduction` (the robot's plans: the particles, each the optimal
trajectory of its reward), and a random baseline (:class:`rrc.RandomScorer`, a uniform kind, then
a uniform query of it).

Domains (``domain``): ``linear_combo`` (above) or INQUIRE's ``linear_dynamical_system``
(:mod:`pipelines.linear_domain.lds`: 8 features of a 4-dimensional linear system's states and
controls; each query's sample starts at INQUIRE's query state of that query, the teacher's pools
at the same state; the same methods, INQUIRE's learner among them, candidates, readings and
teachers, each teacher made at the query's state, the local edit's neighbourhood by the domain's
distance between trajectories). INQUIRE's numbers (the figure's
points, the goal) are for ``linear_combo`` only. Both learners read a run's draws from
:func:`protocol`.

Table ``results``: one row per (method, true reward, run, query), query 0 the prior:
``method``, ``reward_index`` (0 is INQUIRE's reward), ``run``, ``query``, ``kind`` (asked, ``none``
for the prior), ``answered`` (False for a correction the teacher does not give), ``distance``,
``performance``, ``cpu_s`` and ``wall_s`` (the run's process CPU time and wall time, teacher
included, on every row of the run); in ``linear_dynamical_system`` a first column ``domain``.
Issue 30's comparison (a task with a ``teacher``, ``reading`` or ``candidates``) adds
``world_cpu_s``, the part of ``cpu_s`` that is not the learner's (the query draws, the teacher's
answers, the distance and performance of each estimate: :class:`WorldClock`), and
``learner_cpu_s``, the rest (D-44).
The claims (D-32) were fixed before the full-size run.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import AfterValidator, Field

import rrc
from pipelines.framework import (
    Base,
    Beta,
    Claim,
    ConfigError,
    Resources,
    Schema,
    at_most,
    distinct,
    hydra_entry,
    lazy,
    run_tasks,
    validator,
    verdict,
)
from pipelines.linear_domain import inquire_learner, lds
from pipelines.linear_domain.domain import (
    BINARY_QUANTILE,
    LinearSample,
    LinearTeacher,
    distance,
    initial_weight_samples,
    performance,
    restart_weight_samples,
    sample_trajectories,
    true_rewards,
)
from pipelines.linear_domain.full_set import FullSetGain, best_full_query
from pipelines.linear_domain.teachers import (
    PAIRWISE_KIND,
    READINGS,
    TEACHERS,
    BetterThanShown,
    make_teacher,
)
from rrc.answers import Ordinal, SetValued
from rrc.selection.kernels.leave_one_out import leave_one_out_choices
from rrc.stats import NOISE_STDERRS, paired_difference

pd = lazy("pandas")

FIGURE = "linear_domain"
GROUP = "beyond"
KNOWN_FAILURES = ("all kinds by expected regret reduction reaches",)  # D-32
SINGLE = {"preferences": "comparison", "binary": "binary", "corrections": "correction"}
KINDS = tuple(SINGLE.values())
RRC_METHODS = (*SINGLE, "all_kinds", "all_kinds_regret", "random_kind")
INQUIRE_METHODS = {  # INQUIRE's learner (inquire_learner.py): its agents and their modalities
    "inquire_no_demos": inquire_learner.MODALITIES,
    "inquire_preferences": ("comparison",),
    "inquire_corrections": ("correction",),
    "inquire_binary": ("binary",),
}
METHODS = (*RRC_METHODS, *INQUIRE_METHODS)
CANDIDATE_SETS = ("subset", "full")
"""rrc's candidates: ``subset`` (``candidates.pairs``, ``candidates.binary``, one correction) or
``full``, INQUIRE's (every pair, every binary label, a correction of every trajectory). INQUIRE's
learner always scores the full set."""
CHUNK = 40
"""Queries per batch of the full set's binary and correction candidates (bounds the memory)."""
INQUIRE_RUNS = 10
"""INQUIRE's ``--runs``: run ``r`` of true reward ``t`` takes its weight block ``t * 10 + r``."""
TASK_LIST_KEYS = ("true_rewards", "runs", "runs_per_other_reward")
"""The keys that only enumerate the tasks, left out of their cache keys (D-41): a task carries
its reward index and run, true reward ``t`` is the ``t``-th draw whatever their number
(:func:`~pipelines.linear_domain.domain.true_rewards`, and INQUIRE's tasks of
:func:`~pipelines.linear_domain.lds.draw_tasks`), and a run's draws are its block of INQUIRE's
streams (:func:`inquire_streams`). A task keeps its place in the list, hence its stream, when
the runs grow in the comparison (its tasks are ordered run by run), not in D-32's order."""

# Issue 19's table: INQUIRE's own code (linear_combo, 10 runs of 20 queries on the seed-42
# reward, beta 20, no demonstrations), run on the 2-core machine this project is measured on.
INQUIRE_QUERIES = (1, 2, 5, 10, 15, 20)
INQUIRE = {  # method: (mean distance at INQUIRE_QUERIES, CPU s per run)
    "no-demos": ((0.247, 0.240, 0.173, 0.086, 0.084, 0.061), 70.0),
    "preferences": ((0.431, 0.377, 0.277, 0.187, 0.104, 0.064), 63.0),
    "corrections": ((0.247, 0.240, 0.173, 0.086, 0.084, 0.067), 50.0),
    "binary": ((0.463, 0.466, 0.417, 0.329, 0.309, 0.277), 301.0),
}
GOAL_CPU_S = 7.0
"""The goal's CPU time per run: a tenth of INQUIRE no-demos' 70 s."""


# --- config -----------------------------------------------------------------------------------

class Candidates(Schema):
    pairs: int = Field(ge=2)   # comparisons: every pair of the sample's first `pairs`
    binary: int = Field(ge=1)  # binary labels: the sample's first `binary`


DOMAINS = ("linear_combo", "linear_dynamical_system")
"""INQUIRE's domains the pipeline runs: :mod:`~pipelines.linear_domain.domain` and
:mod:`~pipelines.linear_domain.lds`."""


def _every_reading(bounds: dict) -> dict:
    missing = [reading for reading in READINGS if reading not in bounds]
    if missing:
        raise ValueError(f"got no bound for {', '.join(missing)}; allowed: a bound for each "
                         f"of {', '.join(READINGS)}")
    return bounds


class Config(Base):
    domain: Literal[DOMAINS] = "linear_combo"
    true_rewards: int = Field(ge=1)     # INQUIRE's --tasks: draws of default_rng(42)
    runs: int = Field(ge=1, le=INQUIRE_RUNS)  # runs on INQUIRE's reward (the first)
    runs_per_other_reward: int = Field(ge=0, le=INQUIRE_RUNS)
    queries: int = Field(ge=1)
    samples: int = Field(ge=2)          # trajectories per query (INQUIRE's -N)
    weight_samples: int = Field(ge=1)   # particles (INQUIRE's -M)
    beta: Beta
    binary: Literal["threshold", "set_valued"]
    candidates: Candidates
    methods: Annotated[list[Literal[METHODS]], Field(min_length=1), AfterValidator(distinct)]
    teacher_max_batches: int = Field(ge=1)
    # issue 30's axes (D-37); each given as a list adds its column to the table, None leaves
    # the table as it was: the optimal teacher, rrc's reading, rrc's subset of candidates
    teachers: Annotated[list[Literal[TEACHERS]], Field(min_length=1),
                        AfterValidator(distinct)] | None = None
    readings: Annotated[list[Literal[READINGS]], Field(min_length=1),
                        AfterValidator(distinct)] | None = None
    candidate_sets: Annotated[list[Literal[CANDIDATE_SETS]], Field(min_length=1),
                              AfterValidator(distinct)] | None = None
    teacher_neighbours: int = Field(default=20, ge=1)  # local_edit's neighbourhood
    # INQUIRE's learner: its gradient ascent's bound on the iterations of an update, per reading
    # of a correction (D-39); the rows of its runs count the restarts the bound stopped
    inquire_max_iterations: Annotated[dict[Literal[READINGS], Annotated[int, Field(ge=1)]],
                                      AfterValidator(_every_reading)]

    sizes = at_most(("candidates.pairs", "samples"), ("candidates.binary", "samples"),
                    ("teacher_neighbours", "samples"))


comparison_config = validator(Config)
"""The config of issue 30's comparison (:mod:`pipelines.linear_domain_inquire`): its axes
allowed."""

AXES = {"teacher": "teachers", "reading": "readings", "candidates": "candidate_sets"}
"""Issue 30's columns (D-37) and the config keys that list them; present when a config lists
them, which only the comparison does (its own figure)."""


def validate(cfg) -> Config:
    """linear_domain's config, D-32's table: issue 30's axes (:data:`AXES`) are the comparison's,
    which writes its own outputs (``python -m pipelines.linear_domain_inquire``), and are refused
    here (one line), so that no comparison run overwrites linear_domain's."""
    config = comparison_config(cfg)
    for key in AXES.values():
        if getattr(config, key) is not None:
            raise ConfigError(f"{key}: got {getattr(config, key)}; allowed: null in linear_domain "
                              "(issue 30's comparison is python -m "
                              "pipelines.linear_domain_inquire, its own outputs)")
    return config


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): per query, the binary
    candidates' values against the whole sample and the pairs' values, for every particle."""
    m, n = config.weight_samples, config.samples
    pairs = config.candidates.pairs * (config.candidates.pairs - 1) // 2
    per_query = m * (config.candidates.binary * n + pairs + n)
    runs = config.runs + (config.true_rewards - 1) * config.runs_per_other_reward
    return Resources(8.0 * 4 * m * (config.candidates.binary * n + pairs),
                     len(config.methods) * runs * config.queries * per_query,
                     ("candidates.binary", "candidates.pairs", "samples", "weight_samples",
                      "queries", "runs", "runs_per_other_reward", "true_rewards"))


# --- one run ----------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Context:
    """What every task shares: the true rewards and the protocol's sizes (and, in
    ``linear_dynamical_system``, INQUIRE's tasks: their query and test states)."""

    rewards: np.ndarray
    config: Config
    tasks: tuple = ()


def inquire_streams(reward_index: int, run: int, config: Config, with_restarts: bool = False):
    """INQUIRE's draws for one run: its initial weight samples, and a generator of its query
    samples (the ``pref-only`` / ``corr-only`` agents' stream, which does not depend on the
    answers); with ``with_restarts``, each sample with the restarts of its update
    (``restart_weight_samples``)."""
    weights = np.random.RandomState(0)
    for _ in range(reward_index * INQUIRE_RUNS + run):
        initial_weight_samples(config.weight_samples, weights)
    initial = initial_weight_samples(config.weight_samples, weights)
    agent = np.random.RandomState(0)

    def query_samples():
        for _ in range(run * config.queries):
            sample_trajectories(config.samples, agent)
            restart_weight_samples(config.weight_samples, agent)
        while True:
            sample = sample_trajectories(config.samples, agent)
            restarts = restart_weight_samples(config.weight_samples, agent)
            yield (sample, restarts) if with_restarts else sample

    return initial, query_samples()


@dataclass(frozen=True, eq=False)
class Draw:
    """One query's draws in its domain: ``sample``, the sample's features ``[trajectory,
    feature]``; ``teacher``, the teacher of that sample; ``plans(rewards)``, the features of the
    optimal trajectories of ``rewards[particle, feature]``; ``restarts``, INQUIRE's restarts of
    the update after this query ``[sample, feature]``; ``fresh(generator)``, a fresh sample's
    features where this query was (a binary answer's comparison set in INQUIRE's learner)."""

    sample: np.ndarray
    teacher: object
    plans: object
    restarts: np.ndarray
    fresh: object


@dataclass(frozen=True, eq=False)
class Protocol:
    """One run's draws in its domain: the initial weight samples; the query draws, each a
    :class:`Draw`; the performance of an estimate."""

    initial: np.ndarray
    queries: object
    performance: object


def _same(rewards: np.ndarray) -> np.ndarray:
    """``linear_combo``'s plans: a reward's optimal trajectory is the reward (``phi = w``)."""
    return rewards


def protocol(task: dict, context: Context) -> Protocol:
    """The draws of ``task``'s run (its true reward ``reward_index``, its ``run``, its
    ``teacher``) in ``config.domain``: INQUIRE's (:func:`inquire_streams`; in
    ``linear_dynamical_system`` the query samples start at INQUIRE's query states,
    :func:`pipelines.linear_domain.lds.agent_samples`, and each query's teacher is made at its
    state: its pool the optimal teacher's first batch there, the local edit's distance
    :meth:`~pipelines.linear_domain.lds.LDSTeacher.pool_distances`)."""
    config, index, run = context.config, task["reward_index"], task["run"]
    truth = context.rewards[index]
    initial, samples = inquire_streams(index, run, config, with_restarts=True)
    if config.domain == "linear_combo":
        teacher = teacher_for(task, truth, config)

        def fresh(generator):
            return sample_trajectories(config.samples, generator)

        return Protocol(initial, (Draw(sample, teacher, _same, restarts, fresh)
                                  for sample, restarts in samples),
                        lambda estimate: performance(estimate, truth))
    lds_task = context.tasks[index]  # INQUIRE's scripts: -I (the optimum's pool) = -N 1000
    teacher = lds.LDSTeacher(truth, n_samples=config.samples, n_optimal=config.samples,
                             max_batches=config.teacher_max_batches)
    name, rng = task.get("teacher", "optimal"), teacher_rng(task, config)
    samples = lds.agent_samples(lds_task, run, config.queries, config.samples,
                                config.weight_samples, n_optimal=config.samples,
                                with_restarts=True)

    def draw(sample: lds.LDSSample, restarts: np.ndarray) -> Draw:
        def fresh(generator):  # at the query's state, as the sample
            return lds.sample_trajectories(config.samples, generator, sample.start_state)

        at = teacher.at(sample)  # a teacher of the query's state, its pools drawn there
        pool = None if name == "optimal" else at.binary_pool
        return Draw(sample.features,
                    make_teacher(name, truth, at, pool, beta=config.beta, rng=rng,
                                 neighbours=config.teacher_neighbours,
                                 distances=at.pool_distances),
                    sample.optimal_trajectories, restarts, fresh)

    return Protocol(initial, (draw(*pair) for pair in samples),
                    lambda estimate: lds.performance(estimate, lds_task, config.samples))


def _chunks(choices: np.ndarray, kind: str, sample: np.ndarray, beta: float, model=None):
    """Batches of at most :data:`CHUNK` queries of ``choices[query, choice]``."""
    extra = {} if model is None else {"model": model}
    return [rrc.QueryBatch(kind, choices[start:start + CHUNK], sample, beta, **extra)
            for start in range(0, len(choices), CHUNK)]


def _shown_first(shown: np.ndarray, n: int) -> np.ndarray:
    """``choices[q] = [shown[q], the other trajectories in order]``."""
    return np.column_stack([shown, leave_one_out_choices(n, shown)])


def candidates(kinds, sample: np.ndarray, config: Config, reading: str = "sample",
               full: bool = False) -> list[rrc.QueryBatch]:
    """This query's candidates of ``kinds``, built from the fresh ``sample`` (D-32): rrc's
    subset, or with ``full`` INQUIRE's full set (every pair, every label, a correction of every
    trajectory); a correction read by ``reading`` (D-37)."""
    beta, n = config.beta, len(sample)
    batches = []
    if "comparison" in kinds:
        pairs = n if full else config.candidates.pairs
        batches.append(rrc.QueryBatch.comparisons(sample, np.arange(pairs), beta=beta))
    if "binary" in kinds:
        shown = np.arange(n if full else config.candidates.binary)
        if config.binary == "threshold":  # the rated trajectory, then the sample as references
            choices = np.column_stack([shown, np.broadcast_to(np.arange(n), (len(shown), n))])
            model, kind = Ordinal([BINARY_QUANTILE]), "binary"
        else:  # the shown trajectory, then the others
            choices, model, kind = _shown_first(shown, n), SetValued.first_or_rest(n), "set_valued"
        batches += (_chunks(choices, kind, sample, beta, model) if full else
                    [rrc.QueryBatch(kind, choices, sample, beta, model=model)])
    if "correction" in kinds:
        if reading == "pairwise":  # the shown trajectory first, then every possible answer
            choices = _shown_first(np.arange(n) if full else np.array([1]), n)
            batches += _chunks(choices, PAIRWISE_KIND, sample, beta, BetterThanShown())
        elif full:  # Eq. 1 over the sample but the shown trajectory, for every shown one
            batches += _chunks(leave_one_out_choices(n), "correction", sample, beta)
        else:  # trajectories 1..n-1, the first of them (index 1) shown
            batches.append(rrc.QueryBatch("correction", np.arange(1, n)[None], sample, beta))
    return batches


def shown_of(query: rrc.Feedback, n: int, full: bool) -> int:
    """The trajectory a correction query shows: the first choice, or under rrc's reading over
    the full set the one trajectory it leaves out."""
    if query.kind == "correction" and full:
        return int(np.setdiff1d(np.arange(n), query.shown)[0])
    return int(query.shown[0])


def answer(query: rrc.Feedback, sample: np.ndarray, teacher,
           config: Config, full: bool = False) -> rrc.Feedback | None:
    """The teacher's answer to ``query`` as the learner reads it (None: no correction given)."""
    env = LinearSample(sample)
    index = shown_of(query, len(sample), full)
    shown = sample[index]
    if query.kind == "comparison":
        return query.answered(teacher.preference(query.choice_features))
    if query.kind == "binary":
        return query.answered(int(teacher.binary(shown)))
    if query.kind == "set_valued":
        return query.answered(0 if teacher.binary(shown) else 1)
    corrected = correct(teacher, shown)
    if corrected is None:
        return None
    if query.kind == PAIRWISE_KIND:  # INQUIRE's reading: better than the shown one
        return rrc.Feedback.improvement(env, corrected, shown, beta=config.beta)
    others = np.delete(sample, index, axis=0)
    return rrc.Feedback.composed(env, corrected, list(others), beta=config.beta)


def correct(teacher, shown: np.ndarray) -> np.ndarray | None:
    """The teacher's correction of ``shown``, None when it gives none."""
    try:
        return teacher.correction(shown)
    except RuntimeError:  # the pool search's bound (teacher_max_batches): no answer, D-32
        return None


def scorer_for(method: str, belief: rrc.ParticleBelief, rng: np.random.Generator,
               plans=_same, full: bool = False):
    """The method's scorer; on the full set, information gain by the full set's kernels
    (:class:`~pipelines.linear_domain.full_set.FullSetGain`, the same gains)."""
    if method == "all_kinds_regret":  # the robot's plans: each particle's optimal trajectory
        return rrc.ExpectedRegretReduction(plans(belief.particles))
    if method == "random_kind":
        return rrc.RandomScorer(rng, per="kind")
    return FullSetGain() if full else rrc.InformationGain()


def teacher_for(task: dict, truth: np.ndarray, config: Config):
    """The task's teacher (D-37): the domain's optimal one, or one of issue 30's, with its own
    generator (the same for every learner of a run)."""
    optimal = LinearTeacher(truth, n_samples=config.samples,
                            max_batches=config.teacher_max_batches)
    return make_teacher(task.get("teacher", "optimal"), truth, optimal, optimal.binary_pool,
                        beta=config.beta, rng=teacher_rng(task, config),
                        neighbours=config.teacher_neighbours)


def teacher_rng(task: dict, config: Config) -> np.random.Generator:
    """The teacher's own generator for ``task``'s run (the same for every learner of it)."""
    return np.random.default_rng([config.seed, task["reward_index"], task["run"],
                                  TEACHERS.index(task.get("teacher", "optimal"))])


class WorldClock:
    """The process time a run spends outside its learner (D-44): the query draws, the teacher's
    answers and the evaluation of each estimate, which both learners of the comparison share in
    kind and neither computes (``seconds``). ``with clock:`` counts a block; ``clock.teacher(t)``
    is ``t`` whose ``preference``, ``binary`` and ``correction`` are counted."""

    def __init__(self):
        self.seconds = 0.0
        self._start = None

    def __enter__(self):
        self._start = time.process_time()
        return self

    def __exit__(self, *_):
        self.seconds += time.process_time() - self._start
        return False

    def teacher(self, teacher) -> _TimedTeacher:
        return _TimedTeacher(teacher, self)


@dataclass(frozen=True, eq=False)
class _TimedTeacher:
    """A teacher whose answers are counted by ``clock`` (:meth:`WorldClock.teacher`)."""

    inner: object
    clock: WorldClock

    def preference(self, trajectories):
        with self.clock:
            return self.inner.preference(trajectories)

    def binary(self, trajectory):
        with self.clock:
            return self.inner.binary(trajectory)

    def correction(self, trajectory):
        with self.clock:
            return self.inner.correction(trajectory)


def _is_comparison(task: dict) -> bool:
    """Issue 30's comparison task (a teacher, reading or candidates axis): its table splits the
    CPU into the learner's and the world's."""
    return bool(task.keys() & {"teacher", "reading", "candidates"})


def learn(task: dict, rng: np.random.Generator, context: Context) -> pd.DataFrame:
    """One run of one method: ``queries`` queries, the distance after each."""
    if task["method"] in INQUIRE_METHODS:
        return learn_inquire(task, rng, context)
    config, method = context.config, task["method"]
    truth = context.rewards[task["reward_index"]]
    reading, full = task.get("reading", "sample"), task.get("candidates", "subset") == "full"
    draws = protocol(task, context)
    belief = rrc.ParticleBelief(draws.initial, np.zeros(len(draws.initial)), rng)
    kinds = (SINGLE[method],) if method in SINGLE else KINDS
    rows = [_row(0, "none", True, belief.mean(), truth, draws.performance)]
    clock = WorldClock()
    cpu, wall = time.process_time(), time.perf_counter()
    for query_number in range(1, config.queries + 1):
        with clock:
            draw = next(draws.queries)
        scorer = scorer_for(method, belief, rng, draw.plans, full)
        select = best_full_query if isinstance(scorer, FullSetGain) else rrc.best_query
        query = select(candidates(kinds, draw.sample, config, reading, full), belief,
                       scorer).query
        feedback = answer(query, draw.sample, clock.teacher(draw.teacher), config, full)
        if feedback is not None:
            # one stream for the run, as INQUIRE draws from one: the belief's moves and the
            # random kind's picks share the task's generator (D-32)
            belief = belief.update(feedback, rng=rng)
        kind = {"set_valued": "binary", PAIRWISE_KIND: "correction"}.get(query.kind, query.kind)
        estimate = belief.mean()
        with clock:
            rows.append(_row(query_number, kind, feedback is not None, estimate, truth,
                             draws.performance))
    return _timed(rows, cpu, wall, clock if _is_comparison(task) else None)


def learn_inquire(task: dict, rng: np.random.Generator, context: Context) -> pd.DataFrame:
    """One run of INQUIRE's learner (D-37): its selection over the full sets, its update.

    The query samples and the restarts are INQUIRE's stream (:func:`protocol`, the same
    samples as rrc's methods); a binary answer's fresh comparison set, which INQUIRE draws from
    the same stream, comes from the task's own generator (at the answer's query state), so the
    samples stay paired with rrc's."""
    config = context.config
    truth = context.rewards[task["reward_index"]]
    draws = protocol(task, context)
    reading = task.get("reading", "pairwise")  # INQUIRE's own reading unless told
    reading = "pairwise" if reading == "none" else reading
    bound = config.inquire_max_iterations[reading]
    learner = inquire_learner.InquireLearner(draws.initial, config.beta,
                                             INQUIRE_METHODS[task["method"]], reading=reading,
                                             max_iterations=bound)
    fresh_rng = np.random.RandomState(int(rng.integers(2**32)))
    rows = [_row(0, "none", True, learner.estimate(), truth, draws.performance)
            | {"ascent_capped": 0}]
    clock = WorldClock()
    cpu, wall = time.process_time(), time.perf_counter()
    for query_number in range(1, config.queries + 1):
        with clock:
            draw = next(draws.queries)
        sample, teacher = draw.sample, clock.teacher(draw.teacher)
        query = learner.query(sample)
        answered = True
        if query.modality == "comparison":
            pair = sample[list(query.shown)]
            best = teacher.preference(pair)
            learner.record_preference(pair[best], pair[1 - best])
        elif query.modality == "binary":
            shown = sample[query.shown[0]]
            learner.record_binary(shown, teacher.binary(shown), fresh=draw.fresh)
        else:
            shown = sample[query.shown[0]]
            corrected = correct(teacher, shown)
            answered = corrected is not None
            if answered:
                learner.record_correction(corrected, shown, sample)
        learner.update(fresh_rng, starts=draw.restarts)
        estimate = learner.estimate()
        with clock:
            rows.append(_row(query_number, query.modality, answered, estimate, truth,
                             draws.performance) | {"ascent_capped": learner.capped})
    return _timed(rows, cpu, wall, clock if _is_comparison(task) else None)


def _timed(rows: list[dict], cpu: float, wall: float,
           world: WorldClock | None = None) -> pd.DataFrame:
    frame = pd.DataFrame(rows)
    frame["cpu_s"] = time.process_time() - cpu
    frame["wall_s"] = time.perf_counter() - wall
    if world is not None:
        frame["world_cpu_s"] = world.seconds
        frame["learner_cpu_s"] = frame["cpu_s"] - world.seconds
    return frame


def _row(query: int, kind: str, answered: bool, estimate: np.ndarray, truth: np.ndarray,
         score) -> dict:
    return {"query": query, "kind": kind, "answered": answered,
            "distance": float(distance(estimate, truth)),
            "performance": float(score(estimate))}


def tasks_of(config: Config) -> list[dict]:
    """Every task: method x teacher x reading x candidates x reward x run. An axis given in the
    config (``teachers``, ``readings``, ``candidate_sets``) is a key of the task, hence a column;
    a method that asks no correction has no reading (``none``), INQUIRE's learner always scores
    the full set."""
    axes = {"teacher": config.teachers, "reading": config.readings,
            "candidates": config.candidate_sets}
    tasks = []
    for method in config.methods:
        corrections = method in ("corrections", "all_kinds", "all_kinds_regret", "random_kind",
                                 "inquire_no_demos", "inquire_corrections")
        values = {
            "teacher": config.teachers or [None],
            "reading": (config.readings or [None]) if corrections else (
                ["none"] if config.readings else [None]),
            "candidates": (["full"] if config.candidate_sets else [None])
            if method in INQUIRE_METHODS else (config.candidate_sets or [None]),
        }
        for teacher in values["teacher"]:
            for reading in values["reading"]:
                for chosen in values["candidates"]:
                    for index in range(config.true_rewards):
                        runs = config.runs if index == 0 else config.runs_per_other_reward
                        for run_index in range(runs):
                            task = {"method": method, "reward_index": index, "run": run_index}
                            for key, value in (("teacher", teacher), ("reading", reading),
                                               ("candidates", chosen)):
                                if axes[key] is not None:
                                    task[key] = value
                            tasks.append(task)
    return tasks


def run(config: Config) -> dict[str, pd.DataFrame]:
    lds_tasks = ()
    if config.domain == "linear_combo":
        rewards = true_rewards(config.true_rewards)
    else:  # INQUIRE's tasks: 10 runs x `queries` query states each, then 10 test states
        lds_tasks = tuple(lds.draw_tasks(config.true_rewards, INQUIRE_RUNS * config.queries))
        rewards = np.array([t.reward for t in lds_tasks])
    tasks = tasks_of(config)
    if any(task.keys() - {"method", "reward_index", "run"} for task in tasks):
        # issue 30's comparison runs reward by reward, every cell of a reward together, so a
        # run stopped early holds whole (reward, run) blocks (D-37)
        tasks.sort(key=lambda task: (task["run"], task["reward_index"]))
    results = run_tasks(learn, tasks, cfg=config, context=Context(rewards, config, lds_tasks),
                        desc=FIGURE)
    if config.domain != "linear_combo":  # linear_combo's table keeps its columns
        results.insert(0, "domain", config.domain)
    return {"results": results}


# --- summary, figure and claims (from the table only) ------------------------------------------

def curves(results: pd.DataFrame, metric: str = "distance") -> pd.DataFrame:
    """Mean and standard error of ``metric`` per (method, query) over the runs: columns
    ``method``, ``query``, ``mean``, ``stderr``, ``runs``."""
    rows = []
    for method, part in results.groupby("method", sort=False):
        table = part.pivot_table(index=["reward_index", "run"], columns="query", values=metric)
        estimate = rrc.stats.mean_and_stderr(table.to_numpy())
        rows += [{"method": method, "query": int(q), "mean": float(m), "stderr": float(s),
                  "runs": len(table)} for q, m, s in zip(table.columns, estimate.mean,
                                                         estimate.stderr, strict=True)]
    return pd.DataFrame(rows)


def inquire_reward(results: pd.DataFrame) -> pd.DataFrame:
    """The rows of INQUIRE's own true reward (seed 42's first draw)."""
    return results[results["reward_index"] == 0]


def default_cells(results: pd.DataFrame) -> pd.DataFrame:
    """The rows of D-32's setting: the optimal teacher, rrc's reading, rrc's subset (every row
    when the table has none of :data:`AXES`)."""
    keep = np.ones(len(results), dtype=bool)
    for column, values in (("teacher", ["optimal"]), ("reading", ["sample", "none"]),
                           ("candidates", ["subset"])):
        if column in results:
            inquire = results["method"].isin(list(INQUIRE_METHODS))
            allowed = results[column].isin(values)
            if column == "reading":  # INQUIRE's learner is drawn with its own reading
                allowed = allowed.where(~inquire, results[column].isin(["pairwise", "none"]))
            if column == "candidates":
                allowed = allowed | inquire
            keep &= allowed.to_numpy()
    return results[keep]


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.linear_domain import distance_curves

    results = tables["results"]
    default = default_cells(results)
    panels = {"INQUIRE's reward (seed 42)": curves(inquire_reward(default))}
    if default["reward_index"].nunique() > 1:
        panels[f"{default['reward_index'].nunique()} true rewards"] = curves(default)
    reference = INQUIRE if domain_of(results) == "linear_combo" else {}  # its numbers' domain
    fig, _ = distance_curves(panels, reference, INQUIRE_QUERIES)
    return {FIGURE: fig}


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    results = default_cells(tables["results"])
    results = results[~results["method"].isin(list(INQUIRE_METHODS))]
    own = inquire_reward(results)
    return [
        Claim.check(FIGURE, "on INQUIRE's reward, all kinds (information gain) is at or below "
                    "the best single kind at the last query, within 2 SE of the paired "
                    "difference", lambda: claim_all_kinds_best(own)),
        Claim.check(FIGURE, "over the true rewards, all kinds (information gain) is at or "
                    "below the best single kind at the last query, within 2 SE of the paired "
                    "difference", lambda: claim_all_kinds_best(results)),
        Claim.check(FIGURE, "goal: all kinds' distance at or below INQUIRE no-demos' at "
                    f"queries {', '.join(map(str, INQUIRE_QUERIES))}, at most "
                    f"{GOAL_CPU_S:g} CPU s per run", lambda: claim_goal(own)),
        Claim.check(FIGURE, "all kinds (information gain) is below the random kind at the "
                    "last query beyond 2 SE of the paired difference",
                    lambda: claim_beats_random(own)),
        Claim.check(FIGURE, "all kinds by expected regret reduction reaches information gain's "
                    "performance at the last query, within 2 SE of the paired difference",
                    lambda: claim_regret_scorer(own)),
    ]


def paired_last(results: pd.DataFrame, metric: str = "distance") -> pd.DataFrame:
    """``metric`` at the last query, ``[(reward_index, run), method]``."""
    last = results[results["query"] == results["query"].max()]
    return last.pivot_table(index=["reward_index", "run"], columns="method", values=metric)


def _needs(paired: pd.DataFrame, *methods: str) -> str:
    missing = [m for m in methods if m not in paired.columns]
    return f"methods {', '.join(missing)} not run" if missing else ""


def _difference(paired: pd.DataFrame, first: str, second: str, digits: int = 3):
    """The paired difference ``first - second`` over the runs, and its evidence text."""
    difference = paired_difference(paired[first], paired[second])
    return difference, (f"paired difference {float(difference.mean):+.{digits}f} +/- "
                        f"{float(difference.stderr):.{digits}f} (SE, {len(paired)} runs)")


def claim_all_kinds_best(results: pd.DataFrame) -> tuple[bool, str]:
    paired = paired_last(results)
    single = [m for m in SINGLE if m in paired.columns]
    if missing := _needs(paired, "all_kinds") or ("" if single else "no single kind run"):
        return False, missing
    best = min(single, key=lambda m: paired[m].mean())
    difference, text = _difference(paired, "all_kinds", best)
    return verdict(difference.mean <= NOISE_STDERRS * difference.stderr + 1e-12, (
        f"query {int(results['query'].max())}: all kinds {paired['all_kinds'].mean():.3f}, best "
        f"single kind {best} {paired[best].mean():.3f}; {text}"), difference)


def domain_of(results: pd.DataFrame) -> str:
    """The table's domain: its ``domain`` column, which only ``linear_dynamical_system`` has."""
    return str(results["domain"].iloc[0]) if "domain" in results else "linear_combo"


def claim_goal(results: pd.DataFrame) -> tuple[bool, str]:
    if domain_of(results) != "linear_combo":
        return False, f"INQUIRE's numbers are for linear_combo; none for {domain_of(results)}"
    table = curves(results[results["method"] == "all_kinds"])
    if table.empty:
        return False, "all_kinds not run"
    means = table.set_index("query")["mean"]
    queries = [q for q in INQUIRE_QUERIES if q in means.index]
    if len(queries) < len(INQUIRE_QUERIES):
        return False, f"the run has {int(means.index.max())} queries; the goal needs 20"
    reference = dict(zip(INQUIRE_QUERIES, INQUIRE["no-demos"][0], strict=True))
    below = [means[q] <= reference[q] for q in queries]
    cpu = float(results[results["method"] == "all_kinds"].groupby(["reward_index", "run"])[
        "cpu_s"].first().mean())
    listing = ", ".join(f"q{q} {means[q]:.3f} vs {reference[q]:.3f}" for q in queries)
    return all(below) and cpu <= GOAL_CPU_S, (
        f"{listing}; {sum(below)} of {len(queries)} at or below; {cpu:.2f} CPU s per run "
        f"(goal <= {GOAL_CPU_S:g}, INQUIRE {INQUIRE['no-demos'][1]:g})")


def claim_beats_random(results: pd.DataFrame) -> tuple[bool, str]:
    paired = paired_last(results)
    if missing := _needs(paired, "all_kinds", "random_kind"):
        return False, missing
    difference, text = _difference(paired, "all_kinds", "random_kind")
    return verdict(difference.mean < -NOISE_STDERRS * difference.stderr, (
        f"all kinds {paired['all_kinds'].mean():.3f}, random kind "
        f"{paired['random_kind'].mean():.3f}; {text}"), difference)


def claim_regret_scorer(results: pd.DataFrame) -> tuple[bool, str]:
    paired = paired_last(results, "performance")
    if missing := _needs(paired, "all_kinds", "all_kinds_regret"):
        return False, missing
    difference, text = _difference(paired, "all_kinds", "all_kinds_regret", digits=4)
    return verdict(difference.mean <= NOISE_STDERRS * difference.stderr + 1e-12, (
        f"performance: regret reduction {paired['all_kinds_regret'].mean():.4f}, information "
        f"gain {paired['all_kinds'].mean():.4f}; (gain - regret) {text}"), difference)


main = hydra_entry(__name__, config_name="linear_domain")

if __name__ == "__main__":
    main()
