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
at the same state; the same methods, candidates and readings). INQUIRE's numbers (the figure's
points, the goal) are for ``linear_combo`` only.

Table ``results``: one row per (method, true reward, run, query), query 0 the prior:
``method``, ``reward_index`` (0 is INQUIRE's reward), ``run``, ``query``, ``kind`` (asked, ``none``
for the prior), ``answered`` (False for a correction the teacher does not give), ``distance``,
``performance``, ``cpu_s`` and ``wall_s`` (the run's process CPU time and wall time, teacher
included, on every row of the run); in ``linear_dynamical_system`` a first column ``domain``.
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
from pipelines.linear_domain import lds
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
from rrc.answers import Ordinal, SetValued
from rrc.stats import NOISE_STDERRS, paired_difference

pd = lazy("pandas")

FIGURE = "linear_domain"
GROUP = "beyond"
KNOWN_FAILURES = ("all kinds by expected regret reduction reaches",)  # D-32
SINGLE = {"preferences": "comparison", "binary": "binary", "corrections": "correction"}
KINDS = tuple(SINGLE.values())
METHODS = (*SINGLE, "all_kinds", "all_kinds_regret", "random_kind")
INQUIRE_RUNS = 10
"""INQUIRE's ``--runs``: run ``r`` of true reward ``t`` takes its weight block ``t * 10 + r``."""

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

    sizes = at_most(("candidates.pairs", "samples"), ("candidates.binary", "samples"))


validate = validator(Config)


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


def inquire_streams(reward_index: int, run: int, config: Config):
    """INQUIRE's draws for one run: its initial weight samples, and a generator of its query
    samples (the ``pref-only`` / ``corr-only`` agents' stream, which does not depend on the
    answers)."""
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
            restart_weight_samples(config.weight_samples, agent)
            yield sample

    return initial, query_samples()


@dataclass(frozen=True, eq=False)
class Protocol:
    """One run's draws in its domain: the initial weight samples; the query samples, each as
    ``(features, teacher, plans)`` (the sample's features, the teacher of that sample, and the
    features of the optimal trajectories of rewards ``[particle, feature]``); the performance
    of an estimate."""

    initial: np.ndarray
    queries: object
    performance: object


def protocol(reward_index: int, run: int, context: Context) -> Protocol:
    """The draws of run ``run`` of true reward ``reward_index`` in ``config.domain``: INQUIRE's
    (:func:`inquire_streams`; in ``linear_dynamical_system`` the query samples start at INQUIRE's
    query states, :func:`pipelines.linear_domain.lds.agent_samples`)."""
    config, truth = context.config, context.rewards[reward_index]
    initial, samples = inquire_streams(reward_index, run, config)
    if config.domain == "linear_combo":
        teacher = LinearTeacher(truth, n_samples=config.samples,
                                max_batches=config.teacher_max_batches)
        return Protocol(initial, ((sample, teacher, lambda rewards: rewards) for sample in samples),
                        lambda estimate: performance(estimate, truth))
    task = context.tasks[reward_index]  # INQUIRE's scripts: -I (the optimum's pool) = -N 1000
    teacher = lds.LDSTeacher(truth, n_samples=config.samples, n_optimal=config.samples,
                             max_batches=config.teacher_max_batches)
    samples = lds.agent_samples(task, run, config.queries, config.samples, config.weight_samples,
                                n_optimal=config.samples)
    return Protocol(initial, ((sample.features, teacher.at(sample), sample.optimal_trajectories)
                              for sample in samples),
                    lambda estimate: lds.performance(estimate, task, config.samples))


def candidates(kinds, sample: np.ndarray, config: Config) -> list[rrc.QueryBatch]:
    """This query's candidates of ``kinds``, built from the fresh ``sample`` (D-32)."""
    beta, n = config.beta, len(sample)
    batches = []
    if "comparison" in kinds:
        batches.append(rrc.QueryBatch.comparisons(sample, np.arange(config.candidates.pairs),
                                                  beta=beta))
    if "binary" in kinds:
        shown = np.arange(config.candidates.binary)
        if config.binary == "threshold":  # the rated trajectory, then the sample as references
            choices = np.column_stack([shown, np.broadcast_to(np.arange(n), (len(shown), n))])
            batches.append(rrc.QueryBatch("binary", choices, sample, beta,
                                          model=Ordinal([BINARY_QUANTILE])))
        else:  # the shown trajectory, then the others
            choices = np.array([[i, *np.delete(np.arange(n), i)] for i in shown])
            batches.append(rrc.QueryBatch("set_valued", choices, sample, beta,
                                          model=SetValued.first_or_rest(n)))
    if "correction" in kinds:  # trajectories 1..n-1, the first of them (index 1) shown
        batches.append(rrc.QueryBatch("correction", np.arange(1, n)[None], sample, beta))
    return batches


