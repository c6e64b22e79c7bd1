# A Boltzmann-rational human (Eq. 1) with rationality beta; the pipeline gives r* and the
# seeded generator of the task. Placed next to a `beta` (Figure 4's soft.beta), it takes that
# one: the human is as rational as the robot assumes.
_target_: rrc.learning.BoltzmannHuman
_partial_: true
beta: ${oc.select:..beta,5.0}
