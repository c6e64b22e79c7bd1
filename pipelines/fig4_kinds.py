"""Beyond the paper: active selection among every feedback kind the RGB gridworlds ground.

Figure 4's soft setting (a Boltzmann belief over the Fibonacci sphere, a Boltzmann human,
greedy information gain, Appendix C), with candidate queries of every kind of Table 1 that a
query set grounds (:mod:`rrc.envs.gridworld.feedback`, D-21): "all_kinds" chooses among the kinds
of ``all_kinds``, against Figure 4's demonstrations, comparisons and both, all four on the same
trajectory libraries and through the same :func:`rrc.selection.best_query` (``costs`` per kind
subtracted from the gain, for every method). A fifth method, "all_kinds_decision" (D-30), asks
among the same kinds by the expected reduction in the regret of the robot's plan
(:class:`rrc.selection.ExpectedRegretReduction`) in place of information gain, the plans being
every reward's optimal trajectory in the held-out (world, start, goal) of the regret
(``decision_plans: held_out``) or in the training query sets (``training``).

``run`` plans one trajectory library per training (world, start, goal) of the first
``query_sets_per_world`` pairs of each training world, and the optimal trajectory of every
reward in the first ``held_out_sets_per_world`` pairs of each held-out world; then one task per
(method, r*) asks ``iterations`` queries.

The table ``results`` has one row per (method, true reward, iteration), iteration 0 being the
prior: the kind asked, its query set and gain, the volume of the credible set (the smallest
set of rewards holding ``credible_mass`` of the belief, as a fraction of the sphere),
the max held-out regret over it, the average held-out regret (the belief's expectation) and
the belief's entropy. Regret is ``r*(xi_{r*}) - r*(xi_r)`` on the held-out (world, start, goal).

The claims (D-22, and D-30 for all_kinds_decision) were written down before the numbers were
seen; they compare all_kinds with both, and all_kinds_decision with all_kinds and both, paired
over the same r*. D-22's claims keep their four methods.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import AfterValidator, Field

from pipelines.framework import (
    Base,
    Beta,
    Claim,
    Resources,
    Schema,
    at_most,
    checked_by,
    distinct,
    hydra_entry,
    lazy,
    run_tasks,
    summarize,
    validator,
    verdict,
)
from pipelines.gridworlds import METHOD_KINDS, held_out_regret
from pipelines.groups import (
    RewardSpace3D,
    RGBWorlds,
    Trajectories,
    build_reward_space,
    build_worlds,
    draw_ground_truths,
)
from rrc import metrics
from rrc.belief import GridBelief
from rrc.envs.gridworld.feedback import GROUNDED_KINDS, GridFeedbackEnvironment
from rrc.envs.gridworld.planning import manhattan, plan, trajectory_library
from rrc.learning import BoltzmannHuman, active_learning
from rrc.selection import (
    ExpectedRegretReduction,
    InformationGain,
    best_query,
    candidate_queries,
    plan_table,
)
from rrc.stats import NOISE_STDERRS, beyond_noise, paired_difference

joblib = lazy("joblib")
pd = lazy("pandas")

FIGURE = "fig4_kinds"
GROUP = "beyond"
KNOWN_FAILURES = (  # D-22, D-30
    "all kinds reaches both",
    "at the last iteration all_kinds_decision's average regret is not above both's",
    "all_kinds_decision reaches both",
)
DECISION = "all_kinds_decision"
"""The decision-aware method (D-30): all kinds, by the expected reduction in plan regret."""
METHODS = ("demonstrations", "comparisons", "both", "all_kinds", DECISION)
ALL_KINDS_METHODS = ("all_kinds", DECISION)
"""The methods that ask among every kind of ``all_kinds``."""
DECISION_PLANS = ("held_out", "training")
METRICS = ("volume", "max_regret", "avg_regret", "entropy")

# Per worker process: the query chosen depends on the belief alone (not on r*), and every run of
# a method starts from the same prior, so selections are memoized by (context, method, belief).
_SELECTION_CACHE: dict[tuple, object] = {}

# --- config -----------------------------------------------------------------------------------

class Grounding(Schema):
    n_corrections: int = Field(ge=2)
    segment_length: int = Field(ge=1)
    proxy_count: int = Field(ge=1)


Methods = Annotated[list[Literal[METHODS]], Field(min_length=1), AfterValidator(distinct)]
Kinds = Annotated[list[Literal[GROUNDED_KINDS]], Field(min_length=1), AfterValidator(distinct)]


class Config(Base):
    env: RGBWorlds
    reward_space: RewardSpace3D  # the gridworld's RGB features
    trajectories: Trajectories
    query_sets_per_world: int = Field(ge=1)
    held_out_sets_per_world: int = Field(ge=1)
    n_ground_truths: int = Field(ge=1)
    iterations: int = Field(ge=1)
    beta: Beta
    methods: Methods
    all_kinds: Kinds
    costs: dict[Literal[GROUNDED_KINDS], Annotated[float, Field(ge=0.0)]] = {}
    max_candidates: int = Field(ge=2)
    min_weight: float
    credible_mass: float = Field(gt=0.0, lt=1.0)
    decision_plans: Literal[DECISION_PLANS]
    grounding: Grounding

    min_weight_range = checked_by("min_weight", InformationGain)
    sizes = at_most(("query_sets_per_world", "env.n_pairs"),
                    ("held_out_sets_per_world", "env.n_pairs"),
                    ("n_ground_truths", "reward_space.n"),
                    ("grounding.proxy_count", "reward_space.n"))


validate = validator(Config)


PLANS_PER_SET_SHARE = 0.1
"""Distinct optimal trajectories of a plan set per reward of the space, roughly (for the
estimate)."""


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): the trajectory libraries with
    their paths and the values of a query set (memory), planning and every kind's candidates over
    every query set at every iteration (work)."""
    n, env, sizes = config.reward_space.n, config.env, config.trajectories
    horizon = env.height + env.width + sizes.detour
    cells = (env.height + 2) * (env.width + 2)
    trajectories = n * (1 + sizes.noisy_per_reward)
    query_sets = config.query_sets_per_world * env.n_train
    memory = 8.0 * (query_sets * trajectories * (horizon + 4) + n * trajectories
                    + 256 * (horizon + 1) * cells)
    planning = (query_sets + config.held_out_sets_per_world * env.n_test) * n * horizon * cells
    answers = trajectories + config.max_candidates**2 + trajectories * horizon
    selection = len(config.methods) * config.n_ground_truths * config.iterations * query_sets * (
        n * answers)
    # the decision-aware method: every answer's posterior against every plan of every plan set
    # (the distinct optimal trajectories of a set, PLANS_PER_SET_SHARE of the rewards' count)
    plan_sets = (config.held_out_sets_per_world * env.n_test if config.decision_plans ==
                 "held_out" else query_sets)
    decision = config.methods.count(DECISION) * config.n_ground_truths * config.iterations * (
        query_sets * n * answers * plan_sets * max(1.0, PLANS_PER_SET_SHARE * n))
    return Resources(memory * max(1, config.n_jobs), planning + selection + decision, (
        "reward_space.n", "iterations", "max_candidates", "n_ground_truths",
        "query_sets_per_world", "trajectories.noisy_per_reward", "env.height", "env.width"))



