"""Figure 6 across scenes: the work (one task per scene), and the per-scene summary that the
figure and the claims read from the merged table."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from pipelines.fig6_scenes.config import FIGURE, Config, correction_counts
from pipelines.framework import lazy, run_tasks
from pipelines.groups import build_reward_space
from pipelines.lava_scenes import beta0_grid, build_lava, true_reward_indices
from rrc import stats
from rrc.envs.gridworld import lava
from rrc.misspecification import event_sequence_curves

pd = lazy("pandas")

# FIGURE: run_tasks' cache folder of this module's tasks
__all__ = ["FIGURE", "run", "scene_summary"]

RESULTS_COLUMNS = ["kind", "scene", "k", "rule", "true_index", "beta0", "kl", "expected_regret"]


def _generator_arguments(config: Config) -> dict:
    spec = config.generator
    return {
        "rows": (spec.rows.low, spec.rows.high),
        "cols": (spec.cols.low, spec.cols.high),
        "spur_probability": float(spec.spur_probability),
        "goal_scale": float(config.env.goal_scale),
    }


@dataclass(frozen=True, eq=False)
class Context:
    """What every scene task shares: the rewards, the r* and their held-out regret rows, the
    beta_0 grid, the human's betas, the decision rules, the generator's arguments and the
    committed scenes (by name)."""

    rewards: np.ndarray
    true_indices: np.ndarray
    regret: np.ndarray
    beta0_grid: np.ndarray
    beta0_star: float
    beta_off: float
    beta_correction: float
    rules: list
    generator: dict
    committed: dict


# --- the work ----------------------------------------------------------------------------------


def scene_task(task: dict, rng: np.random.Generator, context: Context) -> pd.DataFrame:
    """One scene (random, drawn from ``default_rng([seed, scene number])``, or committed): KL
    and expected regret for every r*, rule and beta_0, exactly over the human's answers (so
    ``rng`` is unused); plus the scene's map."""
    if task["kind"] == "committed":
        scene = context.committed[task["scene"]]
    else:  # seeded by (seed, scene number): scene i has the same layout draws at every k
        scene_rng = np.random.default_rng(task["scene_seed"])
        scene = lava.random_scene(scene_rng, task["k"], name=task["scene"],
                                  **context.generator)
    types = lava.feedback_types(scene, context.beta_off, context.beta_correction)
    k = len(scene.corrections)
    grid, indices = context.beta0_grid, context.true_indices
    frames = []
    for rule in context.rules:
        curves = event_sequence_curves(context.rewards, [types], context.beta0_star, grid,
                                       indices, context.regret, rule=rule)
        frames.append(pd.DataFrame({
            "table": "results", "kind": task["kind"], "scene": task["scene"], "k": k,
            "rule": rule, "true_index": np.repeat(indices, grid.size),
            "beta0": np.tile(grid, indices.size), "kl": curves.kl.ravel(),
            "expected_regret": curves.expected_regret.ravel(),
        }))
    rows = ["".join(row) for row in np.where(scene.layout.lava, "L", ".")]
    start, goal = scene.layout.start, scene.layout.goal
    rows[start[0]] = rows[start[0]][: start[1]] + "S" + rows[start[0]][start[1] + 1:]
    rows[goal[0]] = rows[goal[0]][: goal[1]] + "G" + rows[goal[0]][goal[1] + 1:]
    frames.append(pd.DataFrame({
        "table": "scenes", "kind": task["kind"], "scene": task["scene"], "k": k,
        "row": np.arange(len(rows)), "map": rows,
        "corrections": json.dumps([path.tolist() for path in scene.corrections]),
    }))
    return pd.concat(frames, ignore_index=True)


def run(config: Config) -> dict[str, pd.DataFrame]:
    rewards = build_reward_space(config)
    indices = true_reward_indices(config)
    committed, held_out = build_lava(config)
    context = Context(
        rewards=rewards, true_indices=indices,
        regret=lava.regret_matrix(held_out, rewards)[indices], beta0_grid=beta0_grid(config),
        beta0_star=float(config.human.beta0_star), beta_off=float(config.human.beta_off),
        beta_correction=float(config.human.beta_correction),
        rules=[str(rule) for rule in config.robot.decision_rules],
        generator=_generator_arguments(config), committed=committed,
    )
    tasks = [{"kind": "random", "scene": f"random_{i:03d}", "k": k,
              "scene_seed": [int(config.seed), i]}
             for k in correction_counts(config) for i in range(int(config.generator.n_scenes))]
    tasks += [{"kind": "committed", "scene": name} for name in context.committed]
    frame = run_tasks(scene_task, tasks, cfg=config, context=context, desc=FIGURE)
    results = frame[frame["table"] == "results"][RESULTS_COLUMNS].reset_index(drop=True)
    scenes = frame[frame["table"] == "scenes"][["kind", "scene", "k", "row", "map",
                                                "corrections"]].reset_index(drop=True)
    return {"results": results, "scenes": scenes.astype({"k": int, "row": int})}


# --- the per-scene summary, for the figure and the claims (from the merged table only) ------------


def scene_summary(results: pd.DataFrame) -> pd.DataFrame:
    """One row per (kind, scene, k, rule): the regret at the grid's first and last beta_0 (mean
    over r*), their paired difference and its standard error, the relative change, and the KL
    at the last beta_0 (mean and standard error)."""
    # a merged multirun holds the committed scenes once per job: they are the same numbers
    results = results.drop_duplicates(["kind", "scene", "k", "rule", "true_index", "beta0"])
    first, last = results["beta0"].min(), results["beta0"].max()
    rows = []
    for (kind, scene, k, rule), part in results.groupby(["kind", "scene", "k", "rule"],
                                                        sort=True):
        wide = part.pivot(index="true_index", columns="beta0", values="expected_regret")
        kl = part[part["beta0"] == last].sort_values("true_index")["kl"].to_numpy()
        change = stats.paired_difference(wide[last].to_numpy(), wide[first].to_numpy())
        at_first = float(stats.mean(wide[first].to_numpy()))
        kl_estimate = stats.mean_and_stderr(kl)
        rows.append({
            "kind": kind, "scene": scene, "k": int(k), "rule": rule,
            "regret_first": at_first, "regret_last": float(stats.mean(wide[last].to_numpy())),
            "change": float(change.mean), "change_stderr": float(change.stderr),
            "relative_change": float(change.mean) / at_first if at_first > 0 else np.nan,
            "kl_last": float(kl_estimate.mean), "kl_last_stderr": float(kl_estimate.stderr),
        })
    return pd.DataFrame(rows)
