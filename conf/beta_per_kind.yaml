# Beyond the paper: a beta per kind of feedback, inferred jointly with the reward (D-31).
#   python -m pipelines.beta_per_kind [key=value ...]
defaults:
  - base
  - reward_space: sphere
  - _self_
  - experiment: null        # experiment=beta_per_kind_smoke shrinks it for CI

reward_space:
  n: 500                    # a Fibonacci sphere of rewards in 3 features
n_ground_truths: 20         # r*, one task each
events_per_kind: 15         # feedback events of each kind, interleaved (comparison first)
kinds:                      # each kind's choice set and the human's true beta (4x apart)
  comparison:
    choices: 2              # two random trajectories
    beta: 2.0
  demonstration:
    choices: 20             # twenty random trajectories
    beta: 8.0
beta_grid:                  # the robot's grid of betas for every kind, uniform prior
  start: 0.5
  stop: 16.0
  num: 32
