"""Figure 6: what misspecified meta-rationality costs (Appendix D.3).

A simulated human with ground truth r* (drawn from the reward space) and meta-rationality beta_0*
gives one feedback event in a scene of Figure 5 (the ``lava`` config group Figure 5 uses; the
``scenes`` key picks among them; ``events`` below): off or a correction, by Eq. 10-12. Robots that
assume beta_0 on a grid over [0, 10] update their belief on it. For every (beta_0*, scene, r*,
beta_0) the table holds, exactly over the human's answers (D-13, D-14;
``rrc.misspecification.event_sequence_curves``):

- ``kl``: E_{a ~ P(. | r*, beta_0*)} KL(P_{beta_0*}(r | a) || Q_{beta_0}(r | a));
- ``expected_regret``: E_{a ~ P(. | r*, beta_0*)} sum_r regret(r*, r) Q_{beta_0}(r | a), regret
  on the held-out layouts of ``env.held_out`` (``rrc.envs.gridworld.lava.regret_matrix``).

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

How the robots act on their belief (``robot.decision_rule``): ``posterior`` (Appendix D.3's
posterior-weighted regret, the default), ``map`` or ``mean`` (``rrc.misspecification``). What
the single-event reading shows for beta_0* = 0, on which scenes and under which rule: D-15 in
docs/DECISIONS.md.

Tables: ``results`` (beta0_star, scene, true_index, beta0, kl, expected_regret) and ``by_type``
(beta0_star, scene, true_index, beta0, type, type_frequency = P(type | r*, beta_0*),
expected_regret given that type).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from pipelines.lava_scenes import (
    PAPER_BETA0_STAR,
    LavaContext,
    LavaExperiment,
    beta0_star_values,
    lava_context,
    lava_resources,
)
from pipelines.framework import Claim, Resources, hydra_entry, lazy, run_tasks, validator, verdict
from rrc import stats
from rrc.misspecification import event_sequence_curves, event_type_names

pd = lazy("pandas")

FIGURE = "fig6"
GROUP = "reproduce"
# One Hydra job per beta_0*, n_jobs of them at once (joblib launcher); inside a job the tasks run
# in-process (n_jobs=1), as nesting workers under the launcher's only adds start-up time. The
# aggregator merges the jobs.
STEPS = ("fig6 -m human.beta0_star=0,2.5,5,7.5 hydra/launcher=joblib "
         "hydra.launcher.n_jobs={n_jobs} n_jobs=1 hydra.sweep.dir={sweep}",
         "aggregate {sweep} --pipeline fig6")
KNOWN_FAILURES = ("beta_0* = 0: assuming metareasoning",)  # D-15
# "The KL stays small" for beta_0* > 0: its largest value over the grid is at most this fraction
# of the largest KL of the beta_0* = 0 column. A constant, not a config value, so that
# ``pipelines.verify`` re-checks the claim from the saved table alone.
SMALL_KL_FRACTION = 1.0 / 3.0
EVENTS = ("each_scene", "all_scenes")
"""``events``: one feedback event per scene, each its own experiment (the formula of Appendix
D.3, the default), or one human who gives one event in every scene, combined by Eq. 6."""

# --- config ------------------------------------------------------------------------------------


class Config(LavaExperiment):
    events: Literal[EVENTS]


validate = validator(Config)


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): planning, the posteriors on the
    beta_0 grid, and the KL and expected regret of every r* at every beta_0* and scene."""
    memory, work = lava_resources(config, config.n_ground_truths)
    columns = len(beta0_star_values(config)) * len(config.scenes)
    curves = columns * config.n_ground_truths * config.robot.beta0_grid.num * (
        config.reward_space.n * 8)
    return Resources(memory * max(1, config.n_jobs), work + curves, (
        "reward_space.n", "robot.beta0_grid.num", "env.horizon", "n_ground_truths",
        "human.beta0_star", "scenes"))



# --- the work ----------------------------------------------------------------------------------


RESULTS_COLUMNS = ["beta0_star", "scene", "true_index", "beta0", "kl", "expected_regret"]
BY_TYPE_COLUMNS = ["beta0_star", "scene", "true_index", "beta0", "type", "type_frequency",
                   "expected_regret"]


@dataclass(frozen=True, eq=False)
class Context(LavaContext):
    """The lava figures' shared context and the robots' decision rule."""

    decision_rule: str = "posterior"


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


# --- figure and claims (from the merged table only) --------------------------------------------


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


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.fig6 import plot_misspecification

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


def _kl_grows_for_zero(results: pd.DataFrame) -> tuple[bool, str]:
    kl = per_truth(results, "kl", 0.0)
    values, grid = kl.to_numpy(), kl.columns.to_numpy(float)
    no_step_down, steps = stats.no_dip_beyond(values[:, 1:], values[:, :-1])
    rises, total = stats.rise_beyond(values[:, -1], values[:, 0])
    curve = stats.mean(values)
    return verdict(no_step_down and rises, (
        f"beta_0*=0: KL {curve[0]:.4g} at beta_0={grid[0]:g} -> {curve[-1]:.4g} at "
        f"beta_0={grid[-1]:g} (paired rise {float(total.mean):.4g} +/- {float(total.stderr):.2g}); "
        f"smallest step {steps.mean.min():.3g}; passes on a rise beyond {stats.NOISE_STDERRS:g} SE "
        "and no step down beyond it"
    ), steps, total)


