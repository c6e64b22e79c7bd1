"""Quickstart: learn a reward from three kinds of feedback, then ask the next best query.

Your trajectories are feature vectors phi(xi) (here: speed, comfort, safety); a reward is a weight
vector w, r(xi) = w . phi(xi). Every kind of feedback is a choice among grounded choices (Eq. 1).
"""

import numpy as np

import rrc

rng = np.random.default_rng(0)
rewards = rrc.fibonacci_sphere(2000)                  # candidate reward weights [reward, feature]
trajectories = rng.uniform(0.0, 1.0, size=(30, 3))    # your trajectories' features [xi, feature]
robot = trajectories[0]                               # the trajectory the robot was executing

feedback = [
    # "I prefer trajectory 4 over trajectory 7"
    rrc.Feedback("comparison", trajectories[[4, 7]], answer=0, beta=5.0),
    # the human demonstrated trajectory 12 out of all 30
    rrc.Feedback("demonstration", trajectories, answer=12, beta=5.0),
    # the human switched the robot off: stopping halfway (half the features) beat continuing
    rrc.Feedback("off", np.stack([0.5 * robot, robot]), answer=0, beta=5.0,
                 labels=("off", "continue")),
]
belief = rrc.GridBelief.uniform(rewards)                  # a belief holds its rewards
for answer in feedback:                               # Eq. 6: independent evidence multiplies
    belief = belief.update(answer)

top = np.argsort(-belief.probabilities)[:3]
for index in top:
    print(f"reward {np.round(rewards[index], 2)}: posterior {belief.probabilities[index]:.4f}")

# The next query, of any kind: the candidate with the largest information gain.
candidates = [rrc.QueryBatch.comparisons(trajectories, beta=5.0),
              rrc.QueryBatch.demonstration(trajectories, beta=5.0),
              rrc.Feedback("off", np.stack([0.5 * robot, robot]), beta=5.0)]
query, gain = rrc.best_query(candidates, belief, rrc.InformationGain())
print(f"next: a {query.kind} over choices {query.shown[:8]}, gain {gain:.3f} nats")
