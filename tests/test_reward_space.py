"""Discretizations of the reward space: counts, norms, supports and rough uniformity."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rrc.reward_space import circle, circle_angles, fibonacci_sphere, octant

counts = st.integers(1, 3000)


def uniformity_tolerance(n: int) -> float:
    """Allowed error of an area fraction estimated from n points.

    Twice the largest standard error sqrt(f (1 - f) / n) <= 0.5 / sqrt(n) of n independent
    uniform points, plus one point's share: a low-discrepancy lattice does better than
    independent points, so this fails only when the points are clumped or the map is not
    area-preserving."""
    return 1.0 / np.sqrt(n) + 1.0 / n


@settings(deadline=None)
@given(counts)
def test_fibonacci_sphere_unit_vectors_balanced_hemispheres(n):
    points = fibonacci_sphere(n)
    assert points.shape == (n, 3)
    assert np.allclose(np.linalg.norm(points, axis=1), 1.0)
    assert (points[:, 2] > 1e-12).sum() == (points[:, 2] < -1e-12).sum()


@pytest.mark.parametrize("n", [200, 1000, 4000])
def test_fibonacci_sphere_caps_hold_their_area_fraction(n):
    points = fibonacci_sphere(n)
    rng = np.random.default_rng(n)
    for _ in range(10):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        half_angle = rng.uniform(0.3, 1.5)
        inside = (points @ axis >= np.cos(half_angle)).mean()
        area_fraction = (1.0 - np.cos(half_angle)) / 2.0
        assert abs(inside - area_fraction) < uniformity_tolerance(n)


@settings(deadline=None)
@given(counts)
def test_octant_exact_count_non_negative_unit_vectors(n):
    points = octant(n)
    assert points.shape == (n, 3)
    assert (points >= 0).all()
    assert np.allclose(np.linalg.norm(points, axis=1), 1.0)
    assert len(np.unique(points.round(12), axis=0)) == n


def test_octant_paper_count():
    points = octant(1371)
    assert points.shape == (1371, 3)
    assert (points >= 0).all()


@pytest.mark.parametrize("n", [300, 1371, 3000])
def test_octant_caps_and_symmetric_thirds_hold_their_area_fraction(n):
    points = octant(n)
    tolerance = uniformity_tolerance(n)
    center = np.ones(3) / np.sqrt(3.0)
    # Caps about the centre that stay inside the octant (radius < arcsin(1/sqrt 3)); the octant
    # has area pi/2, a cap 2 pi (1 - cos a).
    for half_angle in (0.2, 0.4, 0.6):
        inside = (points @ center >= np.cos(half_angle)).mean()
        assert abs(inside - 4.0 * (1.0 - np.cos(half_angle))) < tolerance
    # The octant is symmetric under permuting coordinates: each is the largest on a third.
    largest = np.bincount(points.argmax(axis=1), minlength=3) / n
    assert np.all(np.abs(largest - 1.0 / 3.0) < tolerance)


@settings(deadline=None)
@given(st.integers(1, 500))
def test_circle_points_at_equal_angles(n):
    points = circle(n)
    assert points.shape == (n, 2)
    assert np.allclose(np.linalg.norm(points, axis=1), 1.0)
    assert np.allclose(np.arctan2(points[:, 1], points[:, 0]) % (2 * np.pi),
                       circle_angles(n) % (2 * np.pi), atol=1e-12)
    if n > 1:
        neighbours = np.linalg.norm(points - np.roll(points, 1, axis=0), axis=1)
        assert np.allclose(neighbours, 2.0 * np.sin(np.pi / n))


@pytest.mark.parametrize("make", [fibonacci_sphere, octant, circle])
@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "10"])
def test_bad_counts_are_clear_errors(make, bad):
    with pytest.raises(ValueError, match="integer >= 1"):
        make(bad)
