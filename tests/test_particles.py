"""The particle belief: Eq. 6 weights, resampling and moves that keep the posterior."""

from __future__ import annotations

import numpy as np
import pytest

import rrc
from rrc import Feedback, ParticleBelief


def angle_degrees(a: np.ndarray, b: np.ndarray) -> float:
    cosine = a @ b / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))))


def comparisons_answered(true_reward, n, features, rng, beta):
    human = rrc.BoltzmannHuman(true_reward, beta, rng)
    queries = []
    for _ in range(n):
        query = Feedback("comparison", rng.normal(size=(2, features)), beta=beta)
        queries.append(human(query))
    return queries


def test_weights_follow_eq_6_until_the_ess_drops():
    rng = np.random.default_rng(0)
    belief = ParticleBelief.uniform(400, 3, rng, ess_threshold=1e-6)  # never move
    feedback = Feedback("comparison", np.eye(3)[:2], answer=0, beta=2.0)
    updated = belief.update(feedback)
    expected = feedback.log_likelihood(belief.particles)
    expected -= np.log(np.exp(expected).sum())
    np.testing.assert_allclose(updated.log_weights, expected, atol=1e-12)
    assert updated.moves == 0 and np.array_equal(updated.particles, belief.particles)
    assert np.isclose(updated.probabilities.sum(), 1.0)


def test_moves_target_the_posterior_on_the_circle():
    """On the circle the exact posterior is a fine grid away: the moved particles match it."""
    rng = np.random.default_rng(1)
    true_reward = np.array([np.cos(0.7), np.sin(0.7)])
    feedback = comparisons_answered(true_reward, 25, 2, rng, beta=3.0)
    grid = rrc.circle(20_000)
    log_posterior = sum(item.log_likelihood(grid) for item in feedback)
    weights = np.exp(log_posterior - log_posterior.max())
    exact_mean = weights @ grid / weights.sum()
    belief = ParticleBelief.uniform(2000, 2, np.random.default_rng(2))
    for item in feedback:
        belief = belief.update(item)
    assert belief.moves >= 1 and 0.05 < belief.acceptance < 1.0
    estimate = belief.expectation(belief.particles)
    assert angle_degrees(estimate, exact_mean) < 2.0
    assert abs(np.linalg.norm(estimate) - np.linalg.norm(exact_mean)) < 0.03  # the spread too


def test_particles_keep_the_true_rewards_neighbourhood_in_8_features():
    rng = np.random.default_rng(3)
    true_reward = rrc.sphere_samples(1, 8, rng)[0]
    feedback = comparisons_answered(true_reward, 60, 8, rng, beta=10.0)
    particles = ParticleBelief.uniform(1000, 8, np.random.default_rng(4))
    grid_points = rrc.sphere_samples(1000, 8, np.random.default_rng(4))
    grid = rrc.GridBelief.uniform(grid_points)
    for item in feedback:
        particles = particles.update(item)
        grid = grid.update(item)
    particle_angle = angle_degrees(particles.mean(), true_reward)
    grid_angle = angle_degrees(grid.mean(), true_reward)
    assert particles.moves > 0
    assert particle_angle < 20.0
    assert particle_angle < grid_angle  # the fixed grid has run out of resolution


def test_feedback_that_rules_out_every_particle_is_an_error():
    points = np.abs(rrc.sphere_samples(50, 2, np.random.default_rng(0))) + [1e-3, 0.0]
    belief = ParticleBelief(points / np.linalg.norm(points, axis=1, keepdims=True),
                            np.zeros(50), np.random.default_rng(1))
    # Every particle has a positive first weight, so it prefers trajectory 1: answer 0 is
    # impossible for a perfectly rational human.
    impossible = Feedback("comparison", np.array([[0.0, 0.0], [1.0, 0.0]]), answer=0,
                          beta=np.inf)
    with pytest.raises(ValueError, match="rules out every particle"):
        belief.update(impossible)
    with pytest.raises(ValueError, match="no answer"):
        belief.update(Feedback("comparison", np.eye(2)))


def test_the_loop_learns_with_a_particle_belief():
    rng = np.random.default_rng(5)
    true_reward = rrc.sphere_samples(1, 4, rng)[0]
    trajectories = rng.normal(size=(12, 4))
    batch = rrc.selection.QueryBatch.comparisons(trajectories, beta=8.0)

    def select(belief):
        return rrc.selection.best_query([batch], belief, rrc.selection.InformationGain())

    run = rrc.active_learning(ParticleBelief.uniform(600, 4, np.random.default_rng(6)), select,
                              rrc.BoltzmannHuman(true_reward, 8.0, rng), iterations=15,
                              measure=lambda b: {"angle": angle_degrees(b.mean(), true_reward)})
    angles = [record["angle"] for record in run.records]
    assert len(run.feedback) == 15 and angles[-1] < 35.0 and angles[-1] < angles[1]
    assert all(isinstance(belief, ParticleBelief) for belief in run.beliefs)
    assert all(record["score"] > 0 for record in run.records[1:])  # information gains


