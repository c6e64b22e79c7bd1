# Appendix A: beta(eps) over the whole range of the satisficing error, and Theorem A.1 checked
# by a constrained optimizer. `python -m pipelines.appendix_a [key=value ...]`
defaults:
  - base
  - _self_
  - experiment: null   # experiment=appendix_a_smoke shrinks every size for CI

# Each choice set is one task. kinds: random (count values uniform in [low, high]);
# lattice_paths (the returns of every monotone path through a rows x cols grid with uniform
# random cell rewards in [low, high]); gridworld (an RGB gridworld's trajectory set for one
# start-goal pair, as in Figure 4: the optimal trajectory of each of reward_count sphere rewards
# plus n_noisy noisy rollouts each, scored by one random reward).
choice_sets:
  - {name: random_5, kind: random, count: 5, low: 0.0, high: 1.0}
  - {name: random_30, kind: random, count: 30, low: -1.0, high: 1.0}
  - {name: lattice_4x4, kind: lattice_paths, rows: 4, cols: 4, low: -1.0, high: 1.0}
  - {name: lattice_4x5, kind: lattice_paths, rows: 4, cols: 5, low: 0.0, high: 1.0}
  - {name: gridworld_8x8, kind: gridworld, height: 8, width: 8, n_regions: 6, detour: 4,
     reward_count: 200, n_noisy: 0, noise_scale: 0.5}

epsilon_grid:
  count: 201               # evenly spaced eps in [0, max - min], both ends included
  log_points: 12           # geometric eps towards each end, where beta grows like log(1/eps)
  log_min_fraction: 1.0e-9 # the innermost eps, as a fraction of max - min

maxent_check:
  epsilon_count: 7         # eps (evenly spaced in [low, high] * (max - min)) per choice set
  low: 0.05
  high: 0.95
  starts: 2                # random starting points of the optimizer per eps
  method: SLSQP            # SLSQP or trust-constr

tolerances:
  kl: 1.0e-5               # largest KL(optimizer || Boltzmann) accepted
  entropy: 1.0e-7          # largest entropy (nats) an optimizer may find above Boltzmann
  feasibility: 1.0e-7      # optimizer solutions violating the constraint by more are not counted
  zero_beta: 1.0e-8        # |beta (max - min)| accepted at eps = max - mean
  limit_threshold: 10.0    # beta (max - min) beyond which the innermost eps count as the limits
