"""Appendix A's work: beta(eps) and Theorem A.1's check for one choice set (one task each), and
the tables."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipelines.appendix_a.choice_sets import CHOICE_SET_KINDS
from pipelines.appendix_a.config import FIGURE, Config, EpsilonGrid, MaxentCheck
from pipelines.framework import lazy, run_tasks
from rrc.belief import GridBelief, kl_divergence
from rrc.choice import beta_from_epsilon, boltzmann_entropy, log_choice_probabilities

pd = lazy("pandas")

__all__ = ["FIGURE", "run"]  # FIGURE: run_tasks' cache folder of this module's tasks


def epsilon_grid(span: float, count: int, log_points: int, log_min: float) -> np.ndarray:
    """eps over [0, span]: ``count`` evenly spaced points (ends included: beta = +/-inf there)
    plus ``log_points`` geometric points on each side towards the ends, down to
    ``log_min * span``, where beta grows like log(1/eps)."""
    fractions = np.linspace(0.0, 1.0, count)
    if log_points:
        near = np.geomspace(log_min, 0.5 / count, log_points)
        fractions = np.concatenate([fractions, near, 1.0 - near])
    return span * np.unique(fractions)


# The optimizer keeps every p >= PROBABILITY_FLOOR so that the entropy's gradient, -log p - 1,
# stays finite; mass below the floor changes the entropy and the KL by less than 1e-10.
PROBABILITY_FLOOR = 1e-12
OPTIMIZER_OPTIONS = {
    "SLSQP": {"ftol": 1e-14, "maxiter": 500},
    "trust-constr": {"gtol": 1e-10, "xtol": 1e-12, "maxiter": 2000},
}


def _negative_entropy(p: np.ndarray) -> tuple[float, np.ndarray]:
    safe = np.maximum(p, PROBABILITY_FLOOR)
    return float((safe * np.log(safe)).sum()), np.log(safe) + 1.0


def max_entropy_distribution(
    unit_values: np.ndarray, target: float, start: np.ndarray, method: str
) -> tuple[np.ndarray, bool]:
    """Maximize H(p) subject to ``sum p = 1``, ``p >= 0`` and ``p . unit_values = target``
    (problem (8) on values scaled to [0, 1]) from ``start``, without using the Boltzmann form.

    Returns the optimizer's p, shape (choice,), renormalized on the simplex, and its success.
    """
    from scipy.optimize import Bounds, LinearConstraint, minimize

    constraint = LinearConstraint(
        np.vstack([np.ones_like(unit_values), unit_values]), [1.0, target], [1.0, target]
    )
    solution = minimize(
        _negative_entropy, start, jac=True, method=method,
        bounds=Bounds(PROBABILITY_FLOOR, 1.0), constraints=[constraint],
        options=OPTIMIZER_OPTIONS[method],
    )
    p = np.clip(solution.x, 0.0, None)
    return p / p.sum(), bool(solution.success)


def maxent_rows(values: np.ndarray, check: MaxentCheck, rng: np.random.Generator) -> list[dict]:
    """Theorem A.1 at ``check.epsilon_count`` eps per set, from random starting points."""
    low, span = values.min(), values.max() - values.min()
    unit_values = (values - low) / span
    epsilons = span * np.linspace(check.low, check.high, check.epsilon_count)
    rows = []
    for epsilon in epsilons:
        beta = beta_from_epsilon(values, epsilon)
        log_boltzmann = log_choice_probabilities(values, beta)
        for start_index in range(check.starts):
            start = rng.dirichlet(np.ones(len(values)))
            p, success = max_entropy_distribution(unit_values, 1.0 - epsilon / span, start,
                                                  check.method)
            rows.append({
                "table": "maxent", "epsilon": epsilon, "beta": beta, "start": start_index,
                "entropy_boltzmann": float(boltzmann_entropy(values, beta)),
                "entropy_optimizer": GridBelief(np.log(p)).entropy(),
                "kl_optimizer_boltzmann": kl_divergence(np.log(p), log_boltzmann),
                "constraint_violation": abs(float(p @ values) - (values.max() - epsilon)) / span,
                "optimizer_success": float(success),
            })
    return rows


@dataclass(frozen=True)
class Context:
    """What every task shares: the eps grid and the maximum-entropy check's settings."""

    grid: EpsilonGrid
    maxent: MaxentCheck


