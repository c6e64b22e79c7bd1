"""Trajectory optimization for the arm, pooled trajectory sets and batched planning.

Stands in for TrajOpt (Appendix B): a trajectory is ``n_waypoints`` joint configurations with the
first and last fixed to the environment's start and goal; the interior waypoints minimize the
cost ``theta . phi(tau)`` (D-2) with the joint limits as bounds, by scipy's L-BFGS-B with the
analytic gradient of ``rrc.envs.arm.features``, from several initializations (the straight line
in joint space and detours through a displaced midpoint). The locally optimal trajectories of
thetas of a fixed design (:func:`pool_design`) form the pool T of an environment, and the planned
trajectory of every theta is ``xi(theta) = argmin_{xi in T} theta . phi(xi)``, one matrix product
for all thetas.

The design is nested: the pool of ``n`` design thetas is the first part of the pool of any larger
``n`` (:func:`pool_from_optima` builds both from the same optimizations), so a larger pool only
adds trajectories to a smaller one. With a design that is redrawn for every size (a lattice of
exactly ``n`` points) every pooled trajectory would change with ``n``.

Array conventions: ``thetas[theta, feature]``, ``pool_features[trajectory, feature]``,
``costs[theta, trajectory]``, trajectories ``[trajectory, waypoint, joint]``.
"""

from __future__ import annotations

import hashlib
import shutil
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rrc._checks import check_count
from rrc.envs.arm.features import (
    N_FEATURES,
    ArmEnvironment,
    trajectory_features,
    trajectory_features_with_gradient,
)
from rrc.envs.arm.kinematics import JOINT_LOWER, JOINT_UPPER, N_JOINTS, within_joint_limits
from rrc.io import atomic_path, not_a_regular_file

PLASTIC_NUMBER = 1.324717957244746  # the real root of x^3 = x + 1


