# @package _global_
# The comparison at issue 30's size, that of the README's tables: the 10 true rewards x 10 runs
# each (100 paired runs per cell), in either domain:
#   python -m pipelines.linear_domain_inquire experiment=linear_domain_inquire_full
#   python -m pipelines.linear_domain_inquire_lds experiment=linear_domain_inquire_full
# Only the number of runs changes. The cache keys leave it out (D-41), so the default run's
# tasks are this one's run 0, read back; a stopped run resumes from the runs it finished.
defaults:
  - linear_domain_inquire
  - _self_

runs: 10
runs_per_other_reward: 10
