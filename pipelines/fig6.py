"""Figure 6: what misspecified meta-rationality costs (Appendix D.3).

A simulated human with ground truth r* (drawn from the reward space) and meta-rationality beta_0*
gives one feedback event in a scene of Figure 5 (the ``lava`` config group Figure 5 uses; the
``scenes`` key picks among them): off or a correction, by Eq. 10-12. Robots that
assume beta_0 on a grid over [0, 10] update their belief on it. For every (beta_0*, scene, r*,
beta_0) the table holds, exactly over the human's answers (D-13, D-14;
``rrc.misspecification.misspecification_curves``):

- ``kl``: E_{a ~ P(. | r*, beta_0*)} KL(P_{beta_0*}(r | a) || Q_{beta_0}(r | a));
- ``expected_regret``: E_{a ~ P(. | r*, beta_0*)} sum_r regret(r*, r) Q_{beta_0}(r | a), regret
  on the held-out layouts of ``lava.held_out`` (``rrc.envs.lava.regret_matrix``).

The figure averages over r* and the scenes: top row KL, bottom row expected regret, a column per
beta_0*. ``make fig6`` runs one Hydra multirun job per beta_0* and merges them with
``python -m pipelines.aggregate``; a single run takes ``human.beta0_star`` as a list.

Table ``results``: beta0_star, scene, true_index, beta0, kl, expected_regret.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipelines._framework import (
    Claim,
    ConfigError,
    hydra_entry,
    lookup,
    require_keys,
    require_non_empty,
    require_number,
    require_numbers,
    require_positive_int,
    require_range,
    run_tasks,
)
from pipelines.fig5 import build_held_out, build_scenes, validate_lava
from rrc.envs import lava
from rrc.misspecification import misspecification_curves
from rrc.plotting.fig6 import plot_misspecification
from rrc.reward_space import circle

FIGURE = "fig6"
PAPER_BETA0_STAR = (0.0, 2.5, 5.0, 7.5)
TOP_KEYS = (
    "seed", "n_jobs", "progress", "paths", "lava", "reward_space", "human", "robot", "scenes",
    "n_true_rewards",
)
# "The KL stays small" for beta_0* > 0: its largest value over the grid is at most this fraction
# of the largest KL of the beta_0* = 0 column. A constant, not a config value, so that
# ``pipelines.verify`` re-checks the claim from the saved table alone.
SMALL_KL_FRACTION = 1.0 / 3.0

# --- config ------------------------------------------------------------------------------------


def beta0_star_values(cfg) -> list[float]:
    """``human.beta0_star`` as a list: a number (one multirun job) or a list (one run)."""
    value = lookup(cfg, "human.beta0_star")
    if isinstance(value, int | float) and not isinstance(value, bool):
        return [require_number(cfg, "human.beta0_star")]
    return require_numbers(cfg, "human.beta0_star")


def beta0_grid(cfg) -> np.ndarray:
    """The robots' beta_0: ``numpy.linspace(start, stop, num)`` of ``robot.beta0_grid``."""
    spec = lookup(cfg, "robot.beta0_grid")
    return np.linspace(float(spec["start"]), float(spec["stop"]), int(spec["num"]))


def validate_lava_experiment(cfg) -> None:
    """The keys fig6 and fig6_adaptive share: reward space, human, robot grid, scenes, r*."""
    n_rewards = require_positive_int(cfg, "reward_space.n")
    require_keys(cfg, "reward_space", ["n"], required=["n"])
    require_keys(cfg, "human", ["beta0_star", "beta_off", "beta_correction"],
                 required=["beta0_star", "beta_off", "beta_correction"])
    for value in beta0_star_values(cfg):
        if value < 0:
            raise ConfigError(f"human.beta0_star: got {value}; allowed: numbers >= 0")
    require_number(cfg, "human.beta_off")
    require_number(cfg, "human.beta_correction")
    require_keys(cfg, "robot", ["beta0_grid"], required=["beta0_grid"])
    require_keys(cfg, "robot.beta0_grid", ["start", "stop", "num"],
                 required=["start", "stop", "num"])
    start = require_number(cfg, "robot.beta0_grid.start")
    require_range(cfg, "robot.beta0_grid.stop", start, float("inf"))
    num = require_positive_int(cfg, "robot.beta0_grid.num")
    if num < 2:
        raise ConfigError(f"robot.beta0_grid.num: got {num}; allowed: an integer >= 2")
    validate_lava(cfg)
    known = list(lookup(cfg, "lava.scenes"))
    scenes = require_non_empty(cfg, "scenes")
    for index, name in enumerate(scenes):
        if name not in known:
            raise ConfigError(
                f"scenes[{index}]: got {name!r}; allowed: one of {', '.join(known)} (lava.scenes)"
            )
    n_true = require_positive_int(cfg, "n_true_rewards")
    if n_true > n_rewards:
        raise ConfigError(
            f"n_true_rewards: got {n_true}; allowed: at most reward_space.n = {n_rewards}"
        )


