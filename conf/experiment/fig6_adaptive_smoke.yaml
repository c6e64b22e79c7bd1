# @package _global_
# A few seconds: a coarse reward space and beta_0 grid, few ground truths and sequences.
reward_space:
  n: 24
robot:
  beta0_grid:
    num: 9
n_true_rewards: 6
feedback_rounds: 2
n_sequences: 20
concentration_rounds: 4
