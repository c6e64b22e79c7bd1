# @package _global_
# What goes with env=flights in a study (conf/study.yaml picks this file by the env option): the
# 8 flight features; the belief is exact over the grid {-1, -0.5, 0, 0.5, 1}^8 that the rewards
# of FlightPref were drawn from (reward_space names its size; the world builds the grid itself).
defaults:
  - /reward_space: sampled

reward_space:
  n: 390625
  dimension: 8
kinds: [comparison, language]
n_queries: 10
