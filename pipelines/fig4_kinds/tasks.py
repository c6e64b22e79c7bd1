"""fig4_kinds' work: the worlds and plan sets every task shares, one task per (method, r*), and
the curves over r* that the figure and the claims read from the table."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

import numpy as np

from pipelines.fig4_kinds.config import (
    ALL_KINDS_METHODS,
    DECISION,
    FIGURE,
    METHODS,
    METRICS,
    Config,
)
from pipelines.framework import lazy, run_tasks, summarize
from pipelines.framework.runner import task_pool
from pipelines.gridworlds import METHOD_KINDS, held_out_regret
from pipelines.groups import build_reward_space, build_worlds, draw_ground_truths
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

joblib = lazy("joblib")
pd = lazy("pandas")

# FIGURE: run_tasks' cache folder of this module's tasks
__all__ = ["FIGURE", "curves_of", "kind_shares", "run"]

# Per worker process: the query chosen depends on the belief alone (not on r*), and every run of
# a method starts from the same prior, so selections are memoized by (context, method, belief).
_SELECTION_CACHE: dict[tuple, object] = {}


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
    with task_pool():  # the workers that then run the tasks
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


# --- curves over r*, for the figure and the claims (from the table only) --------------------------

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
