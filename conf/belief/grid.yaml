# A belief on the grid of the reward space (rrc.GridBelief): log-weights over its rewards, Eq. 6.
# The pipeline gives the rewards (reward_space).
_target_: rrc.belief.GridBelief.uniform
_partial_: true