def plan_world(world, rewards: np.ndarray, config: Config, seed: np.random.SeedSequence,
               train: bool, proxies: np.ndarray) -> list:
    """The libraries (training world) or the held-out optimal features of the first pairs."""
    trajectories, grounding = config.trajectories, config.grounding
    if not train:
        return [plan(world, rewards, int(start), int(goal),
                     manhattan(world, start, goal) + trajectories.detour)[0]
                for start, goal in world.start_goal_pairs[:config.held_out_sets_per_world]]
    return [
        GridFeedbackEnvironment(
            trajectory_library(
                world, pair, rewards, detour=trajectories.detour,
                noise_scale=trajectories.noise_scale,
                n_noisy=trajectories.noisy_per_reward, rng=np.random.default_rng(child),
            ),
            n_corrections=grounding.n_corrections, segment_length=grounding.segment_length,
            proxies=proxies,
        )
        for pair, child in enumerate(seed.spawn(config.query_sets_per_world))
    ]


def ground_truth_indices(config: Config) -> np.ndarray:
    """The r* (indices into the reward space): :func:`pipelines.groups.draw_ground_truths`,
    stream 4, in the order drawn, as Figure 4's."""
    return draw_ground_truths(config.reward_space.n, config.n_ground_truths, config.seed,
                              stream=4)


