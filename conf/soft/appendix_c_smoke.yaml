# Figure 4's soft variant at the smoke preset's sizes (experiment=fig4_smoke picks it)
defaults:
  - appendix_c
  - _self_

n_ground_truths: 3
max_candidates: 6
