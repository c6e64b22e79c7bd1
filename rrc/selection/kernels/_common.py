"""What the kernel families share: the order of pairs, ``p log p`` and the check of a belief's
weights against a values array."""

from __future__ import annotations

import functools

import numpy as np


@functools.lru_cache(maxsize=256)
def pair_indices(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``numpy.triu_indices(n, k=1)``, every pair ``i < j`` of n items, computed once per n
    (read-only arrays)."""
    first, second = np.triu_indices(n, k=1)
    first.flags.writeable = False
    second.flags.writeable = False
    return first, second


def _entropy_terms(probabilities: np.ndarray) -> np.ndarray:
    """``p log p`` elementwise, 0 where ``p <= 0`` (no warning, no nan)."""
    return probabilities * np.log(np.maximum(probabilities, np.finfo(float).tiny))


def _check_weights(weights: np.ndarray, values: np.ndarray) -> np.ndarray:
    weights = np.asarray(weights, dtype=float)
    if values.shape[:1] != weights.shape:
        raise ValueError(
            f"weights: got shape {weights.shape}; allowed: {values.shape[:1]}, one weight per "
            f"reward of the first axis of the {values.shape} array"
        )
    return weights
