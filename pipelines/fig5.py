"""Figure 5: meta-choice in the lava gridworld, the naive robot against the metareasoning robot.

Appendix D.2. In each of two scenes (``conf/env/lava_paper.yaml``) the human can turn the robot
off or correct it; the human picks the type by Eq. 10 with meta-rationality beta_0 and the
answer by Eq. 1 (``rrc.meta``). The naive robot updates with ``P(c | r, C_i)``, the
metareasoning robot with ``P(i, c | r)`` (Eq. 12), both from a uniform prior over the reward
circle (D-10).

- Regret: for every ground truth r*, the expected regret on the held-out layouts of the belief
  after one feedback event, exact over the human's (type, answer) (D-13): one task per block of
  ``ground_truths_per_task`` r*, through ``run_tasks``; the answer frequencies and the
  posteriors after every possible answer are computed once per scene and shared as the tasks'
  context.
- How the robots act on their belief when regret is measured: ``robot.decision_rule``
  (``posterior``, Appendix D.3's posterior-weighted regret, the default; ``map``; ``mean``; D-18).
- Claims that compare the two robots' regret curves do so paired over r*, counting an effect
  only beyond 2 standard errors (``rrc.stats``; D-19).
- Beliefs: after the most probable feedback of the human with ``belief.true_angle_deg`` at
  ``belief.beta0`` (off in the first scene, the lava-free correction in the second).

Tables: ``results`` (true_index, true_angle_deg, scene, model, beta0, expected_regret, and the
claims' tolerance), ``beliefs`` (scene, model, reward_index, angle_deg, probability, entropy,
beta0, true_angle_deg and the feedback shown) and ``scenes`` (scene, element, index, step, row,
col: every map cell and path, for drawing; the ``grid`` element is the bottom-right corner).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import Field, model_validator

from pipelines._lava import Lava, Robot, beta0_grid, build_lava, lava_resources
from pipelines.framework import (
    Base,
    Beta,
    Claim,
    ConfigError,
    Resources,
    Schema,
    hydra_entry,
    lazy,
    run_tasks,
    verdict,
)
from pipelines.framework import validator as schema_validator
from pipelines.groups import RewardSpace2D, build_reward_space
from rrc import meta, stats
from rrc.belief import GridBelief
from rrc.envs.gridworld import lava
from rrc.feedback import Feedback
from rrc.misspecification import expected_regret_under_rule

pd = lazy("pandas")

FIGURE = "fig5"
GROUP = "reproduce"
STEPS = ("fig5",)
MODELS = ("naive", "metareasoning")


# --- building the world from config -------------------------------------------------------------

def reward_angles_deg(rewards: np.ndarray) -> np.ndarray:
    """Angle of each reward in degrees, in (-180, 180]."""
    return np.degrees(np.arctan2(rewards[:, 1], rewards[:, 0]))


def nearest_reward(rewards: np.ndarray, angle_deg: float) -> int:
    angle = np.radians(angle_deg)
    return int(np.argmax(rewards @ np.array([np.cos(angle), np.sin(angle)])))


def ground_truth_indices(config, rewards: np.ndarray) -> list[int]:
    angles = config.ground_truth_angles_deg
    if angles is None:
        return list(range(len(rewards)))
    return sorted({nearest_reward(rewards, angle) for angle in angles})


def feedback_types(config, scene: lava.Scene) -> list[Feedback]:
    return lava.feedback_types(scene, config.human.beta_off,
                               config.human.beta_correction)


# --- regret --------------------------------------------------------------------------------------

def scene_context(rewards, types, beta0) -> dict[str, np.ndarray]:
    """What every ground truth of a scene shares: the human's answer frequencies and both
    robots' posteriors after every possible answer.

    Shapes: ``frequencies[beta0, true, answer]``, ``naive[reward, answer]``,
    ``metareasoning[beta0, reward, answer]`` (log posteriors).
    """
    return {
        "frequencies": meta.answer_probabilities(rewards, types, beta0),
        "naive": meta.posterior_log_weights(meta.naive_log_likelihoods(rewards, types)),
        "metareasoning": meta.posterior_log_weights(
            meta.metareasoning_log_likelihoods(rewards, types, beta0)
        ),
    }


@dataclass(frozen=True, eq=False)
class Context:
    """What every block of r* shares: the beta_0 grid, the rewards and their angles, the
    decision rule, the held-out regret matrix ``[true reward, reward]`` and each scene's
    :func:`scene_context`."""

    beta0: np.ndarray
    rewards: np.ndarray
    decision_rule: str
    angles_deg: np.ndarray
    regret_matrix: np.ndarray
    scenes: dict


def regret_of_ground_truths(task: dict, rng: np.random.Generator,
                            context: Context) -> pd.DataFrame:
    """One task: both robots' expected regret for a block of r*, in every scene, at every beta_0.

    The human answers at the same beta_0 the metareasoning robot assumes; the computation is
    exact (D-13), so ``rng`` is not needed. The robots act on their belief by the config's
    ``decision_rule`` (``rrc.misspecification.decision_weights``).
    """
    true_indices = np.asarray(task["true_indices"], dtype=int)
    regret_rows = context.regret_matrix[true_indices]  # [true, reward]
    beta0 = context.beta0
    frames = []
    for scene, shared in context.scenes.items():
        frequencies = shared["frequencies"][:, true_indices]  # [beta0, true, answer]
        for model in MODELS:
            regret = expected_regret_under_rule(frequencies, shared[model], regret_rows,
                                                context.decision_rule, context.rewards)
            frames.append(pd.DataFrame({
                "true_index": np.tile(true_indices, len(beta0)),
                "scene": scene, "model": model, "beta0": np.repeat(beta0, len(true_indices)),
                "expected_regret": regret.ravel(),
            }))
    frame = pd.concat(frames, ignore_index=True)
    frame.insert(1, "true_angle_deg", context.angles_deg[frame["true_index"]])
    order = ["true_index", "scene", "model", "beta0"]
    return frame.sort_values(order, kind="stable").reset_index(drop=True)


def regret_table(config: Config, rewards, scenes, held_out) -> pd.DataFrame:
    beta0 = beta0_grid(config)
    context = Context(
        beta0=beta0, rewards=rewards, decision_rule=config.robot.decision_rule,
        angles_deg=reward_angles_deg(rewards),
        regret_matrix=lava.regret_matrix(held_out, rewards),
        scenes={name: scene_context(rewards, feedback_types(config, scene), beta0)
                for name, scene in scenes.items()},
    )
    # Blocks of ground truths, not one task each: a task is a few milliseconds of numpy, so
    # shipping the shared context to a worker per ground truth would dominate the run.
    indices = ground_truth_indices(config, rewards)
    size = config.ground_truths_per_task
    tasks = [{"true_indices": indices[start : start + size]}
             for start in range(0, len(indices), size)]
    return run_tasks(regret_of_ground_truths, tasks, cfg=config, context=context,
                     desc="fig5 ground truths")


# --- beliefs and scene drawings ------------------------------------------------------------------

def belief_table(config, rewards, scenes) -> pd.DataFrame:
    """Both robots' beliefs after the human's most probable feedback under ``belief.*``."""
    beta0 = config.belief.beta0
    true_index = nearest_reward(rewards, config.belief.true_angle_deg)
    frames = []
    for name, scene in scenes.items():
        types = feedback_types(config, scene)
        type_of_answer, choice_of_answer = meta.answer_index(types)
        shown = int(np.argmax(meta.answer_probabilities(rewards[true_index], types, beta0)))
        type_index, answer = int(type_of_answer[shown]), int(choice_of_answer[shown])
        likelihoods = {
            "naive": meta.naive_log_likelihood(rewards, types, type_index, answer),
            "metareasoning": meta.metareasoning_log_likelihood(rewards, types, type_index,
                                                               answer, beta0),
        }
        for model in MODELS:
            belief = GridBelief.uniform(len(rewards)).condition(likelihoods[model])
            frames.append(pd.DataFrame({
                "scene": name, "model": model, "reward_index": np.arange(len(rewards)),
                "angle_deg": reward_angles_deg(rewards), "probability": belief.probabilities,
                "entropy": belief.entropy(), "beta0": beta0,
                "true_angle_deg": reward_angles_deg(rewards)[true_index],
                "feedback_type": types[type_index].kind,
                "feedback_answer": types[type_index].labels[answer],
            }))
    return pd.concat(frames, ignore_index=True)


def _cells(scene_name: str, element: str, cells, index: int = 0) -> pd.DataFrame:
    cells = np.asarray(cells, dtype=int).reshape(-1, 2)
    return pd.DataFrame({"scene": scene_name, "element": element, "index": index,
                         "step": np.arange(len(cells)), "row": cells[:, 0], "col": cells[:, 1]})


def scene_table(scenes) -> pd.DataFrame:
    """Every map cell and path of the scenes, one row per cell: enough to draw them."""
    frames = []
    for name, scene in scenes.items():
        layout = scene.layout
        frames += [
            _cells(name, "grid", [[layout.shape[0] - 1, layout.shape[1] - 1]]),
            _cells(name, "lava", np.argwhere(layout.lava)),
            _cells(name, "start", [layout.start]),
            _cells(name, "goal", [layout.goal]),
            _cells(name, "robot", scene.robot_path),
            _cells(name, "stop", [scene.stop_cell]),
        ]
        frames += [_cells(name, "correction", path, k) for k, path in enumerate(scene.corrections)]
    return pd.concat(frames, ignore_index=True)


def run(config: Config) -> dict[str, pd.DataFrame]:
    rewards = build_reward_space(config)
    scenes, held_out = build_lava(config)
    results = regret_table(config, rewards, scenes, held_out)
    results["tolerance"] = config.claims.tolerance
    return {"results": results, "beliefs": belief_table(config, rewards, scenes),
            "scenes": scene_table(scenes)}


# --- plot and claims -----------------------------------------------------------------------------

def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.fig5 import plot_figure5

    fig, _ = plot_figure5(tables["scenes"], tables["beliefs"], mean_regret(tables["results"]))
    return {FIGURE: fig}


def mean_regret(results: pd.DataFrame) -> pd.DataFrame:
    """Regret averaged over ground truths: scene, model, beta0, mean, stderr (``rrc.stats``)."""
    rows = []
    for (scene, model, beta0), part in results.groupby(["scene", "model", "beta0"], sort=False):
        estimate = stats.mean_and_stderr(part["expected_regret"].to_numpy())
        rows.append({"scene": scene, "model": model, "beta0": beta0,
                     "mean": float(estimate.mean), "stderr": float(estimate.stderr),
                     "count": len(part)})
    return pd.DataFrame(rows)


def _per_truth(tables):
    """Per scene: (beta0 grid, naive, metareasoning) with curves ``[true, beta0]``, and the
    tolerance of "equal"."""
    results = tables["results"]
    curves = {}
    for scene, part in results.groupby("scene", sort=False):
        wide = {model: part[part["model"] == model].pivot(
            index="true_index", columns="beta0", values="expected_regret").sort_index()
            for model in MODELS}
        curves[scene] = (wide["naive"].columns.to_numpy(float), wide["naive"].to_numpy(),
                         wide["metareasoning"].loc[wide["naive"].index].to_numpy())
    return curves, float(results["tolerance"].iloc[0])


def _equal_at_zero(tables) -> tuple[bool, str]:
    curves, tolerance = _per_truth(tables)
    parts, passed = [], True
    for scene, (beta0, naive, metareasoning) in curves.items():
        if beta0[0] != 0:
            return False, f"{scene}: the beta_0 grid does not start at 0"
        naive_zero, meta_zero = stats.mean(naive[:, 0]), stats.mean(metareasoning[:, 0])
        difference = abs(naive_zero - meta_zero)
        passed &= difference <= tolerance * max(1.0, abs(naive_zero))
        parts.append(f"{scene}: naive {naive_zero:.4f}, metareasoning {meta_zero:.4f}")
    return passed, "; ".join(parts) + f" at beta_0 = 0 (tolerance {tolerance:g})"


def _never_worse(tables) -> tuple[bool, str]:
    curves, _ = _per_truth(tables)
    parts, passed, gaps = [], True, []
    for scene, (beta0, naive, metareasoning) in curves.items():
        above = beta0 > 0
        ok, gap = stats.no_dip_beyond(naive[:, above], metareasoning[:, above])
        passed &= ok
        gaps.append(gap)
        worst = int(np.argmin(gap.mean))
        parts.append(f"{scene}: smallest naive - metareasoning over beta_0 > 0 is "
                     f"{gap.mean[worst]:.4f} +/- {gap.stderr[worst]:.4f} (beta_0 = "
                     f"{beta0[above][worst]:g})")
    return verdict(passed, f"paired over r*, failing only on a gap below 0 by more than "
                         f"{stats.NOISE_STDERRS:g} SE: " + "; ".join(parts), *gaps)


def _gap_grows(tables) -> tuple[bool, str]:
    curves, _ = _per_truth(tables)
    parts, passed, estimates = [], True, []
    for scene, (beta0, naive, metareasoning) in curves.items():
        gap = naive - metareasoning  # [true, beta0]
        no_step_down, steps = stats.no_dip_beyond(gap[:, 1:], gap[:, :-1])
        rises, total = stats.rise_beyond(gap[:, -1], gap[:, 0])
        passed &= no_step_down and rises
        estimates += [steps, total]
        worst = int(np.argmin(steps.mean))
        parts.append(
            f"{scene}: gap {stats.mean(gap[:, 0]):.4f} at beta_0 = {beta0[0]:g} -> "
            f"{stats.mean(gap[:, -1]):.4f} at {beta0[-1]:g} (rise {float(total.mean):.4f} +/- "
            f"{float(total.stderr):.4f}), smallest step {steps.mean[worst]:.2e} +/- "
            f"{steps.stderr[worst]:.2e}"
        )
    return verdict(passed, f"paired over r*: a rise beyond {stats.NOISE_STDERRS:g} SE from "
                         "the first to the last beta_0 and no step down beyond it: "
                         + "; ".join(parts), *estimates)


def _lower_entropy(tables) -> tuple[bool, str]:
    beliefs = tables["beliefs"]
    entropy = beliefs.groupby(["scene", "model"], sort=False)["entropy"].first().unstack()
    passed = bool((entropy["metareasoning"] < entropy["naive"]).all())
    parts = [f"{scene}: {row['metareasoning']:.3f} vs naive {row['naive']:.3f} nats"
             for scene, row in entropy.iterrows()]
    return passed, "; ".join(parts)


def _rational_meta_choice(tables) -> tuple[bool, str]:
    shown = tables["beliefs"].groupby("scene", sort=False).first()
    expected = {"every_correction_crosses_lava": "off", "a_correction_avoids_lava": "correction"}
    parts = [f"{scene}: {row['feedback_type']} ({row['feedback_answer']})"
             for scene, row in shown.iterrows()]
    missing = [scene for scene in expected if scene not in shown.index]
    if missing:
        return False, f"the paper's scenes {missing} are not in this run"
    passed = all(shown.loc[scene, "feedback_type"] == kind for scene, kind in expected.items())
    return passed, "most probable feedback of r*: " + "; ".join(parts)


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    checks = [
        ("the human turns the robot off when every correction crosses lava, and corrects it "
         "when a correction avoids lava", _rational_meta_choice),
        ("naive and metareasoning robots have equal regret at beta_0 = 0", _equal_at_zero),
        ("the metareasoning robot's regret is at most the naive robot's for every beta_0 > 0",
         _never_worse),
        ("the metareasoning robot's advantage grows with beta_0", _gap_grows),
        ("the metareasoning belief has lower entropy than the naive belief in both layouts "
         "(beta_0 = 10)", _lower_entropy),
    ]
    return [Claim.check(FIGURE, text, lambda check=check: check(tables)) for text, check in checks]


# --- config schema -----------------------------------------------------------------------------

class LavaHuman(Schema):
    beta_off: Beta            # D-12
    beta_correction: Beta     # D-12


class BeliefPanel(Schema):
    beta0: Beta
    true_angle_deg: float


class Claims(Schema):
    tolerance: float = Field(gt=0.0)


class Config(Base):
    env: Lava
    reward_space: RewardSpace2D  # the lava world's goal and lava features (D-10)
    human: LavaHuman
    robot: Robot
    ground_truth_angles_deg: list[float] | None = Field(None, min_length=1)  # null: every r
    ground_truths_per_task: int = Field(ge=1)
    belief: BeliefPanel
    claims: Claims

    @model_validator(mode="after")
    def _grid_from_zero(self):
        if self.robot.beta0_grid.start != 0:
            raise ConfigError(f"robot.beta0_grid.start: got {self.robot.beta0_grid.start!r}; "
                              "allowed: 0 (the claims compare the two robots at beta_0 = 0)")
        return self


validate = schema_validator(Config)


def estimate(config: Config) -> Resources:
    """Peak memory and work (:mod:`pipelines.framework.resources`): planning, both robots'
    posteriors after every answer, and the expected regret of every r* (every reward without
    angles)."""
    truths = len(config.ground_truth_angles_deg or []) or config.reward_space.n
    memory, work = lava_resources(config, truths)
    regret = config.robot.beta0_grid.num * truths * config.reward_space.n * 8 * 2
    return Resources(memory * max(1, config.n_jobs), work + regret, (
        "reward_space.n", "robot.beta0_grid.num", "env.horizon", "ground_truth_angles_deg"))



main = hydra_entry(__name__, config_name="fig5")

if __name__ == "__main__":
    main()
