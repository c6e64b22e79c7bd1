"""Regret, volume and diameter against their definitions computed one case at a time."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rrc.metrics import diameter, expected_regret, regret, volume

features = st.floats(-5, 5)


@settings(deadline=None)
@given(st.data())
def test_regret_is_the_return_gap_batched(data):
    n_features = data.draw(st.integers(1, 4))
    true_reward = data.draw(arrays(float, n_features, elements=features))
    optimal = data.draw(arrays(float, n_features, elements=features))
    planned = data.draw(arrays(float, (3, 2, n_features), elements=features))
    result = regret(true_reward, planned, optimal)
    assert result.shape == (3, 2)
    for index in np.ndindex(3, 2):
        direct = sum(w * (o - p) for w, o, p in zip(true_reward, optimal, planned[index],
                                                    strict=True))
        assert np.isclose(result[index], direct, atol=1e-9)


@settings(deadline=None)
@given(arrays(float, (6, 3), elements=features), arrays(float, 3, elements=features))
def test_regret_of_the_optimum_is_zero_and_non_negative_for_the_best(candidates, true_reward):
    best = candidates[np.argmax(candidates @ true_reward)]
    assert regret(true_reward, best, best) == 0.0
    # Candidates tied with the best may round either way.
    rounding = 1e-12 * (1.0 + np.abs(candidates).max() * np.abs(true_reward).sum())
    assert np.all(regret(true_reward, candidates, best) >= -rounding)


@settings(deadline=None)
@given(st.data())
def test_expected_regret_is_the_belief_weighted_regret(data):
    n_rewards = data.draw(st.integers(1, 8))
    weights = data.draw(arrays(float, n_rewards, elements=st.floats(0.01, 1.0)))
    probabilities = weights / weights.sum()
    true_reward = data.draw(arrays(float, 2, elements=features))
    optimal = data.draw(arrays(float, 2, elements=features))
    planned = data.draw(arrays(float, (n_rewards, 4, 2), elements=features))
    result = expected_regret(probabilities, true_reward, planned, optimal)
    direct = sum(probabilities[r] * regret(true_reward, planned[r], optimal)
                 for r in range(n_rewards))
    assert result.shape == (4,)
    assert np.allclose(result, direct)


@settings(deadline=None)
@given(arrays(bool, st.tuples(st.integers(1, 3), st.integers(1, 30))))
def test_volume_is_the_kept_fraction_per_row(mask):
    result = volume(mask)
    for row, row_volume in zip(mask, result, strict=True):
        assert row_volume == pytest.approx(sum(row) / len(row))
    assert volume(mask[0]) == pytest.approx(mask[0].sum() / mask.shape[1])


@settings(deadline=None)
@given(st.data())
def test_diameter_against_all_pairs(data):
    n = data.draw(st.integers(1, 30))
    dim = data.draw(st.integers(1, 4))
    points = data.draw(arrays(float, (n, dim), elements=features))
    mask = data.draw(arrays(bool, n))
    kept = points[mask]
    brute_force = max(
        (float(np.linalg.norm(a - b)) for a, b in itertools.combinations(kept, 2)), default=0.0
    )
    assert diameter(points, mask) == pytest.approx(brute_force, abs=1e-12)


def test_diameter_of_the_whole_sphere_is_two_and_of_close_points_exact():
    from rrc.reward_space import fibonacci_sphere

    points = fibonacci_sphere(2000)
    assert diameter(points, np.ones(2000, bool)) == pytest.approx(2.0, abs=1e-3)
    close = np.array([[1.0, 0.0], [1.0 + 1e-9, 0.0]])
    assert diameter(close, np.ones(2, bool)) == pytest.approx(1e-9, rel=1e-6)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: regret(np.ones(2), np.ones(3), np.ones(2)), "feature axes"),
        (lambda: regret(np.ones((2, 2)), np.ones(2), np.ones(2)), "1-D"),
        (lambda: expected_regret(np.ones(3) / 3, np.ones(2), np.ones((2, 2)), np.ones(2)),
         "first axis"),
        (lambda: volume(np.array([1, 0])), "boolean"),
        (lambda: diameter(np.ones((3, 2)), np.ones(2, bool)), "mask"),
    ],
)
def test_bad_input_is_a_clear_error(call, message):
    with pytest.raises(ValueError, match=message):
        call()
