# A uniform random score per candidate: the baseline (the pipeline gives the seeded generator)
_target_: rrc.selection.RandomScorer
_partial_: true
