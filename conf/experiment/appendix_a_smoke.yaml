# @package _global_
# A few seconds: three small choice sets, a coarse eps grid, one optimizer start.
choice_sets:
  - {name: random_4, kind: random, count: 4, low: 0.0, high: 1.0}
  - {name: lattice_3x3, kind: lattice_paths, rows: 3, cols: 3, low: -1.0, high: 1.0}
  - {name: gridworld_5x5, kind: gridworld, height: 5, width: 5, n_regions: 4, detour: 2,
     reward_count: 32, n_noisy: 0, noise_scale: 0.5}

epsilon_grid:
  count: 21
  log_points: 4

maxent_check:
  epsilon_count: 3
  starts: 1
