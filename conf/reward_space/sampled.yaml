# n points drawn uniformly from the unit sphere in `dimension` dimensions; the pipeline gives
# the random generator (from the run's seed), so the points depend on `seed` only
_target_: rrc.reward_space.sphere_samples
_partial_: true
n: 1000
dimension: 3
