# The mutual information between the reward and the answer (Appendix C), in nats; rewards
# lighter than min_weight leave its sums (0 is exact)
_target_: rrc.selection.InformationGain
min_weight: ${oc.select:..min_weight,0.0}   # 0 (exact), or the min_weight next to it
