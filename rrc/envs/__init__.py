"""Environments: the gridworlds (:mod:`rrc.envs.gridworld`: the RGB worlds of Figure 3 and the
lava gridworld of Figures 5 and 6) and the 7-DoF arm of Figure 2 (:mod:`rrc.envs.arm`)."""