def validate(cfg) -> None:
    require_keys(cfg, "", TOP_KEYS + ("hydra",))
    validate_lava_experiment(cfg)


# --- shared by fig6 and fig6_adaptive ----------------------------------------------------------


def true_reward_indices(cfg) -> np.ndarray:
    """Indices of the ground truths r*: the same for every job of a sweep over beta_0*.

    Drawn from the root ``SeedSequence(seed)`` (the tasks use its spawned children), so a
    multirun's jobs share the r* and each column of the figure averages over the same rewards.
    """
    rng = np.random.default_rng(np.random.SeedSequence(int(cfg.seed)))
    indices = rng.choice(int(cfg.reward_space.n), size=int(cfg.n_true_rewards), replace=False)
    return np.sort(indices)


def lava_context(cfg) -> dict:
    """Everything the tasks share, derived from the config alone: rewards, each scene's
    feedback types, the held-out regret matrix rows of the ground truths, the beta_0 grid."""
    rewards = circle(int(cfg.reward_space.n))
    scenes = build_scenes(cfg)
    types = {
        name: lava.feedback_types(
            scenes[name], float(cfg.human.beta_off), float(cfg.human.beta_correction)
        )
        for name in cfg.scenes
    }
    indices = true_reward_indices(cfg)
    regret = lava.regret_matrix(build_held_out(cfg), rewards)
    return {
        "rewards": rewards,
        "types": types,
        "true_indices": indices,
        "regret": regret[indices],
        "beta0_grid": beta0_grid(cfg),
    }


# --- the work ----------------------------------------------------------------------------------


def misspecification_task(task: dict, rng: np.random.Generator, context: dict) -> pd.DataFrame:
    """One beta_0* and one scene: KL and expected regret for every r* and every beta_0.

    Exact over the human's answers, so ``rng`` is unused.
    """
    grid = context["beta0_grid"]
    indices = context["true_indices"]
    curves = misspecification_curves(
        context["rewards"], context["types"][task["scene"]], task["beta0_star"], grid,
        indices, context["regret"],
    )
    return pd.DataFrame({
        "beta0_star": task["beta0_star"],
        "scene": task["scene"],
        "true_index": np.repeat(indices, len(grid)),
        "beta0": np.tile(grid, len(indices)),
        "kl": curves.kl.ravel(),
        "expected_regret": curves.expected_regret.ravel(),
    })


def run(cfg) -> dict[str, pd.DataFrame]:
    tasks = [
        {"beta0_star": beta0_star, "scene": str(scene)}
        for beta0_star in beta0_star_values(cfg)
        for scene in cfg.scenes
    ]
    results = run_tasks(
        misspecification_task, tasks, cfg=cfg, context=lava_context(cfg), desc="fig6"
    )
    return {"results": results}


# --- figure and claims (from the merged table only) --------------------------------------------


def curves_by_column(results: pd.DataFrame, quantity: str) -> pd.DataFrame:
    """Mean of ``quantity`` over r* and scenes: rows beta0_star, columns beta0."""
    per_truth = results.groupby(["beta0_star", "beta0", "true_index"])[quantity].mean()
    return per_truth.groupby(["beta0_star", "beta0"]).mean().unstack("beta0").sort_index()


def stderr_by_column(results: pd.DataFrame, quantity: str) -> pd.DataFrame:
    """Standard error over r* (after averaging the scenes), same layout as ``curves_by_column``."""
    per_truth = results.groupby(["beta0_star", "beta0", "true_index"])[quantity].mean()
    grouped = per_truth.groupby(["beta0_star", "beta0"])
    return (grouped.std(ddof=1) / np.sqrt(grouped.count())).unstack("beta0").sort_index()


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    results = tables["results"]
    kl, regret = curves_by_column(results, "kl"), curves_by_column(results, "expected_regret")
    fig, _ = plot_misspecification(
        beta0_grid=kl.columns.to_numpy(float),
        beta0_star=kl.index.to_numpy(float),
        kl_mean=kl.to_numpy(),
        kl_stderr=stderr_by_column(results, "kl").to_numpy(),
        regret_mean=regret.to_numpy(),
        regret_stderr=stderr_by_column(results, "expected_regret").to_numpy(),
    )
    return {FIGURE: fig}


