# @package _global_
# A few seconds: small worlds, a coarse sphere, few rewards and iterations.
defaults:
  - override /soft: appendix_c_smoke   # the soft runs at these sizes (soft=none: none)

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
n_ground_truths: 6
iterations: 4
max_candidates: 16
