# Figure 5: meta-choice in the lava gridworld, the naive robot against the metareasoning robot
# (Appendix D.2). `python -m pipelines.fig5 [key=value ...]`, `make fig5`.
defaults:
  - base
  - reward_space: circle # D-10: rewards are n angles on the unit circle, uniform prior
  - env: lava_paper     # the lava scenes and held-out layouts (conf/env/lava_paper.yaml)
  - _self_
  - experiment: null     # experiment=fig5_smoke shrinks every size for CI

# The whole computation is a fraction of a second of numpy: worker processes would only add their
# start-up time, so Figure 5 runs its tasks in-process unless n_jobs is given.
n_jobs: 1

reward_space:
  n: 100

human:
  beta_off: 1.0          # D-12: within-type rationality of the off channel {off, continue}
  beta_correction: 1.0   # D-12: within-type rationality of the corrections

# The x-axis of the regret panel: the robots' beta_0, at which the human answers too (the
# metareasoning robot knows it; Figure 6 lifts that). numpy.linspace(start, stop, num); start
# must be 0, where the two robots must agree.
robot:
  beta0_grid:
    start: 0.0
    stop: 10.0
    num: 21
  # How the robots act on their belief when regret is measured: posterior (the regret weighted
  # by the posterior, Appendix D.3's formula), map (plan with the most probable reward) or mean
  # (with the reward nearest the posterior-mean reward); rrc.misspecification.decision_weights.
  decision_rule: posterior

# Ground truths r* for the regret panel: null averages over every reward of the space (the
# paper's sum over r* in R), a list of angles in degrees over the nearest rewards.
ground_truth_angles_deg: null
ground_truths_per_task: 25   # the ground truths of one run_tasks task (changes speed, not results)

belief:                  # the middle panels: the belief after the feedback the human gives
  beta0: 10.0            # with this beta_0 (the paper's 10), naive and metareasoning
  true_angle_deg: -60.0  # r*: likes the goal, dislikes lava more (-w_lava > 5/6 w_goal)

claims:
  tolerance: 1.0e-9      # slack of "equal", "<=" and "non-decreasing" on the mean regrets
