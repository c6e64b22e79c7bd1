# Figure 4: active selection of demonstrations vs comparisons vs both, hard constraints, on the
# RGB gridworlds of Figure 3; optionally the soft variant of Appendix C (information gain).
#   python -m pipelines.fig4 [key=value ...]      python -m pipelines.fig4 experiment=fig4_smoke
defaults:
  - base
  - env: rgb_worlds
  - _self_
  - experiment: null        # experiment=fig4_smoke shrinks every size for CI

reward_space:
  count: 1000               # D-8: points of the Fibonacci sphere (the whole unit sphere in 3-D)

trajectories:               # the set Xi of every (world, start, goal); D-7 and D-9
  detour: 8                 # moves allowed beyond the Manhattan distance (the horizon's slack)
  noise_scale: 0.5          # D-9: std of the noise on the look-ahead values, per cell reward
  noisy_per_reward: 1       # noisy rollouts per reward of the space, added to Xi

ground_truth_count: 50      # r* drawn without replacement from the reward space (seeded)
iterations: 10              # queries per run
methods: [demonstrations, comparisons, both]

selection:
  max_candidates: 48        # trajectories per query set entering the comparison search

soft:                       # Appendix C: Boltzmann belief, information gain, Boltzmann human
  enabled: true
  beta: 5.0                 # the human's (and the robot's model of the human's) rationality
  ground_truth_count: 20    # r* of the soft runs (the first ones of the hard runs)
  max_candidates: 12        # trajectories per query set entering the pair search
  min_weight: 1.0e-9        # rewards lighter than this leave the gain's sums (0 is exact)
  credible_mass: 0.95       # metrics are taken on the smallest set holding this much belief