def _kl_largest_for_zero(results: pd.DataFrame) -> tuple[bool, str]:
    """Column 0's largest KL against each other column's, paired over r* at each peak."""
    zero = per_truth(results, "kl", 0.0)
    peak_zero = int(np.argmax(stats.mean(zero.to_numpy())))
    verdicts, differences = [], []
    described = [f"beta_0*=0: {stats.mean(zero.to_numpy())[peak_zero]:.4g}"]
    for beta0_star in sorted(set(results["beta0_star"].unique()) - {0.0}):
        other = per_truth(results, "kl", beta0_star).loc[zero.index]
        peak = int(np.argmax(stats.mean(other.to_numpy())))
        above, difference = stats.rise_beyond(zero.to_numpy()[:, peak_zero],
                                              other.to_numpy()[:, peak])
        verdicts.append(above)
        differences.append(difference)
        described.append(f"beta_0*={beta0_star:g}: {stats.mean(other.to_numpy())[peak]:.4g} "
                         f"(difference {float(difference.mean):.4g} +/- "
                         f"{float(difference.stderr):.2g})")
    return verdict(bool(verdicts) and all(verdicts), (
        "largest KL over the grid per column, paired over r*: " + ", ".join(described)),
        *differences)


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


def _zero_column(results: pd.DataFrame):
    regret = per_truth(results, "expected_regret", 0.0)
    return regret.columns.to_numpy(float), regret.to_numpy()


def _regret_not_lowered_for_zero(results: pd.DataFrame) -> tuple[bool, str]:
    grid, regret = _zero_column(results)
    passed, difference = stats.no_dip_beyond(regret[:, 1:], regret[:, 0])
    at_zero = stats.mean(regret[:, 0])
    low, high = int(np.argmin(difference.mean)), int(np.argmax(difference.mean))
    with np.errstate(divide="ignore", invalid="ignore"):  # a zero regret at beta_0 = 0
        relative = difference.mean / at_zero
    return verdict(passed, (
        f"beta_0*=0: regret {at_zero:.4g} at beta_0={grid[0]:g}; paired over r*, the change "
        f"ranges from {difference.mean[low]:+.4g} +/- {difference.stderr[low]:.2g} "
        f"({relative[low]:+.1%}, beta_0={grid[1:][low]:g}) to {difference.mean[high]:+.4g} +/- "
        f"{difference.stderr[high]:.2g} ({relative[high]:+.1%}, beta_0={grid[1:][high]:g}); "
        f"fails only on a dip beyond {stats.NOISE_STDERRS:g} SE (D-15)"
    ), difference)


def _regret_raised_for_zero(results: pd.DataFrame) -> tuple[bool, str]:
    grid, regret = _zero_column(results)
    passed, difference = stats.rise_beyond(regret[:, -1], regret[:, 0])
    at_zero = stats.mean(regret[:, 0])
    return verdict(passed, (
        f"beta_0*=0: regret {at_zero:.4g} at beta_0={grid[0]:g} -> "
        f"{stats.mean(regret[:, -1]):.4g} at beta_0={grid[-1]:g}, paired change "
        f"{float(difference.mean):+.4g} +/- {float(difference.stderr):.2g} "
        f"({float(difference.mean) / at_zero:+.1%}); passes on a rise beyond "
        f"{stats.NOISE_STDERRS:g} SE (D-15)"
    ), difference)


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
                    lambda: _kl_grows_for_zero(results)),
        Claim.check(FIGURE, "beta_0* = 0: the KL is the largest of the four columns",
                    lambda: _kl_largest_for_zero(results)),
        Claim.check(FIGURE, f"beta_0* in {{2.5, 5, 7.5}}: the KL stays small over the grid "
                    f"(at most {fraction:.3g} of the beta_0* = 0 column's largest KL)",
                    lambda: _kl_small_for_positive(kl, fraction)),
        Claim.check(FIGURE, "beta_0* = 0: assuming metareasoning (beta_0 > 0) does not lower "
                    "the expected regret",
                    lambda: _regret_not_lowered_for_zero(results)),
        Claim.check(FIGURE, "beta_0* = 0: assuming metareasoning raises the expected regret "
                    "(beta_0 = 10 against beta_0 = 0, the paper's 'high')",
                    lambda: _regret_raised_for_zero(results)),
        Claim.check(FIGURE, "the expected regret is not always smallest at beta_0 = beta_0*",
                    lambda: _regret_argmin_not_always_true(regret)),
    ]


# The importable name, not __name__: under `python -m` a launcher worker (joblib, submitit)
# has its own __main__ and must import the pipeline by name.
main = hydra_entry("pipelines.fig6", config_name="fig6")

if __name__ == "__main__":
    main()