_UNIT = np.eye(3)


@pytest.mark.parametrize(("arguments", "options", "error", "message"), [
    ((np.zeros((0, 3)), np.zeros(0)), {}, ValueError, "particles: got shape (0, 3)"),
    ((np.ones(3), np.zeros(3)), {}, ValueError, "particles: got shape (3,)"),
    ((np.full((3, 3), np.nan), np.zeros(3)), {}, ValueError, "particles: got a non-finite"),
    ((2 * _UNIT, np.zeros(3)), {}, ValueError, "particles: got rows of norm 2 to 2; allowed: unit"),
    ((_UNIT, np.zeros(2)), {}, ValueError, "log_weights: got shape (2,); allowed: (3,)"),
    ((_UNIT, np.full(3, -np.inf)), {}, ValueError, "log_weights: got nan, +inf or only -inf"),
    ((_UNIT, np.array([0.0, np.nan, 0.0])), {}, ValueError, "log_weights: got nan"),
    ((_UNIT, np.zeros(3)), {"ess_threshold": 0.0}, ValueError, "ess_threshold: got 0.0; allowed"),
    ((_UNIT, np.zeros(3)), {"ess_threshold": True}, ValueError, "ess_threshold: got True"),
    ((_UNIT, np.zeros(3)), {"mh_steps": 2.5}, ValueError, "mh_steps: got 2.5; allowed: an int"),
    ((_UNIT, np.zeros(3)), {"mh_steps": -1}, ValueError, "mh_steps: got -1; allowed: an integer"),
    ((_UNIT, np.zeros(3)), {"min_step": 0}, ValueError, "min_step: got 0; allowed: a number > 0"),
    ((_UNIT, np.zeros(3)), {"min_step": np.inf}, ValueError, "min_step: got inf"),
])
def test_a_bad_particle_belief_is_one_line_naming_the_argument(arguments, options, error,
                                                               message):
    with pytest.raises(error) as caught:
        ParticleBelief(*arguments, np.random.default_rng(0), **options)
    assert str(caught.value).startswith(message) and "\n" not in str(caught.value)


def test_a_bad_rng_or_size_of_a_uniform_particle_belief_is_one_line():
    with pytest.raises(TypeError, match=r"^rng: got RandomState; allowed: a numpy.random.Gen"):
        ParticleBelief.uniform(10, 3, np.random.RandomState(0))
    with pytest.raises(TypeError, match=r"^rng: got int"):
        ParticleBelief(_UNIT, np.zeros(3), 0)
    for n, dimension, name in ((0, 3, "n"), (10, 0, "dimension"), (2.0, 3, "n"),
                               (10, True, "dimension")):
        with pytest.raises(ValueError, match=rf"^{name}: got .*; allowed: an integer >= 1$"):
            ParticleBelief.uniform(n, dimension, np.random.default_rng(0))
    # a norm off by rounding is a unit vector; weights of -inf are allowed beside finite ones
    nearly = _UNIT * (1 + 1e-9)
    belief = ParticleBelief(nearly, np.array([0.0, -np.inf, 0.0]), np.random.default_rng(0))
    assert np.allclose(belief.probabilities, [0.5, 0.0, 0.5])


def test_the_same_update_of_one_belief_gives_the_same_particles():
    belief = ParticleBelief.uniform(300, 3, np.random.default_rng(4), ess_threshold=1.0)
    sharp = Feedback("comparison", np.eye(3)[:2], answer=0, beta=30.0)
    state = belief.rng.bit_generator.state
    first, second = belief.update(sharp), belief.update(sharp)
    assert first.moves == second.moves == 1  # both resampled and moved
    np.testing.assert_array_equal(first.particles, second.particles)
    np.testing.assert_array_equal(first.log_weights, second.log_weights)
    assert first.rng is not belief.rng and belief.rng.bit_generator.state == state
    # a generator given to the update is the one it draws from
    given = [belief.update(sharp, rng=np.random.default_rng(9)) for _ in range(2)]
    np.testing.assert_array_equal(given[0].particles, given[1].particles)
    assert not np.array_equal(given[0].particles, first.particles)
    # a chain of updates stays reproducible, and its streams differ from step to step
    chain = [belief]
    for _ in range(3):
        chain.append(chain[-1].update(sharp))
    again = belief.update(sharp).update(sharp).update(sharp)
    np.testing.assert_array_equal(chain[-1].particles, again.particles)
    assert not np.array_equal(chain[1].particles, chain[2].particles)
