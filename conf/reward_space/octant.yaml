# n points of the unit sphere with every coordinate >= 0 (Figure 2's cost weights)
_target_: rrc.reward_space.octant
n: 1371
