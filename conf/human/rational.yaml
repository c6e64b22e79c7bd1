# A perfectly rational human (Eq. 1 at beta = +inf); the pipeline gives the reward r*
_target_: rrc.learning.RationalHuman
_partial_: true