def answer(query: rrc.Feedback, sample: np.ndarray, teacher: LinearTeacher,
           config: Config) -> rrc.Feedback | None:
    """The teacher's answer to ``query`` as the learner reads it (None: no correction given)."""
    env, shown = LinearSample(sample), sample[query.shown[0]]
    if query.kind == "comparison":
        return query.answered(teacher.preference(query.choice_features))
    if query.kind == "binary":
        return query.answered(int(teacher.binary(shown)))
    if query.kind == "set_valued":
        return query.answered(0 if teacher.binary(shown) else 1)
    try:
        corrected = teacher.correction(shown)
    except RuntimeError:  # the pool search's bound (teacher_max_batches): no answer, D-32
        corrected = None
    if corrected is None:
        return None
    others = np.delete(sample, query.shown[0], axis=0)
    return rrc.Feedback.composed(env, corrected, list(others), beta=config.beta)


def scorer_for(method: str, belief: rrc.ParticleBelief, rng: np.random.Generator,
               plans=lambda rewards: rewards):
    if method == "all_kinds_regret":  # the robot's plans: each particle's optimal trajectory
        return rrc.ExpectedRegretReduction(plans(belief.particles))
    if method == "random_kind":
        return rrc.RandomScorer(rng, per="kind")
    return rrc.InformationGain()


def learn(task: dict, rng: np.random.Generator, context: Context) -> pd.DataFrame:
    """One run of one method: ``queries`` queries, the distance after each."""
    config, method = context.config, task["method"]
    truth = context.rewards[task["reward_index"]]
    draws = protocol(task["reward_index"], task["run"], context)
    belief = rrc.ParticleBelief(draws.initial, np.zeros(len(draws.initial)), rng)
    kinds = (SINGLE[method],) if method in SINGLE else KINDS
    rows = [_row(0, "none", True, belief, truth, draws.performance)]
    cpu, wall = time.process_time(), time.perf_counter()
    for query_number in range(1, config.queries + 1):
        sample, teacher, plans = next(draws.queries)
        scorer = scorer_for(method, belief, rng, plans)
        query = rrc.best_query(candidates(kinds, sample, config), belief, scorer).query
        feedback = answer(query, sample, teacher, config)
        if feedback is not None:
            # one stream for the run, as INQUIRE draws from one: the belief's moves and the
            # random kind's picks share the task's generator (D-32)
            belief = belief.update(feedback, rng=rng)
        kind = "binary" if query.kind == "set_valued" else query.kind
        rows.append(_row(query_number, kind, feedback is not None, belief, truth,
                         draws.performance))
    frame = pd.DataFrame(rows)
    frame["cpu_s"] = time.process_time() - cpu
    frame["wall_s"] = time.perf_counter() - wall
    return frame


def _row(query: int, kind: str, answered: bool, belief, truth: np.ndarray, score) -> dict:
    estimate = belief.mean()
    return {"query": query, "kind": kind, "answered": answered,
            "distance": float(distance(estimate, truth)),
            "performance": float(score(estimate))}


def run(config: Config) -> dict[str, pd.DataFrame]:
    tasks = ()
    if config.domain == "linear_combo":
        rewards = true_rewards(config.true_rewards)
    else:  # INQUIRE's tasks: 10 runs x `queries` query states each, then 10 test states
        tasks = tuple(lds.draw_tasks(config.true_rewards, INQUIRE_RUNS * config.queries))
        rewards = np.array([t.reward for t in tasks])
    runs = [{"method": method, "reward_index": index, "run": run_index}
             for method in config.methods
             for index in range(config.true_rewards)
             for run_index in range(config.runs if index == 0 else config.runs_per_other_reward)]
    results = run_tasks(learn, runs, cfg=config, context=Context(rewards, config, tasks),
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


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.linear_domain import distance_curves

    results = tables["results"]
    panels = {"INQUIRE's reward (seed 42)": curves(inquire_reward(results))}
    if results["reward_index"].nunique() > 1:
        panels[f"{results['reward_index'].nunique()} true rewards"] = curves(results)
    reference = INQUIRE if domain_of(results) == "linear_combo" else {}  # its numbers' domain
    fig, _ = distance_curves(panels, reference, INQUIRE_QUERIES)
    return {FIGURE: fig}


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    results = tables["results"]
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
