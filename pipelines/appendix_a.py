"""Appendix A: beta as a function of the satisficing error eps, and Theorem A.1 checked.

For every configured choice set (values of each choice under one reward): the curve
beta(eps) = ``rrc.choice.beta_from_epsilon`` over the whole range [0, max - min], with the three
regimes of Corollary A.1 (eps -> 0: beta -> +inf; eps = max - mean: beta = 0;
eps -> max - min: beta -> -inf); and, at several eps, a constrained optimizer (scipy SLSQP or
trust-constr) maximizing the entropy subject to the satisficing constraint (8)
``sum p = 1, p >= 0, E_p[r] = max - eps``, compared with the Boltzmann distribution at
beta(eps): Theorem A.1 says no distribution meeting the constraint has more entropy.

Choice sets (config ``choice_sets``, one task each): ``random`` values, the returns of every
monotone path through a small random grid (``lattice_paths``), and a gridworld's trajectory
returns (``gridworld``, the trajectory sets of Figure 4 scored by one reward).

Tables: ``curve`` (set, eps, beta), ``maxent`` (set, eps, both entropies, KL), ``choices``
(set, choice, value) and ``results`` (one row per choice set: the three regimes and the largest
KL and entropy gap found).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from pipelines.framework import (
    Base,
    Claim,
    ConfigError,
    Resources,
    Schema,
    hydra_entry,
    lazy,
    ordered,
    run_tasks,
    validator,
)
from rrc.belief import GridBelief, kl_divergence
from rrc.choice import (
    beta_from_epsilon,
    boltzmann_entropy,
    log_choice_probabilities,
)

pd = lazy("pandas")

FIGURE = "appendix_a"
GROUP = "reproduce"


# --- choice sets -------------------------------------------------------------------------------

def random_values(spec: dict, rng: np.random.Generator) -> np.ndarray:
    """``spec["count"]`` choice values drawn uniformly from [low, high]; shape (choice,)."""
    return rng.uniform(spec["low"], spec["high"], size=spec["count"])


def lattice_path_values(spec: dict, rng: np.random.Generator) -> np.ndarray:
    """Returns of every monotone (right/down) path from the top-left to the bottom-right cell
    of a ``rows x cols`` grid whose cell rewards are uniform in [low, high]: a real trajectory
    choice set (a demonstration's C). Shape (choice,), C(rows + cols - 2, rows - 1) paths."""
    rows, cols = spec["rows"], spec["cols"]
    cell_rewards = rng.uniform(spec["low"], spec["high"], size=(rows, cols))
    n_steps = rows + cols - 2
    down_steps = np.array(list(combinations(range(n_steps), rows - 1)), dtype=int)
    is_down = np.zeros((len(down_steps), n_steps), dtype=int)
    np.put_along_axis(is_down, down_steps, 1, axis=1)
    row = np.concatenate([np.zeros((len(is_down), 1), int), np.cumsum(is_down, axis=1)], axis=1)
    col = np.arange(n_steps + 1)[None, :] - row
    return cell_rewards[row, col].sum(axis=1)


def gridworld_values(spec: dict, rng: np.random.Generator) -> np.ndarray:
    """Returns, under one random reward on the sphere, of a seeded RGB gridworld's trajectory
    set for one start-goal pair: the optimal trajectory of each of ``reward_count`` Fibonacci
    rewards plus ``n_noisy`` noisy rollouts each (as in Figure 4's Xi), deduplicated.
    Shape (choice,)."""
    from rrc.envs.gridworld import make_gridworld
    from rrc.envs.gridworld.planning import trajectory_library
    from rrc.reward_space import fibonacci_sphere

    height, width = spec["height"], spec["width"]
    world = make_gridworld(
        "appendix_a", height=height, width=width, n_pairs=1,
        min_pair_distance=(height + width) // 2, rng=rng, n_regions=spec["n_regions"],
    )
    trajectories = trajectory_library(
        world, 0, fibonacci_sphere(spec["reward_count"]), detour=spec["detour"],
        noise_scale=spec["noise_scale"], n_noisy=spec["n_noisy"], rng=rng,
    ).ordered_by_features()
    reward = rng.normal(size=trajectories.features.shape[1])
    return trajectories.features @ (reward / np.linalg.norm(reward))


# --- config schema -----------------------------------------------------------------------------

class ValueRange(Schema):
    """A choice set whose values lie in [low, high]."""

    low: float
    high: float

    order = ordered("low", "high", strict=True)


class RandomSet(ValueRange):
    kind: Literal["random"]
    name: str | None = None
    count: int = Field(ge=2)


class LatticeSet(ValueRange):
    kind: Literal["lattice_paths"]
    name: str | None = None
    rows: int = Field(ge=2)
    cols: int = Field(ge=2)


class GridworldSet(Schema):
    kind: Literal["gridworld"]
    name: str | None = None
    height: int = Field(ge=2)
    width: int = Field(ge=2)
    n_regions: int = Field(ge=1)
    detour: int = Field(ge=0)
    reward_count: int = Field(ge=2)
    n_noisy: int = Field(ge=0)
    noise_scale: float = Field(ge=0.0, le=100.0)


class EpsilonGrid(Schema):
    count: int = Field(ge=3)
    log_points: int = Field(ge=0)
    log_min_fraction: float = Field(gt=0.0, lt=0.01)


class MaxentCheck(Schema):
    epsilon_count: int = Field(ge=1)
    low: float = Field(gt=0.0, lt=1.0)
    high: float = Field(gt=0.0, lt=1.0)
    starts: int = Field(ge=1)
    method: Literal["SLSQP", "trust-constr"]

    order = ordered("low", "high", strict=True)


class Tolerances(Schema):
    kl: float = Field(gt=0.0)
    entropy: float = Field(gt=0.0)
    feasibility: float = Field(gt=0.0)
    zero_beta: float = Field(gt=0.0)
    limit_threshold: float = Field(gt=0.0)


# A further kind is one more entry: a builder (spec, rng) -> values[choice], and its schema in
# the union ChoiceSet.
CHOICE_SET_KINDS = {
    "random": random_values,
    "lattice_paths": lattice_path_values,
    "gridworld": gridworld_values,
}
ChoiceSet = Annotated[RandomSet | LatticeSet | GridworldSet, Field(discriminator="kind")]


class Config(Base):
    choice_sets: list[ChoiceSet] = Field(min_length=1)
    epsilon_grid: EpsilonGrid
    maxent_check: MaxentCheck
    tolerances: Tolerances

    @model_validator(mode="after")
    def _distinct_names(self):
        names = [spec.name or f"{spec.kind}_{index}"
                 for index, spec in enumerate(self.choice_sets)]
        if len(set(names)) != len(names):
            raise ConfigError(f"choice_sets: names repeat ({names}); allowed: distinct names")
        return self


validate = validator(Config)


def _choice_count(spec) -> int:
    """The number of choices a choice set's builder makes (at most, for a gridworld)."""
    if spec.kind == "random":
        return spec.count
    if spec.kind == "lattice_paths":
        return math.comb(spec.rows + spec.cols - 2, spec.rows - 1)
    return spec.reward_count * (1 + spec.n_noisy)


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): the constrained optimizations of
    Theorem A.1's check, cubic in a choice set's size, and beta(eps) on the grid."""
    check, grid = config.maxent_check, config.epsilon_grid
    sizes = [_choice_count(spec) for spec in config.choice_sets]
    points = grid.count + 2 * grid.log_points
    memory = 8.0 * max(size * size for size in sizes)
    work = sum(check.epsilon_count * check.starts * size**3 + points * size * 60
               for size in sizes)
    return Resources(memory, work, ("choice_sets", "maxent_check.starts",
                                    "maxent_check.epsilon_count", "epsilon_grid.count"))



# --- one choice set ----------------------------------------------------------------------------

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


# --- plot and claims ---------------------------------------------------------------------------

def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.appendix_a import plot_appendix_a

    fig, _ = plot_appendix_a(tables["curve"], tables["results"], tables["maxent"])
    return {FIGURE: fig}


def _monotone(tables) -> tuple[bool, str]:
    worst, points = -np.inf, 0
    curves = tables["curve"]
    by = [column for column in ("job", "set") if column in curves.columns]
    for _, curve in curves.groupby(by, sort=False):
        beta = curve.sort_values("epsilon")["beta"].to_numpy()
        finite = beta[np.isfinite(beta)]
        points += len(beta)
        steps = np.diff(finite)
        worst = max(worst, steps.max() if len(steps) else -np.inf)
        if not (beta[0] >= finite.max() and beta[-1] <= finite.min()):
            return False, "an infinite end of the curve is out of order"
    evidence = f"largest step of beta between neighbouring eps: {worst:.3g} over {points} points"
    return worst < 0, evidence


def _zero_at_random(tables) -> tuple[bool, str]:
    results = tables["results"]
    scaled = (results["beta_at_random"] * (results["max"] - results["min"])).abs().max()
    tolerance = results["tolerance_zero_beta"].min()
    return scaled <= tolerance, (f"max |beta (max - min)| at eps = max - mean: {scaled:.3g} "
                                 f"(tolerance {tolerance:.3g})")


def _limits(tables) -> tuple[bool, str]:
    results = tables["results"]
    threshold = results["tolerance_limit_threshold"].min()
    ends = (results["beta_at_zero"] == np.inf).all() and (results["beta_at_max"] == -np.inf).all()
    near_zero = results["scaled_beta_near_zero"].min()
    near_max = results["scaled_beta_near_max"].max()
    passed = ends and near_zero > threshold and near_max < -threshold
    return passed, (f"beta = +inf at eps = 0 and -inf at eps = max - min: {ends}; beta (max - min) "
                    f"at the innermost eps: >= {near_zero:.3g} and <= {near_max:.3g} "
                    f"(threshold {threshold:.3g})")


def _maxent(tables) -> tuple[bool, str]:
    results = tables["results"]
    kl, gap = results["max_kl"].max(), results["max_entropy_gap"].max()
    kl_tolerance = results["tolerance_kl"].min()
    entropy_tolerance = results["tolerance_entropy"].min()
    feasible, runs = results["n_feasible_runs"].sum(), results["n_optimizer_runs"].sum()
    passed = kl <= kl_tolerance and gap <= entropy_tolerance and feasible > 0
    return passed, (f"largest KL(optimizer || Boltzmann) {kl:.3g} (tolerance {kl_tolerance:.3g}); "
                    f"largest entropy excess over Boltzmann {gap:.3g} nats (tolerance "
                    f"{entropy_tolerance:.3g}); {feasible} of {runs} optimizer runs feasible")


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    checks = [
        ("beta decreases monotonically in eps (Corollary A.1)", _monotone),
        ("beta = 0 at eps = max - mean (random chooser)", _zero_at_random),
        ("beta -> +inf as eps -> 0 and -> -inf as eps -> max - min", _limits),
        ("the maximum-entropy distribution under the satisficing constraint is Boltzmann "
         "(Theorem A.1)", _maxent),
    ]
    return [Claim.check(FIGURE, text, lambda check=check: check(tables)) for text, check in checks]


main = hydra_entry(__name__, config_name="appendix_a")

if __name__ == "__main__":
    main()
