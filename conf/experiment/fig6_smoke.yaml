# @package _global_
# A few seconds: a coarse reward space and beta_0 grid, ten ground truths.
reward_space:
  n: 24
robot:
  beta0_grid:
    num: 9               # step 1.25: 0, 2.5, 5 and 7.5 stay on the grid
n_ground_truths: 10
