"""Figure 4's runs: the shared data (worlds, trajectory sets, held-out optima), one task per
(variant, method, r*), and the table of means and standard errors the plot and the claims read.

See the package docstring for what a task does and how it is made fast.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

import numpy as np

from pipelines.fig4.config import FIGURE, METRICS, Config
from pipelines.fig4.methods import hard_query_features, reported_score, select_hard, select_soft
from pipelines.framework import lazy, run_tasks, summarize
from pipelines.framework.runner import task_pool
from pipelines.gridworlds import held_out_regret
from pipelines.groups import (
    Trajectories,
    build_human,
    build_reward_space,
    build_scorer,
    build_worlds,
    draw_ground_truths,
)
from rrc import metrics
from rrc.belief import FeasibleSet, GridBelief
from rrc.envs.gridworld.planning import trajectory_library
from rrc.learning import active_learning
from rrc.selection import RandomScorer, ScoredQuery, candidate_pool

joblib = lazy("joblib")
pd = lazy("pandas")

__all__ = ["FIGURE", "run", "summary"]  # FIGURE: run_tasks' cache folder of this module's tasks

# Per worker process: the query chosen for a feasible set (a belief) does not depend on r*, and
# many r* share their early feasible sets (beliefs), so selections are memoized by (context,
# method, mask or belief); so is the diameter of a kept set, quadratic in its size.
_SELECTION_CACHE: dict[tuple, ScoredQuery] = {}
_DIAMETER_CACHE: dict[tuple, float] = {}


def plan_world(world, rewards: np.ndarray, trajectories: Trajectories,
               seed: np.random.SeedSequence, noisy: bool = True):
    """Trajectory sets of every pair of one world, the rows of each shuffled by its seed (the
    order in which comparison candidates are filled, see :mod:`rrc.selection.candidates`):
    the library's rows in their canonical order
    (:meth:`~rrc.envs.gridworld.planning.TrajectoryLibrary.ordered_by_features`), then permuted.

    ``noisy=False`` (the held-out worlds, which need each reward's optimal trajectory only)
    skips the noisy rollouts: the optimal features are the same either way.
    """
    sets = []
    n_noisy = trajectories.noisy_per_reward if noisy else 0
    for pair, child in enumerate(seed.spawn(len(world.start_goal_pairs))):
        rng = np.random.default_rng(child)
        xi = trajectory_library(
            world, pair, rewards, detour=trajectories.detour,
            noise_scale=trajectories.noise_scale, n_noisy=n_noisy, rng=rng,
        ).ordered_by_features()
        order = rng.permutation(len(xi.features))
        position = np.argsort(order)
        sets.append((xi.features[order], position[xi.optimal]))
    return sets


@dataclass(frozen=True, eq=False)
class Context:
    """What every task shares, planned once from the config.

    Attributes
    ----------
    key : str
        A digest of the config keys the selections depend on (the selection caches' key).
    rewards : ndarray, shape (reward, 3)
    train_features : list of ndarray (trajectory, 3)
        Xi of every training (world, start, goal), rows shuffled.
    query_features : list of ndarray (trajectory, 3)
        The rows of each Xi the hard selection needs (:func:`hard_query_features`).
    candidate_pools : list of ndarray of int
        :func:`rrc.selection.candidate_pool` of each Xi over the whole space.
    query_pools : list of ndarray of int
        The same of each set of ``query_features``.
    test_optimal : ndarray, shape (held-out set, reward, 3)
        Each reward's optimal features in every held-out (world, start, goal).
    config : Config
    """

    key: str
    rewards: np.ndarray
    train_features: list
    query_features: list
    candidate_pools: list
    query_pools: list
    test_optimal: np.ndarray
    config: Config


def build_context(config: Config) -> Context:
    """Rewards, training trajectory features and held-out optimal features, planned once."""
    rewards = build_reward_space(config)
    train, test = build_worlds(config.env)
    seeds = np.random.SeedSequence(config.env.seed).spawn(len(train) + len(test))
    with task_pool():  # the workers that then run the tasks
        planned = joblib.Parallel(n_jobs=config.n_jobs)(
            joblib.delayed(plan_world)(world, rewards, config.trajectories, seed,
                                       noisy=index < len(train))
            for index, (world, seed) in enumerate(zip(train + test, seeds, strict=True))
        )
    train_sets = [features for world in planned[: len(train)] for features, _ in world]
    test_optimal = np.stack(
        [features[optimal] for world in planned[len(train):] for features, optimal in world]
    )
    key_source = config.model_dump(mode="json", by_alias=True, include={
        "env", "reward_space", "trajectories", "selection", "max_candidates", "seed"})
    key = hashlib.sha256(json.dumps(key_source, sort_keys=True).encode()).hexdigest()[:16]
    query_features = [hard_query_features(f, rewards, config.max_candidates) for f in train_sets]
    return Context(
        key=key, rewards=rewards, train_features=train_sets, query_features=query_features,
        candidate_pools=[candidate_pool(rewards @ f.T) for f in train_sets],
        query_pools=[candidate_pool(rewards @ f.T) for f in query_features],
        test_optimal=test_optimal, config=config,
    )


def ground_truth_indices(config: Config) -> np.ndarray:
    """The r* (indices into the reward space): :func:`pipelines.groups.draw_ground_truths`,
    stream 4, in the order drawn (the soft runs take the first ones)."""
    return draw_ground_truths(config.reward_space.n, config.n_ground_truths, config.seed,
                              stream=4)


# --- one task ----------------------------------------------------------------------------------

def regret_of(context: Context, true_reward: int) -> np.ndarray:
    """``regret[reward, held-out set]`` of planning with each reward, under r*."""
    return held_out_regret(context.test_optimal, context.rewards, true_reward)


def hard_metrics(context: Context, mask: np.ndarray, regret: np.ndarray) -> dict:
    kept = regret[mask]
    return {
        "volume": metrics.volume(mask),
        "diameter": cached_diameter(context, mask),
        "max_regret": float(kept.max()),
        "avg_regret": float(kept.mean()),
    }


def cached_diameter(context: Context, mask: np.ndarray) -> float:
    """:func:`rrc.metrics.diameter` of the kept rewards, computed once per worker and mask."""
    key = (context.key, np.packbits(mask).tobytes())
    if key not in _DIAMETER_CACHE:
        _DIAMETER_CACHE[key] = metrics.diameter(context.rewards, mask)
    return _DIAMETER_CACHE[key]


def cached_selection(context: Context, method: str, feasible: FeasibleSet,
                     scorer) -> ScoredQuery:
    """The hard query for a feasible set, computed once per worker and mask (a random
    scorer's every time). The query sets are :func:`hard_query_features`' rows of Xi."""
    key = (context.key, method, np.packbits(feasible.mask).tobytes())
    if key not in _SELECTION_CACHE or isinstance(scorer, RandomScorer):
        _SELECTION_CACHE[key] = select_hard(method, context.query_features, feasible,
                                            context.config.max_candidates, scorer,
                                            pools=context.query_pools)
    return _SELECTION_CACHE[key]


def as_record(records: list[dict], scorer) -> list[dict]:
    """The learning loop's records as Figure 4's rows: the query's source is its query set
    (-1 for the prior), the score the one Figure 4 records (:func:`reported_score`)."""
    def row(record: dict) -> dict:
        renamed = {("query_set" if key == "source" else key): value
                   for key, value in record.items()}
        renamed["query_set"] = -1 if record["source"] is None else record["source"]
        renamed["score"] = reported_score(record["score"], scorer)
        return renamed

    return [row(record) for record in records]


def run_hard(task: dict, rng: np.random.Generator, context: Context) -> list[dict]:
    """Greedy selection (volume removal by default) with a perfectly rational human for r*
    (Figure 4)."""
    config, rewards = context.config, context.rewards
    regret = regret_of(context, task["true_reward"])
    scorer = build_scorer(config.selection, rng)
    run = active_learning(
        FeasibleSet.full(rewards),
        lambda feasible: cached_selection(context, task["method"], feasible, scorer),
        build_human(config.human, rewards[task["true_reward"]], rng), config.iterations,
        measure=lambda feasible: hard_metrics(context, feasible.mask, regret),
    )
    return as_record(run.records, scorer)


def soft_metrics(context: Context, belief: GridBelief, regret: np.ndarray) -> dict:
    mask = metrics.credible_set(belief.probabilities, context.config.soft.credible_mass)
    row = hard_metrics(context, mask, regret)
    row["avg_regret"] = float(belief.expectation(regret.mean(axis=1)))
    row["entropy"] = belief.entropy()
    return row


def cached_soft_selection(context: Context, method: str, belief: GridBelief,
                          scorer) -> ScoredQuery:
    """The soft query for a belief, computed once per worker and belief (every r* starts from
    the uniform prior; a random scorer's every time). The values of one query set at a time are
    computed over the belief's support, never the whole ``values[reward, trajectory]`` of every
    set."""
    soft = context.config.soft
    digest = hashlib.sha256(belief.log_weights.tobytes()).digest()
    key = (context.key, soft.beta, soft.max_candidates, soft.min_weight,
           soft.selection.model_dump_json(), method, digest)
    if key not in _SELECTION_CACHE or isinstance(scorer, RandomScorer):
        _SELECTION_CACHE[key] = select_soft(
            method, context.train_features, belief, soft.beta, soft.max_candidates,
            soft.min_weight, pools=context.candidate_pools, scorer=scorer,
        )
    return _SELECTION_CACHE[key]


def run_soft(task: dict, rng: np.random.Generator, context: Context) -> list[dict]:
    """Greedy information gain (by default), Boltzmann belief and Boltzmann human
    (Appendix C)."""
    soft, rewards = context.config.soft, context.rewards
    regret = regret_of(context, task["true_reward"])
    scorer = build_scorer(soft.selection, rng)
    run = active_learning(
        GridBelief.uniform(rewards),
        lambda belief: cached_soft_selection(context, task["method"], belief, scorer),
        build_human(soft.human, rewards[task["true_reward"]], rng), context.config.iterations,
        measure=lambda belief: soft_metrics(context, belief, regret),
    )
    return as_record(run.records, scorer)


def run_one(task: dict, rng: np.random.Generator, context: Context) -> pd.DataFrame:
    """One (variant, method, r*) run: a row per iteration."""
    if task["variant"] == "hard":
        rows = run_hard(task, rng, context)
    else:
        rows = run_soft(task, rng, context)
    return pd.DataFrame(rows)


def tasks_for(config: Config) -> list[dict]:
    truths = ground_truth_indices(config)
    tasks = [{"variant": "hard", "method": m, "true_reward": int(r)}
             for m in config.methods for r in truths]
    if config.soft:
        tasks += [{"variant": "soft", "method": m, "true_reward": int(r)}
                  for m in config.methods for r in truths[: config.soft.n_ground_truths]]
    return tasks


def run(config: Config) -> dict[str, pd.DataFrame]:
    context = build_context(config)
    results = run_tasks(run_one, tasks_for(config), cfg=config, context=context,
                        desc="fig4 runs")
    return {"results": results}


def summary(results: pd.DataFrame, variant: str = "hard") -> pd.DataFrame:
    """Mean and standard error over r* of every metric, per (method, iteration)."""
    frame = results[results["variant"] == variant].copy()
    frame["chose_demonstration"] = (frame["feedback"] == "demonstration").astype(float)
    return summarize(frame, ["method", "iteration"], [*METRICS, "chose_demonstration"])
