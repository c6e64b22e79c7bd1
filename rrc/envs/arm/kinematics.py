"""Forward kinematics of the 7-DoF Franka Emika Panda arm (modified Denavit-Hartenberg).

The table of link parameters is Franka Emika's published one: "Robot and interface
specifications", section "Denavit-Hartenberg parameters" (Franka Control Interface
documentation, control_parameters.html), in Craig's modified convention, with the flange
0.107 m along the last joint axis. The joint limits are from the same specification.

Array convention of this module: joint configurations are ``configurations[..., joint]`` with 7
joints; every function accepts any number of leading axes (waypoints, trajectories, ...) and
returns arrays with the same leading axes, e.g. ``positions[..., xyz]``.
"""

from __future__ import annotations

import numpy as np

N_JOINTS = 7

# Craig's convention: row i holds (a_{i-1}, d_i, alpha_{i-1}) of the transform into frame i.
DH_A = np.array([0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088])
DH_D = np.array([0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0])
DH_ALPHA = np.array([0.0, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2])
FLANGE_D = 0.107

JOINT_LOWER = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
JOINT_UPPER = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])


def check_configurations(configurations: np.ndarray) -> np.ndarray:
    """Return ``configurations`` as a float array, or raise if its last axis is not 7 joints."""
    configurations = np.asarray(configurations, dtype=float)
    if configurations.ndim == 0 or configurations.shape[-1] != N_JOINTS:
        raise ValueError(
            f"configurations: last axis has shape {configurations.shape}; allowed: 7 joints"
        )
    return configurations


def _link_transforms(configurations: np.ndarray) -> np.ndarray:
    """Transforms from frame i-1 to frame i, ``RotX(alpha) TransX(a) RotZ(q) TransZ(d)``.

    Returns ``transforms[..., joint, 4, 4]``.
    """
    cos_q, sin_q = np.cos(configurations), np.sin(configurations)
    cos_a, sin_a = np.cos(DH_ALPHA), np.sin(DH_ALPHA)
    transforms = np.zeros(configurations.shape + (4, 4))
    transforms[..., 0, 0] = cos_q
    transforms[..., 0, 1] = -sin_q
    transforms[..., 0, 3] = DH_A
    transforms[..., 1, 0] = sin_q * cos_a
    transforms[..., 1, 1] = cos_q * cos_a
    transforms[..., 1, 2] = -sin_a
    transforms[..., 1, 3] = -sin_a * DH_D
    transforms[..., 2, 0] = sin_q * sin_a
    transforms[..., 2, 1] = cos_q * sin_a
    transforms[..., 2, 2] = cos_a
    transforms[..., 2, 3] = cos_a * DH_D
    transforms[..., 3, 3] = 1.0
    return transforms


def joint_frames(configurations: np.ndarray) -> np.ndarray:
    """World poses of the 7 joint frames, ``frames[..., joint, 4, 4]``.

    Frame i's z axis is joint i's rotation axis and its origin lies on that axis.
    """
    configurations = check_configurations(configurations)
    links = _link_transforms(configurations)
    frames = np.empty_like(links)
    frames[..., 0, :, :] = links[..., 0, :, :]
    for joint in range(1, N_JOINTS):  # a chain of 7 products, each batched over all waypoints
        frames[..., joint, :, :] = frames[..., joint - 1, :, :] @ links[..., joint, :, :]
    return frames


def _flange_from_frames(frames: np.ndarray) -> np.ndarray:
    last = frames[..., -1, :, :]
    return last[..., :3, 3] + FLANGE_D * last[..., :3, 2]


def forward_kinematics(configurations: np.ndarray) -> np.ndarray:
    """End-effector (flange) position ``g_st(q)`` in the base frame.

    Parameters
    ----------
    configurations : array (..., 7)
        Joint angles in radians.

    Returns
    -------
    positions : array (..., 3)
        Flange position in metres; the base is at the origin with z up.
    """
    return _flange_from_frames(joint_frames(configurations))


def forward_kinematics_with_jacobian(configurations: np.ndarray):
    """Flange position and its positional Jacobian ``d g_st / d q``.

    For a revolute joint j with axis z_j through o_j, ``d p / d q_j = z_j x (p - o_j)``.

    Returns
    -------
    positions : array (..., 3)
    jacobians : array (..., 3, 7)
        ``jacobians[..., xyz, joint]``.
    """
    frames = joint_frames(configurations)
    positions = _flange_from_frames(frames)
    axes = frames[..., :3, 2]
    origins = frames[..., :3, 3]
    lever = positions[..., None, :] - origins
    jacobians = np.cross(axes, lever)  # (..., joint, xyz)
    return positions, np.swapaxes(jacobians, -1, -2)


def within_joint_limits(configurations: np.ndarray, tolerance: float = 1e-9) -> np.ndarray:
    """Boolean ``inside[...]``: whether every joint lies within the published limits."""
    configurations = check_configurations(configurations)
    above = configurations >= JOINT_LOWER - tolerance
    below = configurations <= JOINT_UPPER + tolerance
    return np.all(above & below, axis=-1)


def joint_bounds() -> list[tuple[float, float]]:
    """The joint limits as ``(lower, upper)`` pairs, one per joint."""
    return list(zip(JOINT_LOWER.tolist(), JOINT_UPPER.tolist(), strict=True))