@dataclass(frozen=True, eq=False)
class Context:
    """What every task shares, planned once from the config: ``key`` (a digest of the config,
    the selection cache's key), ``rewards[reward, 3]``, the training query sets
    (``environments``, each a GridFeedbackEnvironment over its library), the held-out optimal
    features ``test_optimal[set, reward, 3]``, the decision-aware method's plan sets
    ``decision_plans[set, plan, 3]`` (:func:`rrc.selection.plan_table`), and the config."""

    key: str
    rewards: np.ndarray
    environments: list
    test_optimal: np.ndarray
    decision_plans: np.ndarray
    config: Config


def decision_plans(config: Config, rewards: np.ndarray, environments: list,
                   test_optimal: np.ndarray) -> np.ndarray:
    """The plan sets of the decision-aware method (D-30): every reward's optimal trajectory in
    each held-out (world, start, goal), or its best library path in each training query set."""
    if config.decision_plans == "held_out":
        return plan_table(test_optimal)
    libraries = [env.library.features for env in environments]
    return plan_table([features[np.argmax(rewards @ features.T, axis=1)]
                       for features in libraries])


def build_context(config: Config) -> Context:
    rewards = build_reward_space(config)
    train, test = build_worlds(config.env)
    seeds = np.random.SeedSequence(config.env.seed).spawn(len(train) + len(test))
    proxies = rewards[draw_ground_truths(len(rewards), config.grounding.proxy_count,
                                         config.seed, stream=5, sort=True)]
    planned = joblib.Parallel(n_jobs=config.n_jobs)(
        joblib.delayed(plan_world)(world, rewards, config, seed, index < len(train), proxies)
        for index, (world, seed) in enumerate(zip(train + test, seeds, strict=True))
    )
    key_source = config.model_dump(mode="json", by_alias=True,
                                   exclude={"n_jobs", "progress", "paths"})
    environments = [env for world in planned[: len(train)] for env in world]
    test_optimal = np.stack([f for world in planned[len(train):] for f in world])
    return Context(
        key=hashlib.sha256(json.dumps(key_source, sort_keys=True).encode()).hexdigest()[:16],
        rewards=rewards,
        environments=environments,
        test_optimal=test_optimal,
        decision_plans=decision_plans(config, rewards, environments, test_optimal),
        config=config,
    )


# --- one task ----------------------------------------------------------------------------------

def measure(belief: GridBelief, regret: np.ndarray, mass: float) -> dict:
    mask = metrics.credible_set(belief.probabilities, mass)
    return {
        "volume": metrics.volume(mask),
        "max_regret": float(regret[mask].max()),
        "avg_regret": float(belief.expectation(regret.mean(axis=1))),
        "entropy": belief.entropy(),
    }


def method_kinds(config: Config, method: str) -> tuple[str, ...]:
    return tuple(config.all_kinds) if method in ALL_KINDS_METHODS else METHOD_KINDS[method]


def method_scorer(context: Context, method: str):
    """Information gain, or for the decision-aware method the expected reduction in the regret
    of the robot's plan over the context's plan sets (D-30)."""
    min_weight = context.config.min_weight
    if method == DECISION:
        return ExpectedRegretReduction(context.decision_plans, min_weight)
    return InformationGain(min_weight)


def run_one(task: dict, rng: np.random.Generator, context: Context) -> pd.DataFrame:
    """One (method, r*) run: greedy selection among the method's kinds, by its scorer."""
    config, rewards = context.config, context.rewards
    kinds = method_kinds(config, task["method"])
    scorer = method_scorer(context, task["method"])
    regret = held_out_regret(context.test_optimal, rewards, task["true_reward"])

    def select(belief: GridBelief):
        key = (context.key, task["method"], hashlib.sha256(belief.log_weights.tobytes()).digest())
        if key not in _SELECTION_CACHE:
            candidates = candidate_queries(
                context.environments, kinds, belief, beta=config.beta,
                max_candidates=config.max_candidates, min_weight=config.min_weight,
            )
            _SELECTION_CACHE[key] = best_query(candidates, belief, scorer, costs=config.costs)
        return _SELECTION_CACHE[key]

    run = active_learning(
        GridBelief.uniform(rewards), select,
        BoltzmannHuman(rewards[task["true_reward"]], config.beta, rng), config.iterations,
        measure=lambda belief: measure(belief, regret, config.credible_mass),
    )
    frame = pd.DataFrame(run.records).rename(columns={"source": "query_set"})
    frame["query_set"] = frame["query_set"].fillna(-1).astype(int)
    return frame


