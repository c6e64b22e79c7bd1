"""Bounded scores: single-precision bounds on comparison gains, and best_query's pruning.

- comparison_gain_bounds holds every pair's exact gain (comparison_gains, itself checked
  against the general path in test_generators) between its bounds, for positive, zero and
  negative beta, uniform and uneven weights, weights light enough to be subnormal in float32,
  up to its range limit and on random problems (hypothesis); it declines (None) where float32
  cannot serve.
- best_query with a scorer that bounds its scores picks the query that full scoring picks, with
  the same score to 1e-12, while scoring only the few contenders; it scores a batch whole when
  the bounds leave too many, and an earlier batch's best prunes a later batch.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rrc
from rrc.selection import InformationGain, QueryBatch, best_query, comparison_gain_bounds
from rrc.selection.kernels import (
    FACTORED_ENTRIES,
    SINGLE_RANGE,
    comparison_gains,
)

N_CANDIDATES = 64
N_PAIRS = N_CANDIDATES * (N_CANDIDATES - 1) // 2
N_REWARDS = -(-FACTORED_ENTRIES // N_PAIRS)  # just enough (reward, pair) entries to bound


def _problem(seed: int, uneven: bool):
    rng = np.random.default_rng(seed)
    rewards = rrc.sphere_samples(N_REWARDS, 5, rng)
    features = rrc.sphere_samples(N_CANDIDATES, 5, rng)  # values in [-1, 1]
    values = rewards @ features.T
    weights = rng.dirichlet(np.full(N_REWARDS, 0.3)) if uneven else np.full(N_REWARDS,
                                                                              1 / N_REWARDS)
    return values, weights


@pytest.mark.parametrize(("beta", "uneven"), [(0.0, False), (2.0, True), (-7.0, False),
                                              (30.0, True)])
def test_the_bounds_hold_every_pair_s_exact_gain(beta, uneven):
    values, weights = _problem(int(abs(beta)), uneven)
    low, high = comparison_gain_bounds(values, weights, beta, np.arange(N_CANDIDATES))
    gains, pairs = comparison_gains(values, weights, beta, np.arange(N_CANDIDATES))
    assert low.shape == high.shape == (len(pairs),)
    assert np.all(low <= gains) and np.all(gains <= high)
    # a gain of one of two answers lies in [0, log 2] (weights summing to one, to rounding)
    assert np.all(low >= 0.0) and np.all(high <= np.log(2.0) + 1e-12)
    assert (high - low).max() < 0.05  # tight enough to prune
    if beta == 0.0:
        assert np.all(low == 0.0)  # a random answer teaches nothing


def test_the_bounds_hold_up_to_the_range_limit():
    values, weights = _problem(4, uneven=True)
    beta = 0.99 * SINGLE_RANGE / np.ptp(values, axis=1).max()
    low, high = comparison_gain_bounds(values, weights, beta, np.arange(N_CANDIDATES))
    gains, _ = comparison_gains(values, weights, beta, np.arange(N_CANDIDATES))
    assert np.all(low <= gains) and np.all(gains <= high)


def test_the_bounds_decline_where_single_precision_cannot_serve():
    values, weights = _problem(5, uneven=False)
    candidates = np.arange(N_CANDIDATES)
    wide = 1.01 * SINGLE_RANGE / np.ptp(values, axis=1).min()
    assert comparison_gain_bounds(values, weights, wide, candidates) is None
    assert comparison_gain_bounds(values, weights, np.inf, candidates) is None
    few = values[: N_REWARDS // 2], weights[: N_REWARDS // 2] * 2
    assert comparison_gain_bounds(*few, 1.0, candidates) is None  # cheap enough exactly
    broken = values.copy()
    broken[0, 0] = np.nan
    assert comparison_gain_bounds(broken, weights, 1.0, candidates) is None


class _Recorded(InformationGain):
    """Information gain that records the size of every batch it scores; ``bounded=False``
    offers no bounds (full scoring), ``loose`` bounds that prune nothing."""

    def __init__(self, bounded: bool = True, loose: bool = False):
        super().__init__()
        self.bounded, self.loose, self.scored = bounded, loose, []

    def __call__(self, batch, values, weights):
        self.scored.append(len(batch))
        return super().__call__(batch, values, weights)

    def bounds(self, batch, values, weights):
        if not self.bounded:
            return None
        if self.loose:
            gains = super().__call__(batch, values, weights)
            return gains - 1.0, gains + 1.0
        return super().bounds(batch, values, weights)


def _pair_batch(seed: int, n: int = 100) -> QueryBatch:
    trajectories = np.random.default_rng(seed).normal(size=(n, 5))
    return QueryBatch.comparisons(trajectories, np.arange(n), beta=8.0)


@pytest.mark.parametrize("seed", [0, 1])
def test_best_query_with_bounds_picks_what_full_scoring_picks_scoring_few(seed):
    belief = rrc.ParticleBelief.uniform(1000, 5, np.random.default_rng(seed))
    batch = _pair_batch(seed)
    assert len(belief.particles) * len(batch) >= FACTORED_ENTRIES  # the bounds apply
    bounded, full = _Recorded(), _Recorded(bounded=False)
    pruned = best_query([batch], belief, bounded)
    whole = best_query([batch], belief, full)
    assert pruned.query.shown == whole.query.shown
    assert pruned.score == pytest.approx(whole.score, abs=1e-12)
    assert full.scored == [len(batch)]
    assert len(bounded.scored) == 1 and bounded.scored[0] < 0.01 * len(batch)


def test_an_earlier_batch_s_best_prunes_a_later_batch_and_keeps_its_tie():
    belief = rrc.ParticleBelief.uniform(1000, 5, np.random.default_rng(2))
    batch = _pair_batch(2)
    copy = QueryBatch("comparison", batch.choices, batch.groundings, beta=batch.beta,
                      source="copy", pair_candidates=batch.pair_candidates)
    tie = best_query([batch, copy], belief, _Recorded())
    assert tie.query.source is None  # the tie goes to the earlier batch, as in full scoring
    assert best_query([batch, copy], belief, _Recorded(bounded=False)).query.source is None
    # a demonstration of the same trajectories teaches more than any comparison can (log 2)
    demonstration = QueryBatch.demonstration(batch.groundings, beta=batch.beta)
    pruning, full = _Recorded(), _Recorded(bounded=False)
    chosen = best_query([demonstration, batch], belief, pruning)
    assert chosen.query.kind == "demonstration" and chosen.score > np.log(2.0)
    assert best_query([demonstration, batch], belief, full).score == chosen.score
    assert pruning.scored == [1] and full.scored == [1, len(batch)]


def test_a_batch_is_scored_whole_when_the_bounds_leave_too_many():
    belief = rrc.ParticleBelief.uniform(1000, 5, np.random.default_rng(3))
    batch = _pair_batch(3)
    loose = _Recorded(loose=True)
    chosen = best_query([batch], belief, loose)
    assert chosen.query.shown == best_query([batch], belief, InformationGain()).query.shown
    assert loose.scored[-1] == len(batch)


def test_a_batch_of_one_trajectory_repeated_is_still_uninformative():
    belief = rrc.ParticleBelief.uniform(1000, 5, np.random.default_rng(4))
    same = np.repeat(np.random.default_rng(4).normal(size=(1, 5)), 100, axis=0)
    batch = QueryBatch.comparisons(same, np.arange(100), beta=8.0)
    with pytest.raises(ValueError, match="^candidates: none is informative"):
        best_query([batch], belief, InformationGain())


def test_the_bounds_hold_with_weights_light_enough_to_be_subnormal_in_float32():
    # weights down to 1e-30 times exponentials down to exp(-79): products far below float32's
    # smallest normal number (1.2e-38), where rounding is absolute, not relative
    values, _ = _problem(6, uneven=False)
    weights = np.logspace(0, -30, N_REWARDS)
    weights /= weights.sum()
    beta = 0.99 * SINGLE_RANGE / np.ptp(values, axis=1).max()
    low, high = comparison_gain_bounds(values, weights, beta, np.arange(N_CANDIDATES))
    gains, _ = comparison_gains(values, weights, beta, np.arange(N_CANDIDATES))
    assert np.all(low <= gains) and np.all(gains <= high)
    assert (high - low).max() < 0.05


@settings(max_examples=12, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), reach=st.floats(0.0, 1.25 * SINGLE_RANGE),
       negative=st.booleans(), scale=st.floats(1e-3, 2.0),
       concentration=st.sampled_from([0.02, 0.3, 1.0, 30.0]), zeros=st.floats(0.0, 0.9))
def test_the_bounds_hold_or_decline_on_random_problems(seed, reach, negative, scale,
                                                       concentration, zeros):
    """``reach``: beta times the widest reward's range of values."""
    rng = np.random.default_rng(seed)
    values = scale * rng.normal(size=(N_REWARDS, N_CANDIDATES))
    weights = rng.dirichlet(np.full(N_REWARDS, concentration))
    weights[rng.random(N_REWARDS) < zeros] = 0.0  # rewards the support left out
    if weights.sum() == 0:
        weights[0] = 1.0
    weights /= weights.sum()
    beta = (-1 if negative else 1) * reach / np.ptp(values, axis=1).max()
    found = comparison_gain_bounds(values, weights, beta, np.arange(N_CANDIDATES))
    assert (found is None) == (abs(beta) * np.ptp(values, axis=1).max() > SINGLE_RANGE)
    if found is not None:
        low, high = found
        gains, _ = comparison_gains(values, weights, beta, np.arange(N_CANDIDATES))
        assert np.all(low <= gains) and np.all(gains <= high)


@pytest.mark.parametrize("bounds", [
    (np.zeros(3), np.ones(3)),            # the wrong number of queries
    (np.ones(4950), np.zeros(4950)),      # low above high
    (np.full(4950, np.nan), np.ones(4950)),
    "not bounds",
])
def test_bad_bounds_from_a_scorer_are_one_line(bounds):
    class Broken(InformationGain):
        name = "broken"

        def bounds(self, batch, values, weights):
            return bounds

    belief = rrc.ParticleBelief.uniform(1000, 5, np.random.default_rng(5))
    with pytest.raises(ValueError, match=r"^broken.bounds: got .*; allowed: \(low\[query\], "
                                         r"high\[query\]\) without nan, or None$"):
        best_query([_pair_batch(5)], belief, Broken())
