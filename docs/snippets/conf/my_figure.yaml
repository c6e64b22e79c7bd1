# An example figure: how fast a soft belief concentrates under comparisons, for each beta.
#   python -m pipelines.my_figure [key=value ...]
defaults:
  - base
  - reward_space: sphere   # n points of the Fibonacci sphere (D-8)
  - _self_
  - experiment: null       # experiment=my_figure_smoke shrinks every size for CI

betas: [1.0, 5.0, 20.0]    # the human's and the belief's rationality: one curve each
n_ground_truths: 20        # r* per beta, drawn from the seed
iterations: 10             # comparisons answered per run
n_trajectories: 30         # the trajectory set of a run, every pair a candidate
