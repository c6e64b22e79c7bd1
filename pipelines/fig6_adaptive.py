"""Beyond the paper: a robot that infers the human's beta_0 instead of assuming it.

Appendix D.3 concludes that a robot should not assume metareasoning when the human is poor at
it, but a robot does not know beta_0*. This robot treats beta_0 as one more unknown of the
human: from a sequence of one simulated human's independent feedback events (each scene of
Figure 5 visited ``feedback_rounds`` times, the human answering by Eq. 10-12 with r* and
beta_0*), it keeps a joint posterior over (beta_0, reward) on the grid, uniform prior on both
(``rrc.misspecification.joint_log_posterior``), and plans with its reward marginal.

For each (beta_0*, r*) the pipeline draws ``n_sequences`` answer sequences (the expectation over
sequences is too large to enumerate: |answers|^events) and scores, on the same sequences, the
inferring robot and every fixed-beta_0 robot of the grid by the expected regret of Appendix D.3
on the held-out lava layouts, ``sum_r regret(r*, r) P(r | a_1..a_K)``.

Tables: ``results`` (beta0_star, true_index, robot = fixed | inferred, beta0 (empty for the
inferred robot), n_events, expected_regret: means over the sequences) and ``concentration``
(beta0_star, true_index, n_events, beta0_posterior_mean, beta0_posterior_sd, window_mass: the
posterior mass within ``WINDOW_HALF_WIDTH`` of beta_0*, beta0_posterior_error: the posterior's
expected |beta_0 - beta_0*|; means over the sequences, after each prefix of a longer sequence of
the same human, ``concentration_rounds`` rounds, whose first ``feedback_rounds`` rounds are the
answers the robots' regret uses).

The claims compare curves paired over r*, beyond 2 standard errors (``rrc.stats``; D-19): the
margin claim against the fixed beta_0 chosen on the other half of the r*, the concentration
claim by stated factors from the first to the last event.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydantic import Field

from pipelines.lava_scenes import (
    PAPER_BETA0_STAR,
    LavaContext,
    LavaExperiment,
    beta0_star_values,
    lava_context,
    lava_resources,
)
from pipelines.framework import (
    Claim,
    Resources,
    hydra_entry,
    lazy,
    run_tasks,
    too_few,
    validator,
    verdict,
)
from rrc import meta, stats
from rrc import misspecification as mis

pd = lazy("pandas")

FIGURE = "fig6_adaptive"
GROUP = "reproduce"
KNOWN_FAILURES = ("the posterior over beta_0 concentrates",)  # docs/DECISIONS.md
# The claim's margin: the inferred-beta_0 robot's regret may exceed that of the fixed robot
# chosen without hindsight (the best fixed beta_0 on the other half of the r*) by at most this
# fraction of the spread between the worst and the best fixed robot of the column.
MARGIN_FRACTION = 0.1
WINDOW_HALF_WIDTH = 1.0
"""Half width of the window around beta_0* whose posterior mass the concentration table holds."""
# "Concentrates": from the first event to the last of the concentration sequence, the
# posterior's expected error |beta_0 - beta_0*| falls to at most ERROR_FACTOR of its first value
# and its sd to at most SD_FACTOR, each beyond 2 standard errors over r* (decided before the
# numbers were seen; constants so that ``pipelines.verify`` re-checks from the tables alone).
ERROR_FACTOR = 0.5
SD_FACTOR = 2.0 / 3.0


class Config(LavaExperiment):
    feedback_rounds: int = Field(ge=1)
    concentration_rounds: int = Field(ge=1)
    n_sequences: int = Field(ge=1)


validate = validator(Config)


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): every sequence's joint posterior
    over (beta_0, reward) after every event, for every (beta_0*, r*)."""
    memory, work = lava_resources(config, config.n_ground_truths)
    events = len(config.scenes) * max(config.feedback_rounds, config.concentration_rounds)
    grid, n = config.robot.beta0_grid.num, config.reward_space.n
    joint = config.n_sequences * grid * n
    memory += 8.0 * (3 * joint + config.n_sequences * events * grid)
    tasks = len(beta0_star_values(config)) * config.n_ground_truths
    return Resources(memory * max(1, config.n_jobs), work + tasks * events * joint, (
        "n_sequences", "reward_space.n", "robot.beta0_grid.num", "env.horizon",
        "n_ground_truths", "feedback_rounds", "concentration_rounds", "human.beta0_star"))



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


