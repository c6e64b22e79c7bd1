# @package _global_
# About a second: a coarse reward space and beta_0 grid.
reward_space:
  n: 24
robot:
  beta0_grid:
    num: 5
