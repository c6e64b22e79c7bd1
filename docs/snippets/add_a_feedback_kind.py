"""A new kind of feedback: the human points at the door the robot should take.

The choice set is the doors; a door's grounding is uniform over the routes through it (a
stochastic grounding, as language's), so its feature vector is the mean of those routes'.
docs/howto/add-a-feedback-kind.md explains each step; the checks below are the tests to write.
"""

import numpy as np

import rrc

# --8<-- [start:environment]
ROUTES = {  # features of each route: (speed, -crowding, -noise)
    "left door": [[0.9, -0.1, -0.3], [0.8, -0.2, -0.2]],
    "middle door": [[0.5, -0.8, -0.6], [0.6, -0.9, -0.5]],
    "right door": [[0.2, -0.4, -0.9]],
}


class Room:
    """An environment: routes are (door, index) pairs; it provides the method the kind needs."""

    def trajectory_features(self, route):
        door, index = route
        return np.array(ROUTES[door][index])

    def trajectories_through(self, door):
        return [(door, index) for index in range(len(ROUTES[door]))]
# --8<-- [end:environment]


# --8<-- [start:constructor]
def pointing(env, doors, answer=None, beta=1.0) -> rrc.Feedback:
    """C = the doors; psi(door) uniform over ``env.trajectories_through(door)``."""
    features = np.stack([
        np.mean([env.trajectory_features(route) for route in env.trajectories_through(door)],
                axis=0)
        for door in doors
    ])
    return rrc.Feedback("custom", features, answer, beta, labels=tuple(doors))
# --8<-- [end:constructor]


# --8<-- [start:checks]
rewards = rrc.fibonacci_sphere(500)
doors = list(ROUTES)
pointed = pointing(Room(), doors, answer=0, beta=5.0)       # "take the left door"

# beta = 0: a random pointer says nothing about the reward.
assert np.allclose(pointed.log_likelihood(rewards, beta=0.0), np.log(1 / len(doors)))

# beta = +inf: the constraint. Against a plain reference, the rewards for which the left
# door's expected return is the best:
values = rewards @ pointed.choice_features.T                # values[reward, door]
kept = values[:, 0] >= values.max(axis=1)
assert np.array_equal(pointed.log_likelihood(rewards, beta=np.inf) > -np.inf, kept)

# Every belief reads it, softly (its own beta) or as a constraint:
soft = rrc.GridBelief.uniform(rewards).update(pointed)
hard = rrc.FeasibleSet.full(rewards).update(pointed)
assert soft.entropy() < np.log(len(rewards)) and hard.count == kept.sum()

# Unanswered, it is a query that competes with every other kind:
candidates = [pointing(Room(), doors, beta=5.0),
              rrc.Feedback("comparison", np.array(ROUTES["left door"]), beta=5.0)]
query, gain = rrc.best_query(candidates, soft, rrc.InformationGain())
print(f"kept {hard.count} of {len(rewards)} rewards; next: {query.kind}, gain {gain:.3f} nats")
# --8<-- [end:checks]


# --8<-- [start:register]
import tempfile  # noqa: E402  (the section stands on its own in the how-to)

from rrc.io import FeedbackRecord, read_feedback, write_feedback  # noqa: E402


@rrc.register_model
class Hesitant:
    """Eq. 1, except that with probability ``lapse`` the human points at random."""

    name = "hesitant"

    def __init__(self, lapse):
        self.lapse = lapse

    def n_answers(self, n_choices):
        return n_choices

    def log_probabilities(self, values, beta):
        chosen = rrc.choice_probabilities(values, beta)
        return np.log((1 - self.lapse) * chosen + self.lapse / values.shape[-1])

    def labels(self, n_choices):
        return tuple(map(str, range(n_choices)))


rrc.register_kind("pointing", Hesitant, grounding="uniform over the routes through the door",
                  form="pick")  # a "pointing" feedback answers by Hesitant
said = rrc.Feedback("pointing", pointed.choice_features, answer=0, beta=5.0,
                    labels=tuple(doors), model=Hesitant(0.1))
belief = rrc.GridBelief.uniform(rewards).update(said)           # read through Hesitant
assert np.allclose(belief.log_weights, rrc.GridBelief.uniform(rewards).update(
    rrc.Feedback("custom", said.choice_features, 0, 5.0, model=Hesitant(0.1))).log_weights)
path = f"{tempfile.mkdtemp()}/session.jsonl"
write_feedback(path, FeedbackRecord(said))
[record] = read_feedback(path)
assert record.feedback.kind == "pointing" and record.feedback.model.lapse == 0.1
assert np.array_equal(record.feedback.log_likelihood(rewards), said.log_likelihood(rewards))
replayed = rrc.GridBelief.uniform(rewards).update(record.feedback)
assert np.array_equal(replayed.log_weights, belief.log_weights)
assert rrc.kinds.kind_spec("pointing").json == ("hesitant",)
# --8<-- [end:register]


# --8<-- [start:refusals]
try:
    rrc.Feedback("pointing", pointed.choice_features, answer=0)     # Eq. 1, not Hesitant
except ValueError as error:
    assert str(error).startswith("pointing: model: got Choice()")
else:
    raise AssertionError("the misuse passed silently")
try:
    rrc.Feedback("rating", pointed.choice_features, answer=0, model=Hesitant(0.1))
except ValueError as error:
    assert str(error).startswith("rating: model: got") and "pointing" in str(error)
else:
    raise AssertionError("the misuse passed silently")
# --8<-- [end:refusals]
