"""RGB gridworlds of Figure 3: cells coloured from a seed, start-goal pairs, 4-connected moves.

A world is a ``height x width`` grid whose cell features are the cell's RGB colour in [0, 1]^3;
a reward ``r`` (a point of the unit sphere in R^3) scores a cell by ``r . colour``.

Colours (decision D-6) are smooth random fields: each channel is white noise blurred by a
Gaussian filter of width ``smoothness`` cells, then rescaled to fill [0, 1]. This gives
coloured regions of a few cells' size without drawing anything by hand, and the same seed
always gives the same world.

Cells are indexed flat, ``cell = row * width + column``. Array conventions:
``colours[row, column, channel]``, ``cell_features[cell, channel]``,
``start_goal_pairs[pair, 2]`` (flat start cell, flat goal cell).

The dynamics and the return (decision D-7) are in :mod:`rrc.envs.planning`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter

N_FEATURES = 3


@dataclass(frozen=True)
class GridWorld:
    """One RGB gridworld with its start-goal pairs.

    Attributes
    ----------
    name : str
        Label used in tables and figures (e.g. ``"train-0"``).
    colours : ndarray, shape (height, width, 3)
        RGB colour of each cell in [0, 1].
    start_goal_pairs : ndarray of int, shape (pairs, 2)
        Flat indices of the start and goal cell of each pair.
    """

    name: str
    colours: np.ndarray
    start_goal_pairs: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return self.colours.shape[0], self.colours.shape[1]

    @property
    def cell_features(self) -> np.ndarray:
        """Colours as ``cell_features[cell, channel]``, shape (height * width, 3)."""
        return self.colours.reshape(-1, N_FEATURES)

    def coordinates(self, cells: np.ndarray) -> np.ndarray:
        """Flat cell indices -> ``[..., (row, column)]``."""
        return np.stack(np.divmod(np.asarray(cells), self.shape[1]), axis=-1)


def colour_field(height: int, width: int, smoothness: float, rng: np.random.Generator):
    """Smooth random RGB field, shape (height, width, 3), each channel rescaled to [0, 1].

    Parameters
    ----------
    height, width : int
        Grid size, both >= 2.
    smoothness : float
        Standard deviation (in cells) of the Gaussian blur applied to white noise; >= 0.
    rng : numpy.random.Generator
    """
    if height < 2 or width < 2:
        raise ValueError(f"grid size must be at least 2x2, got {height}x{width}")
    if smoothness < 0:
        raise ValueError(f"smoothness must be >= 0, got {smoothness}")
    noise = rng.standard_normal((height, width, N_FEATURES))
    field = gaussian_filter(noise, sigma=(smoothness, smoothness, 0), mode="wrap")
    low = field.min(axis=(0, 1), keepdims=True)
    span = field.max(axis=(0, 1), keepdims=True) - low
    return (field - low) / np.where(span > 0, span, 1.0)


def sample_start_goal_pairs(
    height: int, width: int, n_pairs: int, min_distance: int, rng: np.random.Generator
) -> np.ndarray:
    """Distinct random (start, goal) pairs at Manhattan distance >= ``min_distance``.

    Returns
    -------
    ndarray of int, shape (n_pairs, 2)
        Flat start and goal cells.
    """
    if n_pairs < 1:
        raise ValueError(f"n_pairs must be >= 1, got {n_pairs}")
    rows, columns = np.divmod(np.arange(height * width), width)
    distance = np.abs(rows[:, None] - rows[None, :]) + np.abs(columns[:, None] - columns[None, :])
    starts, goals = np.nonzero(distance >= min_distance)
    if len(starts) < n_pairs:
        raise ValueError(
            f"min_distance={min_distance} leaves {len(starts)} pairs on a {height}x{width} grid; "
            f"allowed: a distance that leaves at least n_pairs={n_pairs}"
        )
    chosen = rng.choice(len(starts), size=n_pairs, replace=False)
    return np.stack([starts[chosen], goals[chosen]], axis=1)


def make_gridworld(
    name: str,
    *,
    height: int,
    width: int,
    n_pairs: int,
    smoothness: float,
    min_pair_distance: int,
    rng: np.random.Generator,
) -> GridWorld:
    """A seeded RGB gridworld (decision D-6) with ``n_pairs`` start-goal pairs."""
    colours = colour_field(height, width, smoothness, rng)
    pairs = sample_start_goal_pairs(height, width, n_pairs, min_pair_distance, rng)
    return GridWorld(name=name, colours=colours, start_goal_pairs=pairs)


def make_gridworlds(
    *,
    n_train: int,
    n_test: int,
    height: int,
    width: int,
    n_pairs: int,
    smoothness: float,
    min_pair_distance: int,
    seed: int,
) -> tuple[list[GridWorld], list[GridWorld]]:
    """The training and held-out worlds of Figure 3, each from its own child of ``seed``.

    Returns
    -------
    train, test : list of GridWorld
        Named ``train-k`` and ``test-k``.
    """
    if n_train < 1 or n_test < 1:
        raise ValueError(f"n_train and n_test must be >= 1, got {n_train} and {n_test}")
    children = np.random.SeedSequence(seed).spawn(n_train + n_test)
    names = [f"train-{k}" for k in range(n_train)] + [f"test-{k}" for k in range(n_test)]
    worlds = [
        make_gridworld(
            name,
            height=height,
            width=width,
            n_pairs=n_pairs,
            smoothness=smoothness,
            min_pair_distance=min_pair_distance,
            rng=np.random.default_rng(child),
        )
        for name, child in zip(names, children, strict=True)
    ]
    return worlds[:n_train], worlds[n_train:]
