# A Boltzmann-rational human (Eq. 1) with rationality beta; the pipeline gives r* and the
# seeded generator of the task
_target_: rrc.learning.BoltzmannHuman
_partial_: true
beta: 5.0
