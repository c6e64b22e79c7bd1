"""Your own environment: a 1-D corridor that grounds demonstrations, corrections and "off".

An environment provides what rrc.FeedbackEnvironment asks of it, only the methods its feedback
kinds need; rrc.Feedback's constructors then build each kind's choice set and grounding.
"""

import itertools

import numpy as np

import rrc

CELLS, HORIZON, START, PUDDLE = 7, 6, 3, (5,)  # a puddle at cell 5, the goal at the right end


class Corridor:
    """Trajectories are tuples of cells, one per time step, moving -1, 0 or +1 at each step."""

    def trajectory_features(self, trajectory):
        cells = np.asarray(trajectory)
        progress = (cells[-1] - cells[0]) / (CELLS - 1)           # towards the goal on the right
        wet = np.isin(cells, PUDDLE).mean()                       # time spent in the puddle
        effort = np.abs(np.diff(cells)).sum() / HORIZON           # moves made
        return np.array([progress, -wet, -effort])

    def all_trajectories(self):
        paths = []
        for moves in itertools.product((-1, 0, 1), repeat=HORIZON - 1):
            cells = START + np.concatenate([[0], np.cumsum(moves)])
            if cells.min() >= 0 and cells.max() < CELLS:
                paths.append(tuple(int(c) for c in cells))
        return paths

    def deformations(self, trajectory):
        """Corrections: the robot's trajectory with one later step moved by -1 or +1."""
        out = []
        for step, shift in itertools.product(range(1, HORIZON), (-1, 1)):
            cells = list(trajectory)
            cells[step] += shift
            steps = np.abs(np.diff(cells))
            if 0 <= cells[step] < CELLS and steps.max() <= 1:
                out.append(tuple(cells))
        return out

    def stopped(self, trajectory, time):
        return tuple(trajectory[:time]) + (trajectory[time - 1],) * (len(trajectory) - time)


env = Corridor()
rewards = rrc.fibonacci_sphere(1000)                       # [reward, (progress, -wet, -effort)]
true_reward = np.array([0.8, 0.6, 0.1]) / np.linalg.norm([0.8, 0.6, 0.1])
human = rrc.RationalHuman(true_reward)                     # answers as the true reward says
robot = (3, 4, 5, 5, 6, 6)                                 # the robot wades through the puddle

queries = [
    rrc.Feedback.demonstration(env, beta=10.0),
    rrc.Feedback.correction(env, robot, beta=10.0),
    rrc.Feedback.off(env, robot, stop_time=2, beta=10.0),
]
belief = rrc.GridBelief.uniform(rewards)
for query in queries:                                      # an unanswered Feedback is a query
    answered = human(query)                                # ... the human answers it
    belief = belief.update(answered)
    print(f"{answered.kind:13s} answer {answered.answer:3d} of {answered.n_choices:3d} choices")

mean = belief.mean()                                       # sum_r b(r) r, not normalized
angle = np.degrees(np.arccos(mean @ true_reward / np.linalg.norm(mean)))
print(f"posterior mean {np.round(mean / np.linalg.norm(mean), 2)}, {angle:.1f} deg from the truth")
