# @package _global_
# The full figure runs in seconds (about 100 optimizations), so the smoke run keeps the paper's
# sizes: shorter trajectories or optimizations would give other pools, for which the scenes were
# not searched (conf/fig2.yaml). It pins the pool to the smallest size of the search's range.
optimizer:
  pool_thetas: 6
