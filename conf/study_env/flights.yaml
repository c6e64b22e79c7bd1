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
schedule: best              # words answer the same query as a pick: no kinds to balance
pages:
  task: >-
    An assistant books flights for you. Each question shows three flights, each described by
    its arrival time before your meeting, its carrier, its longest stop, its number of stops and
    its price. Book the one you would take, or tell the assistant in your own words what you
    want in a flight. Answer with your own preferences; there are no right or wrong answers.
  debrief: >-
    Thank you for taking part. The assistant used your answers to learn what you want in a
    flight. Your answers are saved.
