"""Every feedback type of Table 1 on a five-state chain whose features can be checked by hand.

The chain: positions 0..4, the robot starts at 0 and moves -1, 0 or +1 per step (clipped) for
three steps, so a trajectory is a tuple of four positions. Features of a trajectory (or segment):
``[final position, visits to the hazard at 2, number of moves]``.
"""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rrc
from rrc.choice import TIE_TOLERANCE
from rrc.feedback import KINDS, Feedback
from rrc.reward_space import fibonacci_sphere

HAZARD = 2
LAST = 4
HORIZON = 4


def chain_features(trajectory):
    final = trajectory[-1]
    hazard_visits = sum(1 for state in trajectory if state == HAZARD)
    moves = sum(1 for a, b in itertools.pairwise(trajectory) if a != b)
    return [float(final), float(hazard_visits), float(moves)]


def valid(trajectory):
    return all(0 <= s <= LAST for s in trajectory) and all(
        abs(a - b) <= 1 for a, b in itertools.pairwise(trajectory)
    )


class Chain:
    """The FeedbackEnvironment of the tests."""

    def trajectory_features(self, trajectory):
        return np.array(chain_features(trajectory))

    def all_trajectories(self):
        found = set()
        for steps in itertools.product((-1, 0, 1), repeat=HORIZON - 1):
            states = [0]
            for step in steps:
                states.append(min(max(states[-1] + step, 0), LAST))
            found.add(tuple(states))
        return sorted(found)

    def deformations(self, trajectory):
        deformed = [tuple(trajectory)]
        for index in range(1, len(trajectory)):
            for shift in (-1, 1):
                candidate = list(trajectory)
                candidate[index] += shift
                if valid(candidate):
                    deformed.append(tuple(candidate))
        return deformed

    def stopped(self, trajectory, time):
        return tuple(trajectory[: time + 1]) + (trajectory[time],) * (len(trajectory) - time - 1)

    def trajectories_for(self, utterance):
        rules = {
            "go far": lambda t: t[-1] >= 3,
            "avoid the hazard": lambda t: HAZARD not in t,
            "stay home": lambda t: t[-1] == 0,
        }
        return [t for t in self.all_trajectories() if rules[utterance](t)]

    def optimal_trajectory(self, reward):
        trajectories = self.all_trajectories()
        returns = [float(np.dot(reward, chain_features(t))) for t in trajectories]
        return trajectories[int(np.argmax(returns))]

    def trajectories_ending_in(self, state):
        return [t for t in self.all_trajectories() if t[-1] == state]


ENV = Chain()
ROBOT = (0, 1, 2, 3)
REWARDS = fibonacci_sphere(60)
PROXIES = fibonacci_sphere(12)


def mean_of(trajectories):
    columns = list(zip(*(chain_features(t) for t in trajectories), strict=True))
    return [sum(column) / len(trajectories) for column in columns]


def cases():
    """(feedback, grounding features computed by hand in plain Python) for all ten types."""
    comparison_set = [(0, 1, 2, 3), (0, 0, 0, 0), (0, 1, 1, 1)]
    every = ENV.all_trajectories()
    yield Feedback.comparison(ENV, comparison_set, answer=2), [
        chain_features(t) for t in comparison_set
    ]
    yield Feedback.demonstration(ENV, answer=every.index((0, 1, 2, 3))), [
        chain_features(t) for t in every
    ]
    # One waypoint of (0, 1, 1, 2) moved by one; (0,2,1,2), (0,1,0,2), (0,1,1,3) jump by two.
    deformed = [(0, 1, 1, 2), (0, 0, 1, 2), (0, 1, 2, 2), (0, 1, 1, 1)]
    yield Feedback.correction(ENV, (0, 1, 1, 2), answer=2), [chain_features(t) for t in deformed]
    yield Feedback.improvement(ENV, (0, 1, 1, 1), ROBOT), [
        chain_features((0, 1, 1, 1)), chain_features(ROBOT)
    ]
    yield Feedback.off(ENV, ROBOT, stop_time=1, answer=0), [
        chain_features((0, 1, 1, 1)), chain_features(ROBOT)
    ]
    utterances = ["go far", "avoid the hazard", "stay home"]
    groundings = [
        [t for t in every if t[-1] >= 3],
        [t for t in every if 2 not in t],
        [t for t in every if t[-1] == 0],
    ]
    yield Feedback.language(ENV, utterances, answer=1), [mean_of(g) for g in groundings]
    proxy_groundings = []
    for proxy in PROXIES:
        returns = [sum(w * f for w, f in zip(proxy, chain_features(t), strict=True))
                   for t in every]
        proxy_groundings.append(chain_features(every[returns.index(max(returns))]))
    yield Feedback.proxy_reward(ENV, PROXIES, answer=3), proxy_groundings
    expected = [(0, 0, 0, 0), (0, 1, 1, 1)]
    yield Feedback.reward_punishment(ENV, ROBOT, expected, sign=-1), [
        chain_features(ROBOT), mean_of(expected)
    ]
    states = [0, 1, 2, 3]
    yield Feedback.initial_state(ENV, states, answer=2), [
        mean_of([t for t in every if t[-1] == s]) for s in states
    ]
    yield Feedback.credit_assignment(ENV, ROBOT, length=2, answer=1), [
        chain_features(ROBOT[i : i + 2]) for i in range(3)
    ]


