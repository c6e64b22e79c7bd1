# Figure 6: misspecified meta-rationality (Appendix D.3). The human gives feedback with beta_0*,
# robots update their belief with beta_0 on a grid over [0, 10]; KL between the posteriors (top
# row) and expected regret on the held-out lava layouts (bottom row), a column per beta_0*.
#
#   make fig6   # = a Hydra multirun, one job per beta_0*, merged by the aggregator:
#   python -m pipelines.fig6 -m human.beta0_star=0,2.5,5,7.5 hydra/launcher=joblib \
#       hydra.sweep.dir=outputs/multiruns/fig6/make
#   python -m pipelines.aggregate outputs/multiruns/fig6/make --pipeline fig6
#
# A single run (`python -m pipelines.fig6`) takes human.beta0_star as a list and draws every
# column itself. On a cluster add hydra/launcher=slurm_cluster (see conf/hydra/launcher/).
defaults:
  - base
  - reward_space: circle # D-10: n angles on the unit circle, uniform prior
  - env: lava_paper     # the lava scenes and held-out layouts (conf/env/lava_paper.yaml)
  - _self_
  - experiment: null     # experiment=fig6_smoke shrinks every size for CI

reward_space:
  n: 100

human:
  # beta_0*: a number (one multirun job per value) or a list (every column in one run)
  beta0_star: [0.0, 2.5, 5.0, 7.5]
  beta_off: 1.0          # D-12: within-type rationality of the off channel
  beta_correction: 1.0   # D-12: within-type rationality of the corrections

robot:
  beta0_grid:            # the robots' beta_0: numpy.linspace(start, stop, num)
    start: 0.0
    stop: 10.0
    num: 41              # step 0.25, so every beta_0* of the paper lies on the grid
  # How a robot acts on its belief: posterior (the posterior-weighted regret of Appendix D.3),
  # map (plans with its most probable reward) or mean (the reward nearest its posterior mean).
  decision_rule: posterior

# The scenes of env.scenes on which the human gives feedback; the figure averages over them.
# Regret is measured on the layouts of env.held_out.
scenes: [every_correction_crosses_lava, a_correction_avoids_lava]
# each_scene: one feedback event per scene, each scored on its own, exactly the single-event
#   formula of Appendix D.3 (the paper's reading, the default).
# all_scenes: one human gives one event in every scene, combined by Eq. 6 (exact over the pairs
#   of answers). Not the paper's formula; see D-15 in docs/DECISIONS.md.
events: each_scene

n_ground_truths: 50       # ground truths r*, drawn without replacement from the reward space

