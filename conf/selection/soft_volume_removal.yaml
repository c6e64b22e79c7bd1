# The expected volume removed by a soft update, 1 - sum_c P(c)^2
_target_: rrc.selection.SoftVolumeRemoval
min_weight: ${oc.select:..min_weight,0.0}   # 0 (exact), or the min_weight next to it
