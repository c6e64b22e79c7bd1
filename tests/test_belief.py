"""Beliefs (log-weights), feasible sets (masks) and the belief protocol they share with the
particle belief, against Bayes' rule and brute force; misuse is a clear error."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rrc import ParticleBelief
from rrc.belief import BeliefProtocol, FeasibleSet, GridBelief, kl_divergence
from rrc.feedback import Feedback
from rrc.reward_space import fibonacci_sphere
from rrc.selection import InformationGain, QueryBatch, best_query


def with_zeros(draw_vector, zero_mask):
    return np.where(zero_mask, -np.inf, draw_vector)


@st.composite
def beliefs(draw, size=None):
    n = size if size is not None else draw(st.integers(1, 30))
    log_weights = draw(arrays(float, n, elements=st.floats(-30, 30)))
    zeros = draw(arrays(bool, n))
    zeros[draw(st.integers(0, n - 1))] = False
    return GridBelief.from_log_weights(with_zeros(log_weights, zeros))


@settings(deadline=None)
@given(beliefs())
def test_belief_is_normalized(belief):
    assert np.isclose(belief.probabilities.sum(), 1.0)
    assert len(belief) == belief.log_weights.size


@settings(deadline=None)
@given(st.data())
def test_condition_is_bayes_rule(data):
    belief = data.draw(beliefs())
    n = len(belief)
    log_likelihood = data.draw(arrays(float, n, elements=st.floats(-30.0, 0.0)))
    impossible = data.draw(arrays(bool, n))
    log_likelihood = np.where(impossible, -np.inf, log_likelihood)
    posterior_unnormalized = belief.probabilities * np.exp(log_likelihood)
    if posterior_unnormalized.sum() == 0:
        with pytest.raises(ValueError, match="no mass"):
            belief.condition(log_likelihood)
        return
    posterior = belief.condition(log_likelihood)
    expected = posterior_unnormalized / posterior_unnormalized.sum()
    assert np.allclose(posterior.probabilities, expected, atol=1e-12)
    assert np.all(posterior.probabilities[impossible] == 0.0)


@settings(deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.0, 0.5, 4.0, np.inf, -2.0]))
def test_update_is_bayes_rule_with_the_feedbacks_own_beta(seed, beta):
    rng = np.random.default_rng(seed)
    rewards = fibonacci_sphere(40)
    prior = GridBelief.from_log_weights(rng.normal(size=40), rewards)
    feedback = Feedback("comparison", rng.normal(size=(3, 3)), answer=int(rng.integers(3)),
                        beta=beta)
    likelihood = np.exp(feedback.log_likelihood(rewards))
    evidence = prior.probabilities @ likelihood
    if evidence == 0:  # beta = inf and an answer that no reward of the grid makes the best
        with pytest.raises(ValueError, match="the update leaves no mass"):
            prior.update(feedback)
        return
    expected = prior.probabilities * likelihood / evidence
    posterior = prior.update(feedback)
    np.testing.assert_allclose(posterior.probabilities, expected, rtol=0, atol=1e-12)
    assert posterior.rewards is prior.rewards  # the same rewards, shared


@settings(deadline=None)
@given(beliefs())
def test_kl_with_itself_is_zero(belief):
    assert belief.kl(belief) == pytest.approx(0.0, abs=1e-12)


@settings(deadline=None)
@given(st.integers(1, 20).flatmap(lambda n: st.tuples(beliefs(n), beliefs(n))))
def test_kl_is_non_negative_and_matches_the_definition(pair):
    first, second = pair
    divergence = first.kl(second)
    assert divergence >= 0
    p, q = first.probabilities, second.probabilities
    if np.any((p > 0) & (q == 0)):
        assert divergence == np.inf
    else:
        support = p > 0
        direct = np.sum(p[support] * np.log(p[support] / q[support]))
        assert np.isclose(divergence, direct, rtol=1e-9, atol=1e-9)


def test_kl_divergence_is_batched_and_handles_zero_probabilities():
    with np.errstate(divide="ignore"):
        log_p = np.log(np.array([[1.0, 0.0], [0.5, 0.5], [0.0, 1.0]]))
        log_q = np.log(np.array([[0.5, 0.5], [1.0, 0.0], [0.0, 1.0]]))
    divergence = kl_divergence(log_p, log_q)
    assert divergence.shape == (3,)
    assert np.isclose(divergence[0], np.log(2.0))
    assert divergence[1] == np.inf
    assert divergence[2] == 0.0


@settings(deadline=None)
@given(beliefs())
def test_entropy_matches_the_definition_and_bounds(belief):
    p = belief.probabilities
    support = p > 0
    assert np.isclose(belief.entropy(), -np.sum(p[support] * np.log(p[support])), atol=1e-12)
    assert -1e-12 <= belief.entropy() <= np.log(support.sum()) + 1e-9


@settings(deadline=None)
@given(st.integers(1, 50))
def test_uniform_belief(n):
    belief = GridBelief.uniform(n)
    assert np.allclose(belief.probabilities, 1.0 / n)
    assert np.isclose(belief.entropy(), np.log(n))


@settings(deadline=None)
@given(beliefs())
def test_expectation_is_the_weighted_sum(belief):
    n = len(belief)
    quantity = np.arange(n * 6, dtype=float).reshape(n, 2, 3)
    expected = np.einsum("r,rij->ij", belief.probabilities, quantity)
    assert np.allclose(belief.expectation(quantity), expected)
    assert np.isclose(belief.expectation(np.arange(n, dtype=float)),
                      belief.probabilities @ np.arange(n))


def test_expectation_skips_rewards_without_mass():
    belief = GridBelief.from_log_weights(np.array([0.0, -np.inf]))
    assert belief.expectation(np.array([2.0, np.inf])) == 2.0


def test_belief_is_immutable_and_validated():
    belief = GridBelief.uniform(3)
    with pytest.raises(ValueError):
        belief.log_weights[0] = 0.0
    rewards = fibonacci_sphere(3)
    over_rewards = GridBelief.uniform(rewards)
    with pytest.raises(ValueError):
        over_rewards.rewards[0, 0] = 5.0
    rewards[0, 0] = 5.0  # the belief holds its own copy
    assert over_rewards.rewards[0, 0] != 5.0
    with pytest.raises(ValueError, match="rewards"):
        GridBelief(np.full(3, -np.log(3)), np.ones((4, 3)))
    with pytest.raises(ValueError, match="normalized"):
        GridBelief(np.zeros(3))
    with pytest.raises(ValueError, match="nan"):
        GridBelief.from_log_weights(np.array([0.0, np.nan]))
    with pytest.raises(ValueError, match="mass"):
        GridBelief.from_log_weights(np.array([-np.inf, -np.inf]))
    with pytest.raises(ValueError, match="integer >= 1"):
        GridBelief.uniform(0)


@settings(deadline=None)
@given(st.data())
def test_feasible_set_constrain_count_volume(data):
    n = data.draw(st.integers(1, 40))
    start = data.draw(arrays(bool, n))
    start[data.draw(st.integers(0, n - 1))] = True  # a feasible set keeps some reward
    keep = data.draw(arrays(bool, n))
    expected = [bool(start[i] and keep[i]) for i in range(n)]
    if not any(expected):
        with pytest.raises(ValueError, match="keeps no reward"):
            FeasibleSet(start).constrain(keep)
        return
    constrained = FeasibleSet(start).constrain(keep)
    assert constrained.mask.tolist() == expected
    assert constrained.count == sum(expected)
    assert constrained.volume == pytest.approx(sum(expected) / n)


@settings(deadline=None)
@given(st.data())
def test_feasible_set_diameter_against_all_pairs(data):
    n = data.draw(st.integers(1, 25))
    points = data.draw(arrays(float, (n, 3), elements=st.floats(-3, 3)))
    mask = data.draw(arrays(bool, n))
    mask[data.draw(st.integers(0, n - 1))] = True
    kept = [points[i] for i in range(n) if mask[i]]
    brute_force = max(
        (float(np.linalg.norm(a - b)) for a, b in itertools.combinations(kept, 2)), default=0.0
    )
    assert FeasibleSet(mask).diameter(points) == pytest.approx(brute_force, abs=1e-12)
    assert FeasibleSet(mask, points).diameter() == pytest.approx(brute_force, abs=1e-12)


def test_full_feasible_set_and_its_belief():
    feasible = FeasibleSet.full(4)
    assert feasible.count == 4 and feasible.volume == 1.0
    narrowed = feasible.constrain(np.array([True, False, True, False]))
    assert np.allclose(narrowed.as_belief().probabilities, [0.5, 0.0, 0.5, 0.0])
    with pytest.raises(ValueError, match="boolean"):
        FeasibleSet(np.array([1, 0]))
    with pytest.raises(ValueError, match="shape"):
        feasible.constrain(np.zeros(3, dtype=bool))
    with pytest.raises(ValueError, match="keeps no reward"):
        FeasibleSet(np.zeros(4, dtype=bool))


def test_feasible_set_update_is_the_constraint_whatever_the_beta():
    rewards = fibonacci_sphere(50)
    soft = Feedback("comparison", np.eye(3)[:2], answer=1, beta=0.5)
    feasible = FeasibleSet.full(rewards).update(soft)
    kept = soft.log_likelihood(rewards, beta=np.inf) > -np.inf
    np.testing.assert_array_equal(feasible.mask, kept)
    np.testing.assert_array_equal(feasible.mask, rewards[:, 1] >= rewards[:, 0])


# --- misuse is a clear error ----------------------------------------------------------------

ANSWERED = Feedback("comparison", np.eye(3)[:2], answer=0, beta=2.0)


def test_constrain_takes_a_boolean_mask_not_a_log_likelihood():
    feasible = FeasibleSet.full(fibonacci_sphere(4))
    with pytest.raises(TypeError, match=r"^keep:.*boolean mask") as error:
        feasible.constrain(np.array([0.0, -np.inf, -1.0, -np.inf]))
    assert "update(feedback)" in str(error.value)
    with pytest.raises(ValueError, match="keeps no reward"):
        feasible.constrain(np.zeros(4, dtype=bool))
    narrowed = feasible.constrain(np.array([True, False, False, False]))
    with pytest.raises(ValueError, match="keeps no reward"):
        narrowed.constrain(np.array([False, True, True, True]))  # nothing kept in common


@pytest.mark.parametrize(("build", "lower_level"), [
    (lambda rewards: GridBelief.uniform(rewards), "condition"),
    (lambda rewards: FeasibleSet.full(rewards), "constrain"),
])
def test_update_takes_answered_feedback(build, lower_level):
    rewards = fibonacci_sphere(20)
    belief = build(rewards)
    with pytest.raises(TypeError, match=r"^feedback:") as error:
        belief.update(ANSWERED.log_likelihood(rewards))
    assert lower_level in str(error.value)  # points at the lower-level form for an array
    with pytest.raises(ValueError, match=r"^feedback:.*no answer"):
        belief.update(Feedback("comparison", np.eye(3)[:2], beta=2.0))
    with pytest.raises(ValueError, match=r"^belief:.*no rewards"):
        build(20).update(ANSWERED)  # built over a count: no rewards to read feedback with
    assert type(belief.update(ANSWERED)) is type(belief)


def test_particle_update_takes_answered_feedback():
    belief = ParticleBelief.uniform(50, 3, np.random.default_rng(0))
    with pytest.raises(TypeError, match=r"^feedback:"):
        belief.update(ANSWERED.log_likelihood(belief.particles))
    with pytest.raises(ValueError, match=r"^feedback:.*no answer"):
        belief.update(Feedback("comparison", np.eye(3)[:2], beta=2.0))


def test_kl_divergence_rejects_plus_infinity():
    # +inf is no log-probability; KL(+inf, +inf) used to be nan.
    with pytest.raises(ValueError, match="log_p"):
        kl_divergence(np.array([np.inf, 0.0]), np.array([np.inf, 0.0]))
    with pytest.raises(ValueError, match="log_q"):
        kl_divergence(np.array([0.0, -np.inf]), np.array([np.inf, 0.0]))
    with pytest.raises(ValueError, match="log_p"):
        kl_divergence(np.array([np.nan, 0.0]), np.array([0.0, 0.0]))


# --- one belief protocol ----------------------------------------------------------------------

PROTOCOL_REWARDS = fibonacci_sphere(200)
BELIEFS = {
    "grid": lambda: GridBelief.uniform(PROTOCOL_REWARDS),
    "feasible": lambda: FeasibleSet.full(PROTOCOL_REWARDS),
    "particles": lambda: ParticleBelief.uniform(200, 3, np.random.default_rng(1)),
}


def protocol_feedback():
    rng = np.random.default_rng(2)
    return [
        Feedback("comparison", rng.normal(size=(2, 3)), answer=0, beta=3.0),
        Feedback("comparison", rng.normal(size=(2, 3)), answer=1, beta=np.inf),
        Feedback("demonstration", rng.normal(size=(4, 3)), answer=2, beta=5.0),
    ]


def check_protocol(belief):
    assert isinstance(belief, BeliefProtocol)
    probabilities = belief.probabilities
    rewards = belief.rewards
    assert probabilities.shape == (len(belief),) == (len(rewards),)
    assert probabilities.sum() == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_array_equal(belief.weights, probabilities)
    kept, weights = belief.support()
    np.testing.assert_array_equal(kept, probabilities > 0)
    assert weights.sum() == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(weights, probabilities[kept], rtol=1e-12, atol=0)
    np.testing.assert_allclose(belief.mean(), probabilities @ rewards, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(belief.map(), rewards[np.argmax(probabilities)])
    has_mass = probabilities[probabilities > 0]
    assert belief.entropy() == pytest.approx(-np.sum(has_mass * np.log(has_mass)), abs=1e-12)


@pytest.mark.parametrize("name", BELIEFS)
def test_every_belief_follows_the_protocol(name):
    belief = BELIEFS[name]()
    check_protocol(belief)
    feedback = protocol_feedback()
    for item in feedback:
        updated = belief.update(item)
        assert type(updated) is type(belief)
        assert updated.hard == belief.hard == (name == "feasible")
        check_protocol(updated)
        if name != "particles":  # particles move, so their weights' entropy may grow back
            assert updated.entropy() < belief.entropy() + 1e-12
        belief = updated
    # The beta = +inf comparison ruled rewards out: the ones with weight all satisfy it.
    constraint = feedback[1].log_likelihood(belief.rewards, beta=np.inf) > -np.inf
    assert constraint[belief.probabilities > 0].all()
    if name != "particles":  # (the particles were resampled among those that satisfy it)
        assert not constraint.all()


def test_a_feasible_set_and_its_belief_choose_the_same_query():
    feasible = FeasibleSet.full(PROTOCOL_REWARDS)
    for feedback in protocol_feedback()[:2]:
        feasible = feasible.update(feedback)
    as_belief = feasible.as_belief()
    np.testing.assert_array_equal(as_belief.probabilities, feasible.probabilities)
    trajectories = np.random.default_rng(3).normal(size=(12, 3))
    candidates = [QueryBatch.comparisons(trajectories, beta=3.0),
                  QueryBatch.demonstration(trajectories, beta=3.0)]
    on_set = best_query(candidates, feasible, InformationGain())
    on_belief = best_query(candidates, as_belief, InformationGain())
    assert (on_set.query.kind, on_set.query.shown) == (on_belief.query.kind,
                                                        on_belief.query.shown)
    assert on_set.score == on_belief.score > 0


def test_belief_is_kept_as_the_grid_beliefs_former_name():
    import rrc
    from rrc import belief

    assert rrc.Belief is rrc.GridBelief is belief.Belief is belief.GridBelief
    rewards = np.eye(3)
    built = rrc.Belief.uniform(rewards)
    assert isinstance(built, rrc.GridBelief) and np.allclose(built.probabilities, 1 / 3)
    assert "Belief" in rrc.__all__ and "GridBelief" in rrc.__all__
