# A particle belief on the unit sphere (rrc.ParticleBelief): n particles that are resampled and
# moved (Metropolis-Hastings) when the effective sample size falls below ess_threshold * n.
# The pipeline gives the number of features and the seeded generator.
_target_: rrc.particles.ParticleBelief.uniform
_partial_: true
n: 500
ess_threshold: 0.5
mh_steps: 10
