# Figure 3: the eight RGB gridworlds with their start-goal pairs, training and held out.
#   python -m pipelines.fig3 [key=value ...]
defaults:
  - base
  - env: rgb_worlds
  - _self_
  - experiment: null        # experiment=fig3_smoke shrinks the worlds for CI
