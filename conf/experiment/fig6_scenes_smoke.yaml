# @package _global_
# A few seconds: a coarse reward space, few scenes and ground truths.
reward_space:
  n: 24
robot:
  beta0_grid:
    num: 3
generator:
  n_scenes: 6
n_true_rewards: 8
