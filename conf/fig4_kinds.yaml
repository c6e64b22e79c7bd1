# Beyond the paper: active selection among every feedback kind the RGB gridworlds of Figure 3
# ground (D-21), against Figure 4's demonstrations, comparisons and both, in Figure 4's soft
# setting (Boltzmann belief and human, greedy information gain; Appendix C).
#   python -m pipelines.fig4_kinds [key=value ...]    python -m pipelines.fig4_kinds experiment=fig4_kinds_smoke
defaults:
  - base
  - env: rgb_worlds
  - reward_space: sphere    # D-8: points of the Fibonacci sphere
  - _self_
  - experiment: null        # experiment=fig4_kinds_smoke shrinks every size for CI

reward_space:
  n: 500

trajectories:               # the library of every query set: its rewards' optimal and noisy paths
  detour: 8                 # moves allowed beyond the Manhattan distance (D-7)
  noise_scale: 0.5          # D-9: std of the noise on the look-ahead values, per cell reward
  noisy_per_reward: 1       # noisy rollouts per reward of the space

query_sets_per_world: 3     # the first start-goal pairs of each training world ask the queries
held_out_sets_per_world: 3  # the first pairs of each held-out world measure the regret
n_ground_truths: 20         # r* drawn without replacement from the reward space (seeded)
iterations: 10              # queries per run
beta: 5.0                   # the human's (and the robot's model of the human's) rationality
# all_kinds_decision (D-30): the kinds of all_kinds, by the expected reduction in the regret of the
# robot's plan in place of information gain; last, so the other methods' tasks keep their seeds
methods: [demonstrations, comparisons, both, all_kinds, all_kinds_decision]
# the kinds "all_kinds" and "all_kinds_decision" choose among (D-21); a tie goes to the earlier
# ("off" quoted: YAML reads a bare off as false)
all_kinds: [comparison, demonstration, correction, "off", reward_punishment, credit_assignment,
            language, proxy_reward]
costs: {}                   # kind: cost in nats, subtracted from its gain for every method (0 if absent), e.g. +costs.demonstration=0.2
                            # (all_kinds_decision's scores are regrets, in reward units: so is a cost there)

max_candidates: 12          # comparisons: pairs among this many paths per query set
min_weight: 1.0e-9          # rewards lighter than this leave the gain's sums (0 is exact)
credible_mass: 0.95         # volume and max regret are taken on the smallest set holding this
decision_plans: held_out    # D-30: all_kinds_decision's plan sets: held_out (every reward's optimal
                            # trajectory in each held-out (world, start, goal) of the regret) or
                            # training (its best library path in each training query set)

grounding:                  # D-21
  n_corrections: 8          # a correction's choice set: the robot's path and its nearest paths
  segment_length: 4         # credit assignment: moves per stretch of the robot's path
  proxy_count: 30           # proxy reward: proxies drawn from the reward space (seeded)
