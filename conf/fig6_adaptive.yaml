# Beyond the paper: a robot that infers the human's beta_0 (jointly with the reward, on the
# grid) from a sequence of one human's feedback, against the fixed-beta_0 robots of Figure 6.
#   python -m pipelines.fig6_adaptive [key=value ...]      (make fig6_adaptive)
defaults:
  - base
  - reward_space: circle # D-10: n angles on the unit circle, uniform prior
  - env: lava_paper     # the lava scenes and held-out layouts (conf/env/lava_paper.yaml)
  - _self_
  - experiment: null     # experiment=fig6_adaptive_smoke shrinks every size for CI

reward_space:
  n: 100

human:
  beta0_star: [0.0, 2.5, 5.0, 7.5]   # beta_0*: one column each
  beta_off: 1.0          # D-12
  beta_correction: 1.0   # D-12

robot:
  beta0_grid:            # the fixed robots' beta_0, and the support of the inferring robot's
    start: 0.0           # uniform prior over beta_0: numpy.linspace(start, stop, num)
    stop: 10.0
    num: 41

# The human's feedback events: these scenes of env.scenes in turn, feedback_rounds times
# (independent events, Eq. 6), so 2 x 4 = 8 events by default. Regret: env.held_out.
scenes: [every_correction_crosses_lava, a_correction_avoids_lava]
feedback_rounds: 4
# The concentration table (the posterior over beta_0) follows a longer sequence of the same
# human: these many rounds (2 x 16 = 32 events); its first feedback_rounds are the answers the
# robots' regret uses.
concentration_rounds: 16

n_ground_truths: 50       # the same r* as fig6 (drawn from the seed's root stream)
n_sequences: 30          # simulated answer sequences per (beta_0*, r*), shared by all robots
