"""The 7-DoF robot arm of Figure 2 (Appendix B): one import for its public API.

- ``rrc.envs.arm_kinematics``: Franka Panda forward kinematics (modified DH), its Jacobian and
  joint limits;
- ``rrc.envs.arm_features``: the environment (table, human, start, goal) and the cost features
  efficiency, table and human proximity (D-2, D-3) with their gradients;
- ``rrc.envs.arm_planning``: the trajectory optimizer standing in for TrajOpt, the nested
  design of pool thetas, trajectory pools and the batched planner
  ``xi(theta) = argmin_{xi in T} theta . phi(xi)``;
- ``rrc.envs.arm_study``: the case study, proxy reward, improvement and comparison as hard
  constraints, the active queries (D-5) and the search for theta* (D-1);
- ``rrc.envs.arm_scenes``: the seeded search of the placements of the table and the human, by
  the figure's claims at several pool sizes and under small moves.
"""

from rrc.envs.arm_features import (
    FEATURE_NAMES,
    ArmEnvironment,
    end_effector_paths,
    trajectory_features,
    trajectory_features_with_gradient,
)
from rrc.envs.arm_kinematics import (
    JOINT_LOWER,
    JOINT_UPPER,
    forward_kinematics,
    forward_kinematics_with_jacobian,
    within_joint_limits,
)
from rrc.envs.arm_planning import (
    TrajectoryPool,
    initial_trajectories,
    merge_pools,
    minimal_improvements,
    optimize_for_thetas,
    optimize_trajectory,
    plan,
    pool_design,
    pool_from_optima,
)
from rrc.envs.arm_scenes import PlacementBox, SearchSettings, search_scenes, story
from rrc.envs.arm_study import Study, run_stages, search_true_theta

__all__ = [
    "FEATURE_NAMES",
    "JOINT_LOWER",
    "JOINT_UPPER",
    "ArmEnvironment",
    "PlacementBox",
    "SearchSettings",
    "Study",
    "TrajectoryPool",
    "end_effector_paths",
    "forward_kinematics",
    "forward_kinematics_with_jacobian",
    "initial_trajectories",
    "merge_pools",
    "minimal_improvements",
    "optimize_for_thetas",
    "optimize_trajectory",
    "plan",
    "pool_design",
    "pool_from_optima",
    "run_stages",
    "search_scenes",
    "search_true_theta",
    "story",
    "trajectory_features",
    "trajectory_features_with_gradient",
    "within_joint_limits",
]
