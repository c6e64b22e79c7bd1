"""How the cost grows with the number of rewards: planning, hard and soft selection, a task.

``python -m benchmarks scaling``. At 1000, 2000, 4000, 8000 and 16000 rewards of the sphere,
on the ten start-goal pairs of one 25x25 world of Figure 3 (Xi with one noisy rollout per
reward, as in Figure 4), each fast path against its reference in the same run:

* planning: :func:`rrc.envs.gridworld.planning.plan` on one pair against the per-reward loop of
  ``bench_planning`` (timed on 500 evenly spaced rewards and scaled by N / 500: the loop is
  linear in N by construction; the two agree on those 500 rewards);
* hard selection: :func:`pipelines.fig4.methods.select_hard` for comparisons and for
  demonstrations (what "both" computes; every reward feasible) against the loops of
  ``bench_selection``;
* soft selection: :func:`pipelines.fig4.methods.select_soft` ("both", uniform belief,
  beta = 5, 12 candidates per set) against plain NumPy over the materialized
  ``values[reward, trajectory]`` of every set (a softmax for the demonstrations, a sigmoid for
  the pairs).

Both selections score the same query sets at every N (Xi planned once, at 1000 rewards), so
they measure the cost per reward; Xi itself grows with N (one noisy rollout per reward, about
N^0.5 distinct trajectories), which the whole task below includes;
* comparison gains alone: :func:`rrc.selection.comparison_gains` on 32 candidates (496 pairs)
  against the plain NumPy version of ``bench_gains``, in ns per (pair, reward);
* one whole Figure 4 task: :func:`pipelines.fig4.tasks.run_soft` (method "both", 10 queries; the
  world's own optimal trajectories stand in for the held-out worlds) against the same loop
  with the reference soft selection.

It prints and writes a table (``outputs/benchmarks/scaling.csv``) and a log-log plot
(``outputs/benchmarks/scaling.png``), with the exponent ``b`` of ``time ~ N^b`` fitted to each
line by least squares in log-log. Selection and planning are expected to be linear (b ~ 1).
The whole task also measures the diameter of the belief's credible set after every query,
which is quadratic in that set's size (:func:`rrc.metrics.diameter`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from benchmarks._timing import best_time, results_agree
from benchmarks.bench_gains import plain_pair_gains, plain_softmax_gains
from benchmarks.bench_planning import reference as reference_planning
from benchmarks.bench_selection import MAX_CANDIDATES, reference_comparison, reference_demonstration
from pipelines.fig4 import tasks as fig4_tasks
from pipelines.fig4.methods import hard_query_features, select_hard, select_soft
from rrc.belief import FeasibleSet, GridBelief
from rrc.envs.gridworld import make_gridworlds
from rrc.envs.gridworld.planning import manhattan, plan, trajectory_library
from rrc.feedback import Feedback
from rrc.learning import BoltzmannHuman, active_learning
from rrc.reward_space import fibonacci_sphere
from rrc.selection import ScoredQuery, candidate_pool, comparison_candidates, comparison_gains

SIZES = (1_000, 2_000, 4_000, 8_000, 16_000)
PLANNING_SAMPLE = 500
SOFT = {"beta": 5.0, "max_candidates": 12, "min_weight": 1e-9, "credible_mass": 0.95}
ITERATIONS = 10
OUTPUT = Path("outputs/benchmarks")


def world():
    (train, *_), _ = make_gridworlds(
        n_train=1, n_test=1, height=25, width=25, n_pairs=10, min_pair_distance=10, seed=0
    )
    return train


def planned_sets(grid, rewards):
    """Xi of each pair (features) and each reward's optimal features, per pair."""
    rng = np.random.default_rng(0)
    sets = [trajectory_library(grid, pair, rewards, detour=8, noise_scale=0.5, n_noisy=1,
                               rng=rng).ordered_by_features()
            for pair in range(len(grid.start_goal_pairs))]
    return [xi.features for xi in sets], np.stack([xi.optimal_features for xi in sets])


def reference_query(values_sets, features_sets, belief: GridBelief) -> ScoredQuery:
    """The soft "both" query from materialized values and plain NumPy gains: the query over
    the rows of ``features_sets`` (``values_sets[i] = rewards @ features_sets[i].T``) and its
    gain, a tie going to the comparison."""
    weights = belief.probabilities
    kept = weights > SOFT["min_weight"]
    weights = weights[kept] / weights[kept].sum()
    beta = SOFT["beta"]
    demonstrations = [float(plain_softmax_gains(v[kept], weights, beta)) for v in values_sets]
    index = int(np.argmax(demonstrations))
    demonstration = ScoredQuery(
        Feedback("demonstration", features_sets[index], beta=beta, source=index),
        max(demonstrations))
    pair = None
    for index, values in enumerate(values_sets):
        values = values[kept]
        candidates = comparison_candidates(values, SOFT["max_candidates"])
        gains = plain_pair_gains(values[:, candidates], weights, beta)
        first, second = np.triu_indices(len(candidates), k=1)
        top = int(np.argmax(gains))
        if pair is None or gains[top] > pair.score:
            shown = (int(candidates[first[top]]), int(candidates[second[top]]))
            query = Feedback("comparison", features_sets[index][list(shown)], beta=beta,
                             source=index, shown=shown)
            pair = ScoredQuery(query, float(gains[top]))
    return demonstration if demonstration.score > pair.score else pair


