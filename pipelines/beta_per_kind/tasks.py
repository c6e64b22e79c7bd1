"""The beta-per-kind figure's work: one task per r*, the joint posterior after every event."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import rrc
from pipelines.beta_per_kind.config import FIGURE, KINDS, Config, Kinds
from pipelines.framework import lazy, run_tasks
from pipelines.groups import build_reward_space, draw_ground_truths

pd = lazy("pandas")

__all__ = ["FIGURE", "run"]  # FIGURE: run_tasks' cache folder of this module's tasks


@dataclass(frozen=True, eq=False)
class Context:
    """What every task shares: the rewards, the beta grid and the kinds' settings."""

    rewards: np.ndarray
    grid: np.ndarray
    kinds: Kinds


def infer(task: dict, rng: np.random.Generator, context: Context) -> pd.DataFrame:
    """One r*: the events in turn, each kind's posterior mean beta after every one."""
    truth = context.rewards[task["true_reward"]]
    belief = rrc.RationalityBelief.uniform(context.rewards, dict.fromkeys(KINDS, context.grid))
    rows = [_row(belief, 0, "none", truth)]
    for event in range(1, 2 * task["events_per_kind"] + 1):
        kind = KINDS[(event - 1) % len(KINDS)]
        setting = getattr(context.kinds, kind)
        query = rrc.Feedback(kind, rng.uniform(-1.0, 1.0, size=(setting.choices, 3)))
        belief = belief.update(rrc.BoltzmannHuman(truth, setting.beta, rng)(query))
        rows.append(_row(belief, event, kind, truth))
    return pd.DataFrame(rows)


def _row(belief: rrc.RationalityBelief, event: int, kind: str, truth: np.ndarray) -> dict:
    mean = belief.mean()
    cosine = float(mean @ truth / np.linalg.norm(mean)) if np.linalg.norm(mean) > 0 else 0.0
    return {"event": event, "kind": kind,
            **{f"beta_mean_{name}": belief.beta_mean(name) for name in KINDS},
            "angle_deg": float(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))))}


def run(config: Config) -> dict[str, pd.DataFrame]:
    rewards = build_reward_space(config)
    grid = np.linspace(config.beta_grid.start, config.beta_grid.stop, config.beta_grid.num)
    truths = draw_ground_truths(len(rewards), config.n_ground_truths, config.seed, stream=4)
    tasks = [{"true_reward": int(truth), "events_per_kind": config.events_per_kind}
             for truth in truths]
    results = run_tasks(infer, tasks, cfg=config, context=Context(rewards, grid, config.kinds),
                        desc=FIGURE)
    return {"results": results.drop(columns="events_per_kind").rename(
        columns={"true_reward": "true_index"})}
