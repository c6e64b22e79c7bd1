# n points of the Fibonacci sphere: the whole unit sphere in 3-D (D-8)
_target_: rrc.reward_space.fibonacci_sphere
n: 1000
