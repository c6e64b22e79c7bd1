"""Numerical edge cases: KL with underflowing mass, epsilon(beta) without cancellation, and the
tie rule of the beta = +/-inf limit (its own scale per option; one rule in the whole library)."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.special import logsumexp

from rrc import meta
from rrc.belief import GridBelief, kl_divergence
from rrc.choice import (
    TIE_TOLERANCE,
    beta_from_epsilon,
    choice_probabilities,
    epsilon_from_beta,
    log_choice_probabilities,
)
from rrc.feedback import Feedback
from rrc.selection.kernels import comparison_counts, optimal_indicator

# --- KL: mass below exp's underflow where q has none ------------------------------------------

UNDERFLOW_P = np.array([0.0, -800.0])
RULED_OUT_Q = np.array([0.0, -np.inf])


def test_kl_of_underflowing_mass_where_q_has_none_is_inf():
    assert kl_divergence(UNDERFLOW_P, RULED_OUT_Q) == np.inf


def test_belief_kl_of_underflowing_mass_where_q_has_none_is_inf():
    assert GridBelief(UNDERFLOW_P).kl(GridBelief(RULED_OUT_Q)) == np.inf


def test_expected_kl_over_answers_of_underflowing_mass_is_inf():
    # One true reward, one answer of frequency 1; posteriors (reward, answer).
    frequencies = np.ones((1, 1))
    kl = meta.expected_kl_over_answers(frequencies, UNDERFLOW_P[:, None], RULED_OUT_Q[:, None])
    assert kl.shape == (1,)
    assert kl[0] == np.inf


def _log_distributions(draw, n):
    """A normalized log-distribution over n points: entries down to -2000 (exp underflows), -inf."""
    entries = draw(st.lists(
        st.one_of(st.floats(-2000.0, 0.0), st.just(-np.inf)), min_size=n, max_size=n))
    log_weights = np.array(entries)
    assume((log_weights > -np.inf).any())
    return log_weights - logsumexp(log_weights)


@st.composite
def distribution_pairs(draw):
    n = draw(st.integers(1, 6))
    return _log_distributions(draw, n), _log_distributions(draw, n)


@settings(deadline=None)
@given(distribution_pairs())
def test_kl_is_in_zero_to_inf_and_inf_exactly_when_q_misses_mass(pair):
    log_p, log_q = pair
    divergence = kl_divergence(log_p, log_q)
    assert not np.isnan(divergence)
    assert 0.0 <= divergence <= np.inf
    misses_mass = ((log_p > -np.inf) & (log_q == -np.inf)).any()
    assert (divergence == np.inf) == misses_mass
    assert GridBelief(log_p).kl(GridBelief(log_q)) == divergence


@settings(deadline=None)
@given(st.lists(distribution_pairs(), min_size=1, max_size=3),
       st.lists(st.floats(0.0, 1.0), min_size=3, max_size=3))
def test_expected_kl_over_answers_is_the_frequency_weighted_kl(pairs, weights):
    n = len(pairs[0][0])
    pairs = [pair for pair in pairs if len(pair[0]) == n]
    log_p = np.stack([p for p, _ in pairs], axis=-1)  # (reward, answer)
    log_q = np.stack([q for _, q in pairs], axis=-1)
    frequencies = np.array(weights[: len(pairs)])[None, :]  # (true_reward = 1, answer)
    expected = sum(
        weight * kl_divergence(p, q) for weight, (p, q) in zip(frequencies[0], pairs, strict=True)
        if weight > 0
    )
    kl = meta.expected_kl_over_answers(frequencies, log_p, log_q)
    assert not np.isnan(kl).any()
    if expected == np.inf:
        assert kl[0] == np.inf
    else:
        # kl_divergence clips a rounding residue below 0 (p == q up to an ulp) to 0; the
        # expected KL keeps it, within 1e-12.
        assert kl[0] == pytest.approx(expected, rel=1e-12, abs=1e-12)


# --- epsilon(beta): no cancellation, in [0, max - min], a round trip --------------------------


def test_epsilon_of_large_values_close_together_keeps_its_digits():
    values = np.array([1e8, 1e8 + 0.1])
    gap = values[1] - values[0]  # exact (Sterbenz), the stored difference
    # Only the lower value falls short: eps = gap * P(low) = gap / (1 + exp(100 gap)).
    reference = gap / (1.0 + math.exp(100.0 * gap))
    assert epsilon_from_beta(values, 100.0) == pytest.approx(reference, rel=1e-12)


def test_epsilon_at_infinite_beta_is_exactly_zero_and_round_trips():
    values = np.array([5.0] * 7 + [0.0])
    epsilon = epsilon_from_beta(values, np.inf)
    assert epsilon == 0.0
    assert beta_from_epsilon(values, epsilon) == np.inf
    assert epsilon_from_beta(values, -np.inf) == 5.0


ROUND_TRIP_BETA = 1e-6
"""The round trip's stated tolerance: ``beta_from_epsilon(v, epsilon_from_beta(v, b))`` is b to
``ROUND_TRIP_BETA * (1 + |b| span) / span`` (span = max - min) where ``|b| span <= 20``, and at
every beta its epsilon is the original epsilon to ``ROUND_TRIP_EPSILON * span``."""
ROUND_TRIP_EPSILON = 1e-12


@st.composite
def satisficing_problems(draw):
    """Values with |v| up to 1e8 around a centre, spans from 1e-3 to 1e3, and a unit beta."""
    n = draw(st.integers(2, 7))
    centre = draw(st.floats(-1e8, 1e8))
    span = draw(st.floats(1e-3, 1e3))
    offsets = draw(st.lists(st.floats(0.0, 1.0), min_size=n, max_size=n))
    values = centre + span * np.array(offsets)
    assume(values.max() > values.min())
    # outside the band where the beta = +/-inf limit ties every option (rrc.choice.TIE_TOLERANCE):
    # inside it epsilon_from_beta(v, -inf) spreads over the tied options by design, so an epsilon
    # of max - min, reached only at -inf, does not come back from its beta
    assume(values.max() - values.min() > 10 * TIE_TOLERANCE * np.abs(values).max())
    unit_beta = draw(st.one_of(st.floats(-40.0, 40.0), st.sampled_from([-np.inf, np.inf])))
    return values, unit_beta / (values.max() - values.min())


@settings(deadline=None, max_examples=200)
@given(satisficing_problems())
def test_epsilon_lies_in_zero_to_span_and_round_trips(problem):
    values, beta = problem
    span = values.max() - values.min()
    epsilon = epsilon_from_beta(values, beta)
    assert 0.0 <= epsilon <= span
    recovered = beta_from_epsilon(values, epsilon)
    assert abs(epsilon_from_beta(values, recovered) - epsilon) <= ROUND_TRIP_EPSILON * span
    if abs(beta) * span <= 20:
        assert abs(recovered - beta) * span <= ROUND_TRIP_BETA * (1 + abs(beta) * span)


# --- the tie rule at beta = +/-inf ------------------------------------------------------------


def test_an_unrelated_large_option_does_not_widen_the_tie_band():
    # The worst two, 0.5 and 0.4999, differ far beyond 1e-9 of their own scale.
    np.testing.assert_array_equal(choice_probabilities([1e9, 0.5, 0.4999], -np.inf), [0, 0, 1])
    np.testing.assert_array_equal(choice_probabilities([-1e9, 0.5, 0.4999], np.inf), [0, 1, 0])


def test_infinite_beta_is_the_limit_of_large_beta_outside_the_tie_band():
    values = np.array([1.0, 1.0 + 1e-7])  # a gap 100 times the band
    np.testing.assert_array_equal(choice_probabilities(values, 1e13), [0, 1])
    np.testing.assert_array_equal(choice_probabilities(values, np.inf), [0, 1])


def test_inside_the_tie_band_infinite_beta_shares_the_mass():
    # The documented exception (TIE_TOLERANCE's docstring): 1e-10 is inside the band of 1e-9.
    np.testing.assert_array_equal(choice_probabilities([1.0, 1.0 + 1e-10], np.inf), [0.5, 0.5])


def _tied(values, sign):
    return log_choice_probabilities(values, sign * np.inf) > -np.inf


magnitudes = st.one_of(st.floats(-10.0, 10.0), st.floats(-1e12, 1e12))


@st.composite
def rows_with_near_ties(draw):
    """Rows mixing scales, with some entries nudged by a few tie tolerances off another."""
    base = draw(st.lists(magnitudes, min_size=1, max_size=5))
    nudged = [
        value * (1 + draw(st.sampled_from([-3, -1, -0.5, 0, 0.5, 1, 3])) * TIE_TOLERANCE)
        for value in draw(st.lists(st.sampled_from(base), max_size=3))
    ]
    return np.array(base + nudged)


@settings(deadline=None, max_examples=300)
@given(rows_with_near_ties(), magnitudes, st.sampled_from([1.0, -1.0]), st.booleans())
def test_no_option_that_is_not_the_best_changes_which_others_are_tied(row, extra, sign, blocked):
    assume(sign * extra <= (sign * row).max())
    grown = np.append(row, extra)
    if blocked:  # an unreachable option changes nothing either
        grown = np.append(grown, -np.inf)
    np.testing.assert_array_equal(_tied(grown, sign)[: row.size], _tied(row, sign))


@settings(deadline=None, max_examples=300)
@given(rows_with_near_ties(), st.sampled_from([1.0, -1.0]))
def test_infinite_beta_agrees_with_large_finite_beta_outside_the_tie_band(row, sign):
    best = (sign * row).max()
    gaps = best - sign * row
    band = TIE_TOLERANCE * np.maximum(abs(best), np.abs(row))
    # Rows with no option inside the band (or at its edge) other than the best value itself.
    assume(np.all((gaps == 0) | (gaps > 2 * band)))
    beta = sign * np.inf
    smallest_gap = gaps[gaps > 0].min() if (gaps > 0).any() else 1.0
    assume(smallest_gap > 1e-280)  # so that a finite beta makes beta * gap large
    large = sign * 50.0 / smallest_gap
    np.testing.assert_allclose(
        choice_probabilities(row, large), choice_probabilities(row, beta), rtol=0, atol=1e-20)


# --- one tie rule: the constraint likelihood, optimal_indicator and comparison_counts ---------


@st.composite
def scaled_choice_sets(draw):
    """One-feature rewards and trajectories, so every value is a single product (no summation
    order can differ between a full matrix and a sub-matrix) and near-ties occur at all scales."""
    features = draw(st.lists(st.sampled_from(
        [1.0, 1.0 + 3e-10, 1.0 + 2e-9, 1.0 - 5e-10, 2.0, -1.0, 1e6, 1e6 + 1e-4]),
        min_size=2, max_size=5))
    rewards = draw(st.lists(st.one_of(st.floats(-1e3, 1e3), st.floats(-1e10, 1e10)),
                            min_size=1, max_size=6))
    return np.array(rewards)[:, None], np.array(features)[:, None]


@settings(deadline=None, max_examples=200)
@given(scaled_choice_sets())
def test_selection_tie_rule_equals_the_constraint_likelihoods_sets(problem):
    rewards, features = problem
    values = rewards @ features.T  # (reward, trajectory)
    demonstration = Feedback("demonstration", features, beta=np.inf)
    for trajectory in range(features.shape[0]):
        kept = demonstration.log_likelihood(rewards, answer=trajectory) > -np.inf
        np.testing.assert_array_equal(optimal_indicator(values)[:, trajectory], kept)
    counts = comparison_counts(values)
    for i in range(features.shape[0]):
        for j in range(features.shape[0]):
            comparison = Feedback("comparison", features[[i, j]], beta=np.inf)
            kept = comparison.log_likelihood(rewards, answer=0) > -np.inf
            assert counts[i, j] == kept.sum()


@settings(deadline=None)
@given(arrays(float, st.tuples(st.integers(1, 4), st.integers(2, 5)), elements=magnitudes))
def test_tie_rule_is_symmetric_under_negation(values):
    np.testing.assert_array_equal(_tied(values, 1.0), _tied(-values, -1.0))
