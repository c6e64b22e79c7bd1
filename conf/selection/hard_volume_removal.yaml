# Volume removal with hard constraints (Figure 4): the worst case for the kinds listed, the
# expected remaining volume for the others
_target_: rrc.selection.HardVolumeRemoval
worst_case_kinds: [comparison]