def _kl_grows_for_zero(kl: pd.DataFrame) -> tuple[bool, str]:
    curve = kl.loc[0.0]
    steps = np.diff(curve.to_numpy())
    passed = bool(np.all(steps >= -1e-12) and curve.iloc[-1] > curve.iloc[0])
    return passed, (
        f"beta_0*=0: KL {curve.iloc[0]:.4g} at beta_0={curve.index[0]:g} -> "
        f"{curve.iloc[-1]:.4g} at beta_0={curve.index[-1]:g}; smallest step {steps.min():.3g}"
    )


def _kl_largest_for_zero(kl: pd.DataFrame) -> tuple[bool, str]:
    peaks = kl.max(axis=1)
    others = peaks.drop(0.0)
    passed = bool(len(others) > 0 and (peaks.loc[0.0] > others).all())
    described = ", ".join(f"beta_0*={b:g}: {v:.4g}" for b, v in peaks.items())
    return passed, f"largest KL over the grid per column: {described}"


def _kl_small_for_positive(kl: pd.DataFrame, fraction: float) -> tuple[bool, str]:
    peaks = kl.max(axis=1)
    threshold = fraction * peaks.loc[0.0]
    others = peaks.drop(0.0)
    passed = bool(len(others) > 0 and (others <= threshold).all())
    described = ", ".join(f"beta_0*={b:g}: {v:.4g}" for b, v in others.items())
    return passed, (
        f"threshold {fraction:.3g} x {peaks.loc[0.0]:.4g} (beta_0*=0 column) = {threshold:.4g}; "
        f"largest KL: {described}"
    )


def _regret_argmin_not_always_true(regret: pd.DataFrame) -> tuple[bool, str]:
    grid = regret.columns.to_numpy(float)
    half_step = 0.5 * float(np.min(np.diff(grid)))
    argmins = {b: float(grid[np.argmin(row)]) for b, row in zip(regret.index, regret.to_numpy(),
                                                                strict=True)}
    away = [b for b, argmin in argmins.items() if abs(argmin - b) > half_step]
    described = ", ".join(f"beta_0*={b:g}: argmin beta_0={a:g}" for b, a in argmins.items())
    return bool(away), f"{described}; columns with argmin != beta_0*: {len(away)}/{len(argmins)}"


def _regret_high_for_zero(regret: pd.DataFrame) -> tuple[bool, str]:
    curve = regret.loc[0.0]
    at_zero, above = float(curve.iloc[0]), curve.iloc[1:]
    passed = bool((above >= at_zero - 1e-12).all())
    return passed, (
        f"beta_0*=0: regret {at_zero:.4g} at beta_0=0, min {above.min():.4g} / "
        f"max {above.max():.4g} over beta_0 > 0"
    )


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    results = tables["results"]
    columns = set(results["beta0_star"].unique())
    missing = sorted(set(PAPER_BETA0_STAR) - columns)
    if missing:
        return [Claim(FIGURE, "the four columns beta_0* = 0, 2.5, 5, 7.5 are present", False,
                      f"missing beta_0*: {missing}")]
    kl = curves_by_column(results, "kl")
    regret = curves_by_column(results, "expected_regret")
    fraction = SMALL_KL_FRACTION
    return [
        Claim.check(FIGURE, "beta_0* = 0: the KL grows with beta_0",
                    lambda: _kl_grows_for_zero(kl)),
        Claim.check(FIGURE, "beta_0* = 0: the KL is the largest of the four columns",
                    lambda: _kl_largest_for_zero(kl)),
        Claim.check(FIGURE, f"beta_0* in {{2.5, 5, 7.5}}: the KL stays small over the grid "
                    f"(at most {fraction:.3g} of the beta_0* = 0 column's largest KL)",
                    lambda: _kl_small_for_positive(kl, fraction)),
        Claim.check(FIGURE, "beta_0* = 0: assuming metareasoning (beta_0 > 0) does not lower "
                    "the expected regret", lambda: _regret_high_for_zero(regret)),
        Claim.check(FIGURE, "the expected regret is not always smallest at beta_0 = beta_0*",
                    lambda: _regret_argmin_not_always_true(regret)),
    ]


# The importable name, not __name__: under `python -m` a launcher worker (joblib, submitit)
# has its own __main__ and must import the pipeline by name.
main = hydra_entry("pipelines.fig6", config_name="fig6")

if __name__ == "__main__":
    main()
