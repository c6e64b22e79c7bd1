"""Figure 6: what misspecified meta-rationality costs (Appendix D.3).

A simulated human with ground truth r* (drawn from the reward space) and meta-rationality beta_0*
gives one feedback event in a scene of Figure 5 (the ``lava`` config group Figure 5 uses; the
``scenes`` key picks among them; ``events`` below): off or a correction, by Eq. 10-12. Robots that
assume beta_0 on a grid over [0, 10] update their belief on it. For every (beta_0*, scene, r*,
beta_0) the table holds, exactly over the human's answers (D-13, D-14;
``rrc.misspecification.event_sequence_curves``):

- ``kl``: E_{a ~ P(. | r*, beta_0*)} KL(P_{beta_0*}(r | a) || Q_{beta_0}(r | a));
- ``expected_regret``: E_{a ~ P(. | r*, beta_0*)} sum_r regret(r*, r) Q_{beta_0}(r | a), regret
  on the held-out layouts of ``lava.held_out`` (``rrc.envs.lava.regret_matrix``).

The figure averages over r* and the scenes: top row KL, bottom row expected regret, a column per
beta_0*. ``make fig6`` runs one Hydra multirun job per beta_0* and merges them with
``python -m pipelines.aggregate``; a single run takes ``human.beta0_star`` as a list.

How many feedback events (``events``)
-------------------------------------
The paper's regret formula (Appendix D.3) is for one feedback event: one choice of type ``C_i``
and one answer ``c*``, summed over both with the human's frequencies. ``events: each_scene`` (the
default) is that reading: each scene is one event, scored on its own. ``events: all_scenes`` is
the other reading the text allows ("our simulated human provided supervision"): one human gives
one event in every scene, and the robots update on all of them (Eq. 6); the table's ``scene``
is then the scenes joined by ``+`` and its types the tuples of the events' types.

What the single-event reading shows: the KL claims hold, but for beta_0* = 0 the expected regret
is flat in beta_0 (within a few percent either way), not high. The regret is the
posterior-weighted one, linear in the posterior; at beta_0* = 0 the human picks off or a
correction by a fair coin, the robot with beta_0 > 0 misreads "off" as lava being bad and a
correction as the opposite, and the two misreadings cancel in the regret while each moves the
posterior (the KL). ``rrc.misspecification`` gives the argument; the ``by_type`` table holds
the regret given each type, which shows the two opposite moves. The regret rises once the
within-type answers have concentrated the posterior near r*: with two events
(``all_scenes``) it rises clearly past a dip below the beta_0 = 0 value at the smallest beta_0,
well inside one standard error; with the eight events of ``fig6_adaptive`` it rises steeply.

Tables: ``results`` (beta0_star, scene, true_index, beta0, kl, expected_regret) and ``by_type``
(beta0_star, scene, true_index, beta0, type, type_frequency = P(type | r*, beta_0*),
expected_regret given that type).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import MISSING

from pipelines._framework import (
    Base,
    Claim,
    ConfigError,
    at_least,
    check,
    hydra_entry,
    lookup,
    number,
    one_of,
    options,
    register,
    run_tasks,
)
from pipelines._groups import REWARD_SPACES, build_reward_space
from pipelines.fig5 import Lava, Robot, build_held_out, build_scenes, validate_lava
from rrc.envs import lava
from rrc.misspecification import event_sequence_curves, event_type_names
from rrc.plotting.fig6 import plot_misspecification

FIGURE = "fig6"
PAPER_BETA0_STAR = (0.0, 2.5, 5.0, 7.5)
# "The KL stays small" for beta_0* > 0: its largest value over the grid is at most this fraction
# of the largest KL of the beta_0* = 0 column. A constant, not a config value, so that
# ``pipelines.verify`` re-checks the claim from the saved table alone.
SMALL_KL_FRACTION = 1.0 / 3.0
# Wording only (the verdict is strict): a failing beta_0* = 0 regret curve is described as flat
# when no beta_0 > 0 raises it by more than this fraction of its beta_0 = 0 value.
FLAT_FRACTION = 0.05
EVENTS = ("each_scene", "all_scenes")
"""``events``: one feedback event per scene, each its own experiment (the formula of Appendix
D.3, the default), or one human who gives one event in every scene, combined by Eq. 6."""

# --- config ------------------------------------------------------------------------------------


def beta0_star_values(cfg) -> list[float]:
    """``human.beta0_star`` as a list: a number (one multirun job) or a list (one run)."""
    value = lookup(cfg, "human.beta0_star")
    values = value if isinstance(value, list) else [value]
    if not values or not all(isinstance(v, int | float) and not isinstance(v, bool)
                             and 0 <= v < np.inf for v in values):
        raise ConfigError(f"human.beta0_star: got {value!r}; allowed: a number >= 0 or a "
                          "non-empty list of them")
    return [float(v) for v in values]


def beta0_grid(cfg) -> np.ndarray:
    """The robots' beta_0: ``numpy.linspace(start, stop, num)`` of ``robot.beta0_grid``."""
    spec = lookup(cfg, "robot.beta0_grid")
    return np.linspace(float(spec["start"]), float(spec["stop"]), int(spec["num"]))


