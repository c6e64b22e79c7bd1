# @package _global_
env:
  height: 9
  width: 9
  n_train: 2
  n_test: 2
  n_pairs: 3
  min_pair_distance: 4
  n_regions: 4
