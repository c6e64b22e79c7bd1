# @package _global_
# A study small enough for the tests: a coarse reward space, few queries.
reward_space:
  n: 120
n_queries: 8
port: 0
