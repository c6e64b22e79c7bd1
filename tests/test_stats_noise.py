"""Noise-aware verdicts of rrc.stats on synthetic curves: paired over r*, 2 standard errors."""

from __future__ import annotations

import numpy as np
import pytest

from rrc import stats


def _curves(effect, n_true=40, n_points=20, noise=0.2, seed=0):
    """Curves ``[true, point]`` like the figures': r*-specific levels (large) and an r*-specific
    smooth wobble (noise), plus ``effect[point]``; the reference ``[true]`` is the level."""
    rng = np.random.default_rng(seed)
    level = rng.normal(0.0, 5.0, n_true)
    x = np.linspace(0.0, 1.0, n_points)
    slope, curvature = rng.normal(0, noise, (2, n_true, 1))
    # centred over r*, so the mean difference is exactly ``effect`` and the wobble is the noise
    wobble = (slope - slope.mean()) * x + (curvature - curvature.mean()) * x**2
    curves = level[:, None] + np.asarray(effect)[None, :] + wobble
    return curves, level


@pytest.mark.parametrize("seed", range(5))
def test_a_pure_noise_dip_passes_does_not_lower(seed):
    # a dip growing to -0.02, well inside the wobble's standard error (about 0.045 at the end)
    curves, reference = _curves(np.linspace(0.0, -0.02, 20), seed=seed)
    assert stats.mean(curves - reference[:, None]).min() < 0  # the raw curve does dip
    assert stats.no_dip_beyond(curves, reference)[0]


@pytest.mark.parametrize("seed", range(5))
def test_a_real_rise_passes_both(seed):
    curves, reference = _curves(np.linspace(0.5, 2.0, 20), seed=seed)
    assert stats.no_dip_beyond(curves, reference)[0]
    assert stats.rise_beyond(curves, reference[:, None])[0]


@pytest.mark.parametrize("seed", range(5))
def test_a_real_fall_fails_does_not_lower(seed):
    effect = np.zeros(20)
    effect[7] = -0.5  # one real dip, ten standard errors deep
    curves, reference = _curves(effect, seed=seed)
    passed, difference = stats.no_dip_beyond(curves, reference)
    assert not passed
    assert int(np.argmin(difference.mean)) == 7


def test_noise_alone_does_not_pass_as_a_rise():
    curves, reference = _curves(np.zeros(20))
    assert not stats.rise_beyond(curves, reference[:, None])[0]


def test_the_paired_difference_removes_the_spread_between_rewards():
    # levels spread by 5 across r*: unpaired, a rise of 0.5 would be far inside one SE
    curves, reference = _curves(np.full(20, 0.5))
    assert stats.stderr(curves[:, 0]) > 0.5
    assert stats.rise_beyond(curves[:, 0], reference)[0]


def test_beyond_noise_finds_no_effect_where_the_stderr_is_missing():
    # nan and inf inputs of every helper: tests/test_reliability_claims.py
    estimate = stats.Estimate(np.array([0.1, -0.1]), np.array([np.nan, np.nan]))
    assert stats.beyond_noise(estimate).tolist() == [False, False]


def test_shapes_must_pair():
    with pytest.raises(ValueError, match="one shape"):
        stats.no_dip_beyond(np.zeros((4, 3)), np.zeros((5, 3)))
