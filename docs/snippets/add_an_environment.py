"""A new environment: a robot picks its speed at each of four steps.

It grounds comparisons and demonstrations (a trajectory set), corrections and turning the robot
off (the FeedbackEnvironment methods), and for active selection it is a QuerySet: the candidate
queries of those kinds around the robot's current plan. docs/howto/add-an-environment.md
explains each step.
"""

import itertools

import numpy as np

import rrc

SPEEDS, STEPS = (0, 1, 2), 4


# --8<-- [start:environment]
class SpeedProfiles:
    """Trajectories are tuples of speeds, one per step; features (distance, -energy, -jerk)."""

    def __init__(self):
        self.trajectories = list(itertools.product(SPEEDS, repeat=STEPS))
        self.features = np.stack([self.trajectory_features(t) for t in self.trajectories])

    # -- rrc.FeedbackEnvironment: the methods of the kinds it grounds --

    def trajectory_features(self, trajectory):
        speeds = np.asarray(trajectory, dtype=float)
        return np.array([speeds.sum() / 8, -np.square(speeds).sum() / 16,
                         -np.abs(np.diff(speeds)).sum() / 6])

    def all_trajectories(self):
        return self.trajectories

    def deformations(self, trajectory):
        """Corrections: one step one speed faster or slower."""
        changed = []
        for step, change in itertools.product(range(STEPS), (-1, 1)):
            speeds = list(trajectory)
            speeds[step] += change
            if speeds[step] in SPEEDS:
                changed.append(tuple(speeds))
        return changed

    def stopped(self, trajectory, time):
        return tuple(trajectory[:time]) + (0,) * (STEPS - time)

    # -- rrc.selection.QuerySet: `features` above, and the queries of the other kinds --

    def robot_trajectory(self, belief):
        """The robot's plan: the best trajectory under the posterior-mean reward."""
        return self.trajectories[int(np.argmax(self.features @ belief.mean()))]

    def queries(self, kind, belief, beta):
        robot = self.robot_trajectory(belief)
        if kind == "correction":
            return [rrc.Feedback.correction(self, robot, beta=beta)]
        if kind == "off":
            return [rrc.Feedback.off(self, robot, stop_time=time, beta=beta)
                    for time in range(1, STEPS)]
        raise ValueError(f"kinds: {kind!r} is not grounded by SpeedProfiles; allowed: "
                         "comparison, demonstration, correction, off")
# --8<-- [end:environment]


# --8<-- [start:learn]
env = SpeedProfiles()
assert isinstance(env, rrc.selection.QuerySet)
rewards = rrc.fibonacci_sphere(500)                       # [reward, (distance, -energy, -jerk)]
true_reward = np.array([0.8, 0.5, 0.3]) / np.linalg.norm([0.8, 0.5, 0.3])
human = rrc.BoltzmannHuman(true_reward, beta=10.0, rng=np.random.default_rng(0))


def select(belief):
    candidates = rrc.candidate_queries([env], ["comparison", "demonstration", "correction",
                                               "off"], belief, beta=10.0, max_candidates=12)
    return rrc.best_query(candidates, belief, rrc.InformationGain())


run = rrc.active_learning(rrc.GridBelief.uniform(rewards), select, human, iterations=6,
                          measure=lambda belief: {"entropy": belief.entropy()})
for record in run.records:
    print(f"{record['iteration']}  {record['feedback']:13s}  entropy {record['entropy']:.2f}")
# --8<-- [end:learn]
assert run.records[-1]["entropy"] < run.records[0]["entropy"]