def check_same_queries(name: str, fast: list[Feedback], reference: list[Feedback]) -> None:
    """Raise unless the queries agree in kind, query set and (comparisons) trajectories."""
    def key(query: Feedback) -> tuple:
        return query.kind, query.source, query.shown if query.kind == "comparison" else None

    if [key(query) for query in fast] != [key(query) for query in reference]:
        raise AssertionError(f"{name}: the fast and the reference selection chose different "
                             f"queries: {[key(q) for q in fast]} and {[key(q) for q in reference]}")


def task_context(rewards, features_sets, optimal) -> dict:
    return {
        "key": f"scaling-{len(rewards)}",
        "rewards": rewards,
        "train_features": features_sets,
        "query_features": features_sets,
        "candidate_pools": [candidate_pool(rewards @ f.T) for f in features_sets],
        "test_optimal": optimal,
        "soft": {**SOFT, "enabled": True,
                 "selection": {"_target_": "rrc.selection.InformationGain",
                               "min_weight": SOFT["min_weight"]},
                 "human": {"_target_": "rrc.learning.BoltzmannHuman", "_partial_": True,
                           "beta": SOFT["beta"]}},
        "max_candidates": MAX_CANDIDATES,
        "iterations": ITERATIONS,
    }


def reference_task(task: dict, context: dict) -> list[dict]:
    """``fig4_tasks.run_soft`` with the selection over materialized values and plain NumPy gains."""
    rewards = context["rewards"]
    regret = fig4_tasks.regret_of(context, task["true_reward"])
    values_sets = [rewards @ features.T for features in context["train_features"]]

    def select(belief):
        return reference_query(values_sets, context["train_features"], belief)

    human = BoltzmannHuman(rewards[task["true_reward"]], SOFT["beta"], np.random.default_rng(0))
    run = active_learning(GridBelief.uniform(rewards), select, human, ITERATIONS,
                          measure=lambda belief: fig4_tasks.soft_metrics(context, belief, regret))
    return run.records


def _clear_caches() -> None:
    fig4_tasks._SELECTION_CACHE.clear()
    fig4_tasks._DIAMETER_CACHE.clear()