# --- figure and claims (from the tables only) --------------------------------------------------


def _mean_and_stderr(frame: pd.DataFrame, by: list[str], quantity: str):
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
    fixed_mean, fixed_stderr = _mean_and_stderr(fixed, ["beta0_star", "beta0"], "expected_regret")
    inferred_mean, inferred_stderr = _mean_and_stderr(inferred, ["beta0_star"], "expected_regret")
    return (fixed_mean.unstack("beta0"), fixed_stderr.unstack("beta0"),
            inferred_mean, inferred_stderr)


def _wide(results: pd.DataFrame, beta0_star: float):
    """One column: fixed robots ``[true, beta0]`` and the inferred robot ``[true]``."""
    column = results[np.isclose(results["beta0_star"], beta0_star)]
    fixed = column[column["robot"] == "fixed"].pivot(
        index="true_index", columns="beta0", values="expected_regret").sort_index()
    inferred = column[column["robot"] == "inferred"].set_index("true_index")["expected_regret"]
    return fixed, inferred.loc[fixed.index].to_numpy()


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.fig6 import plot_adaptive

    fixed_mean, fixed_stderr, inferred_mean, inferred_stderr = regret_summary(tables["results"])
    posterior_mean, posterior_stderr = _mean_and_stderr(
        tables["concentration"], ["beta0_star", "n_events"], "beta0_posterior_mean"
    )
    posterior_mean = posterior_mean.unstack("n_events")
    fig, _ = plot_adaptive(
        beta0_grid=fixed_mean.columns.to_numpy(float),
        beta0_star=fixed_mean.index.to_numpy(float),
        fixed_mean=fixed_mean.to_numpy(),
        fixed_stderr=fixed_stderr.to_numpy(),
        adaptive_mean=inferred_mean.loc[fixed_mean.index].to_numpy(),
        adaptive_stderr=inferred_stderr.loc[fixed_mean.index].to_numpy(),
        events=posterior_mean.columns.to_numpy(float),
        posterior_mean=posterior_mean.to_numpy(),
        posterior_stderr=posterior_stderr.unstack("n_events").to_numpy(),
    )
    return {FIGURE: fig}


def _within_margin(results: pd.DataFrame) -> tuple[bool, str]:
    """Against the fixed beta_0 chosen without hindsight: the best one on the even-numbered r*
    (in index order), scored with the inferred robot on the odd-numbered ones, paired: a
    split that needs at least two r*."""
    truths = int(results["true_index"].nunique())
    if too_few(truths):
        return verdict(False, "the fixed beta_0 is chosen on half of the r* and scored "
                             "on the other half", samples=truths)
    verdicts, described, excesses = [], [], []
    for beta0_star in sorted(results["beta0_star"].unique()):
        fixed, inferred = _wide(results, beta0_star)
        select, score = np.arange(len(fixed)) % 2 == 0, np.arange(len(fixed)) % 2 == 1
        chosen = int(np.argmin(stats.mean(fixed.to_numpy()[select])))
        held_out = fixed.to_numpy()[score]
        curve = stats.mean(held_out)
        margin = MARGIN_FRACTION * float(curve.max() - curve.min())
        excess = stats.paired_difference(inferred[score], held_out[:, chosen])
        over = stats.Estimate(excess.mean - margin, excess.stderr)
        verdicts.append(not bool(stats.beyond_noise(over)))
        excesses.append(excess)
        described.append(
            f"beta_0*={beta0_star:g}: inferred - fixed beta_0={fixed.columns[chosen]:g} "
            f"(chosen on the other r*) {float(excess.mean):+.4g} +/- {float(excess.stderr):.2g}, "
            f"margin {margin:.4g}"
        )
    return verdict(bool(verdicts) and all(verdicts), (
        f"fails only when the excess over the margin is beyond {stats.NOISE_STDERRS:g} SE: "
        + "; ".join(described)), *excesses)


