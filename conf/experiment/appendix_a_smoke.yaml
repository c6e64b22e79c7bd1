# @package _global_
# A few seconds: two small choice sets, a coarse eps grid, one optimizer start.
choice_sets:
  - {name: random_4, kind: random, count: 4, low: 0.0, high: 1.0}
  - {name: lattice_3x3, kind: lattice_paths, rows: 3, cols: 3, low: -1.0, high: 1.0}

epsilon_grid:
  count: 21
  log_points: 4

maxent_check:
  epsilon_count: 3
  starts: 1
