# @package _global_
# About a second: a coarse sphere, few r* and iterations.
reward_space:
  n: 100
betas: [1.0, 20.0]
n_ground_truths: 3
iterations: 3
n_trajectories: 8
