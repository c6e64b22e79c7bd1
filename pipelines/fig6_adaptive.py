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
posterior mass within ``WINDOW_HALF_WIDTH`` of beta_0*, means over the sequences, after each
prefix of the sequence).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from pipelines._framework import Claim, at_least, check, hydra_entry, register, run_tasks
from pipelines.fig6 import (
    PAPER_BETA0_STAR,
    LavaExperiment,
    beta0_star_values,
    lava_context,
    validate_lava_experiment,
)
from rrc import meta
from rrc import misspecification as mis
from rrc.plotting.fig6 import plot_adaptive

FIGURE = "fig6_adaptive"
# The claim's margin: the inferred-beta_0 robot's regret may exceed the best fixed robot's by at
# most this fraction of the spread between the worst and the best fixed robot of the column.
MARGIN_FRACTION = 0.1
WINDOW_HALF_WIDTH = 1.0
"""Half width of the window around beta_0* whose posterior mass the concentration table holds."""


@dataclasses.dataclass
class Config(LavaExperiment):
    feedback_rounds: int = at_least(1)
    n_sequences: int = at_least(1)


register(FIGURE, Config)


def validate(cfg) -> None:
    check(cfg, Config)
    validate_lava_experiment(cfg)


def adaptive_context(cfg) -> dict:
    """``lava_context`` plus the event sequence: the scenes in turn, ``feedback_rounds`` times,
    and each event's likelihood on the beta_0 grid (``rrc.meta``, Eq. 12)."""
    context = lava_context(cfg)
    event_types = [context["types"][name] for name in cfg.scenes] * int(cfg.feedback_rounds)
    context["event_types"] = event_types
    context["event_log_likelihoods"] = [
        meta.metareasoning_log_likelihoods(context["rewards"], types, context["beta0_grid"])
        for types in event_types
    ]
    context["n_sequences"] = int(cfg.n_sequences)
    return context


def _concentration_rows(context, answers, log_priors, beta0_star):
    """Posterior over beta_0 after each prefix: mean, sd and mass near beta_0* (sequence means).

    Returns arrays of shape (event,).
    """
    grid = context["beta0_grid"]
    beta0_posterior = np.exp(mis.beta0_log_posterior_by_prefix(
        context["event_log_likelihoods"], answers, *log_priors
    ))  # (sequence, event, beta0)
    mean = beta0_posterior @ grid
    sd = np.sqrt(np.maximum(beta0_posterior @ grid**2 - mean**2, 0.0))
    mass = beta0_posterior[..., np.abs(grid - beta0_star) <= WINDOW_HALF_WIDTH].sum(axis=-1)
    return {
        "n_events": np.arange(1, answers.shape[1] + 1),
        "beta0_posterior_mean": mean.mean(axis=0),
        "beta0_posterior_sd": sd.mean(axis=0),
        "window_mass": mass.mean(axis=0),
    }


def adaptive_task(task: dict, rng: np.random.Generator, context: dict) -> pd.DataFrame:
    """One (beta_0*, r*): simulate the sequences, score the inferred and the fixed robots.

    Returns a long frame whose ``table`` column says which output table a row belongs to.
    """
    grid, rewards = context["beta0_grid"], context["rewards"]
    position = int(np.flatnonzero(context["true_indices"] == task["true_index"])[0])
    regret_row = context["regret"][position]
    frequencies = [
        meta.answer_probabilities(rewards[task["true_index"]], types, task["beta0_star"])
        for types in context["event_types"]
    ]
    answers = mis.sample_answer_sequences(frequencies, context["n_sequences"], rng)
    final = mis.sequence_log_likelihood(context["event_log_likelihoods"], answers)
    log_priors = (np.full(grid.size, -np.log(grid.size)),
                  np.full(len(rewards), -np.log(len(rewards))))  # uniform: beta_0, reward
    fixed = mis.posterior_expected_regret(mis.fixed_beta0_log_posteriors(final, log_priors[1]),
                                          regret_row).mean(axis=0)
    inferred = mis.posterior_expected_regret(
        mis.reward_log_marginal(mis.joint_log_posterior(final, *log_priors)), regret_row
    ).mean()
    n_events = answers.shape[1]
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


def run(cfg) -> dict[str, pd.DataFrame]:
    context = adaptive_context(cfg)
    tasks = [
        {"beta0_star": beta0_star, "true_index": int(index)}
        for beta0_star in beta0_star_values(cfg)
        for index in context["true_indices"]
    ]
    frame = run_tasks(adaptive_task, tasks, cfg=cfg, context=context, desc=FIGURE)
    results = frame[frame["table"] == "results"]
    concentration = frame[frame["table"] == "concentration"]
    return {
        "results": results[["beta0_star", "true_index", "robot", "beta0", "n_events",
                            "expected_regret"]].reset_index(drop=True),
        "concentration": concentration[["beta0_star", "true_index", "n_events",
                                        "beta0_posterior_mean", "beta0_posterior_sd",
                                        "window_mass"]].reset_index(drop=True),
    }


