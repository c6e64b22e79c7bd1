# Figure 6 across lava scenes: the beta_0* = 0 regret change and the KL of one feedback event on
# random scenes (rrc.envs.gridworld.lava.random_scene), the committed scenes of env.scenes marked.
#   make fig6_scenes   # = a Hydra multirun over generator.corrections, merged by the aggregator:
#   python -m pipelines.fig6_scenes -m generator.corrections=2,3,5 hydra/launcher=joblib \
#       n_jobs=1 hydra.sweep.dir=outputs/multiruns/fig6_scenes/make
#   python -m pipelines.aggregate outputs/multiruns/fig6_scenes/make --pipeline fig6_scenes
defaults:
  - base
  - reward_space: circle # D-10: n angles on the unit circle, uniform prior
  - env: lava_paper     # the lava scenes and held-out layouts (conf/env/lava_paper.yaml)
  - _self_
  - experiment: null     # experiment=fig6_scenes_smoke shrinks every size for CI

# A scene is a few milliseconds of numpy: the scenes run in-process unless n_jobs is given.
n_jobs: 1

reward_space:
  n: 100

human:
  beta0_star: 0.0        # the column of Figure 6 whose regret claim is in question
  beta_off: 1.0          # D-12
  beta_correction: 1.0   # D-12

robot:
  beta0_grid:            # the robots' beta_0: numpy.linspace(start, stop, num); the claims
    start: 0.0           # compare the first and the last
    stop: 10.0
    num: 5
  decision_rules: [posterior, map, mean]   # rrc.misspecification.DECISION_RULES, all scored

generator:               # rrc.envs.gridworld.lava.random_scene; scene i draws from the i-th task stream
  n_scenes: 40
  corrections: [2, 3, 5] # k: a list (one run) or a number (make fig6_scenes: a job per k)
  rows: {low: 5, high: 7}
  cols: {low: 7, high: 9}
  spur_probability: 0.3  # each lava column extends to the top (bottom) edge with this chance

n_ground_truths: 50      # the same r* as Figure 6 (drawn from the seed's root stream)