CASES = list(cases())
IDS = [feedback.kind for feedback, _ in CASES]


TABLE_1 = ("comparison", "demonstration", "correction", "improvement", "off", "language",
           "proxy_reward", "reward_punishment", "initial_state", "credit_assignment")


def test_all_ten_types_are_covered():
    assert sorted(IDS) == sorted(TABLE_1) and set(TABLE_1) < set(KINDS)


@pytest.mark.parametrize(("feedback", "reference"), CASES, ids=IDS)
def test_grounding_features_match_the_hand_computed_ones(feedback, reference):
    assert np.allclose(feedback.choice_features, np.array(reference))


@pytest.mark.parametrize(("feedback", "reference"), CASES, ids=IDS)
@pytest.mark.parametrize("beta", [-np.inf, -3.0, 0.0, 0.5, 4.0, 1e4, np.inf])
def test_likelihood_sums_to_one_over_the_choice_set(feedback, reference, beta):
    total = sum(
        np.exp(feedback.log_likelihood(REWARDS, answer=answer, beta=beta))
        for answer in range(feedback.n_choices)
    )
    assert np.allclose(total, 1.0)


@pytest.mark.parametrize(("feedback", "reference"), CASES, ids=IDS)
def test_beta_zero_is_uniform(feedback, reference):
    log_likelihood = feedback.log_likelihood(REWARDS, beta=0.0)
    assert np.allclose(log_likelihood, -np.log(feedback.n_choices))


@pytest.mark.parametrize(("feedback", "reference"), CASES, ids=IDS)
def test_hard_likelihood_is_the_constraint_set(feedback, reference):
    hard = feedback.log_likelihood(REWARDS, beta=np.inf)
    # The cases are chosen so the constraint keeps some rewards and removes others.
    assert 0 < (hard > -np.inf).sum() < len(REWARDS)
    for reward, log_likelihood in zip(REWARDS, hard, strict=True):
        returns = [sum(w * f for w, f in zip(reward, features, strict=True))
                   for features in reference]
        best = max(returns)

        def tied(value, best=best):  # TIE_TOLERANCE's rule, at the option's own scale
            return best - value <= TIE_TOLERANCE * max(abs(best), abs(value))

        satisfied = tied(returns[feedback.answer])
        assert (log_likelihood > -np.inf) == satisfied
        if satisfied:
            assert np.isclose(log_likelihood, -np.log(sum(map(tied, returns))))


@pytest.mark.parametrize(("feedback", "reference"), CASES, ids=IDS)
def test_soft_likelihood_is_eq_1(feedback, reference):
    beta = 1.7
    for reward, log_likelihood in zip(
        REWARDS[:10], feedback.log_likelihood(REWARDS[:10], beta=beta), strict=True
    ):
        returns = np.array([np.dot(reward, features) for features in reference])
        weights = np.exp(beta * returns)
        assert np.isclose(np.exp(log_likelihood), weights[feedback.answer] / weights.sum())


@settings(deadline=None)
@given(st.integers(0, len(REWARDS) - 1))
def test_a_rational_demonstration_satisfies_its_own_constraint(index):
    reward = REWARDS[index]
    every = ENV.all_trajectories()
    demonstration = Feedback.demonstration(
        ENV, answer=every.index(ENV.optimal_trajectory(reward)), beta=np.inf
    )
    assert demonstration.log_likelihood(reward[None])[0] > -np.inf


def test_each_proxy_is_consistent_with_itself():
    feedback = Feedback.proxy_reward(ENV, PROXIES)
    for index, proxy in enumerate(PROXIES):
        assert feedback.log_likelihood(proxy[None], answer=index, beta=np.inf)[0] > -np.inf


def test_off_grounds_to_the_held_trajectory_and_labels():
    feedback = Feedback.off(ENV, ROBOT, stop_time=2)
    assert feedback.labels == ("off", "continue")
    assert feedback.choice_features[0].tolist() == chain_features((0, 1, 2, 2))