def tasks_for(config: Config) -> list[dict]:
    return [{"method": method, "true_reward": int(r)}
            for method in config.methods for r in ground_truth_indices(config)]


def run(config: Config) -> dict[str, pd.DataFrame]:
    context = build_context(config)
    results = run_tasks(run_one, tasks_for(config), cfg=config, context=context,
                        desc="fig4_kinds runs")
    return {"results": results}


# --- figures and claims ------------------------------------------------------------------------

def curves_of(results: pd.DataFrame) -> dict:
    """``curves[method][metric] = (mean, stderr)`` over r* and ``curves[method]["iteration"]``."""
    table = summarize(results, ["method", "iteration"], METRICS)
    curves = {}
    for method in [m for m in METHODS if m in set(table["method"])]:
        rows = table[table["method"] == method].sort_values("iteration")
        curves[method] = {metric: (rows[f"{metric}_mean"].to_numpy(),
                                   rows[f"{metric}_stderr"].fillna(0).to_numpy())
                          for metric in METRICS}
        curves[method]["iteration"] = rows["iteration"].to_numpy()
    return curves


def kind_shares(results: pd.DataFrame, method: str = "all_kinds") -> pd.DataFrame:
    """Share of the runs of ``method`` asking each kind, a row per iteration >= 1."""
    asked = results[(results["method"] == method) & (results["iteration"] > 0)]
    shares = pd.crosstab(asked["iteration"], asked["feedback"], normalize="index")
    order = [kind for kind in GROUNDED_KINDS if kind in shares.columns]
    return shares[order + [kind for kind in shares.columns if kind not in order]]


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.fig4_kinds import kinds_curves

    results = tables["results"]
    shares = {}
    for method in [m for m in ALL_KINDS_METHODS if m in set(results["method"])]:
        table = kind_shares(results, method)
        shares[method] = (table.index.to_numpy(),
                          {kind: table[kind].to_numpy() for kind in table.columns})
    fig, _ = kinds_curves(curves_of(results), shares)
    return {"fig4_kinds": fig}


def paired_at(results: pd.DataFrame, metric: str, iteration: int) -> dict[str, np.ndarray]:
    """``metric`` at ``iteration`` per method, as arrays in the order of the sorted r*."""
    rows = results[results["iteration"] == iteration]
    table = rows.pivot(index="true_reward", columns="method", values=metric).sort_index()
    return {method: table[method].to_numpy(float) for method in table.columns}


D22_METHODS = METHODS[:4]
"""The methods D-22's claims are about (fixed before all_kinds_decision existed)."""
LABELS = {"all_kinds": "all kinds", "both": "both", DECISION: DECISION}


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    results = tables["results"]
    present = set(results["method"])
    if not {"both", "all_kinds"} <= present:
        return [Claim(FIGURE, "both and all_kinds ran", False,
                      f"methods present: {sorted(present)}")]
    curves = curves_of(results)
    last = int(results["iteration"].max())
    d22_curves = {method: curve for method, curve in curves.items() if method in D22_METHODS}
    return [
        Claim.check(FIGURE, "every method's average regret falls from the prior to the last "
                    "iteration", lambda: claim_regret_falls(d22_curves)),
        Claim.check(FIGURE, "all kinds reaches both's final average regret in no more "
                    "iterations than both", lambda: claim_reaches_as_fast(curves)),
        *(Claim.check(FIGURE, f"at the last iteration all kinds' {label} is not above both's "
                      "beyond 2 standard errors of the paired difference over r*",
                      lambda metric=metric: claim_not_worse(results, metric, last))
          for metric, label in (("avg_regret", "average regret"), ("max_regret", "max regret"),
                                ("volume", "credible-set volume"))),
        Claim.check(FIGURE, "all kinds asks kinds other than demonstrations and comparisons in "
                    "at least 10% of its queries", lambda: claim_other_kinds(results)),
        *decision_claims(results, curves, last, present),
    ]