def measure(n_rewards: int, grid, fixed_features) -> list[dict]:
    rewards = fibonacci_sphere(n_rewards)
    rows = []

    def row(name, fast_seconds, reference_seconds, fast_result, reference_result, note=""):
        agree = results_agree(fast_result, reference_result)
        rows.append({"benchmark": name, "rewards": n_rewards, "fast_seconds": fast_seconds,
                     "reference_seconds": reference_seconds,
                     "ratio": reference_seconds / fast_seconds, "agree": agree})
        print(f"{name}, {n_rewards} rewards: fast {fast_seconds:.4f} s, reference "
              f"{reference_seconds:.4f} s{note}, ratio {reference_seconds / fast_seconds:.1f} x"
              + ("" if agree else "  (RESULTS DISAGREE)"), flush=True)
        if not agree:
            raise AssertionError(f"{name} at {n_rewards} rewards: fast and reference disagree")

    start, goal = (int(c) for c in grid.start_goal_pairs[0])
    horizon = manhattan(grid, start, goal) + 8
    sample = np.linspace(0, n_rewards - 1, PLANNING_SAMPLE).astype(int)
    fast_seconds, optimal = best_time(lambda: plan(grid, rewards, start, goal, horizon)[0], 2)
    sample_seconds, sample_returns = best_time(
        lambda: reference_planning(grid, rewards[sample], start, goal, horizon))
    fast_returns = np.einsum("rf,rf->r", rewards[sample], optimal[sample])
    row("planning", fast_seconds, sample_seconds * n_rewards / PLANNING_SAMPLE, fast_returns,
        sample_returns, f" (timed on {PLANNING_SAMPLE} rewards, scaled)")

    hard_features = [hard_query_features(f, rewards, MAX_CANDIDATES) for f in fixed_features]
    feasible = FeasibleSet.full(rewards)

    def fast_hard():  # what "both" computes: V_comp and V_demo, minus the scores
        return (-select_hard("comparisons", hard_features, feasible, MAX_CANDIDATES).score,
                -select_hard("demonstrations", hard_features, feasible, MAX_CANDIDATES).score)

    fast_seconds, fast_result = best_time(fast_hard, 2)
    hard_sets = [rewards @ features.T for features in hard_features]
    reference_seconds, reference_result = best_time(
        lambda: (reference_comparison(hard_sets), reference_demonstration(hard_sets)))
    row("hard selection", fast_seconds, reference_seconds, fast_result, reference_result)

    belief = GridBelief.uniform(rewards)
    fast_seconds, query = best_time(lambda: select_soft(
        "both", fixed_features, belief, SOFT["beta"], SOFT["max_candidates"],
        SOFT["min_weight"]), 2)
    values_sets = [rewards @ features.T for features in fixed_features]
    reference_seconds, reference = best_time(
        lambda: reference_query([rewards @ f.T for f in fixed_features], fixed_features, belief))
    row("soft selection", fast_seconds, reference_seconds, query.score, reference.score)
    check_same_queries("soft selection", [query.query], [reference.query])
    entries = n_rewards * sum(len(features) for features in fixed_features)
    print(f"  ns per (trajectory, reward): fast {fast_seconds * 1e9 / entries:.1f}, plain NumPy "
          f"{reference_seconds * 1e9 / entries:.1f}")

    values = values_sets[int(np.argmax([f.shape[0] for f in fixed_features]))]
    candidates = np.arange(min(32, values.shape[1]))
    weights = np.full(n_rewards, 1.0 / n_rewards)
    fast_seconds, gains = best_time(
        lambda: comparison_gains(values, weights, 1.0, candidates)[0], 5)
    reference_seconds, reference_gains = best_time(
        lambda: plain_pair_gains(values[:, candidates], weights, 1.0), 5)
    row("comparison gains (496 pairs)", fast_seconds, reference_seconds, gains, reference_gains)
    pairs = len(gains) * n_rewards
    print(f"  ns per (pair, reward): fast {fast_seconds * 1e9 / pairs:.1f}, plain NumPy "
          f"{reference_seconds * 1e9 / pairs:.1f}")
    rows[-1]["fast_ns_per_pair"] = fast_seconds * 1e9 / pairs
    rows[-1]["reference_ns_per_pair"] = reference_seconds * 1e9 / pairs
    del values_sets

    features_sets, optimal_sets = planned_sets(grid, rewards)
    context = task_context(rewards, features_sets, optimal_sets)
    task = {"variant": "soft", "method": "both", "true_reward": n_rewards // 3}
    _clear_caches()
    fast_seconds, records = best_time(
        lambda: fig4_tasks.run_soft(task, np.random.default_rng(0), context))
    _clear_caches()
    reference_seconds, reference_records = best_time(lambda: reference_task(task, context))
    _clear_caches()
    row("Figure 4 soft task", fast_seconds, reference_seconds,
        [r["score"] for r in records[1:]], [r["score"] for r in reference_records[1:]])
    asked = [(r["feedback"], r["query_set"]) for r in records[1:]]
    if asked != [(r["feedback"], r["source"]) for r in reference_records[1:]]:
        raise AssertionError(f"Figure 4 soft task at {n_rewards} rewards: the fast and the "
                             "reference runs asked different queries")
    return rows


def exponent(sizes, seconds) -> float:
    """``b`` of ``seconds ~ a * sizes^b``, least squares in log-log."""
    return float(np.polyfit(np.log(sizes), np.log(seconds), 1)[0])


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(dict.fromkeys(row["benchmark"] for row in rows))
    figure, axes = plt.subplots(1, len(names), figsize=(3.6 * len(names), 3.4), squeeze=False)
    for axis, name in zip(axes[0], names, strict=True):
        selected = [row for row in rows if row["benchmark"] == name]
        sizes = np.array([row["rewards"] for row in selected], dtype=float)
        for key, label, style in (("fast_seconds", "rrc", "o-"),
                                  ("reference_seconds", "reference", "s--")):
            seconds = np.array([row[key] for row in selected])
            fitted = exponent(sizes, seconds)
            axis.loglog(sizes, seconds, style, label=f"{label} (b = {fitted:.2f})")
        axis.set_title(name, fontsize=9)
        axis.set_xlabel("rewards N")
        axis.legend(fontsize=7)
    axes[0][0].set_ylabel("seconds")
    figure.suptitle("time ~ N^b, fitted exponent b", fontsize=10)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=120)
    plt.close(figure)


def main(sizes=SIZES, output: Path = OUTPUT) -> list[dict]:
    grid = world()
    fixed_features, _ = planned_sets(grid, fibonacci_sphere(SIZES[0]))
    rows = [row for n_rewards in sizes for row in measure(n_rewards, grid, fixed_features)]
    import csv

    output.mkdir(parents=True, exist_ok=True)
    columns = list(dict.fromkeys(key for row in rows for key in row))
    with open(output / "scaling.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
    print("fitted exponents b of time ~ N^b:")
    for name in dict.fromkeys(row["benchmark"] for row in rows):
        selected = [row for row in rows if row["benchmark"] == name]
        sizes_ = [row["rewards"] for row in selected]
        ratios = [row["ratio"] for row in selected]
        print(f"  {name}: rrc {exponent(sizes_, [r['fast_seconds'] for r in selected]):.2f}, "
              f"reference {exponent(sizes_, [r['reference_seconds'] for r in selected]):.2f}; "
              f"ratio {min(ratios):.1f}-{max(ratios):.1f} x")
    if len(sizes) > 1:
        plot(rows, output / "scaling.png")
        print(f"table: {output / 'scaling.csv'}; plot: {output / 'scaling.png'}")
    return rows


if __name__ == "__main__":
    main()
