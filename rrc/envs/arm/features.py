"""Cost features of arm trajectories, with their gradients (the paper's Appendix B).

A trajectory is a sequence of waypoints in joint space, ``trajectories[..., waypoint, joint]``;
features are ``features[..., feature]`` in the order of ``FEATURE_NAMES``; gradients are
``gradients[..., feature, waypoint, joint]``. Any leading axes (trajectories, thetas, ...) are
carried through.

Features of a trajectory tau with N waypoints (Appendix B, read with D-3):

- efficiency ``sum_{i=1}^{N-1} ||tau[i] - tau[i-1]||^2`` (joint space);
- table proximity ``sum_{i=0}^{N-1} exp(-dist_i)``, ``dist_i = |g_st(tau[i])_z - table_z|``;
- human proximity ``sum_{i=0}^{N-1} exp(-dist_i)``,
  ``dist_i = ||P_x (g_st(tau[i]) - human)||^2`` with ``P_x = I - x x^T`` the projection onto
  the plane normal to the human's axis x (body [0, 0, 1], arm [0, 1, 0]). The distance is the
  *squared* one, as the paper prints it.

D-3: the paper prints ``1 - exp(-dist)``, which grows with distance, so a positive weight would
pull the arm toward the table and the human; the proximity costs ``exp(-dist)`` carry the same
information with the sign that makes theta >= 0 keep away. D-2: the cost is ``theta . phi`` and
the reward ``-theta . phi``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rrc.envs.arm.kinematics import (
    check_configurations,
    forward_kinematics,
    forward_kinematics_with_jacobian,
    within_joint_limits,
)

FEATURE_NAMES = ("efficiency", "table", "human")
N_FEATURES = len(FEATURE_NAMES)


@dataclass(frozen=True)
class ArmEnvironment:
    """One planning problem: the table, the human and the endpoints of the motion.

    Attributes
    ----------
    name : str
    table_height : float
        z of the table plane in metres.
    human_position : array (3,)
        A point on the human's axis.
    human_axis : array (3,)
        Direction of the human's body or arm; normalized on construction.
    start, goal : array (7,)
        Fixed first and last waypoints (joint angles).
    """

    name: str
    table_height: float
    human_position: np.ndarray
    human_axis: np.ndarray
    start: np.ndarray
    goal: np.ndarray

    def __post_init__(self):
        position = np.asarray(self.human_position, dtype=float)
        axis = np.asarray(self.human_axis, dtype=float)
        if position.shape != (3,) or not np.isfinite(position).all():
            raise ValueError(f"human_position: got {position.tolist()}; allowed: 3 finite "
                             f"numbers (environment {self.name})")
        if axis.shape != (3,) or not np.linalg.norm(axis) > 0:
            raise ValueError(f"human_axis: got {axis.tolist()}; allowed: a direction, 3 numbers "
                             f"not all 0 (environment {self.name})")
        if not np.isfinite(self.table_height):
            raise ValueError(f"table_height: got {self.table_height}; allowed: a finite number "
                             f"(environment {self.name})")
        object.__setattr__(self, "human_position", position)
        object.__setattr__(self, "human_axis", axis / np.linalg.norm(axis))
        for name in ("start", "goal"):
            joints = np.asarray(getattr(self, name), dtype=float)
            if joints.shape != (7,) or not within_joint_limits(joints):
                raise ValueError(f"{name}: got {joints.tolist()}; allowed: 7 joint angles within "
                                 "the Franka Panda joint limits (rrc.envs.arm.kinematics."
                                 f"JOINT_LOWER/UPPER; environment {self.name})")
            object.__setattr__(self, name, check_configurations(joints).reshape(7).copy())

    @property
    def human_projection(self) -> np.ndarray:
        """``P_x = I - x x^T``, shape (3, 3)."""
        return np.eye(3) - np.outer(self.human_axis, self.human_axis)


def _check_trajectories(trajectories: np.ndarray) -> np.ndarray:
    trajectories = check_configurations(trajectories)
    if trajectories.ndim < 2 or trajectories.shape[-2] < 2:
        raise ValueError(
            f"trajectories: shape {trajectories.shape}; allowed: (..., waypoints >= 2, 7)"
        )
    return trajectories


def efficiency(trajectories: np.ndarray) -> np.ndarray:
    """``sum_i ||tau[i] - tau[i-1]||^2``, shape ``trajectories.shape[:-2]``."""
    steps = np.diff(trajectories, axis=-2)
    return np.sum(steps**2, axis=(-2, -1))


def _proximity_terms(positions: np.ndarray, environment: ArmEnvironment):
    """Per-waypoint ``exp(-dist)`` for the table and the human, with what the gradient needs."""
    height = positions[..., 2] - environment.table_height
    table = np.exp(-np.abs(height))
    offsets = (positions - environment.human_position) @ environment.human_projection
    human = np.exp(-np.sum(offsets**2, axis=-1))
    return table, np.sign(height), human, offsets


def trajectory_features(trajectories: np.ndarray, environment: ArmEnvironment) -> np.ndarray:
    """Feature vector ``phi(tau)`` of every trajectory.

    Parameters
    ----------
    trajectories : array (..., waypoint, 7)
    environment : ArmEnvironment

    Returns
    -------
    features : array (..., 3)
        ``[efficiency, table proximity, human proximity]``.
    """
    trajectories = _check_trajectories(trajectories)
    positions = forward_kinematics(trajectories)
    table, _, human, _ = _proximity_terms(positions, environment)
    return np.stack([efficiency(trajectories), table.sum(-1), human.sum(-1)], axis=-1)


def trajectory_features_with_gradient(trajectories: np.ndarray, environment: ArmEnvironment):
    """Features and their gradients with respect to every waypoint's joint angles.

    The proximity gradients go through the FK Jacobian J = d g_st / d q:
    ``d exp(-|z - z_t|) / dq = -exp(-|z - z_t|) sign(z - z_t) J_z`` and
    ``d exp(-||P r||^2) / dq = -2 exp(-||P r||^2) (P r)^T J`` with ``r = g_st(q) - human``
    (P symmetric and idempotent).

    Returns
    -------
    features : array (..., 3)
    gradients : array (..., 3, waypoint, 7)
    """
    trajectories = _check_trajectories(trajectories)
    positions, jacobians = forward_kinematics_with_jacobian(trajectories)
    table, height_sign, human, offsets = _proximity_terms(positions, environment)
    steps = np.diff(trajectories, axis=-2)
    efficiency_gradient = np.zeros_like(trajectories)
    efficiency_gradient[..., 1:, :] += 2 * steps
    efficiency_gradient[..., :-1, :] -= 2 * steps
    table_gradient = -(table * height_sign)[..., None] * jacobians[..., 2, :]
    human_gradient = -2 * human[..., None] * np.einsum("...x,...xj->...j", offsets, jacobians)
    features = np.stack([np.sum(steps**2, axis=(-2, -1)), table.sum(-1), human.sum(-1)], -1)
    gradients = np.stack([efficiency_gradient, table_gradient, human_gradient], axis=-3)
    return features, gradients


def end_effector_paths(trajectories: np.ndarray) -> np.ndarray:
    """End-effector positions along each trajectory, ``paths[..., waypoint, xyz]``."""
    return forward_kinematics(_check_trajectories(trajectories))
