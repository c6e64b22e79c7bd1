"""Trajectory optimization for the arm, pooled trajectory sets and batched planning.

Stands in for TrajOpt (Appendix B): a trajectory is ``n_waypoints`` joint configurations with the
first and last fixed to the environment's start and goal; the interior waypoints minimize the
cost ``theta . phi(tau)`` (D-2) with the joint limits as bounds, by scipy's L-BFGS-B with the
analytic gradient of ``rrc.envs.arm_features``, from several initializations (the straight line
in joint space and detours through a displaced midpoint). The locally optimal trajectories of
many thetas form the pool T of an environment, and the planned trajectory of every theta is
``xi(theta) = argmin_{xi in T} theta . phi(xi)``, one matrix product for all thetas.

Array conventions: ``thetas[theta, feature]``, ``pool_features[trajectory, feature]``,
``costs[theta, trajectory]``, trajectories ``[trajectory, waypoint, joint]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from rrc.envs.arm_features import (
    N_FEATURES,
    ArmEnvironment,
    trajectory_features,
    trajectory_features_with_gradient,
)
from rrc.envs.arm_kinematics import JOINT_LOWER, JOINT_UPPER, N_JOINTS, within_joint_limits


def initial_trajectories(
    environment: ArmEnvironment, n_waypoints: int, detours: np.ndarray
) -> np.ndarray:
    """The straight line in joint space and one detour per row of ``detours``.

    A detour adds ``sin(pi s) * offset`` to the straight line (s from 0 at the start to 1 at the
    goal), so it passes through the midpoint displaced by ``offset``; waypoints are clipped to the
    joint limits.

    Parameters
    ----------
    n_waypoints : int, >= 3
    detours : array (n_detours, 7)
        Joint-space offsets of the midpoint.

    Returns
    -------
    trajectories : array (1 + n_detours, n_waypoints, 7)
    """
    if n_waypoints < 3:
        raise ValueError(f"n_waypoints: {n_waypoints}; allowed: an integer >= 3")
    detours = np.asarray(detours, dtype=float).reshape(-1, N_JOINTS)
    progress = np.linspace(0.0, 1.0, n_waypoints)[:, None]
    straight = (1 - progress) * environment.start + progress * environment.goal
    bump = np.sin(np.pi * progress)
    offsets = np.concatenate([np.zeros((1, N_JOINTS)), detours])
    trajectories = straight[None] + bump[None] * offsets[:, None, :]
    return np.clip(trajectories, JOINT_LOWER, JOINT_UPPER)


def _assemble(interior: np.ndarray, environment: ArmEnvironment, n_waypoints: int) -> np.ndarray:
    trajectory = np.empty((n_waypoints, N_JOINTS))
    trajectory[0], trajectory[-1] = environment.start, environment.goal
    trajectory[1:-1] = interior.reshape(n_waypoints - 2, N_JOINTS)
    return trajectory


def optimize_trajectory(
    environment: ArmEnvironment,
    theta: np.ndarray,
    initial: np.ndarray,
    *,
    max_iterations: int = 300,
    tolerance: float = 1e-9,
) -> tuple[np.ndarray, bool]:
    """Locally minimize ``theta . phi(tau)`` from ``initial`` with fixed endpoints.

    Parameters
    ----------
    theta : array (3,)
        Cost weights (efficiency, table, human).
    initial : array (n_waypoints, 7)
        Starting trajectory; its first and last waypoints are replaced by start and goal.

    Returns
    -------
    trajectory : array (n_waypoints, 7)
        Within the joint limits.
    converged : bool
        Whether L-BFGS-B reported convergence.
    """
    theta = np.asarray(theta, dtype=float)
    initial = np.clip(np.asarray(initial, dtype=float), JOINT_LOWER, JOINT_UPPER)
    n_waypoints = initial.shape[0]

    def cost_and_gradient(interior):
        trajectory = _assemble(interior, environment, n_waypoints)
        features, gradients = trajectory_features_with_gradient(trajectory, environment)
        gradient = np.tensordot(theta, gradients[:, 1:-1, :], axes=1)
        return float(theta @ features), gradient.ravel()

    bounds = list(zip(np.tile(JOINT_LOWER, n_waypoints - 2), np.tile(JOINT_UPPER, n_waypoints - 2),
                      strict=True))
    result = minimize(
        cost_and_gradient,
        initial[1:-1].ravel(),
        jac=True,
        method="L-BFGS-B",
        bounds=bounds,
        options={"maxiter": max_iterations, "ftol": tolerance, "gtol": 1e-7},
    )
    return _assemble(result.x, environment, n_waypoints), bool(result.success)


@dataclass(frozen=True)
class TrajectoryPool:
    """The pooled trajectories T of one environment.

    Attributes
    ----------
    trajectories : array (trajectory, waypoint, 7)
    features : array (trajectory, 3)
    source_thetas : array (trajectory, 3)
        The theta each trajectory was optimized for (NaN for the unoptimized initializations).
    """

    trajectories: np.ndarray
    features: np.ndarray
    source_thetas: np.ndarray

    def __len__(self) -> int:
        return self.features.shape[0]


def optimize_for_thetas(
    environment: ArmEnvironment,
    thetas: np.ndarray,
    initials: np.ndarray,
    *,
    max_iterations: int = 300,
) -> TrajectoryPool:
    """Optimize from every initialization for every theta (the raw, undeduplicated pool).

    Returns a pool with ``len(thetas) * len(initials)`` trajectories, theta-major.
    """
    thetas = np.atleast_2d(np.asarray(thetas, dtype=float))
    results = [
        optimize_trajectory(environment, theta, initial, max_iterations=max_iterations)[0]
        for theta in thetas
        for initial in initials
    ]
    trajectories = np.stack(results) if results else np.empty((0,) + initials.shape[1:])
    return TrajectoryPool(
        trajectories=trajectories,
        features=trajectory_features(trajectories, environment),
        source_thetas=np.repeat(thetas, len(initials), axis=0),
    )


def merge_pools(pools: list[TrajectoryPool], feature_tolerance: float = 1e-3) -> TrajectoryPool:
    """Concatenate pools and keep one trajectory per distinct feature vector.

    Trajectories whose features agree within ``feature_tolerance`` (max-norm) count as one, and
    the first of them is kept: the claims compare features, and optimizations from different
    initializations that stop a little short of the same local optimum would otherwise split
    the thetas that prefer it between near-copies.
    """
    if not feature_tolerance > 0:
        raise ValueError(f"feature_tolerance: {feature_tolerance}; allowed: > 0")
    trajectories = np.concatenate([pool.trajectories for pool in pools])
    features = np.concatenate([pool.features for pool in pools])
    sources = np.concatenate([pool.source_thetas for pool in pools])
    gaps = np.max(np.abs(features[:, None, :] - features[None, :, :]), axis=-1)
    duplicate_of_earlier = np.tril(gaps <= feature_tolerance, k=-1)
    keep = np.ones(len(features), dtype=bool)
    for index in np.flatnonzero(duplicate_of_earlier.any(axis=1)):
        # a trajectory goes only when it copies one that is itself kept
        keep[index] = not np.any(duplicate_of_earlier[index] & keep)
    return TrajectoryPool(trajectories[keep], features[keep], sources[keep])


def unoptimized_pool(environment: ArmEnvironment, initials: np.ndarray) -> TrajectoryPool:
    """The initializations themselves as pool members (candidates to show, rarely optimal)."""
    return TrajectoryPool(
        trajectories=initials,
        features=trajectory_features(initials, environment),
        source_thetas=np.full((len(initials), N_FEATURES), np.nan),
    )


def plan(thetas: np.ndarray, pool_features: np.ndarray) -> np.ndarray:
    """``xi(theta) = argmin_{xi in T} theta . phi(xi)`` for every theta at once.

    Parameters
    ----------
    thetas : array (theta, 3)
    pool_features : array (trajectory, 3)

    Returns
    -------
    choices : int array (theta,)
        Index into the pool of each theta's planned trajectory (the first on exact ties).
    """
    thetas = np.atleast_2d(np.asarray(thetas, dtype=float))
    pool_features = np.asarray(pool_features, dtype=float)
    if thetas.shape[-1] != pool_features.shape[-1] or pool_features.shape[0] == 0:
        raise ValueError(
            f"plan: thetas {thetas.shape} and pool_features {pool_features.shape}; "
            "allowed: matching feature axes and a non-empty pool"
        )
    return np.argmin(thetas @ pool_features.T, axis=1)


def check_pool(pool: TrajectoryPool, environment: ArmEnvironment) -> None:
    """Raise if a pooled trajectory leaves the joint limits or misses its endpoints."""
    if not np.all(within_joint_limits(pool.trajectories)):
        raise ValueError(f"{environment.name}: a pooled trajectory leaves the joint limits")
    if not (np.allclose(pool.trajectories[:, 0], environment.start)
            and np.allclose(pool.trajectories[:, -1], environment.goal)):
        raise ValueError(f"{environment.name}: a pooled trajectory misses start or goal")
