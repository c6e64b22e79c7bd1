"""Figure 5's work: the scenes' shared context, the regret of every r*, the beliefs and the
scenes' cells as tables."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipelines.fig5.config import FIGURE, Config
from pipelines.framework import lazy, run_tasks
from pipelines.groups import build_reward_space
from pipelines.lava_scenes import beta0_grid, build_lava
from rrc import meta, stats
from rrc.belief import GridBelief
from rrc.envs.gridworld import lava
from rrc.feedback import Feedback
from rrc.misspecification import expected_regret_under_rule

pd = lazy("pandas")

# FIGURE: run_tasks' cache folder of this module's tasks
__all__ = ["FIGURE", "MODELS", "mean_regret", "run"]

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


def mean_regret(results: pd.DataFrame) -> pd.DataFrame:
    """Regret averaged over ground truths: scene, model, beta0, mean, stderr (``rrc.stats``)."""
    rows = []
    for (scene, model, beta0), part in results.groupby(["scene", "model", "beta0"], sort=False):
        estimate = stats.mean_and_stderr(part["expected_regret"].to_numpy())
        rows.append({"scene": scene, "model": model, "beta0": beta0,
                     "mean": float(estimate.mean), "stderr": float(estimate.stderr),
                     "count": len(part)})
    return pd.DataFrame(rows)
