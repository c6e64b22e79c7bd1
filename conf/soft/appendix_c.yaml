# Figure 4's soft variant (Appendix C): a Boltzmann belief, information gain, a Boltzmann human.
# `soft=none` leaves the soft runs out.
defaults:
  - /selection@selection: information_gain
  - /human@human: boltzmann
  - _self_

beta: 5.0                 # the robot's model of the human's rationality (and a Boltzmann
                          # human's: conf/human/boltzmann.yaml)
n_ground_truths: 20       # r* of the soft runs (the first ones of the hard runs)
max_candidates: 12        # trajectories per query set entering the pair search
credible_mass: 0.95       # metrics are taken on the smallest set holding this much belief
min_weight: 1.0e-9        # rewards lighter than this leave the scorer's sums (0 is exact)
