"""The 7-DoF robot arm of Figure 2 (Appendix B): one import for its public API.

- ``rrc.envs.arm.kinematics``: Franka Panda forward kinematics (modified DH), its Jacobian and
  joint limits;
- ``rrc.envs.arm.features``: the environment (table, human, start, goal) and the cost features
  efficiency, table and human proximity (D-2, D-3) with their gradients;
- ``rrc.envs.arm.planning``: the trajectory optimizer standing in for TrajOpt, the nested
  design of pool thetas, trajectory pools and the batched planner
  ``xi(theta) = argmin_{xi in T} theta . phi(xi)``.

Figure 2's case study (the stages, the search for theta*, the search of the scenes) is an
experiment, not library code: it lives with its pipeline, ``pipelines/fig2/``.
"""

from rrc.envs.arm.features import (
    FEATURE_NAMES,
    ArmEnvironment,
    end_effector_paths,
    trajectory_features,
    trajectory_features_with_gradient,
)
from rrc.envs.arm.kinematics import (
    JOINT_LOWER,
    JOINT_UPPER,
    forward_kinematics,
    forward_kinematics_with_jacobian,
    within_joint_limits,
)
from rrc.envs.arm.planning import (
    TrajectoryPool,
    improvements_from_costs,
    initial_trajectories,
    merge_pools,
    minimal_improvements,
    optimize_for_thetas,
    optimize_trajectory,
    plan,
    pool_design,
    pool_from_optima,
)

__all__ = [
    "FEATURE_NAMES",
    "JOINT_LOWER",
    "JOINT_UPPER",
    "ArmEnvironment",
    "TrajectoryPool",
    "end_effector_paths",
    "forward_kinematics",
    "forward_kinematics_with_jacobian",
    "initial_trajectories",
    "improvements_from_costs",
    "merge_pools",
    "minimal_improvements",
    "optimize_for_thetas",
    "optimize_trajectory",
    "plan",
    "pool_design",
    "pool_from_optima",
    "trajectory_features",
    "trajectory_features_with_gradient",
    "within_joint_limits",
]
