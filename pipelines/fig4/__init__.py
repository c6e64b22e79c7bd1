"""Figure 4: active demonstrations vs comparisons vs both, on the RGB gridworlds of Figure 3.

``run`` builds the worlds, plans every reward of the sphere in every (world, start, goal) once
(the trajectory sets Xi of the training worlds, the optimal trajectories of the held-out ones)
and hands these to one task per (variant, method, ground-truth reward). A hard task queries
``iterations`` times with greedy volume removal and a perfectly rational human; a soft task
(Appendix C) with greedy information gain, a Boltzmann belief and a Boltzmann human.

The table ``results`` has one row per (variant, method, true reward, iteration), iteration 0
being the prior: volume (fraction of the sphere kept), diameter, max and average regret on the
held-out worlds (``r*(xi_{r*}) - r*(xi_r)`` over the held-out (world, start, goal) and the kept
rewards r; PAPER.md fixes the paper's typo), the type asked and its score. Soft rows take these
metrics on the smallest set of rewards holding ``soft.credible_mass`` of the belief, the
average regret as the belief's expectation.

Speed (the whole figure at the paper's sizes takes about 20-30 s on two cores):
planning is batched over the sphere (:mod:`rrc.envs.planning`), one job per world; the hard
selection works on the rows of Xi that can matter to it
(:func:`pipelines.fig4.methods.hard_query_features`, exact for demonstrations) and is
memoized per worker by feasible mask, since the query depends on the feasible set alone and
many r* share their first sets; the soft selection is memoized the same way by belief (every
r* starts from the uniform prior), computes one query set's values at a time over the
belief's support from the trajectory features (:func:`pipelines.fig4.methods.select_soft`: no
``values[reward, trajectory]`` of every set is held, which at 10^4 rewards would be
gigabytes), counts comparison candidates on each set's
:func:`rrc.selection.candidate_pool`, leaves out rewards lighter than ``soft.min_weight``
(the default 1e-9 drops at most n * 1e-9 of the mass, changing a gain by about that mass
times log |C|; 0 is exact and slower) and searches pairs among ``soft.max_candidates``
trajectories per set. Diameters (quadratic in the kept set) are memoized by mask.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import AfterValidator, Field

from pipelines.fig4.methods import hard_query_features, reported_score, select_hard, select_soft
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
)
from pipelines.gridworlds import METHODS, held_out_regret
from pipelines.groups import (
    Human,
    RationalHuman,
    RewardSpace3D,
    RGBWorlds,
    Scorer,
    Trajectories,
    build_human,
    build_reward_space,
    build_scorer,
    build_worlds,
    draw_ground_truths,
)
from rrc import metrics
from rrc.belief import Belief, FeasibleSet
from rrc.envs.planning import trajectory_library
from rrc.learning import active_learning
from rrc.selection import InformationGain, RandomScorer, ScoredQuery, candidate_pool

joblib = lazy("joblib")
pd = lazy("pandas")

FIGURE = "fig4"
GROUP = "reproduce"
METRICS = ("volume", "diameter", "max_regret", "avg_regret")

# Per worker process: the query chosen for a feasible set (a belief) does not depend on r*, and
# many r* share their early feasible sets (beliefs), so selections are memoized by (context,
# method, mask or belief); so is the diameter of a kept set, quadratic in its size.
_SELECTION_CACHE: dict[tuple, ScoredQuery] = {}
_DIAMETER_CACHE: dict[tuple, float] = {}


# --- config -----------------------------------------------------------------------------------

class Soft(Schema):
    """conf/soft/appendix_c.yaml (``soft=none`` leaves ``soft`` empty: no soft runs)."""

    beta: Beta
    min_weight: float
    selection: Scorer
    human: Human
    n_ground_truths: int = Field(ge=1)
    max_candidates: int = Field(ge=2)
    credible_mass: float = Field(gt=0.0, lt=1.0)

    min_weight_range = checked_by("min_weight", InformationGain)


class Config(Base):
    env: RGBWorlds
    reward_space: RewardSpace3D  # the gridworld's RGB features
    selection: Scorer
    human: RationalHuman  # the hard runs' constraint update assumes a perfectly rational human
    soft: Soft | Annotated[dict, Field(max_length=0)] | None = None  # soft=none: an empty node
    trajectories: Trajectories
    n_ground_truths: int = Field(ge=1)
    iterations: int = Field(ge=1)
    methods: Annotated[list[Literal[METHODS]], Field(min_length=1),
                       AfterValidator(distinct)]
    max_candidates: int = Field(ge=2)

    sizes = at_most(("n_ground_truths", "reward_space.n"),
                    ("soft.n_ground_truths", "n_ground_truths"))


validate = validator(Config)


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): the trajectory sets and the
    values of a set over the rewards (memory), planning and the selections over every query set at
    every iteration of every task (work)."""
    n, env, sizes = config.reward_space.n, config.env, config.trajectories
    horizon = env.height + env.width + sizes.detour
    cells = (env.height + 2) * (env.width + 2)
    trajectories = n * (1 + sizes.noisy_per_reward)  # at most one per rollout
    query_sets = env.n_pairs * env.n_train
    soft_runs = config.soft.n_ground_truths if config.soft else 0
    tasks = len(config.methods) * (config.n_ground_truths + soft_runs)
    memory = 8.0 * (trajectories * (horizon + 4) + n * trajectories + 256 * (horizon + 1) * cells)
    planning = env.n_pairs * (env.n_train + env.n_test) * n * horizon * cells
    selection = tasks * config.iterations * query_sets * n * (
        trajectories + config.max_candidates**2)
    return Resources(memory * max(1, config.n_jobs), planning + selection, (
        "reward_space.n", "iterations", "max_candidates", "n_ground_truths",
        "trajectories.noisy_per_reward", "trajectories.detour", "env.height", "env.width",
        "env.n_pairs"))



