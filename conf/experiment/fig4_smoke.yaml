# @package _global_
# A few seconds: small worlds, a coarse sphere, few rewards and iterations.
env:
  height: 9
  width: 9
  n_train: 2
  n_test: 2
  pairs_per_world: 3
  min_pair_distance: 4
  n_regions: 4
reward_space:
  count: 120
trajectories:
  detour: 4
ground_truth_count: 6
iterations: 4
selection:
  max_candidates: 16
soft:
  ground_truth_count: 3
  max_candidates: 6
