# The expected volume removed by a soft update, 1 - sum_c P(c)^2
_target_: rrc.selection.SoftVolumeRemoval
min_weight: 0.0
