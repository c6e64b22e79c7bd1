"""RGB gridworlds of Figure 3: cells coloured from a seed, start-goal pairs, 4-connected moves.

A world is a ``height x width`` grid whose cell features are the cell's RGB colour in [0, 1]^3;
a reward ``r`` (a point of the unit sphere in R^3) scores a cell by ``r . colour``.

Colours (decision D-6) come from a seed, in one of two styles:

* ``"regions"`` (the default): a Voronoi partition of the grid around ``n_regions`` random
  centres, each region one uniform random RGB colour. Like the paper's Figure 3, a world is a
  few flat coloured areas, so many rewards share an optimal trajectory and a single
  demonstration leaves a set of rewards to tell apart.
* ``"smooth"``: each channel is white noise blurred by a Gaussian of width ``smoothness``
  cells, rescaled to [0, 1]. Every cell differs, nearly every reward has its own optimal
  trajectory, and one demonstration almost identifies the reward.

The same seed always gives the same world.

Cells are indexed flat, ``cell = row * width + column``. Array conventions:
``colours[row, column, channel]``, ``cell_features[cell, channel]``,
``start_goal_pairs[pair, 2]`` (flat start cell, flat goal cell).

The dynamics and the return (decision D-7) are in :mod:`rrc.envs.gridworld.planning`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rrc._checks import check_integer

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
        raise ValueError(f"height, width: got {height}x{width}; allowed: at least 2x2")
    if smoothness < 0:
        raise ValueError(f"smoothness: got {smoothness}; allowed: a number >= 0")
    from scipy.ndimage import gaussian_filter  # here: `import rrc` does not load scipy.ndimage

    noise = rng.standard_normal((height, width, N_FEATURES))
    field = gaussian_filter(noise, sigma=(smoothness, smoothness, 0), mode="wrap")
    low = field.min(axis=(0, 1), keepdims=True)
    span = field.max(axis=(0, 1), keepdims=True) - low
    return (field - low) / np.where(span > 0, span, 1.0)


def colour_regions(height: int, width: int, n_regions: int, rng: np.random.Generator):
    """Voronoi regions of uniform random colours, shape (height, width, 3), in [0, 1].

    Parameters
    ----------
    height, width : int
        Grid size, both >= 2.
    n_regions : int
        Number of random region centres, >= 1 (a region may end up with no cell).
    rng : numpy.random.Generator
    """
    if height < 2 or width < 2:
        raise ValueError(f"height, width: got {height}x{width}; allowed: at least 2x2")
    if n_regions < 1:
        raise ValueError(f"n_regions: got {n_regions}; allowed: an integer >= 1")
    centres = rng.uniform(0.0, [height, width], size=(n_regions, 2))
    palette = rng.uniform(size=(n_regions, N_FEATURES))
    rows, columns = np.mgrid[0:height, 0:width]
    squared_distance = (rows[..., None] - centres[:, 0]) ** 2 + (
        columns[..., None] - centres[:, 1]
    ) ** 2
    return palette[squared_distance.argmin(axis=-1)]


COLOURINGS = ("regions", "smooth")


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
        raise ValueError(f"n_pairs: got {n_pairs}; allowed: an integer >= 1")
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
    min_pair_distance: int,
    rng: np.random.Generator,
    colouring: str = "regions",
    n_regions: int = 6,
    smoothness: float = 2.0,
) -> GridWorld:
    """A seeded RGB gridworld (decision D-6) with ``n_pairs`` start-goal pairs.

    ``colouring`` is ``"regions"`` (``n_regions`` flat Voronoi regions) or ``"smooth"`` (a
    blurred noise field of width ``smoothness``); see the module docstring.
    """
    if colouring == "regions":
        colours = colour_regions(height, width, n_regions, rng)
    elif colouring == "smooth":
        colours = colour_field(height, width, smoothness, rng)
    else:
        raise ValueError(f"colouring: got {colouring!r}; allowed: one of {', '.join(COLOURINGS)}")
    pairs = sample_start_goal_pairs(height, width, n_pairs, min_pair_distance, rng)
    return GridWorld(name=name, colours=colours, start_goal_pairs=pairs)


def _gap_counts(length: int) -> np.ndarray:
    """``counts[g]``: ordered pairs of positions on a line of ``length`` that are g apart."""
    counts = 2 * (length - np.arange(length))
    counts[0] = length
    return counts


def start_goal_pair_count(height: int, width: int, min_distance: int) -> int:
    """Ordered (start, goal) cell pairs of a grid at Manhattan distance >= ``min_distance``,
    counted from the row and column gaps' distributions in O(height + width).

    Examples
    --------
    >>> from rrc.envs.gridworld import start_goal_pair_count
    >>> start_goal_pair_count(2, 2, 2)       # the two diagonals, both ways
    4
    """
    # Python integers (object arrays): a huge grid's pair count exceeds 64 bits
    rows, columns = _gap_counts(height).astype(object), _gap_counts(width).astype(object)
    # at_least[c]: column pairs at a gap >= c (0 past the widest gap)
    at_least = np.concatenate([np.cumsum(columns[::-1])[::-1], [0]])
    needed = np.clip(min_distance - np.arange(height), 0, width)
    return int((rows * at_least[needed]).sum())


def check_gridworlds(*, n_train: int, n_test: int, height: int, width: int, n_pairs: int,
                     min_pair_distance: int, seed: int, colouring: str = "regions",
                     n_regions: int = 6, smoothness: float = 2.0) -> None:
    """The arguments of :func:`make_gridworlds` checked without building anything: a
    ValueError ``"<argument>: got <value>; allowed: <what is allowed>"`` for the first bad one.

    Examples
    --------
    >>> from rrc.envs.gridworld import check_gridworlds
    >>> check_gridworlds(n_train=1, n_test=1, height=4, width=4, n_pairs=2,
    ...                  min_pair_distance=9, seed=0)
    Traceback (most recent call last):
    ...
    ValueError: min_pair_distance: got 9; allowed: at most height + width - 2 = 6
    """
    for name, value, least in (("n_train", n_train, 1), ("n_test", n_test, 1),
                               ("height", height, 2), ("width", width, 2),
                               ("n_pairs", n_pairs, 1), ("min_pair_distance", min_pair_distance, 0),
                               ("n_regions", n_regions, 1), ("seed", seed, 0)):
        check_integer(value, name, least)
    if colouring not in COLOURINGS:
        raise ValueError(f"colouring: got {colouring!r}; allowed: one of {', '.join(COLOURINGS)}")
    if isinstance(smoothness, bool) or not isinstance(smoothness, int | float | np.floating) or (
        not np.isfinite(smoothness) or smoothness < 0
    ):
        raise ValueError(f"smoothness: got {smoothness!r}; allowed: a finite number >= 0")
    if min_pair_distance > height + width - 2:
        raise ValueError(f"min_pair_distance: got {min_pair_distance}; allowed: at most height + "
                         f"width - 2 = {height + width - 2}")
    pairs = start_goal_pair_count(height, width, min_pair_distance)
    if n_pairs > pairs:
        raise ValueError(f"n_pairs: got {n_pairs}; allowed: at most {pairs}, the start-goal "
                         "pairs at distance >= min_pair_distance on the grid")


def make_gridworlds(
    *,
    n_train: int,
    n_test: int,
    height: int,
    width: int,
    n_pairs: int,
    min_pair_distance: int,
    seed: int,
    colouring: str = "regions",
    n_regions: int = 6,
    smoothness: float = 2.0,
) -> tuple[list[GridWorld], list[GridWorld]]:
    """The training and held-out worlds of Figure 3, each from its own child of ``seed``;
    the colour arguments as in :func:`make_gridworld`.

    Returns
    -------
    train, test : list of GridWorld
        Named ``train-k`` and ``test-k``.
    """
    check_gridworlds(n_train=n_train, n_test=n_test, height=height, width=width, n_pairs=n_pairs,
                     min_pair_distance=min_pair_distance, seed=seed, colouring=colouring,
                     n_regions=n_regions, smoothness=smoothness)
    children = np.random.SeedSequence(seed).spawn(n_train + n_test)
    names = [f"train-{k}" for k in range(n_train)] + [f"test-{k}" for k in range(n_test)]
    worlds = [
        make_gridworld(
            name,
            height=height,
            width=width,
            n_pairs=n_pairs,
            min_pair_distance=min_pair_distance,
            rng=np.random.default_rng(child),
            colouring=colouring,
            n_regions=n_regions,
            smoothness=smoothness,
        )
        for name, child in zip(names, children, strict=True)
    ]
    return worlds[:n_train], worlds[n_train:]