def pool_design(n: int) -> np.ndarray:
    """The first ``n`` thetas of the nested design whose local optima make up a pool.

    Roberts' R2 sequence, ``(u_k, v_k) = frac(0.5 + k (1/p, 1/p^2))`` with p the plastic number,
    is a low-discrepancy sequence in the unit square: every prefix covers it evenly. It is mapped
    onto the non-negative octant by the equal-area map ``(u, v) -> (sqrt(1 - u^2) cos(phi),
    sqrt(1 - u^2) sin(phi), u)``, ``phi = v pi / 2`` (as ``rrc.reward_space.octant``), so every
    prefix covers the octant evenly too, and the design of ``n`` points is the first ``n`` points
    of the design of any ``m > n``. The first point (k = 0) is at ``u = v = 0.5``, near the
    balanced weights.

    Parameters
    ----------
    n : int, >= 1

    Returns
    -------
    thetas : array (n, 3)
        Unit cost weights (efficiency, table, human), every coordinate >= 0.
    """
    n = check_count(n)
    index = np.arange(n)
    height = np.mod(0.5 + index / PLASTIC_NUMBER, 1.0)
    azimuth = np.mod(0.5 + index / PLASTIC_NUMBER**2, 1.0) * (np.pi / 2.0)
    radius = np.sqrt(1.0 - height**2)
    points = np.stack([radius * np.cos(azimuth), radius * np.sin(azimuth), height], axis=-1)
    return np.clip(points, 0.0, None)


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
    bump[[0, -1]] = 0.0  # sin(pi) is 1e-16, and the endpoints must be exact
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
    initial = np.asarray(initial, dtype=float)
    if theta.shape != (N_FEATURES,):
        raise ValueError(f"theta: shape {theta.shape}; allowed: ({N_FEATURES},) cost weights")
    if initial.ndim != 2 or initial.shape[0] < 3 or initial.shape[1] != N_JOINTS:
        raise ValueError(f"initial: shape {initial.shape}; allowed: (waypoints >= 3, 7)")
    initial = np.clip(initial, JOINT_LOWER, JOINT_UPPER)
    n_waypoints = initial.shape[0]

    def cost_and_gradient(interior):
        trajectory = _assemble(interior, environment, n_waypoints)
        features, gradients = trajectory_features_with_gradient(trajectory, environment)
        gradient = np.tensordot(theta, gradients[:, 1:-1, :], axes=1)
        return float(theta @ features), gradient.ravel()

    bounds = list(zip(np.tile(JOINT_LOWER, n_waypoints - 2), np.tile(JOINT_UPPER, n_waypoints - 2),
                      strict=True))
    from scipy.optimize import minimize  # here: importing the module does not load scipy's solvers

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
    families : bool array (initialization, trajectory)
        ``families[k, t]``: trajectory t is initialization k or was optimized from it (after
        merging, a trajectory reached from several initializations belongs to each).
    """

    trajectories: np.ndarray
    features: np.ndarray
    source_thetas: np.ndarray
    families: np.ndarray

    def __len__(self) -> int:
        return self.features.shape[0]


def _one_hot_families(initialization: np.ndarray, n_initializations: int) -> np.ndarray:
    return np.arange(n_initializations)[:, None] == np.asarray(initialization)[None, :]


def optimize_for_thetas(
    environment: ArmEnvironment,
    thetas: np.ndarray,
    initials: np.ndarray,
    *,
    max_iterations: int = 300,
) -> TrajectoryPool:
    """Optimize from every initialization for every theta (the raw, unmerged pool).

    Returns a pool with ``len(thetas) * len(initials)`` trajectories, theta-major.
    """
    thetas = np.atleast_2d(np.asarray(thetas, dtype=float))
    results = [
        optimize_trajectory(environment, theta, initial, max_iterations=max_iterations)[0]
        for theta in thetas
        for initial in initials
    ]
    trajectories = np.stack(results) if results else np.empty((0,) + initials.shape[1:])
    initialization = np.tile(np.arange(len(initials)), len(thetas))
    return TrajectoryPool(
        trajectories=trajectories,
        features=trajectory_features(trajectories, environment),
        source_thetas=np.repeat(thetas, len(initials), axis=0),
        families=_one_hot_families(initialization, len(initials)),
    )


def unoptimized_pool(environment: ArmEnvironment, initials: np.ndarray) -> TrajectoryPool:
    """The initializations themselves as pool members (nominal trajectories to show)."""
    return TrajectoryPool(
        trajectories=initials,
        features=trajectory_features(initials, environment),
        source_thetas=np.full((len(initials), N_FEATURES), np.nan),
        families=_one_hot_families(np.arange(len(initials)), len(initials)),
    )


def merge_pools(pools: list[TrajectoryPool], feature_tolerance: float = 1e-3) -> TrajectoryPool:
    """Concatenate pools and keep one trajectory per distinct feature vector.

    Trajectories whose features agree within ``feature_tolerance`` (max-norm) count as one: the
    earliest is kept and inherits the family memberships of its copies. The claims compare
    features, and optimizations from different initializations that stop a little short of the
    same local optimum would otherwise split the thetas that prefer it between near-copies.
    """
    if not feature_tolerance > 0:
        raise ValueError(f"feature_tolerance: {feature_tolerance}; allowed: > 0")
    trajectories = np.concatenate([pool.trajectories for pool in pools])
    features = np.concatenate([pool.features for pool in pools])
    sources = np.concatenate([pool.source_thetas for pool in pools])
    families = np.concatenate([pool.families for pool in pools], axis=1)
    gaps = np.max(np.abs(features[:, None, :] - features[None, :, :]), axis=-1)
    copies_earlier = np.tril(gaps <= feature_tolerance, k=-1)
    representative = np.arange(len(features))
    for index in np.flatnonzero(copies_earlier.any(axis=1)):
        # a trajectory goes only when it copies one that is itself kept
        kept_before = copies_earlier[index] & (representative == np.arange(len(features)))
        if kept_before.any():
            representative[index] = np.argmax(kept_before)
    keep = np.flatnonzero(representative == np.arange(len(features)))
    merged_families = np.zeros((families.shape[0], len(keep)), dtype=bool)
    position = np.searchsorted(keep, representative)
    np.logical_or.at(merged_families.T, position, families.T)
    return TrajectoryPool(trajectories[keep], features[keep], sources[keep], merged_families)


def pool_from_optima(
    environment: ArmEnvironment,
    initials: np.ndarray,
    optima: TrajectoryPool,
    n_thetas: int,
    feature_tolerance: float = 1e-3,
) -> TrajectoryPool:
    """The pool of the first ``n_thetas`` design thetas, from optimizations of a larger design.

    Parameters
    ----------
    initials : array (initialization, waypoint, 7)
        The initializations, pooled themselves (they are the nominal trajectories to show).
    optima : TrajectoryPool
        From :func:`optimize_for_thetas` with ``pool_design(m)``, ``m >= n_thetas``, and
        ``initials`` (theta-major: the first ``n_thetas * len(initials)`` trajectories are the
        first ``n_thetas`` thetas').

    Returns
    -------
    pool : TrajectoryPool
        ``merge_pools([initials, optima of the first n_thetas thetas])``: the same pool as
        optimizing the design of ``n_thetas`` alone.
    """
    size = n_thetas * len(initials)
    if not 1 <= n_thetas or size > len(optima):
        raise ValueError(f"n_thetas: {n_thetas}; allowed: 1 .. {len(optima) // len(initials)}")
    first = TrajectoryPool(optima.trajectories[:size], optima.features[:size],
                           optima.source_thetas[:size], optima.families[:, :size])
    return merge_pools([unoptimized_pool(environment, initials), first], feature_tolerance)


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


def trajectory_distances(trajectories: np.ndarray) -> np.ndarray:
    """Joint-space distance between trajectories, ``sqrt(sum_i ||a[i] - b[i]||^2)``.

    Parameters
    ----------
    trajectories : array (trajectory, waypoint, 7)

    Returns
    -------
    distances : array (trajectory, trajectory)
    """
    flat = trajectories.reshape(len(trajectories), -1)
    squared = np.sum(flat**2, axis=1)
    gram = flat @ flat.T
    return np.sqrt(np.clip(squared[:, None] + squared[None, :] - 2 * gram, 0.0, None))


def minimal_improvements(
    thetas: np.ndarray, pool_features: np.ndarray, distances: np.ndarray
) -> np.ndarray:
    """The smallest change of each pooled trajectory that a human with weights theta prefers.

    The improvement of ``xi_R`` under theta is the pooled trajectory nearest to ``xi_R`` in joint
    space among those of strictly lower cost ``theta . phi``: the human edits the robot's
    trajectory only as far as needed to make it better.

    Parameters
    ----------
    thetas : array (theta, 3)
    pool_features : array (trajectory, 3)
    distances : array (trajectory, trajectory), from :func:`trajectory_distances`

    Returns
    -------
    improved : int array (trajectory, theta)
        Pool index of each trajectory's improvement (the trajectory itself when it is already
        the best of the pool for theta).
    """
    return improvements_from_costs(np.atleast_2d(thetas) @ pool_features.T, distances)


def improvements_from_costs(costs: np.ndarray, distances: np.ndarray) -> np.ndarray:
    """:func:`minimal_improvements` from ``costs[theta, trajectory] = theta . phi``, shape
    (trajectory, theta)."""
    better = costs[:, None, :] < costs[:, :, None]  # [theta, nominal, other]
    improved = np.argmin(np.where(better, distances[None, :, :], np.inf), axis=-1)
    itself = np.broadcast_to(np.arange(costs.shape[1]), improved.shape)
    return np.where(better.any(axis=-1), improved, itself).T


def check_pool(pool: TrajectoryPool, environment: ArmEnvironment) -> None:
    """Raise if a pooled trajectory leaves the joint limits or misses its endpoints."""
    if not np.all(within_joint_limits(pool.trajectories)):
        raise ValueError(f"{environment.name}: a pooled trajectory leaves the joint limits")
    if not (np.allclose(pool.trajectories[:, 0], environment.start)
            and np.allclose(pool.trajectories[:, -1], environment.goal)):
        raise ValueError(f"{environment.name}: a pooled trajectory misses start or goal")


_POOL_ARRAYS = ("trajectories", "features", "source_thetas", "families")

MAX_POOL_BYTES = 2**30
"""The largest pool file :func:`load_pool` reads (1 GiB; Figure 2's pools take a few MB)."""


class CorruptPoolError(ValueError):
    """A pool file that is not a complete pool as :func:`save_pool` wrote it."""


def _pool_digest(arrays: dict[str, np.ndarray], key: str) -> str:
    """sha256 over the pool's key (its file name's stem) and every array's name, dtype, shape
    and bytes."""
    digest = hashlib.sha256(f"key:{key}".encode())
    for name in _POOL_ARRAYS:
        array = np.ascontiguousarray(arrays[name])
        digest.update(f"{name}:{array.dtype.str}:{array.shape}".encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


def save_pool(pool: TrajectoryPool, path) -> None:
    """Write ``pool`` to ``path`` (npz) through a temporary file and a rename, with its key (the
    file name's stem) and a digest over the key and the content, which :func:`load_pool`
    checks."""
    arrays = {"trajectories": pool.trajectories, "features": pool.features,
              "source_thetas": pool.source_thetas, "families": np.asarray(pool.families, bool)}
    key = Path(path).stem
    with atomic_path(path) as temporary, open(temporary, "wb") as handle:
        # allow_pickle as load_pool reads (no object arrays), which also keeps **arrays from
        # standing for it
        np.savez(handle, key=np.array(key), digest=np.array(_pool_digest(arrays, key)),
                 allow_pickle=False, **arrays)


def _check_pool_shapes(arrays: dict[str, np.ndarray]) -> str:
    """What is wrong with the shapes of a pool's arrays ("" when nothing)."""
    trajectories, features = arrays["trajectories"], arrays["features"]
    n = trajectories.shape[0] if trajectories.ndim == 3 else -1
    if n < 1 or trajectories.shape[2] != N_JOINTS:
        return f"trajectories of shape {trajectories.shape}; allowed (trajectory >= 1, waypoint, 7)"
    for name, shape in (("features", (n, 3)), ("source_thetas", (n, 3))):
        if arrays[name].shape != shape:
            return f"{name} of shape {arrays[name].shape}; allowed {shape}"
    families = arrays["families"]
    if families.ndim != 2 or families.shape[1] != n or families.dtype != bool:
        return f"families of shape {families.shape}, dtype {families.dtype}; allowed bool (k, {n})"
    if not (np.isfinite(trajectories).all() and np.isfinite(features).all()):
        return "non-finite trajectories or features"
    return ""


def load_pool(path) -> TrajectoryPool:
    """Read and verify a pool written by :func:`save_pool` (no pickles: loading runs no code).

    Raises
    ------
    CorruptPoolError
        If the file is unreadable (a directory, no permission, empty, truncated, not an npz),
        not a regular file (a symbolic link, a FIFO, a device: none is opened) or larger than
        :data:`MAX_POOL_BYTES`, lacks an array, the key or the digest, holds the pool of
        another key (a file copied from another pool's), does not match its digest, or holds
        arrays of the wrong shapes; the message starts with the path. A directory in the
        pool's place is removed first, so that the pool can be written there again.
    """
    path = Path(path)
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
        raise CorruptPoolError(f"{path}: a directory, not a pool file (removed)")
    wanted = (*_POOL_ARRAYS, "key", "digest")
    try:
        if problem := not_a_regular_file(path, MAX_POOL_BYTES, "a pool file"):
            raise CorruptPoolError(f"{path}: {problem}")
        with np.load(path, allow_pickle=False) as data:
            missing = [name for name in wanted if name not in data.files]
            if missing:
                raise CorruptPoolError(f"{path}: not a pool file (no {', '.join(missing)})")
            arrays = {name: data[name] for name in _POOL_ARRAYS}
            stored_key, stored_digest = str(data["key"]), str(data["digest"])
    except CorruptPoolError:
        raise
    except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile) as error:
        raise CorruptPoolError(f"{path}: unreadable ({type(error).__name__}: {error})") from None
    if stored_key != path.stem:
        raise CorruptPoolError(f"{path}: the pool of another key ({stored_key}): copied or "
                               "moved here")
    if _pool_digest(arrays, stored_key) != stored_digest:
        raise CorruptPoolError(f"{path}: content does not match its digest (corrupt)")
    problem = _check_pool_shapes(arrays)
    if problem:
        raise CorruptPoolError(f"{path}: wrong schema: {problem}")
    return TrajectoryPool(arrays["trajectories"], arrays["features"], arrays["source_thetas"],
                          arrays["families"])
