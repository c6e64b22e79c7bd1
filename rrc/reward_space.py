"""Uniform discretizations of reward spaces: the unit sphere, its non-negative octant, the circle.

Array convention: ``points[reward, dim]``, one unit vector per row. A linear reward with weights
``points[r]`` gives trajectory xi the return ``points[r] @ phi(xi)``.

The sphere and octant constructions use Archimedes' theorem: the map (z, phi) -> point is
area-preserving, so points uniform in z and azimuth are uniform in area. A Fibonacci (golden
ratio) lattice fills the (z, phi) rectangle with low discrepancy for every count n.
"""

from __future__ import annotations

import numpy as np

from rrc._checks import check_count, check_integer

GOLDEN_RATIO = (1.0 + np.sqrt(5.0)) / 2.0


def _from_height_and_azimuth(height: np.ndarray, azimuth: np.ndarray) -> np.ndarray:
    radius = np.sqrt(np.clip(1.0 - height**2, 0.0, None))
    return np.stack([radius * np.cos(azimuth), radius * np.sin(azimuth), height], axis=-1)


def fibonacci_sphere(n: int) -> np.ndarray:
    """n nearly uniform unit vectors on the sphere S^2 (the Fibonacci lattice).

    Point i has height ``z_i = 1 - (2 i + 1) / n`` (the midpoints of n equal-area bands) and
    azimuth ``i * 2 pi / golden_ratio^2`` (the golden angle). Heights are symmetric about 0, so
    the hemispheres z > 0 and z < 0 hold equally many points.

    Parameters
    ----------
    n : int, n >= 1

    Returns
    -------
    points : array, shape (n, 3), unit norm

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import fibonacci_sphere
    >>> points = fibonacci_sphere(1000)
    >>> points.shape, bool(np.allclose(np.linalg.norm(points, axis=1), 1.0))
    ((1000, 3), True)
    >>> int((points[:, 2] > 0).sum())         # half of the points in each hemisphere
    500
    """
    n = check_count(n)
    index = np.arange(n)
    height = 1.0 - (2.0 * index + 1.0) / n
    azimuth = np.mod(index * 2.0 * np.pi / GOLDEN_RATIO**2, 2.0 * np.pi)
    return _from_height_and_azimuth(height, azimuth)


def octant(n: int) -> np.ndarray:
    """Exactly n nearly uniform unit vectors with every coordinate >= 0.

    The octant {x, y, z >= 0} of S^2 is the image of [0, 1] x [0, pi/2] under the equal-area map
    (z, phi) -> (sqrt(1 - z^2) cos phi, sqrt(1 - z^2) sin phi, z). It is fed a 2-D Fibonacci
    lattice: ``z_i = (i + 0.5) / n`` and ``phi_i = frac(i * golden_ratio) * pi / 2``. Any n
    works (the paper's robot arm study uses 1371).

    Parameters
    ----------
    n : int, n >= 1

    Returns
    -------
    points : array, shape (n, 3), unit norm, all coordinates >= 0

    Examples
    --------
    >>> from rrc import octant
    >>> thetas = octant(1371)                 # the robot arm study's cost weights
    >>> thetas.shape, bool((thetas >= 0).all())
    ((1371, 3), True)
    """
    n = check_count(n)
    index = np.arange(n)
    height = (index + 0.5) / n
    azimuth = np.mod(index * GOLDEN_RATIO, 1.0) * (np.pi / 2.0)
    # cos(pi/2) rounds to +6e-17 and sin never goes negative on [0, pi/2]: the clip only guards
    # against a future change of the azimuth formula.
    return np.clip(_from_height_and_azimuth(height, azimuth), 0.0, None)


def circle(n: int) -> np.ndarray:
    """n unit vectors on the circle at angles ``2 pi k / n``, k = 0 .. n-1.

    Returns
    -------
    points : array, shape (n, 2)

    Examples
    --------
    >>> from rrc import circle
    >>> circle(4).round(12).tolist()
    [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [-0.0, -1.0]]
    """
    angle = circle_angles(n)
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1)


def circle_angles(n: int) -> np.ndarray:
    """The angles ``2 pi k / n`` of :func:`circle`, shape (n,)."""
    n = check_count(n)
    return 2.0 * np.pi * np.arange(n) / n


def sphere_samples(n: int, dimension: int, rng: np.random.Generator) -> np.ndarray:
    """n independent uniform samples on the unit sphere of ``dimension`` features, S^(d-1).

    Normalized standard Gaussian vectors (the Gaussian is rotation invariant, so its direction
    is uniform). For any number of features, where a lattice like :func:`fibonacci_sphere`
    exists only in 3-D; the samples are seeded by ``rng``.

    Parameters
    ----------
    n : int, n >= 1
    dimension : int, dimension >= 1
    rng : numpy.random.Generator

    Returns
    -------
    points : array, shape (n, dimension), unit norm

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import sphere_samples
    >>> points = sphere_samples(5000, 8, np.random.default_rng(0))
    >>> points.shape, bool(np.allclose(np.linalg.norm(points, axis=1), 1.0))
    ((5000, 8), True)
    >>> bool(np.abs(points.mean(axis=0)).max() < 0.05)          # no preferred direction
    True
    """
    n = check_count(n)
    dimension = check_integer(dimension, "dimension", 1)
    points = rng.standard_normal((n, dimension))
    norms = np.linalg.norm(points, axis=1, keepdims=True)
    while (norms == 0).any():  # probability zero; redraw rather than divide by it
        redraw = norms[:, 0] == 0
        points[redraw] = rng.standard_normal((int(redraw.sum()), int(dimension)))
        norms = np.linalg.norm(points, axis=1, keepdims=True)
    return points / norms
