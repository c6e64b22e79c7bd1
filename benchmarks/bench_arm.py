"""Arm kernels against per-waypoint and per-theta loops: FK + features, gradients, planning,
and the scene search's screen against the story of one scene set at a time.

``python -m benchmarks arm``. Inputs are the sizes of Figure 2: a pool of a few hundred
trajectories with 12 waypoints, and the 1371 thetas of the octant; the screen uses the pools
of 6 design thetas of 2 placements per environment (16 scene sets).
"""

from __future__ import annotations

import numpy as np

from benchmarks._timing import compare
from pipelines.fig2.scenes import (
    OptimizerSettings,
    PlacementBox,
    evaluate_scene_set,
    nested_pools,
    optimize_design,
    screen_training_combination,
)
from rrc.envs.arm.features import (
    ArmEnvironment,
    trajectory_features,
    trajectory_features_with_gradient,
)
from rrc.envs.arm.kinematics import DH_A, DH_ALPHA, DH_D, FLANGE_D, JOINT_LOWER, JOINT_UPPER
from rrc.envs.arm.planning import plan
from rrc.reward_space import octant

START = np.array([-1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8])
GOAL = np.array([1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8])
ENVIRONMENT = ArmEnvironment("bench", 0.05, [0.6, 0.1, 0.0], [0.0, 0.0, 1.0], START, GOAL)


def link_transform(a: float, d: float, alpha: float, q: float) -> np.ndarray:
    """One modified-DH link, ``RotX(alpha) TransX(a) RotZ(q) TransZ(d)``, written out."""
    ca, sa, cq, sq = np.cos(alpha), np.sin(alpha), np.cos(q), np.sin(q)
    return np.array([[cq, -sq, 0.0, a],
                     [sq * ca, cq * ca, -sa, -sa * d],
                     [sq * sa, cq * sa, ca, ca * d],
                     [0.0, 0.0, 0.0, 1.0]])


def flange_position(configuration: np.ndarray) -> np.ndarray:
    pose = np.eye(4)
    for joint in range(7):
        pose = pose @ link_transform(DH_A[joint], DH_D[joint], DH_ALPHA[joint],
                                     configuration[joint])
    return pose[:3, 3] + FLANGE_D * pose[:3, 2]


def reference_features(trajectories: np.ndarray, environment: ArmEnvironment) -> np.ndarray:
    """The features one trajectory and one waypoint at a time."""
    axis = environment.human_axis
    out = np.zeros((len(trajectories), 3))
    for t, trajectory in enumerate(trajectories):
        for i, configuration in enumerate(trajectory):
            if i > 0:
                out[t, 0] += np.sum((configuration - trajectory[i - 1]) ** 2)
            position = flange_position(configuration)
            out[t, 1] += np.exp(-abs(position[2] - environment.table_height))
            offset = position - environment.human_position
            offset = offset - (offset @ axis) * axis
            out[t, 2] += np.exp(-(offset @ offset))
    return out


def reference_gradients(trajectories: np.ndarray, environment: ArmEnvironment) -> np.ndarray:
    """Central differences of the batched features, one waypoint coordinate at a time."""
    step = 1e-6
    gradients = np.zeros((len(trajectories), 3) + trajectories.shape[1:])
    for index in np.ndindex(trajectories.shape[1:]):
        bump = np.zeros_like(trajectories)
        bump[(slice(None), *index)] = step
        difference = (trajectory_features(trajectories + bump, environment)
                      - trajectory_features(trajectories - bump, environment))
        gradients[(slice(None), slice(None), *index)] = difference / (2 * step)
    return gradients


def reference_plan(thetas: np.ndarray, features: np.ndarray) -> np.ndarray:
    choices = np.empty(len(thetas), dtype=int)
    for t, theta in enumerate(thetas):
        best, best_cost = 0, np.inf
        for index, row in enumerate(features):
            cost = float(theta @ row)
            if cost < best_cost:
                best, best_cost = index, cost
        choices[t] = best
    return choices


SCENE_BOXES = [  # the boxes of pipelines/fig2/scene_search.py
    (PlacementBox((-0.3, 0.15), (0.2, -1.3, 0.0), (1.0, -0.6, 0.0)), [0.0, 0.0, 1.0]),
    (PlacementBox((-0.3, 0.15), (0.3, 0.0, 0.5), (1.6, 0.0, 1.0)), [0.0, 1.0, 0.0]),
    (PlacementBox((-0.3, 0.15), (0.5, -0.35, 0.0), (1.0, 0.35, 0.0)), [0.0, 0.0, 1.0]),
    (PlacementBox((-0.3, 0.15), (0.3, 0.0, 0.05), (0.9, 0.0, 0.45)), [0.0, 1.0, 0.0]),
]


def scene_benchmark(rng: np.random.Generator):
    """The screen of 2 x 2 x 2 x 2 scene sets (one training combination at a time) against
    :func:`evaluate_scene_set` for each, at one pool size; both give ``passed`` per set."""
    optimizer = OptimizerSettings(12, 300, 1e-3, np.array([
        [0.0, -0.5, 0.0, 0.6, 0.0, -0.3, 0.0], [0.0, 0.4, 0.0, -0.6, 0.0, 0.3, 0.0],
        [0.0, 0.0, 0.8, 0.0, 0.0, 0.0, 0.0]]))
    sizes, thetas, proxy = (6,), octant(1371), np.ones(3)
    pools = []
    for box, axis in SCENE_BOXES:
        base = ArmEnvironment("scene", 0.0, [0.6, 0.0, 0.0], axis, START, GOAL)
        pools.append([nested_pools(env, optimizer, optimize_design(env, optimizer, 6), sizes)
                      for env in box.sample(base, 2, rng)])

    def screen():
        return [row["passed"] for a in range(2) for b in range(2)
                for row in screen_training_combination(thetas, [pools[0][a], pools[1][b]],
                                                       pools[2:], proxy, sizes, 0.02)]

    def one_at_a_time():
        return [evaluate_scene_set(thetas, [pools[0][a], pools[1][b], pools[2][c], pools[3][d]],
                                   (0, 1), (2, 3), proxy, sizes, 0.02)[0]["passed"]
                for a in range(2) for b in range(2) for c in range(2) for d in range(2)]

    return screen, one_at_a_time


def main() -> list[dict]:
    rng = np.random.default_rng(0)
    trajectories = rng.uniform(JOINT_LOWER, JOINT_UPPER, size=(200, 12, 7))
    small = trajectories[:20]
    thetas = octant(1371)
    pool_features = trajectory_features(trajectories, ENVIRONMENT)
    return [
        compare("arm FK + features (200 trajectories x 12 waypoints)",
                lambda: trajectory_features(trajectories, ENVIRONMENT),
                lambda: reference_features(trajectories, ENVIRONMENT)),
        compare("arm feature gradients, analytic vs central differences (20 x 12 x 7)",
                lambda: trajectory_features_with_gradient(small, ENVIRONMENT)[1],
                lambda: reference_gradients(small, ENVIRONMENT),
                check=lambda fast, slow: np.allclose(fast, slow, atol=1e-6)),
        compare("arm planning argmin (1371 thetas x 200 pooled trajectories)",
                lambda: plan(thetas, pool_features),
                lambda: reference_plan(thetas, pool_features)),
        compare("arm scene screen vs the story of each scene set (16 sets, 1371 thetas)",
                *scene_benchmark(rng)),
    ]


if __name__ == "__main__":
    main()