# --- figure and claims (from the tables only) --------------------------------------------------


def _mean_and_stderr(frame: pd.DataFrame, by: list[str], quantity: str):
    grouped = frame.groupby(by)[quantity]
    return grouped.mean(), grouped.std(ddof=1) / np.sqrt(grouped.count())


def regret_summary(results: pd.DataFrame):
    """Fixed robots ``(beta0_star x beta0)`` and the inferred robot ``(beta0_star,)``: mean and
    standard error over r*."""
    fixed = results[results["robot"] == "fixed"]
    inferred = results[results["robot"] == "inferred"]
    fixed_mean, fixed_stderr = _mean_and_stderr(fixed, ["beta0_star", "beta0"], "expected_regret")
    inferred_mean, inferred_stderr = _mean_and_stderr(inferred, ["beta0_star"], "expected_regret")
    return (fixed_mean.unstack("beta0"), fixed_stderr.unstack("beta0"),
            inferred_mean, inferred_stderr)


def plot(tables: dict[str, pd.DataFrame]) -> dict:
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
    fixed_mean, _, inferred_mean, _ = regret_summary(results)
    verdicts, described = [], []
    for beta0_star, curve in fixed_mean.iterrows():
        best, worst = float(curve.min()), float(curve.max())
        allowed = best + MARGIN_FRACTION * (worst - best)
        inferred = float(inferred_mean.loc[beta0_star])
        verdicts.append(inferred <= allowed)
        described.append(
            f"beta_0*={beta0_star:g}: inferred {inferred:.4g}, best fixed {best:.4g} "
            f"(beta_0={curve.idxmin():g}), worst {worst:.4g}, allowed {allowed:.4g}"
        )
    return bool(verdicts) and all(verdicts), "; ".join(described)


def _concentrates(concentration: pd.DataFrame) -> tuple[bool, str]:
    means = concentration.groupby(["beta0_star", "n_events"])[
        ["window_mass", "beta0_posterior_sd"]].mean()
    verdicts, described = [], []
    for beta0_star, per_column in means.groupby(level="beta0_star"):
        first, last = per_column.iloc[0], per_column.iloc[-1]
        verdicts.append(last["window_mass"] > first["window_mass"]
                        and last["beta0_posterior_sd"] < first["beta0_posterior_sd"])
        described.append(
            f"beta_0*={beta0_star:g}: mass within {WINDOW_HALF_WIDTH:g} of beta_0* "
            f"{first['window_mass']:.3f} -> {last['window_mass']:.3f}, posterior sd "
            f"{first['beta0_posterior_sd']:.3f} -> {last['beta0_posterior_sd']:.3f}"
        )
    return bool(verdicts) and all(verdicts), "; ".join(described)


def _zero_column_regret_rises(results: pd.DataFrame) -> tuple[bool, str]:
    fixed_mean = regret_summary(results)[0]
    curve = fixed_mean.loc[0.0]
    at_zero, above = float(curve.iloc[0]), curve.iloc[1:]
    passed = bool((above >= at_zero).all())
    return passed, (
        f"beta_0*=0, fixed robots: regret {at_zero:.4g} at beta_0={curve.index[0]:g}, "
        f"min {above.min():.4g} / max {above.max():.4g} over beta_0 > 0"
    )


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    results = tables["results"]
    missing = sorted(set(PAPER_BETA0_STAR) - set(results["beta0_star"].unique()))
    if missing:
        return [Claim(FIGURE, "the four columns beta_0* = 0, 2.5, 5, 7.5 are present", False,
                      f"missing beta_0*: {missing}")]
    return [
        Claim.check(FIGURE, "inferring beta_0: the expected regret is within "
                    f"{MARGIN_FRACTION:g} x (worst - best fixed) of the best fixed beta_0, "
                    "in every column", lambda: _within_margin(results)),
        Claim.check(FIGURE, "beta_0* = 0, over the sequence of feedback: assuming metareasoning "
                    "(a fixed beta_0 > 0) raises the expected regret (Figure 6's claim)",
                    lambda: _zero_column_regret_rises(results)),
        Claim.check(FIGURE, "the posterior over beta_0 concentrates around beta_0* as feedback "
                    "accumulates (more mass near beta_0*, smaller sd), in every column",
                    lambda: _concentrates(tables["concentration"])),
    ]


# The importable name, not __name__: a launcher worker has its own __main__.
main = hydra_entry("pipelines.fig6_adaptive", config_name="fig6_adaptive")

if __name__ == "__main__":
    main()
