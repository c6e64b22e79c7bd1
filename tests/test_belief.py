"""Beliefs (log-weights) and feasible sets (masks) against Bayes' rule and brute force."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rrc.belief import Belief, FeasibleSet, kl_divergence


def with_zeros(draw_vector, zero_mask):
    return np.where(zero_mask, -np.inf, draw_vector)


@st.composite
def beliefs(draw, size=None):
    n = size if size is not None else draw(st.integers(1, 30))
    log_weights = draw(arrays(float, n, elements=st.floats(-30, 30)))
    zeros = draw(arrays(bool, n))
    zeros[draw(st.integers(0, n - 1))] = False
    return Belief.from_log_weights(with_zeros(log_weights, zeros))


@settings(deadline=None)
@given(beliefs())
def test_belief_is_normalized(belief):
    assert np.isclose(belief.probabilities.sum(), 1.0)
    assert len(belief) == belief.log_weights.size


@settings(deadline=None)
@given(st.data())
def test_update_is_bayes_rule(data):
    belief = data.draw(beliefs())
    n = len(belief)
    log_likelihood = data.draw(arrays(float, n, elements=st.floats(-30.0, 0.0)))
    impossible = data.draw(arrays(bool, n))
    log_likelihood = np.where(impossible, -np.inf, log_likelihood)
    posterior_unnormalized = belief.probabilities * np.exp(log_likelihood)
    if posterior_unnormalized.sum() == 0:
        with pytest.raises(ValueError, match="no mass"):
            belief.update(log_likelihood)
        return
    posterior = belief.update(log_likelihood)
    expected = posterior_unnormalized / posterior_unnormalized.sum()
    assert np.allclose(posterior.probabilities, expected, atol=1e-12)
    assert np.all(posterior.probabilities[impossible] == 0.0)


def test_update_that_leaves_no_mass_is_a_clear_error():
    belief = Belief.from_log_weights(np.array([0.0, -np.inf, 0.0]))
    with pytest.raises(ValueError, match="no mass"):
        belief.update(np.array([-np.inf, 0.0, -np.inf]))
    with pytest.raises(ValueError, match="shape"):
        belief.update(np.zeros(4))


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
    belief = Belief.uniform(n)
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
    belief = Belief.from_log_weights(np.array([0.0, -np.inf]))
    assert belief.expectation(np.array([2.0, np.inf])) == 2.0


def test_belief_is_immutable_and_validated():
    belief = Belief.uniform(3)
    with pytest.raises(ValueError):
        belief.log_weights[0] = 0.0
    with pytest.raises(ValueError, match="normalized"):
        Belief(np.zeros(3))
    with pytest.raises(ValueError, match="nan"):
        Belief.from_log_weights(np.array([0.0, np.nan]))
    with pytest.raises(ValueError, match="no mass"):
        Belief.from_log_weights(np.array([-np.inf, -np.inf]))
    with pytest.raises(ValueError, match="integer >= 1"):
        Belief.uniform(0)


@settings(deadline=None)
@given(st.data())
def test_feasible_set_constrain_count_volume(data):
    n = data.draw(st.integers(1, 40))
    start = data.draw(arrays(bool, n))
    kept_by_likelihood = data.draw(arrays(bool, n))
    log_likelihood = np.where(kept_by_likelihood, data.draw(st.floats(-5, 0)), -np.inf)
    constrained = FeasibleSet(start).constrain(log_likelihood)
    expected = [start[i] and kept_by_likelihood[i] for i in range(n)]
    assert constrained.mask.tolist() == expected
    assert constrained.count == sum(expected)
    assert constrained.volume == pytest.approx(sum(expected) / n)


@settings(deadline=None)
@given(st.data())
def test_feasible_set_diameter_against_all_pairs(data):
    n = data.draw(st.integers(1, 25))
    points = data.draw(arrays(float, (n, 3), elements=st.floats(-3, 3)))
    mask = data.draw(arrays(bool, n))
    kept = [points[i] for i in range(n) if mask[i]]
    brute_force = max(
        (float(np.linalg.norm(a - b)) for a, b in itertools.combinations(kept, 2)), default=0.0
    )
    assert FeasibleSet(mask).diameter(points) == pytest.approx(brute_force, abs=1e-12)


def test_full_feasible_set_and_its_belief():
    feasible = FeasibleSet.full(4)
    assert feasible.count == 4 and feasible.volume == 1.0
    narrowed = feasible.constrain(np.array([0.0, -np.inf, -1.0, -np.inf]))
    assert np.allclose(narrowed.as_belief().probabilities, [0.5, 0.0, 0.5, 0.0])
    with pytest.raises(ValueError, match="boolean"):
        FeasibleSet(np.array([1, 0]))
    with pytest.raises(ValueError, match="shape"):
        feasible.constrain(np.zeros(3))
