# @package _global_
# Issue 30 (D-37): rrc's learner beside INQUIRE's, every teacher, both readings of a correction.
#   python -m pipelines.linear_domain_inquire (conf/linear_domain_inquire.yaml: its own outputs)
true_rewards: 10            # the 10 draws of default_rng(42)
runs: 1                     # one run on each (INQUIRE's stream of that reward)
runs_per_other_reward: 1
methods: [all_kinds, inquire_no_demos]
teachers: [optimal, boltzmann, local_edit]
readings: [sample, pairwise]
candidate_sets: [subset, full]  # rrc on its subset and on INQUIRE's full set (D-37's CPU claim)
inquire_max_iterations:     # D-39: the sample reading's ascent oscillates under soft teachers
  pairwise: 100000
  sample: 2000