@dataclasses.dataclass
class MisspecifiedHuman:
    beta0_star: Any = MISSING               # a number or a list (beta0_star_values)
    beta_off: float = number()               # D-12
    beta_correction: float = number()        # D-12


@dataclasses.dataclass
class LavaExperiment(Base):
    """The keys fig6 and fig6_adaptive share: reward space, human, robot grid, scenes, r*."""

    lava: Lava = dataclasses.field(default_factory=Lava)
    reward_space: Any = options(REWARD_SPACES)
    human: MisspecifiedHuman = dataclasses.field(default_factory=MisspecifiedHuman)
    robot: Robot = dataclasses.field(default_factory=Robot)
    scenes: list[str] = dataclasses.field(default_factory=list)
    n_ground_truths: int = at_least(1)


@dataclasses.dataclass
class Config(LavaExperiment):
    events: str = one_of(*EVENTS)


register(FIGURE, Config)


def validate_lava_experiment(cfg) -> None:
    """What the schema cannot say: beta_0* values, the grid's ends, scenes, r* against the space."""
    beta0_star_values(cfg)
    start, stop = lookup(cfg, "robot.beta0_grid.start"), lookup(cfg, "robot.beta0_grid.stop")
    if stop < start:
        raise ConfigError(f"robot.beta0_grid.stop: got {stop}; allowed: >= start ({start})")
    validate_lava(cfg)
    known = list(lookup(cfg, "lava.scenes"))
    scenes = lookup(cfg, "scenes")
    if not scenes:
        raise ConfigError("scenes: got []; allowed: a non-empty list of lava.scenes")
    for index, name in enumerate(scenes):
        if name not in known:
            raise ConfigError(
                f"scenes[{index}]: got {name!r}; allowed: one of {', '.join(known)} (lava.scenes)"
            )
    n_rewards, n_true = lookup(cfg, "reward_space.n"), lookup(cfg, "n_ground_truths")
    if n_true > n_rewards:
        raise ConfigError(
            f"n_ground_truths: got {n_true}; allowed: at most reward_space.n = {n_rewards}"
        )


def validate(cfg) -> None:
    check(cfg, Config)
    validate_lava_experiment(cfg)


# --- shared by fig6 and fig6_adaptive ----------------------------------------------------------


def true_reward_indices(cfg) -> np.ndarray:
    """Indices of the ground truths r*: the same for every job of a sweep over beta_0*.

    Drawn from the root ``SeedSequence(seed)`` (the tasks use its spawned children), so a
    multirun's jobs share the r* and each column of the figure averages over the same rewards.
    """
    rng = np.random.default_rng(np.random.SeedSequence(int(cfg.seed)))
    indices = rng.choice(int(cfg.reward_space.n), size=int(cfg.n_ground_truths), replace=False)
    return np.sort(indices)


def lava_context(cfg) -> dict:
    """Everything the tasks share, derived from the config alone: rewards, each scene's
    feedback types, the held-out regret matrix rows of the ground truths, the beta_0 grid."""
    rewards = build_reward_space(cfg)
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


RESULTS_COLUMNS = ["beta0_star", "scene", "true_index", "beta0", "kl", "expected_regret"]
BY_TYPE_COLUMNS = ["beta0_star", "scene", "true_index", "beta0", "type", "type_frequency",
                   "expected_regret"]


