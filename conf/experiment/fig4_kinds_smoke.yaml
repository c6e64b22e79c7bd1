# @package _global_
# A few seconds: small worlds, a coarse sphere, few rewards and iterations.
env:
  height: 9
  width: 9
  n_train: 2
  n_test: 2
  n_pairs: 3
  min_pair_distance: 4
  n_regions: 4
reward_space:
  n: 120
trajectories:
  detour: 4
query_sets_per_world: 2
held_out_sets_per_world: 2
n_ground_truths: 4
iterations: 3
max_candidates: 6
grounding:
  proxy_count: 10
