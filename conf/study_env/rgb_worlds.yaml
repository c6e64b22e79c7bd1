# @package _global_
# What goes with env=rgb_worlds in a study (conf/study.yaml picks this file by the env option):
# the 3-D reward space of the colours, and worlds smaller than Figure 3's, so that a person
# draws a path in a few clicks.
defaults:
  - /reward_space: sphere

reward_space:
  n: 500
env:
  height: 10
  width: 10
  n_train: 2
  n_test: 1
  n_pairs: 2
  min_pair_distance: 6
  n_regions: 5