def decision_claims(results: pd.DataFrame, curves: dict, last: int, present: set) -> list[Claim]:
    """D-30's claims about all_kinds_decision, against all_kinds and both, paired over r*."""
    if DECISION not in present:
        return [Claim(FIGURE, f"{DECISION} ran", False, f"methods present: {sorted(present)}")]
    return [
        Claim.check(FIGURE, f"{DECISION}'s average regret falls from the prior to the last "
                    "iteration", lambda: claim_regret_falls({DECISION: curves[DECISION]})),
        *(Claim.check(FIGURE, f"at the last iteration {DECISION}'s average regret is not above "
                      f"{whose} beyond 2 standard errors of the paired difference over r*",
                      lambda other=other: claim_not_worse(results, "avg_regret", last, DECISION,
                                                          other))
          for other, whose in (("all_kinds", "all kinds'"), ("both", "both's"))),
        Claim.check(FIGURE, f"{DECISION} reaches both's final average regret in no more "
                    "iterations than both", lambda: claim_reaches_as_fast(curves, DECISION)),
        Claim.check(FIGURE, f"at the last iteration {DECISION}'s belief entropy is above all "
                    "kinds' beyond 2 standard errors of the paired difference over r* (it "
                    "learns what the plans depend on, not the whole reward)",
                    lambda: claim_above(results, "entropy", last, DECISION, "all_kinds")),
    ]


def claim_regret_falls(curves: dict) -> tuple[bool, str]:
    falls = {method: (curve["avg_regret"][0][0], curve["avg_regret"][0][-1])
             for method, curve in curves.items()}
    passed = all(final < prior for prior, final in falls.values())
    return passed, "; ".join(f"{method}: {prior:.4g} -> {final:.4g}"
                             for method, (prior, final) in falls.items())


def claim_reaches_as_fast(curves: dict, method: str = "all_kinds") -> tuple[bool, str]:
    both = curves["both"]["avg_regret"][0]
    kinds = curves[method]["avg_regret"][0]
    target = both[-1]
    both_first = int(np.flatnonzero(both <= target + 1e-12)[0])
    reached = np.flatnonzero(kinds <= target + 1e-12)
    kinds_first = int(reached[0]) if reached.size else None
    passed = kinds_first is not None and kinds_first <= both_first
    return passed, (f"both's average regret at the last iteration: {target:.4g}, first reached "
                    f"by both at iteration {both_first}, by {LABELS[method]} at iteration "
                    f"{kinds_first}")


def _paired_evidence(paired: dict, difference, iteration: int, first: str,
                     second: str) -> str:
    return (f"iteration {iteration}: {LABELS[first]} {paired[first].mean():.4g}, "
            f"{LABELS[second]} {paired[second].mean():.4g}; paired difference "
            f"{float(difference.mean):.4g} +/- {float(difference.stderr):.2g} (standard error, "
            f"{len(paired[second])} r*)")


def claim_not_worse(results: pd.DataFrame, metric: str, iteration: int, first: str = "all_kinds",
                    second: str = "both") -> tuple[bool, str]:
    paired = paired_at(results, metric, iteration)
    difference = paired_difference(paired[first], paired[second])
    mean, stderr = float(difference.mean), float(difference.stderr)
    passed = mean <= NOISE_STDERRS * stderr + 1e-12  # nan or inf: verdict fails it, with why
    return verdict(passed, _paired_evidence(paired, difference, iteration, first, second),
                   difference)


def claim_above(results: pd.DataFrame, metric: str, iteration: int, first: str,
                second: str) -> tuple[bool, str]:
    """``first``'s metric above ``second``'s beyond noise (2 standard errors, finite)."""
    paired = paired_at(results, metric, iteration)
    difference = paired_difference(paired[first], paired[second])
    passed = bool(beyond_noise(difference))
    return verdict(passed, _paired_evidence(paired, difference, iteration, first, second),
                   difference)


def claim_other_kinds(results: pd.DataFrame) -> tuple[bool, str]:
    asked = results[(results["method"] == "all_kinds") & (results["iteration"] > 0)]["feedback"]
    counts = asked.value_counts()
    others = int((~asked.isin(["demonstration", "comparison"])).sum())
    other = others / len(asked) if len(asked) else 0.0
    listing = ", ".join(f"{kind} {count}" for kind, count in counts.items())
    return other >= 0.1, (f"share of other kinds {others} of {len(asked)} queries ({other:.2%}, "
                          f"asked >= 10%; {listing})")


main = hydra_entry(__name__, config_name="fig4_kinds")

if __name__ == "__main__":
    main()