# --- shared data: worlds, trajectory sets, held-out optima ------------------------------------

def plan_world(world, rewards: np.ndarray, trajectories: Trajectories,
               seed: np.random.SeedSequence, noisy: bool = True):
    """Trajectory sets of every pair of one world, the rows of each shuffled by its seed (the
    order in which comparison candidates are filled, see :mod:`rrc.selection.candidates`):
    the library's rows in their canonical order (:meth:`~rrc.envs.planning.TrajectoryLibrary.
    ordered_by_features`), then permuted.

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


def soft_metrics(context: Context, belief: Belief, regret: np.ndarray) -> dict:
    mask = metrics.credible_set(belief.probabilities, context.config.soft.credible_mass)
    row = hard_metrics(context, mask, regret)
    row["avg_regret"] = float(belief.expectation(regret.mean(axis=1)))
    row["entropy"] = belief.entropy()
    return row


def cached_soft_selection(context: Context, method: str, belief: Belief,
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
        Belief.uniform(rewards),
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


# --- figures and claims ------------------------------------------------------------------------

def summary(results: pd.DataFrame, variant: str = "hard") -> pd.DataFrame:
    """Mean and standard error over r* of every metric, per (method, iteration)."""
    frame = results[results["variant"] == variant].copy()
    frame["chose_demonstration"] = (frame["feedback"] == "demonstration").astype(float)
    return summarize(frame, ["method", "iteration"], [*METRICS, "chose_demonstration"])


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.fig4 import active_learning_curves

    results = tables["results"]
    figures = {}
    for variant, name in (("hard", "fig4"), ("soft", "fig4_soft")):
        if (results["variant"] == variant).any():
            curves = curves_of(summary(results, variant))
            fig, _ = active_learning_curves(curves, soft=variant == "soft")
            figures[name] = fig
    return figures


def curves_of(table: pd.DataFrame):
    """Arrays for :func:`pipelines.plots.fig4.active_learning_curves`."""
    curves = {}
    for method, rows in table.groupby("method", sort=False):
        rows = rows.sort_values("iteration")
        curves[method] = {
            metric: (rows[f"{metric}_mean"].to_numpy(),
                     rows[f"{metric}_stderr"].fillna(0).to_numpy())
            for metric in (*METRICS, "chose_demonstration")
        }
        curves[method]["iteration"] = rows["iteration"].to_numpy()
    return curves


def _mean_curve(table: pd.DataFrame, method: str, metric: str) -> np.ndarray:
    rows = table[table["method"] == method].sort_values("iteration")
    return rows[f"{metric}_mean"].to_numpy()


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    table = summary(tables["results"], "hard")
    present = set(table["method"])
    if not set(METHODS) <= present:
        evidence = f"methods present: {sorted(present)}"
        return [Claim(FIGURE, "all three methods ran", False, evidence)]
    demo, comp, both = (
        {metric: _mean_curve(table, method, metric) for metric in (*METRICS, "chose_demonstration")}
        for method in METHODS
    )
    return [
        claim_demonstrations_flatten(demo["volume"]),
        claim_comparisons_keep_reducing(comp["volume"]),
        claim_both_at_most_demonstrations(demo, both),
        claim_both_faster_than_comparisons(comp["volume"], both["volume"]),
        claim_both_demonstrations_first(both["chose_demonstration"]),
    ]


def claim_demonstrations_flatten(volume: np.ndarray) -> Claim:
    drops = -np.diff(volume)
    late = drops[len(drops) // 2:]
    passed = bool(drops[0] == drops.max() and late.mean() < 0.1 * drops[0])
    return Claim(
        FIGURE, "demonstrations reduce volume most at iteration 1, then flatten", passed,
        f"volume drop at iteration 1: {drops[0]:.4f}; largest later drop {drops[1:].max():.4f}; "
        f"mean drop over the last {len(late)} iterations {late.mean():.5f} (< 10% of the first)",
    )


def claim_comparisons_keep_reducing(volume: np.ndarray) -> Claim:
    drops = -np.diff(volume)
    half = len(drops) // 2
    passed = bool((drops >= 0).all() and volume[-1] < volume[half])
    return Claim(
        FIGURE, "comparisons keep reducing the volume", passed,
        f"mean volume never rises; iteration {half}: {volume[half]:.4f} -> last: {volume[-1]:.4f}",
    )


def claim_both_at_most_demonstrations(demo: dict, both: dict) -> Claim:
    last = {metric: (both[metric][-1], demo[metric][-1]) for metric in METRICS}
    passed = all(b <= d + 1e-12 for b, d in last.values())
    evidence = "; ".join(
        f"{metric}: both {b:.4g} vs demonstrations {d:.4g}" for metric, (b, d) in last.items()
    )
    return Claim(FIGURE, "both <= demonstrations on all four metrics at the last iteration",
                 passed, f"at the last iteration, {evidence}")


def claim_both_faster_than_comparisons(comparison_volume: np.ndarray, both_volume: np.ndarray):
    target = comparison_volume[-1]
    reached = np.flatnonzero(both_volume <= target + 1e-12)
    first = int(reached[0]) if reached.size else None
    last_iteration = len(comparison_volume) - 1
    passed = first is not None and first < last_iteration
    return Claim(
        FIGURE, "both reaches the final volume of comparisons in fewer iterations", passed,
        f"comparisons' volume at iteration {last_iteration}: {target:.4f}; both reaches it at "
        f"iteration {first}",
    )


def claim_both_demonstrations_first(fraction: np.ndarray) -> Claim:
    early, late = fraction[1], fraction[-1]
    passed = bool(early >= 0.5 and late <= 0.5 and early > late)
    return Claim(
        FIGURE, "both picks demonstrations early and comparisons later", passed,
        f"fraction of 'both' runs asking a demonstration: {early:.2f} at iteration 1, "
        f"{late:.2f} at the last iteration",
    )


main = hydra_entry(__name__, config_name="fig4")

if __name__ == "__main__":
    main()
