# @package _global_
# The comparison at smoke size: its settings, linear_domain's smoke sizes, one run per reward.
defaults:
  - linear_domain_inquire
  - linear_domain_smoke
  - _self_

runs: 1
runs_per_other_reward: 1
queries: 2
samples: 60
weight_samples: 12
candidates:
  pairs: 12
  binary: 5
teacher_neighbours: 5
candidate_sets: [subset, full]  # rrc on INQUIRE's full set too, for the CPU claim's two ratios
