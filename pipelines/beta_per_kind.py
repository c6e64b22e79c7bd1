"""Beyond the paper: a beta per kind of feedback, inferred jointly with the reward (D-31).

A human answers comparisons of two random trajectories with one rationality and demonstrations
among twenty with a rationality four times larger (``kinds`` in conf/beta_per_kind.yaml). The
robot does not know either: it holds a :class:`rrc.RationalityBelief`, the joint posterior over
the reward and one beta per kind on a grid (uniform priors), the same machinery as
fig6_adaptive's beta_0. One task per ground truth r* draws the trajectories and the answers from
its own stream and records, after every event, each kind's posterior mean beta and the angle
between the posterior-mean reward and r*.

Table ``results``: one row per (r*, event), the events interleaved kind by kind (event 0 is the
prior): ``true_index``, ``event``, ``kind`` (asked at that event, ``none`` for the prior),
``beta_mean_<kind>`` for each kind, ``angle_deg``. The claim (D-31) was fixed before the run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import Field

import rrc
from pipelines.framework import (
    Base,
    Beta,
    Claim,
    Resources,
    Schema,
    at_most,
    hydra_entry,
    lazy,
    ordered,
    run_tasks,
    validator,
    verdict,
)
from pipelines.groups import RewardSpace3D, build_reward_space, draw_ground_truths

pd = lazy("pandas")

FIGURE = "beta_per_kind"
GROUP = "beyond"
SHARE = 0.8
"""The claim: the more rational kind's posterior mean beta is the larger for at least this share
of the r* (D-31)."""


class KindSetting(Schema):
    choices: int = Field(ge=2)  # trajectories per choice set
    beta: Beta                  # the human's true rationality for this kind


class Kinds(Schema):
    comparison: KindSetting
    demonstration: KindSetting


KINDS = tuple(Kinds.model_fields)
"""The kinds compared: the fields of :class:`Kinds`, in their order."""


class BetaGrid(Schema):
    """``numpy.linspace(start, stop, num)``: the robot's betas of every kind."""

    start: Beta
    stop: Beta
    num: int = Field(ge=2)

    order = ordered("start", "stop", strict=True)


class Config(Base):
    reward_space: RewardSpace3D
    n_ground_truths: int = Field(ge=1)
    events_per_kind: int = Field(ge=1)
    kinds: Kinds
    beta_grid: BetaGrid

    sizes = at_most(("n_ground_truths", "reward_space.n"))


validate = validator(Config)


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): the per-kind tables over
    (reward, beta) and each event's likelihood on the grid."""
    n, grid = config.reward_space.n, config.beta_grid.num
    choices = config.kinds.comparison.choices + config.kinds.demonstration.choices
    events = 2 * config.events_per_kind
    return Resources(8.0 * n * grid * (len(KINDS) + choices),
                     config.n_ground_truths * events * n * grid * choices,
                     ("reward_space.n", "beta_grid.num", "events_per_kind", "n_ground_truths"))


@dataclass(frozen=True, eq=False)
class Context:
    """What every task shares: the rewards, the beta grid and the kinds' settings."""

    rewards: np.ndarray
    grid: np.ndarray
    kinds: Kinds


def infer(task: dict, rng: np.random.Generator, context: Context) -> pd.DataFrame:
    """One r*: the events in turn, each kind's posterior mean beta after every one."""
    truth = context.rewards[task["true_reward"]]
    belief = rrc.RationalityBelief.uniform(context.rewards, dict.fromkeys(KINDS, context.grid))
    rows = [_row(belief, 0, "none", truth)]
    for event in range(1, 2 * task["events_per_kind"] + 1):
        kind = KINDS[(event - 1) % len(KINDS)]
        setting = getattr(context.kinds, kind)
        query = rrc.Feedback(kind, rng.uniform(-1.0, 1.0, size=(setting.choices, 3)))
        belief = belief.update(rrc.BoltzmannHuman(truth, setting.beta, rng)(query))
        rows.append(_row(belief, event, kind, truth))
    return pd.DataFrame(rows)


def _row(belief: rrc.RationalityBelief, event: int, kind: str, truth: np.ndarray) -> dict:
    mean = belief.mean()
    cosine = float(mean @ truth / np.linalg.norm(mean)) if np.linalg.norm(mean) > 0 else 0.0
    return {"event": event, "kind": kind,
            **{f"beta_mean_{name}": belief.beta_mean(name) for name in KINDS},
            "angle_deg": float(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))))}


def run(config: Config) -> dict[str, pd.DataFrame]:
    rewards = build_reward_space(config)
    grid = np.linspace(config.beta_grid.start, config.beta_grid.stop, config.beta_grid.num)
    truths = draw_ground_truths(len(rewards), config.n_ground_truths, config.seed, stream=4)
    tasks = [{"true_reward": int(truth), "events_per_kind": config.events_per_kind}
             for truth in truths]
    results = run_tasks(infer, tasks, cfg=config, context=Context(rewards, grid, config.kinds),
                        desc=FIGURE)
    return {"results": results.drop(columns="events_per_kind").rename(
        columns={"true_reward": "true_index"})}


# --- figure and claims (from the table only) ----------------------------------------------------

def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.style import COLORS, mean_and_band, new_figure

    results = tables["results"]
    fig, axes = new_figure(1, 2, panel_size=(3.6, 3.0))
    colours = {"comparison": COLORS["comparisons"], "demonstration": COLORS["demonstrations"]}
    for kind in KINDS:
        curves = results.pivot(index="true_index", columns="event", values=f"beta_mean_{kind}")
        mean, stderr = rrc.stats.mean_and_stderr(curves.to_numpy())
        mean_and_band(axes[0], curves.columns, mean, stderr, colours[kind], f"{kind}s")
    angles = results.pivot(index="true_index", columns="event", values="angle_deg")
    mean, stderr = rrc.stats.mean_and_stderr(angles.to_numpy())
    mean_and_band(axes[1], angles.columns, mean, stderr, COLORS["both"], "posterior mean")
    axes[0].set(xlabel="feedback events", ylabel="posterior mean beta",
                title="a beta per kind")
    axes[1].set(xlabel="feedback events", ylabel="angle to r* (degrees)", title="the reward")
    axes[0].legend()
    return {FIGURE: fig}


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    return [Claim.check(FIGURE, "with true betas 4x apart, the joint posterior's mean beta is "
                        f"larger for the more rational kind (demonstrations) in at least "
                        f"{SHARE:.0%} of the r*", lambda: claim_more_rational(tables["results"]))]


def claim_more_rational(results: pd.DataFrame) -> tuple[bool, str]:
    last = results[results["event"] == results["event"].max()]
    larger = last["beta_mean_demonstration"] > last["beta_mean_comparison"]
    share = float(larger.mean())
    return verdict(share >= SHARE, (
        f"after {int(last['event'].iloc[0])} events: {int(larger.sum())} of {len(last)} r* "
        f"({share:.1%}, asked >= {SHARE:.0%}); mean beta demonstrations "
        f"{last['beta_mean_demonstration'].mean():.3g}, comparisons "
        f"{last['beta_mean_comparison'].mean():.3g}"), samples=len(last))


main = hydra_entry(__name__, config_name="beta_per_kind")

if __name__ == "__main__":
    main()