def analyse_choice_set(task: dict, rng: np.random.Generator, context: Context) -> pd.DataFrame:
    """One task: build the choice set, trace beta(eps), run the maximum-entropy check.

    Returns a long frame whose ``table`` column says which output table a row belongs to.
    """
    build = CHOICE_SET_KINDS[task["kind"]]
    values = build(task, rng)
    span = values.max() - values.min()
    if not span > 0:
        raise ValueError(f"choice set {task['set']}: all {len(values)} values are equal; "
                         "allowed: a set with at least two different values")
    grid = context.grid
    epsilons = epsilon_grid(span, grid.count, grid.log_points, grid.log_min_fraction)
    betas = beta_from_epsilon(values, epsilons)
    curve = pd.DataFrame({"table": "curve", "epsilon": epsilons, "beta": betas})
    choices = pd.DataFrame({"table": "choices", "choice": np.arange(len(values)), "value": values})
    maxent = pd.DataFrame(maxent_rows(values, context.maxent, rng))
    return pd.concat([choices, curve, maxent], ignore_index=True)


# --- run ---------------------------------------------------------------------------------------

def _tasks(config: Config) -> list[dict]:
    """One task per choice set: its name and the keys the config gives (plain values)."""
    return [{"set": spec.name or f"{spec.kind}_{index}", **spec.model_dump(exclude_unset=True)}
            for index, spec in enumerate(config.choice_sets)]


TABLE_COLUMNS = {
    "choices": ["choice", "value"],
    "curve": ["epsilon", "beta"],
    "maxent": ["epsilon", "beta", "start", "entropy_boltzmann", "entropy_optimizer",
               "kl_optimizer_boltzmann", "constraint_violation", "optimizer_success"],
}


def _split(frame: pd.DataFrame, table: str) -> pd.DataFrame:
    """The rows of one output table from the tasks' long frame, with that table's columns."""
    rows = frame[frame["table"] == table]
    part = rows[["set", "kind", *TABLE_COLUMNS[table]]].reset_index(drop=True)
    # counters became floats in the long frame, where other tables' rows hold nan
    return part.astype({column: int for column in ("choice", "start") if column in part})


def summarize(choices, curve, maxent, tolerances: dict) -> pd.DataFrame:
    """One row per choice set: Corollary A.1's regimes and Theorem A.1's largest deviations."""
    rows = []
    for name, values in choices.groupby("set", sort=False)["value"]:
        values = values.to_numpy()
        span = values.max() - values.min()
        set_curve = curve[curve["set"] == name].sort_values("epsilon")
        finite = set_curve[np.isfinite(set_curve["beta"])]
        set_maxent = maxent[maxent["set"] == name]
        feasible = set_maxent[set_maxent["constraint_violation"] <= tolerances["feasibility"]]
        rows.append({
            "set": name, "n_choices": len(values), "max": values.max(), "mean": values.mean(),
            "min": values.min(), "epsilon_random": values.max() - values.mean(),
            "beta_at_random": beta_from_epsilon(values, values.max() - values.mean()),
            "beta_at_zero": set_curve["beta"].iloc[0],
            "beta_at_max": set_curve["beta"].iloc[-1],
            "scaled_beta_near_zero": finite["beta"].iloc[0] * span,
            "scaled_beta_near_max": finite["beta"].iloc[-1] * span,
            "max_kl": set_maxent["kl_optimizer_boltzmann"].max(),
            "max_entropy_gap": (feasible["entropy_optimizer"]
                                - feasible["entropy_boltzmann"]).max(),
            "max_constraint_violation": set_maxent["constraint_violation"].max(),
            "n_optimizer_runs": len(set_maxent), "n_feasible_runs": len(feasible),
            **{f"tolerance_{key}": value for key, value in tolerances.items()},
        })
    return pd.DataFrame(rows)


def run(config: Config) -> dict[str, pd.DataFrame]:
    """One task per choice set (seeded, cached, in ``n_jobs`` workers); returns the tables
    results, curve, maxent and choices (see the module docstring)."""
    context = Context(config.epsilon_grid, config.maxent_check)
    frame = run_tasks(analyse_choice_set, _tasks(config), cfg=config, context=context,
                      desc="choice sets")
    tables = {name: _split(frame, name) for name in TABLE_COLUMNS}
    tables["results"] = summarize(tables["choices"], tables["curve"], tables["maxent"],
                                  config.tolerances.model_dump())
    return tables
