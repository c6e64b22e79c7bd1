"""An example figure: how fast a soft belief concentrates under comparisons, for each beta.

Each task is one (beta, r*): a Boltzmann human with reward r* answers the comparison of largest
information gain, ``iterations`` times. Tables: ``results`` (beta, ground_truth, iteration,
entropy), one row per iteration; the figure is drawn from it alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from pydantic import Field

import rrc
from pipelines.framework import Base, Beta, Claim, at_most, hydra_entry, run_tasks, validator
from pipelines.groups import RewardSpace3D, build_reward_space, draw_ground_truths
from pipelines.plots.style import mean_and_band, new_figure

FIGURE = "my_figure"
GROUP = "beyond"   # `make beyond` runs it; "reproduce" for a figure of the paper
# STEPS: its command lines, by default ("my_figure n_jobs={n_jobs}",); KNOWN_FAILURES: none


class Config(Base):
    reward_space: RewardSpace3D
    betas: list[Beta] = Field(min_length=1)
    n_ground_truths: int = Field(ge=1)
    iterations: int = Field(ge=1)
    n_trajectories: int = Field(ge=2)

    sizes = at_most(("n_ground_truths", "reward_space.n"))


validate = validator(Config)


@dataclass(frozen=True, eq=False)
class Context:
    """What every task shares (built once from the config)."""

    rewards: np.ndarray


def learn(task: dict, rng: np.random.Generator, context: Context) -> pd.DataFrame:
    """One task: the entropy of the belief after each answered comparison."""
    rewards, beta = context.rewards, task["beta"]
    trajectories = rng.uniform(size=(task["n_trajectories"], rewards.shape[1]))
    human = rrc.BoltzmannHuman(rewards[task["ground_truth"]], beta, rng)

    def select(belief):
        pairs = rrc.QueryBatch.comparisons(trajectories, beta=beta)
        return rrc.best_query([pairs], belief, rrc.InformationGain())

    run = rrc.active_learning(rrc.GridBelief.uniform(rewards), select, human, task["iterations"],
                              measure=lambda belief: {"entropy": belief.entropy()})
    return pd.DataFrame(run.records)[["iteration", "entropy"]]


def run(config: Config) -> dict[str, pd.DataFrame]:
    rewards = build_reward_space(config)
    truths = draw_ground_truths(len(rewards), config.n_ground_truths, config.seed)
    tasks = [{"beta": float(beta), "ground_truth": int(truth), "iterations": config.iterations,
              "n_trajectories": config.n_trajectories}
             for beta in config.betas for truth in truths]
    results = run_tasks(learn, tasks, cfg=config, context=Context(rewards), desc="my_figure")
    return {"results": results}


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    fig, ax = new_figure()
    for index, (beta, runs) in enumerate(tables["results"].groupby("beta")):
        curves = runs.pivot(index="ground_truth", columns="iteration", values="entropy")
        mean, stderr = rrc.stats.mean_and_stderr(curves.to_numpy())   # over r*
        mean_and_band(ax, curves.columns, mean, stderr, f"C{index}", f"beta = {beta:g}")
    ax.set(xlabel="comparisons answered", ylabel="entropy of the belief (nats)")
    ax.legend()
    return {FIGURE: fig}


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    results = tables["results"]
    last = results["iteration"].max()
    entropy = results.groupby(["beta", "iteration"])["entropy"].mean().unstack()
    return [
        Claim(FIGURE, "at every beta the mean entropy falls from the prior to the last iteration",
              bool((entropy[last] < entropy[0]).all()),
              "; ".join(f"beta = {beta:g}: {row[0]:.3f} -> {row[last]:.3f}"
                        for beta, row in entropy.iterrows())),
    ]


main = hydra_entry(__name__, config_name="my_figure")

if __name__ == "__main__":
    main()
