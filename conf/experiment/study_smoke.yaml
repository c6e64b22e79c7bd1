# @package _global_
# A study small enough for the tests: a coarse reward space, few queries.
reward_space:
  n: 120
n_queries: 8
port: 0
design:                 # the tests turn these on where they test them
  attention_checks: 0
pages:
  consent: null
  practice: false
  questionnaire: []
