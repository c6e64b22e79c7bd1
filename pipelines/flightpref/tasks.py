"""FlightPref's evaluation: one belief per eval game, scored on the held-out option sets after
every utterance (one task per game), and the summaries the figure and the claims read."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

import rrc
from pipelines.flightpref.config import FIGURE, PAPER, READINGS, TIE, Config
from pipelines.flightpref.data import Game, load, scored_rounds
from pipelines.flightpref.grounding import (
    FittedGrounding,
    fit,
    log_normaliser,
    reading_log_likelihoods,
    reward_grid,
)
from pipelines.framework import lazy, run_tasks

pd = lazy("pandas")

__all__ = ["FIGURE", "curves", "run"]  # FIGURE: run_tasks' cache folder of this module's tasks


def picks(option_sets: np.ndarray, reward: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(pick[set], values[set, option])``: the option ``reward`` rates highest in each set,
    the first of those within :data:`TIE` of the best."""
    values = option_sets @ np.asarray(reward, dtype=float)
    return np.argmax(values >= values.max(axis=1, keepdims=True) - TIE, axis=1), values


def score(estimate: np.ndarray, truth: np.ndarray, option_sets: np.ndarray) -> dict:
    """The paper's ``sim_regret`` and L2: accuracy (the estimate picks the true reward's pick),
    regret under the true reward, and ``||estimate - truth||``."""
    chosen, _ = picks(option_sets, estimate)
    best, values = picks(option_sets, truth)
    rows = np.arange(len(option_sets))
    return {"accuracy": float((chosen == best).mean()),
            "regret": float((values[rows, best] - values[rows, chosen]).mean()),
            "l2": float(np.linalg.norm(np.asarray(estimate) - truth))}


@dataclass(frozen=True, eq=False)
class Context:
    """What every game shares: the grounding, the grid's log-normaliser and the option sets."""

    grounding: FittedGrounding
    log_z: np.ndarray
    option_sets: np.ndarray
    config: Config


def posterior_mean(log_weights: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """``sum_r b(r) r`` (feature,) of the belief ``b ∝ exp(log_weights)`` over ``grid``'s rewards:
    Bayes' rule exactly, as :class:`rrc.GridBelief` does it, without its checks and copies."""
    weights = np.exp(log_weights - log_weights.max())
    return (grid.T @ weights) / weights.sum()


def listen(task: dict, rng: np.random.Generator, context: Context) -> pd.DataFrame:
    """One game: a belief per reading, updated utterance by utterance, scored after each."""
    config, game = context.config, context_games(context.config)[task["game"]]
    grid = reward_grid(tuple(config.levels))
    log_posteriors = dict.fromkeys(READINGS[:3], np.zeros(len(grid)))  # uniform prior
    predictions, rows = [], []
    for count, round_ in enumerate(scored_rounds(game), start=1):
        x = context.grounding.vocabulary.encode([round_.utterance])
        likelihoods = reading_log_likelihoods(context.grounding, x, round_.options, grid,
                                              context.log_z, config)
        estimates = {}
        for reading, log_likelihood in likelihoods.items():
            log_posteriors[reading] = log_posteriors[reading] + log_likelihood
            estimates[reading] = posterior_mean(log_posteriors[reading], grid)
        predictions.append(np.asarray(x @ context.grounding.regression).ravel())
        estimates["regression"] = np.mean(predictions, axis=0)
        rows += [{"reading": reading, "utterances": count,
                  **score(estimates[reading], game.reward, context.option_sets)}
                 for reading in READINGS]
    return pd.DataFrame(rows, columns=["reading", "utterances", "accuracy", "regret", "l2"])


@lru_cache(maxsize=2)
def _split(config_json: str) -> tuple[tuple[Game, ...], tuple[Game, ...], np.ndarray]:
    """(fit games, scored games, option sets) of a config: train and eval, or in validation
    train minus a seeded share of its games, those games, and train's option sets."""
    config = Config.model_validate_json(config_json)
    data = load(config.data)
    if not config.validation:
        return data.train, data.eval, data.eval_sets
    order = np.random.default_rng([config.seed, 35]).permutation(len(data.train))
    held = set(order[:round(config.validation_share * len(data.train))].tolist())
    fitted = tuple(g for i, g in enumerate(data.train) if i not in held)
    scored = tuple(g for i, g in enumerate(data.train) if i in held)
    sets = np.array([r.options for g in fitted for r in g.rounds])
    return fitted, scored, sets


def context_games(config: Config) -> tuple[Game, ...]:
    return _split(config.model_dump_json())[1]


def run(config: Config) -> dict[str, pd.DataFrame]:
    fitted, scored, option_sets = _split(config.model_dump_json())
    grounding = fit(fitted, config, np.random.default_rng([config.seed, 35, 1]))
    grid = reward_grid(tuple(config.levels))
    log_z = log_normaliser(grid, np.asarray(grounding.x_norm @ grounding.speaker),
                           config.beta_reward)
    count = len(scored) if config.games is None else min(config.games, len(scored))
    tasks = [{"game": g} for g in range(count) if scored_rounds(scored[g])]
    results = run_tasks(listen, tasks, cfg=config,
                        context=Context(grounding, log_z, option_sets, config), desc=FIGURE)
    return {"results": results, "headline": headline(results)}


# --- summaries, for the figure and the claims (from the tables only) ------------------------------

def headline(results: pd.DataFrame) -> pd.DataFrame:
    """Per reading: the mean over every evaluation round (the paper's aggregation), the mean
    over the per-count means (1-6), the rounds and games counted."""
    rows = []
    for reading, part in results.groupby("reading", sort=False):
        per_game = part.groupby("game")["accuracy"].mean()
        rows.append({"reading": reading, "rounds": len(part), "games": len(per_game),
                     "accuracy": float(part["accuracy"].mean()),
                     "accuracy_stderr": float(rrc.stats.stderr(part["accuracy"])),
                     "accuracy_mean_over_counts": float(
                         part.groupby("utterances")["accuracy"].mean().mean()),
                     "regret": float(part["regret"].mean()), "l2": float(part["l2"].mean()),
                     "paper": PAPER.get(reading, np.nan)})
    return pd.DataFrame(rows)


def curves(results: pd.DataFrame, metric: str) -> pd.DataFrame:
    """Mean and standard error of ``metric`` per (reading, utterances) over the games."""
    rows = []
    for (reading, count), part in results.groupby(["reading", "utterances"], sort=False):
        values = part[metric].to_numpy()
        error = float(rrc.stats.stderr(values)) if len(values) > 1 else np.nan
        rows.append({"reading": reading, "utterances": int(count), "mean": float(values.mean()),
                     "stderr": error, "games": len(values)})
    return pd.DataFrame(rows).sort_values(["reading", "utterances"], kind="stable")