def test_reward_punishment_signs_and_weights():
    expected = [(0, 0, 0, 0), (0, 1, 1, 1)]
    assert Feedback.reward_punishment(ENV, ROBOT, expected, sign=1).answer == 0
    assert Feedback.reward_punishment(ENV, ROBOT, expected, sign=-1).answer == 1
    weighted = Feedback.reward_punishment(ENV, ROBOT, expected, weights=np.array([3.0, 1.0]))
    assert np.allclose(weighted.choice_features[1], [0.25, 0.0, 0.25])
    with pytest.raises(ValueError, match="sign"):
        Feedback.reward_punishment(ENV, ROBOT, expected, sign=0)
    with pytest.raises(ValueError, match="weights"):
        Feedback.reward_punishment(ENV, ROBOT, expected, weights=np.array([-1.0, 1.0]))


def test_credit_assignment_segments():
    feedback = Feedback.credit_assignment(ENV, ROBOT, length=4)
    assert feedback.n_choices == 1
    assert Feedback.credit_assignment(ENV, ROBOT, length=1).n_choices == len(ROBOT)
    for bad in (0, 5, 2.0):
        with pytest.raises(ValueError, match="length"):
            Feedback.credit_assignment(ENV, ROBOT, length=bad)


def test_sample_answer_is_rational_at_infinite_beta_and_seeded():
    feedback = Feedback.comparison(ENV, [(0, 1, 2, 3), (0, 0, 0, 0), (0, 1, 1, 1)])
    reward = np.array([1.0, 0.0, 0.0])  # prefers the farthest final position
    rng = np.random.default_rng(0)
    assert all(feedback.sample_answer(reward, rng, beta=np.inf) == 0 for _ in range(20))
    first = [feedback.sample_answer(reward, np.random.default_rng(5)) for _ in range(3)]
    assert len(set(first)) == 1
    assert feedback.answered(2).answer == 2


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: Feedback("wish", np.ones((2, 3))), "unknown feedback kind"),
        (lambda: Feedback("custom", np.ones(3)), "matrix"),
        (lambda: Feedback("custom", np.ones((2, 3)), answer=2),
         "answer: got 2; allowed: an answer's index 0..1"),
        (lambda: Feedback("custom", np.ones((2, 3)), answer=1.0), "an answer's index"),
        (lambda: Feedback("custom", np.ones((2, 3)), beta=np.nan), "beta"),
        (lambda: Feedback.comparison(ENV, [(0, 1, 2, 3)]), "at least 2"),
        (lambda: Feedback.language(ENV, []), "at least one choice"),
        (lambda: Feedback("custom", np.ones((2, 3))).log_likelihood(REWARDS), "no answer"),
        (lambda: Feedback("custom", np.ones((2, 3)), answer=0).values(np.ones((4, 2))),
         "rewards: got shape"),
    ],
)
def test_bad_input_is_a_clear_error(build, message):
    with pytest.raises(ValueError, match=message):
        build()


@pytest.mark.parametrize("beta", ["abc", [1, 2], np.array([1.0, 2.0]), None, True])
def test_a_beta_that_is_not_a_real_number_is_a_type_error(beta):
    with pytest.raises(TypeError, match=r"^custom: beta: got .*allowed: a number") as error:
        Feedback("custom", np.ones((2, 3)), beta=beta)
    assert "\n" not in str(error.value)


@pytest.mark.parametrize(("build", "message"), [
    (lambda: rrc.BoltzmannHuman(np.ones(3), np.inf, np.random.default_rng(0)),
     r"^beta: got inf; allowed: a finite number$"),
    (lambda: rrc.BoltzmannHuman(np.ones(3), "5", np.random.default_rng(0)), r"^beta: got '5'"),
    (lambda: rrc.Feedback("custom", np.ones((2, 3)), beta=-np.inf), None),
])
def test_one_check_for_every_beta(build, message):
    """check_beta's rules: a Boltzmann human's beta is finite (a perfectly rational one is
    RationalHuman), a feedback's may be +-inf (the constraint and its anti-rational mirror)."""
    if message is None:
        assert build().beta == -np.inf
        return
    with pytest.raises((TypeError, ValueError), match=message):
        build()


def test_beta_nan_is_a_value_error_and_numbers_become_floats():
    with pytest.raises(ValueError, match=r"^custom: beta: got nan"):
        Feedback("custom", np.ones((2, 3)), beta=np.nan)
    for beta, expected in ((2, 2.0), (np.float32(0.5), 0.5), (-np.inf, -np.inf)):
        feedback = Feedback("custom", np.ones((2, 3)), beta=beta)
        assert type(feedback.beta) is float and feedback.beta == expected
