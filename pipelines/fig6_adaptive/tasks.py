"""The adaptive robot's work: one task per r*, and the summaries over r* that the figure and the
claims read from the tables."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pipelines.fig6_adaptive.config import FIGURE, Config
from pipelines.framework import lazy, run_tasks
from pipelines.lava_scenes import LavaContext, beta0_star_values, lava_context
from rrc import meta, stats
from rrc import misspecification as mis

pd = lazy("pandas")

# FIGURE: run_tasks' cache folder of this module's tasks
__all__ = ["FIGURE", "grouped_mean_and_stderr", "regret_summary", "run"]

WINDOW_HALF_WIDTH = 1.0
"""Half width of the window around beta_0* whose posterior mass the concentration table holds."""


@dataclass(frozen=True, eq=False)
class Context(LavaContext):
    """The lava figures' shared context plus the event sequence: each event's feedback types
    and its likelihood on the beta_0 grid, the events the regret uses, the sequences per r*."""

    event_types: list = field(default_factory=list)
    event_log_likelihoods: list = field(default_factory=list)
    n_regret_events: int = 0
    n_sequences: int = 1


def adaptive_context(config: Config) -> Context:
    """``lava_context`` plus the event sequence: the scenes in turn, ``max(feedback_rounds,
    concentration_rounds)`` times, and each event's likelihood on the beta_0 grid (``rrc.meta``,
    Eq. 12). The robots' regret uses the first ``feedback_rounds`` rounds; the concentration
    table follows the whole sequence (its first rounds are the same answers)."""
    shared = lava_context(config)
    rounds = max(config.feedback_rounds, config.concentration_rounds)
    scene_likelihoods = {
        name: meta.metareasoning_log_likelihoods(shared.rewards, types, shared.beta0_grid)
        for name, types in shared.types.items()
    }
    return Context(
        **vars(shared),
        event_types=[shared.types[name] for name in config.scenes] * rounds,
        event_log_likelihoods=[scene_likelihoods[name] for name in config.scenes] * rounds,
        n_regret_events=len(config.scenes) * config.feedback_rounds,
        n_sequences=config.n_sequences,
    )


def _concentration_rows(context, answers, log_priors, beta0_star):
    """Posterior over beta_0 after each prefix: mean, sd and mass near beta_0* (sequence means).

    Returns arrays of shape (event,).
    """
    grid = context.beta0_grid
    beta0_posterior = np.exp(mis.beta0_log_posterior_by_prefix(
        context.event_log_likelihoods, answers, *log_priors
    ))  # (sequence, event, beta0)
    mean = beta0_posterior @ grid
    sd = np.sqrt(np.maximum(beta0_posterior @ grid**2 - mean**2, 0.0))
    mass = beta0_posterior[..., np.abs(grid - beta0_star) <= WINDOW_HALF_WIDTH].sum(axis=-1)
    error = beta0_posterior @ np.abs(grid - beta0_star)
    return {
        "n_events": np.arange(1, answers.shape[1] + 1),
        "beta0_posterior_mean": mean.mean(axis=0),
        "beta0_posterior_sd": sd.mean(axis=0),
        "window_mass": mass.mean(axis=0),
        "beta0_posterior_error": error.mean(axis=0),
    }


def adaptive_task(task: dict, rng: np.random.Generator, context: Context) -> pd.DataFrame:
    """One (beta_0*, r*): simulate the sequences, score the inferred and the fixed robots.

    Returns a long frame whose ``table`` column says which output table a row belongs to.
    """
    grid, rewards = context.beta0_grid, context.rewards
    position = int(np.flatnonzero(context.true_indices == task["true_index"])[0])
    regret_row = context.regret[position]
    by_scene = {}  # the events revisit the scenes: each scene's frequencies computed once
    for types in context.event_types:
        if id(types) not in by_scene:
            by_scene[id(types)] = meta.answer_probabilities(rewards[task["true_index"]], types,
                                                            task["beta0_star"])
    frequencies = [by_scene[id(types)] for types in context.event_types]
    answers = mis.sample_answer_sequences(frequencies, context.n_sequences, rng)
    n_regret = context.n_regret_events
    final = mis.sequence_log_likelihood(context.event_log_likelihoods[:n_regret],
                                        answers[:, :n_regret])
    log_priors = (np.full(grid.size, -np.log(grid.size)),
                  np.full(len(rewards), -np.log(len(rewards))))  # uniform: beta_0, reward
    fixed = mis.posterior_expected_regret(mis.fixed_beta0_log_posteriors(final, log_priors[1]),
                                          regret_row).mean(axis=0)
    inferred = mis.posterior_expected_regret(
        mis.reward_log_marginal(mis.joint_log_posterior(final, *log_priors)), regret_row
    ).mean()
    n_events = n_regret
    regret_rows = pd.DataFrame({
        "table": "results",
        "robot": ["fixed"] * grid.size + ["inferred"],
        "beta0": np.append(grid, np.nan),
        "n_events": n_events,
        "expected_regret": np.append(fixed, inferred),
    })
    concentration = pd.DataFrame(
        {"table": "concentration",
         **_concentration_rows(context, answers, log_priors, task["beta0_star"])}
    )
    return pd.concat([regret_rows, concentration], ignore_index=True)


def run(config: Config) -> dict[str, pd.DataFrame]:
    context = adaptive_context(config)
    tasks = [
        {"beta0_star": beta0_star, "true_index": int(index)}
        for beta0_star in beta0_star_values(config)
        for index in context.true_indices
    ]
    frame = run_tasks(adaptive_task, tasks, cfg=config, context=context, desc=FIGURE)
    results = frame[frame["table"] == "results"]
    concentration = frame[frame["table"] == "concentration"]
    return {
        "results": results[["beta0_star", "true_index", "robot", "beta0", "n_events",
                            "expected_regret"]].reset_index(drop=True),
        "concentration": concentration[["beta0_star", "true_index", "n_events",
                                        "beta0_posterior_mean", "beta0_posterior_sd",
                                        "window_mass", "beta0_posterior_error"]
                                       ].reset_index(drop=True),
    }


# --- summaries over r*, for the figure and the claims (from the tables only) ----------------------


def grouped_mean_and_stderr(frame: pd.DataFrame, by: list[str], quantity: str):
    """Mean and standard error over r* (``rrc.stats``) of ``quantity`` in each group ``by``."""
    grouped = frame.groupby(by)[quantity]
    means = grouped.agg(lambda values: float(stats.mean(values.to_numpy())))
    errors = grouped.agg(lambda values: float(stats.stderr(values.to_numpy())))
    return means, errors


def regret_summary(results: pd.DataFrame):
    """Fixed robots ``(beta0_star x beta0)`` and the inferred robot ``(beta0_star,)``: mean and
    standard error over r*."""
    fixed = results[results["robot"] == "fixed"]
    inferred = results[results["robot"] == "inferred"]
    fixed_mean, fixed_stderr = grouped_mean_and_stderr(fixed, ["beta0_star", "beta0"],
                                                       "expected_regret")
    inferred_mean, inferred_stderr = grouped_mean_and_stderr(inferred, ["beta0_star"],
                                                             "expected_regret")
    return (fixed_mean.unstack("beta0"), fixed_stderr.unstack("beta0"),
            inferred_mean, inferred_stderr)
