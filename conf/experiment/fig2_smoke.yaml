# @package _global_
# A few seconds: fewer thetas, short trajectories and shorter optimizations (every claim still
# holds, on a small feasible set).
reward_space:
  count: 400
optimizer:
  n_waypoints: 6
  max_iterations: 40
