# Figure 2: the robot-arm case study, a proxy reward, an improvement and a comparison combined
# in the constraint interpretation (Appendix B). `python -m pipelines.fig2 [key=value ...]`,
# `make fig2`. An environment's role is where it sits (environments.training or
# environments.test); swap one with e.g.
# `env/arm@environments.test.test_body_front=<file in conf/env/arm/>`, drop one with
# `~env/arm@environments.test.test_arm_low`. The paper does not give its scenes: the placements
# of the table and the human in conf/env/arm/ come from `python -m pipelines.fig2.scene_search`
# (D-17 in docs/DECISIONS.md).
defaults:
  - base
  - reward_space: octant   # cost weights theta on the non-negative octant of the sphere
  - env/arm@environments.training.train_human_aside: train_human_aside
  - env/arm@environments.training.train_arm_above: train_arm_above
  - env/arm@environments.test.test_body_front: test_body_front
  - env/arm@environments.test.test_arm_low: test_arm_low
  - _self_
  - experiment: null   # experiment=fig2_smoke shrinks every size for CI

reward_space:
  n: 1371              # the paper's

proxy: [0.55, 0.55, 0.55]   # the designer's proxy weights; D-4: normalized to unit length

optimizer:             # stands in for TrajOpt (rrc/envs/arm/planning.py)
  n_waypoints: 12      # including the fixed start and goal
  pool_thetas: 6       # the pool of an environment holds the local optima, from every
                       # initialization, of the first pool_thetas thetas of a fixed nested design
                       # on the octant: the planner's resolution (D-16); a larger pool only adds
                       # trajectories and shrinks F_proxy
  max_iterations: 300  # L-BFGS-B iterations per optimization
  feature_tolerance: 1.0e-3   # trajectories whose features agree this closely count as one
  # Initializations besides the straight line in joint space: each detour displaces the
  # midpoint by this joint-space offset (radians), with a sine profile from start to goal.
  detours:
    - [0.0, -0.5, 0.0, 0.6, 0.0, -0.3, 0.0]   # lifted: shoulder back, elbow opened
    - [0.0, 0.4, 0.0, -0.6, 0.0, 0.3, 0.0]    # lowered and tucked
    - [0.0, 0.0, 0.8, 0.0, 0.0, 0.0, 0.0]     # twisted through the upper-arm joint