def _concentrates(concentration: pd.DataFrame) -> tuple[bool, str]:
    verdicts, described, falls_by = [], [], []
    for beta0_star, column in concentration.groupby("beta0_star"):
        first_events, last_events = column["n_events"].min(), column["n_events"].max()
        first = column[column["n_events"] == first_events].set_index("true_index").sort_index()
        last = column[column["n_events"] == last_events].set_index("true_index").loc[first.index]
        parts = []
        for quantity, factor, name in (("beta0_posterior_error", ERROR_FACTOR, "error"),
                                       ("beta0_posterior_sd", SD_FACTOR, "sd")):
            before, after = first[quantity].to_numpy(), last[quantity].to_numpy()
            falls, fall = stats.rise_beyond(factor * before, after)
            verdicts.append(falls)
            falls_by.append(fall)
            parts.append(f"{name} {stats.mean(before):.3f} -> {stats.mean(after):.3f} "
                         f"(x{stats.mean(after) / stats.mean(before):.2f}, asked <= x{factor:.2g})")
        described.append(f"beta_0*={beta0_star:g}: " + ", ".join(parts))
    return verdict(bool(verdicts) and all(verdicts), (
        f"posterior over beta_0 after 1 and after {int(concentration['n_events'].max())} events, "
        f"each fall beyond {stats.NOISE_STDERRS:g} SE over r*: " + "; ".join(described)),
        *falls_by)


def _zero_column_regret_rises(results: pd.DataFrame) -> tuple[bool, str]:
    fixed, _ = _wide(results, 0.0)
    values, grid = fixed.to_numpy(), fixed.columns.to_numpy(float)
    no_dip, change = stats.no_dip_beyond(values[:, 1:], values[:, 0])
    rises, total = stats.rise_beyond(values[:, -1], values[:, 0])
    low = int(np.argmin(change.mean))
    return verdict(no_dip and rises, (
        f"beta_0*=0, fixed robots, paired over r*: regret {stats.mean(values[:, 0]):.4g} at "
        f"beta_0={grid[0]:g}; smallest change {change.mean[low]:+.4g} +/- "
        f"{change.stderr[low]:.2g} (beta_0={grid[1:][low]:g}); at beta_0={grid[-1]:g} "
        f"{float(total.mean):+.4g} +/- {float(total.stderr):.2g}; passes on a rise beyond "
        f"{stats.NOISE_STDERRS:g} SE and no dip beyond it"
    ), change, total)


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    results = tables["results"]
    missing = sorted(set(PAPER_BETA0_STAR) - set(results["beta0_star"].unique()))
    if missing:
        return [Claim(FIGURE, "the four columns beta_0* = 0, 2.5, 5, 7.5 are present", False,
                      f"missing beta_0*: {missing}")]
    return [
        Claim.check(FIGURE, "inferring beta_0: the expected regret is within "
                    f"{MARGIN_FRACTION:g} x (worst - best fixed) of the fixed beta_0 chosen "
                    "without hindsight, in every column", lambda: _within_margin(results)),
        Claim.check(FIGURE, "beta_0* = 0, over the sequence of feedback: assuming metareasoning "
                    "(a fixed beta_0 > 0) raises the expected regret (Figure 6's claim)",
                    lambda: _zero_column_regret_rises(results)),
        Claim.check(FIGURE, "the posterior over beta_0 concentrates around beta_0* as feedback "
                    f"accumulates: its expected error falls to x{ERROR_FACTOR:g} and its sd to "
                    f"x{SD_FACTOR:.2g}, in every column",
                    lambda: _concentrates(tables["concentration"])),
    ]


# The importable name, not __name__: a launcher worker has its own __main__.
main = hydra_entry("pipelines.fig6_adaptive", config_name="fig6_adaptive")

if __name__ == "__main__":
    main()
