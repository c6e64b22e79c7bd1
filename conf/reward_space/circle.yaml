# n angles evenly spaced on the unit circle, in 2-D (D-10)
_target_: rrc.reward_space.circle
n: 100
