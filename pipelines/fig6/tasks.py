"""Figure 6's work: the KL and expected regret of every r* (one task each), and the averages
over r* that the figure and the claims read from the merged table."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipelines.fig6.config import FIGURE, Config
from pipelines.framework import lazy, run_tasks
from pipelines.lava_scenes import LavaContext, beta0_star_values, lava_context
from rrc import stats
from rrc.misspecification import event_sequence_curves, event_type_names

pd = lazy("pandas")

# FIGURE: run_tasks' cache folder of this module's tasks
__all__ = ["FIGURE", "curves_by_column", "per_truth", "run", "stderr_by_column"]

RESULTS_COLUMNS = ["beta0_star", "scene", "true_index", "beta0", "kl", "expected_regret"]
BY_TYPE_COLUMNS = ["beta0_star", "scene", "true_index", "beta0", "type", "type_frequency",
                   "expected_regret"]


@dataclass(frozen=True, eq=False)
class Context(LavaContext):
    """The lava figures' shared context and the robots' decision rule."""

    decision_rule: str


def misspecification_task(task: dict, rng: np.random.Generator, context: Context) -> pd.DataFrame:
    """One beta_0* and one scene: KL and expected regret for every r* and every beta_0, and the
    regret split by the type the human chose.

    Exact over the human's answers, so ``rng`` is unused. Returns a long frame whose ``table``
    column says which output table a row belongs to.
    """
    grid = context.beta0_grid
    indices = context.true_indices
    events = [context.types[scene] for scene in task["event_scenes"]]
    curves = event_sequence_curves(
        context.rewards, events, task["beta0_star"], grid, indices, context.regret,
        rule=context.decision_rule,
    )
    names = event_type_names(events)
    results = pd.DataFrame({
        "table": "results",
        "beta0_star": task["beta0_star"],
        "scene": task["scene"],
        "true_index": np.repeat(indices, len(grid)),
        "beta0": np.tile(grid, len(indices)),
        "kl": curves.kl.ravel(),
        "expected_regret": curves.expected_regret.ravel(),
    })
    n_true, n_types = len(indices), len(names)
    by_type = pd.DataFrame({  # (true, beta0, type) in C order
        "table": "by_type",
        "beta0_star": task["beta0_star"],
        "scene": task["scene"],
        "true_index": np.repeat(indices, len(grid) * n_types),
        "beta0": np.tile(np.repeat(grid, n_types), n_true),
        "type": np.tile(names, n_true * len(grid)),
        "type_frequency": np.repeat(curves.type_frequency[:, None, :], len(grid), axis=1).ravel(),
        "expected_regret": curves.regret_by_type.ravel(),
    })
    return pd.concat([results, by_type], ignore_index=True)


def event_groups(config: Config) -> list[list[str]]:
    """The scenes of each simulated human's feedback: ``[[scene], ...]`` for ``each_scene``,
    ``[scenes]`` for ``all_scenes``."""
    scenes = [str(scene) for scene in config.scenes]
    return [scenes] if config.events == "all_scenes" else [[scene] for scene in scenes]


def run(config: Config) -> dict[str, pd.DataFrame]:
    tasks = [
        {"beta0_star": beta0_star, "scene": "+".join(group), "event_scenes": group}
        for beta0_star in beta0_star_values(config)
        for group in event_groups(config)
    ]
    context = Context(**vars(lava_context(config)), decision_rule=config.robot.decision_rule)
    frame = run_tasks(misspecification_task, tasks, cfg=config, context=context, desc="fig6")
    split = {name: frame[frame["table"] == name] for name in ("results", "by_type")}
    return {
        "results": split["results"][RESULTS_COLUMNS].reset_index(drop=True),
        "by_type": split["by_type"][BY_TYPE_COLUMNS].reset_index(drop=True),
    }


# --- summaries over r*, for the figure and the claims (from the merged table only) ----------------


def per_truth(results: pd.DataFrame, quantity: str, beta0_star: float) -> pd.DataFrame:
    """``quantity`` of one column, averaged over the scenes: rows true_index, columns beta0."""
    column = results[np.isclose(results["beta0_star"], beta0_star)]
    return column.groupby(["true_index", "beta0"])[quantity].mean().unstack("beta0").sort_index()


def _by_column(results: pd.DataFrame, quantity: str, statistic) -> pd.DataFrame:
    columns = sorted(results["beta0_star"].unique())
    rows = {}
    for beta0_star in columns:
        wide = per_truth(results, quantity, beta0_star)
        rows[beta0_star] = pd.Series(statistic(wide.to_numpy()), index=wide.columns)
    frame = pd.DataFrame(rows).T
    frame.index.name, frame.columns.name = "beta0_star", "beta0"
    return frame


def curves_by_column(results: pd.DataFrame, quantity: str) -> pd.DataFrame:
    """Mean of ``quantity`` over r* (after averaging the scenes): rows beta0_star, columns
    beta0."""
    return _by_column(results, quantity, stats.mean)


def stderr_by_column(results: pd.DataFrame, quantity: str) -> pd.DataFrame:
    """Standard error over r* (after averaging the scenes), same layout as ``curves_by_column``."""
    return _by_column(results, quantity, stats.stderr)