def misspecification_task(task: dict, rng: np.random.Generator, context: dict) -> pd.DataFrame:
    """One beta_0* and one scene: KL and expected regret for every r* and every beta_0, and the
    regret split by the type the human chose.

    Exact over the human's answers, so ``rng`` is unused. Returns a long frame whose ``table``
    column says which output table a row belongs to.
    """
    grid = context["beta0_grid"]
    indices = context["true_indices"]
    events = [context["types"][scene] for scene in task["event_scenes"]]
    curves = event_sequence_curves(
        context["rewards"], events, task["beta0_star"], grid, indices, context["regret"],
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


def event_groups(cfg) -> list[list[str]]:
    """The scenes of each simulated human's feedback: ``[[scene], ...]`` for ``each_scene``,
    ``[scenes]`` for ``all_scenes``."""
    scenes = [str(scene) for scene in cfg.scenes]
    return [scenes] if lookup(cfg, "events") == "all_scenes" else [[scene] for scene in scenes]


def run(cfg) -> dict[str, pd.DataFrame]:
    tasks = [
        {"beta0_star": beta0_star, "scene": "+".join(group), "event_scenes": group}
        for beta0_star in beta0_star_values(cfg)
        for group in event_groups(cfg)
    ]
    frame = run_tasks(
        misspecification_task, tasks, cfg=cfg, context=lava_context(cfg), desc="fig6"
    )
    split = {name: frame[frame["table"] == name] for name in ("results", "by_type")}
    return {
        "results": split["results"][RESULTS_COLUMNS].reset_index(drop=True),
        "by_type": split["by_type"][BY_TYPE_COLUMNS].reset_index(drop=True),
    }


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


def regret_given_type(by_type: pd.DataFrame, beta0_star: float) -> pd.DataFrame:
    """Mean over scenes and r* of the regret given the type the human chose, and the type's
    mean frequency: rows type, columns beta0 plus ``type_frequency``."""
    column = by_type[np.isclose(by_type["beta0_star"], beta0_star)]
    regret = column.groupby(["type", "beta0"])["expected_regret"].mean().unstack("beta0")
    regret["type_frequency"] = column.groupby("type")["type_frequency"].mean()
    return regret


def _paired_t(results: pd.DataFrame, beta0_star: float, beta0: float) -> float:
    """Mean over r* of regret(beta_0) - regret(grid start), in standard errors of that mean
    (paired over r*, after averaging the scenes)."""
    column = results[np.isclose(results["beta0_star"], beta0_star)]
    per_truth = column.groupby(["beta0", "true_index"])["expected_regret"].mean().unstack("beta0")
    difference = per_truth[beta0] - per_truth.iloc[:, 0]
    stderr = difference.std(ddof=1) / np.sqrt(len(difference))
    return float(difference.mean() / stderr) if stderr > 0 else float("nan")


def _regret_high_for_zero(results: pd.DataFrame, regret: pd.DataFrame,
                          by_type: pd.DataFrame | None) -> tuple[bool, str]:
    curve = regret.loc[0.0]
    at_zero, above = float(curve.iloc[0]), curve.iloc[1:]
    passed = bool((above >= at_zero - 1e-12).all())
    with np.errstate(divide="ignore", invalid="ignore"):  # a zero regret at beta_0 = 0
        low, high = np.divide([above.min(), above.max()], at_zero) - 1.0
    evidence = (
        f"beta_0*=0: regret {at_zero:.4g} at beta_0={curve.index[0]:g}, min {above.min():.4g} "
        f"(beta_0={above.idxmin():g}, {low:+.1%}) / max {above.max():.4g} "
        f"(beta_0={above.idxmax():g}, {high:+.1%}) over beta_0 > 0"
    )
    if by_type is None or not np.isclose(by_type["beta0_star"], 0.0).any():
        return passed, evidence
    split = regret_given_type(by_type, 0.0)
    first, last = curve.index[0], curve.index[-1]
    frequencies = " / ".join(f"{name} {row['type_frequency']:.2g}" for name, row in
                             split.iterrows())
    moves = ", ".join(f"given {name} {row[first]:.4g} -> {row[last]:.4g}" for name, row in
                      split.iterrows())
    if passed:
        return passed, f"{evidence}; regret {moves} (beta_0={first:g} -> {last:g})"
    if high <= FLAT_FRACTION:
        return passed, (
            f"{evidence}: flat, not high, because at beta_0*=0 the human picks the type by a "
            f"fair coin ({frequencies}) and the posterior-weighted regret, linear in the "
            f"posterior, averages the robot's opposite misreadings of it out ({moves} at "
            f"beta_0={first:g} -> {last:g}); it rises only once several feedback events have "
            f"concentrated the posterior (events=all_scenes, fig6_adaptive)"
        )
    t_value = _paired_t(results, 0.0, float(above.idxmin()))
    return passed, (
        f"{evidence}: it rises, but first dips below its beta_0={first:g} value at "
        f"beta_0={above.idxmin():g} (paired over r*: {t_value:.2g} standard errors), a "
        f"first-order effect of the misread type that can take either sign ({moves} at "
        f"beta_0={first:g} -> {last:g})"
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
                    "the expected regret",
                    lambda: _regret_high_for_zero(results, regret, tables.get("by_type"))),
        Claim.check(FIGURE, "the expected regret is not always smallest at beta_0 = beta_0*",
                    lambda: _regret_argmin_not_always_true(regret)),
    ]


# The importable name, not __name__: under `python -m` a launcher worker (joblib, submitit)
# has its own __main__ and must import the pipeline by name.
main = hydra_entry("pipelines.fig6", config_name="fig6")

if __name__ == "__main__":
    main()
