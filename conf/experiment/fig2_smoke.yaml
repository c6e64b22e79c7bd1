# @package _global_
# A few seconds: a coarse reward space, short trajectories, a tiny pool and one detour.
reward_space:
  count: 200
optimizer:
  n_waypoints: 6
  pool_thetas: 4
  max_iterations: 60
  detours:
    - [0.0, -0.5, 0.0, 0.6, 0.0, -0.3, 0.0]
