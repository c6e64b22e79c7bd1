# @package _global_
reward_space:
  n: 120
n_ground_truths: 4
events_per_kind: 4
beta_grid:
  num: 8
