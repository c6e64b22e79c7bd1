"""Information gain of Boltzmann queries (Appendix C) against plain NumPy and a plain loop.

``python -m benchmarks gains``. Inputs: 1000 rewards of the sphere with a random belief, the
values of M = 32 trajectories (random features in [0, 4]^3), beta = 1.

* Comparisons, every pair of the 32 (496 queries): :func:`rrc.selection.comparison_gains`
  against (a) the plain vectorized NumPy version one writes first (the pairs' value
  differences, a sigmoid, the marginal's entropy minus the expected conditional entropy, two
  matrix-vector products) and (b) a plain Python loop over (query, reward) pairs.
* A demonstration (the 32 trajectories as one choice set) and 200 queries of 4 options:
  :func:`rrc.selection.query_gains` against the plain vectorized softmax version.

Each prints ns per (query, reward) pair. At beta = 1e4 the plain vectorized versions overflow
(``exp`` of a large difference): the library's gains stay finite, which is checked here too.
"""

from __future__ import annotations

import math

import numpy as np

from benchmarks._timing import compare
from rrc.reward_space import fibonacci_sphere
from rrc.selection import comparison_gains, query_gains

N_REWARDS = 1_000
N_TRAJECTORIES = 32
BETA = 1.0


def problem(n_rewards: int = N_REWARDS, n_trajectories: int = N_TRAJECTORIES, seed: int = 0):
    """``values[reward, trajectory]`` and belief weights."""
    rng = np.random.default_rng(seed)
    rewards = fibonacci_sphere(n_rewards)
    values = rewards @ rng.uniform(0, 4, (n_trajectories, 3)).T
    weights = rng.dirichlet(np.ones(n_rewards))
    return values, weights


def plain_binary_entropy(p: np.ndarray) -> np.ndarray:
    """``-p log p - (1 - p) log(1 - p)`` elementwise (0 log 0 = 0)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return -np.nan_to_num(p * np.log(p)) - np.nan_to_num((1 - p) * np.log1p(-p))


def plain_pair_gains(values: np.ndarray, weights: np.ndarray, beta: float) -> np.ndarray:
    """The plain vectorized version one writes first: the pairs' value differences, a
    sigmoid, the marginal's entropy minus the expected conditional entropy."""
    first, second = np.triu_indices(values.shape[1], k=1)
    with np.errstate(over="ignore"):
        p_first = 1.0 / (1.0 + np.exp(-beta * (values[:, first] - values[:, second])))
    return plain_binary_entropy(weights @ p_first) - weights @ plain_binary_entropy(p_first)


def plain_softmax_gains(values: np.ndarray, weights: np.ndarray, beta: float) -> np.ndarray:
    """Vectorized Eq. 1 (no shift: it overflows for large beta) then the gain,
    ``values[reward, ..., choice]``."""
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        exponentials = np.exp(beta * values)
        probabilities = exponentials / exponentials.sum(axis=-1, keepdims=True)
        marginal = np.tensordot(weights, probabilities, axes=1)
        marginal_entropy = -np.nan_to_num(marginal * np.log(marginal)).sum(axis=-1)
        entropy = -np.nan_to_num(probabilities * np.log(probabilities)).sum(axis=-1)
    return marginal_entropy - np.tensordot(weights, entropy, axes=1)


def looped_pair_gains(values: np.ndarray, weights: np.ndarray, beta: float) -> np.ndarray:
    """One (pair, reward) at a time, in plain Python floats."""
    n_rewards, n_trajectories = values.shape
    table = values.tolist()
    weight_list = weights.tolist()
    gains = []
    for i in range(n_trajectories):
        for j in range(i + 1, n_trajectories):
            marginal, conditional = 0.0, 0.0
            for r in range(n_rewards):
                difference = beta * (table[r][i] - table[r][j])
                p = 1.0 / (1.0 + math.exp(-difference)) if difference > -700 else 0.0
                q = 1.0 - p
                entropy = -(p * math.log(p) if p > 0 else 0.0) - (q * math.log(q) if q > 0 else 0.0)
                marginal += weight_list[r] * p
                conditional += weight_list[r] * entropy
            m, n = marginal, 1.0 - marginal
            gains.append(-(m * math.log(m) if m > 0 else 0.0) - (n * math.log(n) if n > 0 else 0.0)
                         - conditional)
    return np.array(gains)


def _ns_per_pair(row: dict, pairs: int) -> dict:
    row["fast_ns_per_pair"] = row["fast_seconds"] * 1e9 / pairs
    row["reference_ns_per_pair"] = row["reference_seconds"] * 1e9 / pairs
    print(f"  ns per (query, reward) pair: fast {row['fast_ns_per_pair']:.1f}, reference "
          f"{row['reference_ns_per_pair']:.1f}")
    return row


def main() -> dict:
    values, weights = problem()
    candidates = np.arange(N_TRAJECTORIES)
    n_pairs = N_TRAJECTORIES * (N_TRAJECTORIES - 1) // 2
    size = f"{n_pairs} pairs of {N_TRAJECTORIES} trajectories, {N_REWARDS} rewards, beta {BETA}"
    results = {}

    def library_pairs():
        return comparison_gains(values, weights, BETA, candidates)[0]

    results["pairs_vs_numpy"] = _ns_per_pair(compare(
        f"comparison gains vs plain NumPy, {size}", library_pairs,
        lambda: plain_pair_gains(values, weights, BETA), repeats=7,
    ), n_pairs * N_REWARDS)
    results["pairs_vs_loop"] = _ns_per_pair(compare(
        f"comparison gains vs a loop over (query, reward), {size}", library_pairs,
        lambda: looped_pair_gains(values, weights, BETA), repeats=2,
    ), n_pairs * N_REWARDS)
    results["demonstration"] = _ns_per_pair(compare(
        f"demonstration gain vs plain NumPy, {N_TRAJECTORIES} choices, {N_REWARDS} rewards",
        lambda: float(query_gains(values, weights, BETA)),  # one query: all 32 choices
        lambda: float(plain_softmax_gains(values, weights, BETA)), repeats=15,
    ), N_REWARDS)
    rng = np.random.default_rng(1)
    small_sets = values[:, rng.integers(0, N_TRAJECTORIES, (200, 4))]
    results["four_options"] = _ns_per_pair(compare(
        f"gains of 200 queries of 4 options vs plain NumPy, {N_REWARDS} rewards",
        lambda: query_gains(small_sets, weights, BETA),
        lambda: plain_softmax_gains(small_sets, weights, BETA), repeats=7,
    ), 200 * N_REWARDS)

    large = 1e4
    library = comparison_gains(values, weights, large, candidates)[0]
    plain = plain_pair_gains(values, weights, large)
    demonstration = float(query_gains(values, weights, large))
    plain_demonstration = float(plain_softmax_gains(values, weights, large))
    finite = bool(np.isfinite(library).all() and np.isfinite(demonstration))
    print(f"beta = {large:g}: library gains finite: {finite}; plain NumPy: pairs finite "
          f"{bool(np.isfinite(plain).all())} (largest difference "
          f"{np.abs(plain - library).max():.1e}), "
          f"demonstration {plain_demonstration:.4g} against the library's {demonstration:.4g}")
    if not finite:
        raise AssertionError("the library's gains are not finite at beta = 1e4")
    results["large_beta_finite"] = finite
    return results


if __name__ == "__main__":
    main()
