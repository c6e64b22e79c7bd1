"""Config groups shared by several pipelines: validation and construction from plain values.

A pipeline never imports another pipeline; what two of them read from the same config group
(the RGB worlds of ``conf/env/rgb_worlds.yaml``, used by Figures 3 and 4) lives here, and the
objects themselves are built by ``rrc.envs``.
"""

from __future__ import annotations

import numpy as np

from pipelines._validation import (
    ConfigError,
    lookup,
    require_keys,
    require_non_negative_int,
    require_one_of,
    require_positive_int,
    require_range,
)
from rrc.envs.gridworld import COLOURINGS, make_gridworlds

ENV_KEYS = ["name", "height", "width", "n_train", "n_test", "pairs_per_world",
            "min_pair_distance", "colouring", "n_regions", "smoothness", "seed"]


def validate_env(cfg) -> None:
    """The ``env`` group (conf/env/rgb_worlds.yaml) of Figures 3 and 4."""
    require_keys(cfg, "env", ENV_KEYS, required=ENV_KEYS)
    require_one_of(cfg, "env.name", ["rgb_worlds"])
    for key in ("height", "width", "n_train", "n_test", "pairs_per_world", "n_regions"):
        require_positive_int(cfg, f"env.{key}")
    if min(lookup(cfg, "env.height"), lookup(cfg, "env.width")) < 2:
        raise ConfigError("env.height, env.width: below 2; allowed: integers >= 2")
    distance = require_non_negative_int(cfg, "env.min_pair_distance")
    if distance > lookup(cfg, "env.height") + lookup(cfg, "env.width") - 2:
        raise ConfigError(
            f"env.min_pair_distance: got {distance}; allowed: at most height + width - 2"
        )
    pairs = _pair_count(lookup(cfg, "env.height"), lookup(cfg, "env.width"), distance)
    if lookup(cfg, "env.pairs_per_world") > pairs:
        raise ConfigError(
            f"env.pairs_per_world: got {lookup(cfg, 'env.pairs_per_world')}; allowed: at most "
            f"{pairs}, the start-goal pairs at distance >= env.min_pair_distance on the grid"
        )
    require_one_of(cfg, "env.colouring", COLOURINGS)
    require_range(cfg, "env.smoothness", 0.0, np.inf)
    require_non_negative_int(cfg, "env.seed")


def _pair_count(height: int, width: int, min_distance: int) -> int:
    """Ordered (start, goal) cell pairs at Manhattan distance >= ``min_distance``."""
    row_gaps = np.abs(np.arange(height)[:, None] - np.arange(height)[None, :]).ravel()
    column_gaps = np.abs(np.arange(width)[:, None] - np.arange(width)[None, :]).ravel()
    return int(np.count_nonzero(row_gaps[:, None] + column_gaps[None, :] >= min_distance))


def build_worlds(env: dict):
    """Training and held-out worlds from the ``env`` config (a plain dict)."""
    return make_gridworlds(
        n_train=env["n_train"],
        n_test=env["n_test"],
        height=env["height"],
        width=env["width"],
        n_pairs=env["pairs_per_world"],
        min_pair_distance=env["min_pair_distance"],
        seed=env["seed"],
        colouring=env["colouring"],
        n_regions=env["n_regions"],
        smoothness=env["smoothness"],
    )
