# Figure 4: active selection of demonstrations vs comparisons vs both, hard constraints, on the
# RGB gridworlds of Figure 3; and the soft variant of Appendix C (information gain).
#   python -m pipelines.fig4 [key=value ...]      python -m pipelines.fig4 experiment=fig4_smoke
# Swap a group from the command line: reward_space=sampled, selection=information_gain,
# soft=none (no soft runs), soft/selection@soft.selection=soft_volume_removal.
defaults:
  - base
  - env: rgb_worlds
  - reward_space: sphere    # D-8: the Fibonacci sphere (the whole unit sphere in 3-D)
  - selection: hard_volume_removal   # the scorer of the hard runs
  - human: rational         # the hard runs' human (a constraint update needs a rational one)
  - soft: appendix_c        # the soft runs (conf/soft/); soft=none leaves them out
  - _self_
  - experiment: null        # experiment=fig4_smoke shrinks every size for CI

reward_space:
  n: 1000

trajectories:               # the set Xi of every (world, start, goal); D-7 and D-9
  detour: 8                 # moves allowed beyond the Manhattan distance (the horizon's slack)
  noise_scale: 0.5          # D-9: std of the noise on the look-ahead values, per cell reward
  noisy_per_reward: 1       # noisy rollouts per reward of the space, added to Xi

n_ground_truths: 50         # r* drawn without replacement from the reward space (seeded)
iterations: 10              # queries per run
methods: [demonstrations, comparisons, both]
max_candidates: 48          # trajectories per query set entering the comparison search
