# @package _global_
true_rewards: 2
runs: 2
runs_per_other_reward: 1
queries: 4
samples: 200
weight_samples: 40
candidates:
  pairs: 30
  binary: 10
