"""INQUIRE's ``linear_combo`` domain: its draws, its deterministic teacher and its two metrics.

The peer protocol of issue 19 is INQUIRE's (HARPLab/inquire, CoRL 2022) command
``scripts/corl22.py --domain linear_combo -I 1000 -N 1000 --queries 20 --tests 10 --runs 10``
with beta 20 for every modality. This module holds what the protocol fixes and no learner:
the true reward, the trajectory sampler, the teacher and the metrics, each as INQUIRE computes
it (docs/linear_domain.md lists every draw in order, with the INQUIRE file and function it
comes from, and the places where INQUIRE's code is ambiguous).

The domain
----------
A trajectory is one action ``a`` in ``[-1, 1]^d`` (``d = 8``); its features are the action
normalised, ``phi = a / ||a||``, a point on the unit sphere (INQUIRE:
``LinearCombination.trajectory_rollout``). A reward is ``w . phi``. The trajectory that is optimal
for ``w`` has the features ``w`` itself, not normalised (``optimal_trajectory_from_w``), so the
optimum of the true reward ``w*`` (unit norm) has reward 1 and the worst trajectory, ``-w*``,
reward -1. Here a trajectory *is* its feature vector, as INQUIRE's ``Trajectory.phi``.

The draws, and from which generator
-----------------------------------
- :func:`true_rewards`: ``np.random.default_rng(42)``, one normalised standard Gaussian of ``d``
  numbers per task, in task order (``LinearCombination.generate_random_reward``).
- :func:`sample_trajectories`: INQUIRE's ``TrajectorySampling.uniform_sampling`` on the legacy
  ``np.random.RandomState``: per trajectory sample, one uniform draw on [-1, 1] of size ``n`` per
  feature, feature 0 first. :func:`sample_actions` takes the same doubles from one call.
- :func:`initial_weight_samples` (``Inquire.initialize_weights``) and
  :func:`restart_weight_samples` (the restarts of ``Learning.gradient_descent``): the learner's
  100 weight samples, normalised Gaussians, drawn in INQUIRE's two different orders.
- :class:`LinearTeacher`: INQUIRE's ``OptimalTeacher``; its binary and correction pools come
  from a fresh ``np.random.RandomState(0)`` at every answer, so they are the same every time.

Functions take the generator they draw from. To reproduce INQUIRE's numbers, pass the generator
INQUIRE uses (a ``RandomState``; a ``Generator`` gives other numbers from the same rules).

Array conventions: ``actions[trajectory, feature]``, ``features[trajectory, feature]`` (unit
rows), ``weights[sample, feature]``, ``reward[feature]``; a metric is ``[...]`` over the leading
axes of its estimates ``estimate[..., feature]``.

Examples
--------
>>> import numpy as np
>>> from pipelines.linear_domain.domain import (LinearSample, LinearTeacher, distance, performance,
...                              true_reward)
>>> reward = true_reward()                                  # seed 42, 8 features
>>> sample = LinearSample.draw(1000, np.random.RandomState(0))
>>> teacher = LinearTeacher(reward)
>>> first, second = sample.features[:2]
>>> int(teacher.preference([first, second])) == int(second @ reward > first @ reward)
True
>>> round(float(distance(reward, reward)), 6), round(float(performance(reward, reward)), 6)
(0.0, 1.0)
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property

import numpy as np

from rrc.reward_space import check_count

__all__ = [
    "BINARY_QUANTILE",
    "N_FEATURES",
    "N_SAMPLES",
    "N_WEIGHT_SAMPLES",
    "REWARD_SEED",
    "TEACHER_SEED",
    "LinearSample",
    "LinearTeacher",
    "action_features",
    "distance",
    "initial_weight_samples",
    "performance",
    "point_estimate",
    "restart_weight_samples",
    "sample_actions",
    "sample_trajectories",
    "true_reward",
    "true_rewards",
]

N_FEATURES = 8
"""Features of the domain (``args_handler.setup_domain``: ``w_dim = 8``)."""
REWARD_SEED = 42
"""Seed of ``np.random.default_rng`` for the true rewards (``setup_domain``: ``seed = 42``)."""
N_SAMPLES = 1000
"""Trajectories per sample, the learner's and the teacher's (``-N 1000``)."""
N_WEIGHT_SAMPLES = 100
"""The learner's weight samples (``-M``, default 100)."""
TEACHER_SEED = 0
"""Seed of the teacher's ``RandomState``, fresh at every answer (``OptimalTeacher``)."""
BINARY_QUANTILE = 0.75
"""The binary teacher's quantile of its pool's rewards (``OptimalTeacher._alpha``)."""
POOL_BEST = 32
"""The best trajectories of each correction-pool batch a teacher keeps (``LinearTeacher``)."""
POOL_KEPT_BATCHES = 50_000
"""The batches whose best trajectories a teacher keeps, at most (about 2.3 kB each)."""

RandomSource = np.random.RandomState | np.random.Generator


def check_random_source(rng: RandomSource) -> RandomSource:
    if not isinstance(rng, np.random.RandomState | np.random.Generator):
        raise TypeError(f"rng: got {type(rng).__name__}; allowed: a numpy RandomState "
                        "(INQUIRE's numbers) or a numpy Generator")
    return rng


def check_vector(vector: np.ndarray, name: str, n_features: int | None = None) -> np.ndarray:
    vector = np.asarray(vector, dtype=float)
    if vector.ndim < 1 or (n_features is not None and vector.shape[-1] != n_features):
        wanted = "(feature,)" if n_features is None else f"(..., {n_features})"
        raise ValueError(f"{name}: got shape {vector.shape}; allowed: {wanted}")
    if not np.isfinite(vector).all():
        raise ValueError(f"{name}: got a non-finite entry; allowed: finite numbers")
    return vector


def _unit_rows(vectors: np.ndarray, name: str) -> np.ndarray:
    norms = np.linalg.norm(vectors, axis=-1, keepdims=True)
    if (norms == 0).any():
        raise ValueError(f"{name}: got a zero vector; allowed: vectors with a direction")
    return vectors / norms


# -- the true reward --

def true_rewards(n_tasks: int = 1, seed: int = REWARD_SEED,
                 n_features: int = N_FEATURES) -> np.ndarray:
    """The true rewards of INQUIRE's ``n_tasks`` tasks: normalised Gaussian draws.

    One generator ``np.random.default_rng(seed)`` for all tasks, one draw of ``n_features``
    standard normals per task, in task order, each divided by its norm
    (``LinearCombination.generate_random_reward``, called once by each ``Task``). Task ``t`` is
    the ``t``-th draw of the one stream, not a seed of its own: INQUIRE's ``--tasks 10`` gives
    ``true_rewards(10)``.

    Parameters
    ----------
    n_tasks : int, >= 1
    seed : int
        INQUIRE's is 42.
    n_features : int, >= 1

    Returns
    -------
    rewards : ndarray, shape (task, feature), unit rows

    Examples
    --------
    >>> import numpy as np
    >>> from pipelines.linear_domain.domain import true_rewards
    >>> rewards = true_rewards(3)
    >>> rewards.shape, bool(np.allclose(np.linalg.norm(rewards, axis=1), 1.0))
    ((3, 8), True)
    """
    n_tasks, n_features = check_count(n_tasks), check_count(n_features)
    rng = np.random.default_rng(seed)
    rewards = np.empty((n_tasks, n_features))
    for task in range(n_tasks):
        draw = rng.normal(0, 1, size=(n_features,))
        rewards[task] = draw / np.linalg.norm(draw)
    return rewards


def true_reward(seed: int = REWARD_SEED, n_features: int = N_FEATURES) -> np.ndarray:
    """The true reward of the protocol's one task: the first draw of :func:`true_rewards`.

    Returns
    -------
    reward : ndarray, shape (feature,), unit norm

    Examples
    --------
    >>> from pipelines.linear_domain.domain import true_reward
    >>> true_reward().round(3).tolist()
    [0.106, -0.362, 0.261, 0.328, -0.68, -0.454, 0.045, -0.11]
    """
    return true_rewards(1, seed, n_features)[0]


# -- trajectories --

def sample_actions(n: int, rng: RandomSource, n_features: int = N_FEATURES) -> np.ndarray:
    """``n`` random actions, uniform on ``[-1, 1]^d``, drawn as INQUIRE draws them.

    ``TrajectorySampling.uniform_sampling`` over the action range of ``LinearCombination``
    (bounds -1 and 1, both inclusive, one step per trajectory) calls, for each feature ``i`` in
    order, ``rng.uniform(-1, 1, size=(n, 1))``: column ``i`` of the actions. One call of size
    ``(d, n)`` takes the same doubles in the same order (a generator's uniforms are one flat
    stream), so the actions are those of INQUIRE for the same generator state, and the
    generator is left in the same state.

    Parameters
    ----------
    n : int, >= 1
    rng : numpy.random.RandomState or numpy.random.Generator
        INQUIRE's learner samples from its agent's ``RandomState(0)``, its teacher from a fresh
        ``RandomState(0)``.
    n_features : int, >= 1

    Returns
    -------
    actions : ndarray, shape (trajectory, feature), entries in [-1, 1)

    Examples
    --------
    >>> import numpy as np
    >>> from pipelines.linear_domain.domain import sample_actions
    >>> actions = sample_actions(5, np.random.RandomState(0))
    >>> actions.shape, bool((np.abs(actions) <= 1).all())
    ((5, 8), True)
    """
    n, n_features = check_count(n), check_count(n_features)
    return check_random_source(rng).uniform(-1.0, 1.0, size=(n_features, n)).T


def action_features(actions: np.ndarray) -> np.ndarray:
    """The features of the trajectories of ``actions``: each action divided by its norm.

    ``LinearCombination.trajectory_rollout``: ``state = action / ||action||`` and ``phi = state``.

    Parameters
    ----------
    actions : array, shape (..., feature), no zero row

    Returns
    -------
    features : ndarray, shape (..., feature), unit rows

    Examples
    --------
    >>> from pipelines.linear_domain.domain import action_features
    >>> action_features([[3.0, 4.0], [0.0, -2.0]]).tolist()
    [[0.6, 0.8], [0.0, -1.0]]
    """
    return _unit_rows(check_vector(actions, "actions"), "actions")


def sample_trajectories(n: int, rng: RandomSource, n_features: int = N_FEATURES) -> np.ndarray:
    """``n`` fresh random trajectories, as their features: :func:`sample_actions`, normalised.

    One query's sample of INQUIRE (``Inquire.generate_query``) and each pool of its teacher.
    The parameters are those of :func:`sample_actions`.

    Returns
    -------
    features : ndarray, shape (trajectory, feature), unit rows

    Examples
    --------
    >>> import numpy as np
    >>> from pipelines.linear_domain.domain import sample_trajectories
    >>> features = sample_trajectories(1000, np.random.RandomState(0))
    >>> features.shape, bool(np.allclose(np.linalg.norm(features, axis=1), 1.0))
    ((1000, 8), True)
    """
    return action_features(sample_actions(n, rng, n_features))


# -- the learner's weight samples --

def initial_weight_samples(n_samples: int, rng: RandomSource,
                           n_features: int = N_FEATURES) -> np.ndarray:
    """The learner's weight samples before any query, drawn as INQUIRE draws them.

    ``Inquire.initialize_weights``: ``rng.normal(0, 1, (d, M))``, each column divided by its
    norm, transposed; so sample ``m`` takes the ``m``-th number of each feature's block of ``M``.
    INQUIRE's ``rng`` is ``run``'s ``init_w_rand = RandomState(0)``, one stream for every run.

    Parameters
    ----------
    n_samples : int, >= 1
        ``M``, 100 in the protocol.
    rng : numpy.random.RandomState or numpy.random.Generator
    n_features : int, >= 1

    Returns
    -------
    weights : ndarray, shape (sample, feature), unit rows

    Examples
    --------
    Sample ``m`` is column ``m`` of one ``(d, M)`` draw:

    >>> import numpy as np
    >>> from pipelines.linear_domain.domain import initial_weight_samples
    >>> weights = initial_weight_samples(100, np.random.RandomState(0))
    >>> column = np.random.RandomState(0).normal(0, 1, (8, 100))[:, 1]
    >>> weights.shape, bool(np.allclose(weights[1], column / np.linalg.norm(column)))
    ((100, 8), True)
    """
    n_samples, n_features = check_count(n_samples, 1), check_count(n_features)
    draw = check_random_source(rng).normal(0, 1, (n_features, n_samples))
    return (draw / np.linalg.norm(draw, axis=0)).T


def restart_weight_samples(n_samples: int, rng: RandomSource,
                           n_features: int = N_FEATURES) -> np.ndarray:
    """The starting points of the learner's weight samples at an update, as INQUIRE draws them.

    ``Learning.gradient_descent`` starts each of its ``M`` samples at ``rng.normal(0, 1, d)``
    divided by its norm, one sample after the other (when no previous samples are passed in, as
    in the protocol): ``M`` consecutive blocks of ``d`` numbers, row-major, the transpose of the
    order of :func:`initial_weight_samples`. INQUIRE's ``rng`` is the agent's ``RandomState(0)``,
    the generator of its query samples. The parameters and the result are those of
    :func:`initial_weight_samples`.

    Examples
    --------
    The draws of INQUIRE's loop over its samples, one call of ``d`` numbers each:

    >>> import numpy as np
    >>> from pipelines.linear_domain.domain import restart_weight_samples
    >>> ours, inquire = np.random.RandomState(0), np.random.RandomState(0)
    >>> starts = restart_weight_samples(3, ours)
    >>> loop = [inquire.normal(0, 1, 8) for sample in range(3)]
    >>> bool(np.allclose(starts, [start / np.linalg.norm(start) for start in loop]))
    True
    """
    n_samples, n_features = check_count(n_samples, 1), check_count(n_features)
    draw = check_random_source(rng).normal(0, 1, (n_samples, n_features))
    return draw / np.linalg.norm(draw, axis=1, keepdims=True)


# -- the metrics --

def point_estimate(weights: np.ndarray) -> np.ndarray:
    """INQUIRE's estimate ``w_hat``: the mean of the learner's weight samples, not normalised.

    ``run`` measures ``np.mean(w_opt, axis=0)``: the mean of the converged samples that
    ``update_weights`` returns second (before the first query, the mean of the initial samples).
    Its norm is below 1 when the samples disagree, which lowers :func:`performance` but not
    :func:`distance`.

    Parameters
    ----------
    weights : array, shape (sample, feature)

    Returns
    -------
    estimate : ndarray, shape (feature,)

    Examples
    --------
    >>> from pipelines.linear_domain.domain import point_estimate
    >>> point_estimate([[1.0, 0.0], [0.0, 1.0]]).tolist()
    [0.5, 0.5]
    """
    weights = check_vector(weights, "weights")
    if weights.ndim != 2 or len(weights) == 0:
        raise ValueError(f"weights: got shape {weights.shape}; allowed: (sample, feature)")
    return weights.mean(axis=0)


def distance(estimate: np.ndarray, reward: np.ndarray) -> np.ndarray:
    """The angle between an estimate and the true reward, as a fraction of pi.

    ``Task.distance_from_ground_truth``: ``arccos(cos(w_hat, w*)) / pi``, 0 for the same
    direction, 1/2 for orthogonal and 1 for opposite ones; it ignores the estimate's norm.
    INQUIRE does not clip the cosine, so a cosine rounded past +-1 gives it NaN; here it is
    clipped to [-1, 1], which changes no finite value.

    Parameters
    ----------
    estimate : array, shape (..., feature), no zero vector
    reward : array, shape (feature,), not zero

    Returns
    -------
    distance : ndarray, shape (...), in [0, 1]

    Examples
    --------
    >>> from pipelines.linear_domain.domain import distance
    >>> distance([[2.0, 0.0], [0.0, 1.0], [-1.0, 0.0]], [1.0, 0.0]).round(6).tolist()
    [0.0, 0.5, 1.0]
    """
    reward = check_vector(reward, "reward")
    estimate = check_vector(estimate, "estimate", reward.shape[-1])
    norms = np.linalg.norm(estimate, axis=-1) * np.linalg.norm(reward)
    if (norms == 0).any():
        raise ValueError("distance: got a zero vector; allowed: an estimate and a reward "
                         "with a direction")
    cosine = np.dot(estimate, reward) / norms
    return np.arccos(np.clip(cosine, -1.0, 1.0)) / np.pi


def performance(estimate: np.ndarray, reward: np.ndarray) -> np.ndarray:
    """The true reward of the estimate's optimal trajectory, scaled from the worst to the best.

    ``run``: the robot plans with ``w_hat``; its trajectory is ``optimal_trajectory_from_w``,
    whose features are ``w_hat`` itself, so it earns ``w* . w_hat``. The best trajectory earns
    ``w* . w*`` and the worst, planned with ``-w*``, earns ``w* . (-w*)``; performance is
    ``(w* . w_hat - w* . (-w*)) / (w* . w* - w* . (-w*))``, that is ``(1 + w* . w_hat) / 2`` for a
    unit ``w*``: 1 for ``w_hat = w*``, 0 for ``-w*``, in [0, 1] for every estimate of norm at most
    ``||w*||`` (a mean of unit samples). INQUIRE records it for each of its 10 test states; in
    this domain every state is the zero vector, so the 10 values are equal.

    Parameters
    ----------
    estimate : array, shape (..., feature)
    reward : array, shape (feature,), not zero

    Returns
    -------
    performance : ndarray, shape (...)

    Examples
    --------
    >>> from pipelines.linear_domain.domain import performance
    >>> performance([[1.0, 0.0], [0.0, 1.0], [-0.5, 0.0]], [1.0, 0.0]).tolist()
    [1.0, 0.5, 0.25]
    """
    reward = check_vector(reward, "reward")
    estimate = check_vector(estimate, "estimate", reward.shape[-1])
    best, worst = np.dot(reward, reward), np.dot(reward, -reward)
    if best == worst:
        raise ValueError("performance: got a zero reward; allowed: a reward with a direction")
    return (np.dot(estimate, reward) - worst) / (best - worst)


# -- the environment of one sample --

class LinearSample:
    """One query's fresh sample of trajectories, as a :class:`rrc.feedback.FeedbackEnvironment`.

    A trajectory is its feature vector (shape ``(feature,)``), as INQUIRE's ``Trajectory.phi``.
    The sample is what INQUIRE's learner draws for one query (``Inquire.generate_query``); the
    groundings are:

    - comparison (INQUIRE's preference): two trajectories of the sample;
    - demonstration: ``all_trajectories()`` is the sample. INQUIRE's answered demonstration
      has the choice set ``[optimum] + sample`` (``OptimalTeacher.demonstration``), the optimum
      being :meth:`LinearTeacher.demonstration`;
    - correction: ``deformations(xi)`` is ``xi`` followed by the sample's other trajectories,
      the alternatives INQUIRE's query selection normalises a correction over
      (``Inquire.generate_prob_mat``). The teacher's correction comes from its own pool
      (:meth:`LinearTeacher.correction`), outside the sample; INQUIRE's update reads the
      answered correction as the pair (correction, shown) (``Learning.gradient_descent`` over
      ``Choice.options``), which is rrc's ``Feedback.improvement(env, correction, shown)``;
    - proxy reward and the robot's plan: ``optimal_trajectory(w)`` has the features ``w``.

    Parameters
    ----------
    features : array, shape (trajectory, feature)
        The sample's features (unit rows when drawn by :meth:`draw`).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Feedback
    >>> from pipelines.linear_domain.domain import LinearSample, LinearTeacher, true_reward
    >>> sample = LinearSample.draw(1000, np.random.RandomState(0))
    >>> shown = sample.features[:2]
    >>> answer = LinearTeacher(true_reward()).preference(shown)
    >>> Feedback.comparison(sample, list(shown), answer=answer, beta=20.0).choice_features.shape
    (2, 8)
    >>> len(sample.deformations(sample.features[0]))
    1000
    """

    def __init__(self, features: np.ndarray):
        features = check_vector(features, "features")
        if features.ndim != 2 or len(features) == 0:
            raise ValueError(f"features: got shape {features.shape}; "
                             "allowed: (trajectory, feature) with at least one trajectory")
        self._features = np.array(features)  # a copy: it is made read-only
        self._features.setflags(write=False)

    @classmethod
    def draw(cls, n: int, rng: RandomSource, n_features: int = N_FEATURES) -> LinearSample:
        """A fresh sample of ``n`` trajectories from ``rng`` (:func:`sample_trajectories`)."""
        return cls(sample_trajectories(n, rng, n_features))

    @property
    def features(self) -> np.ndarray:
        """``features[trajectory, feature]`` of the sample (read-only)."""
        return self._features

    @property
    def n_features(self) -> int:
        return self._features.shape[1]

    def __len__(self) -> int:
        return len(self._features)

    # -- the FeedbackEnvironment protocol --

    def trajectory_features(self, trajectory: np.ndarray) -> np.ndarray:
        """phi(xi): a trajectory is its feature vector, shape (feature,)."""
        trajectory = check_vector(trajectory, "trajectory", self.n_features)
        if trajectory.ndim != 1:
            raise ValueError(f"trajectory: got shape {trajectory.shape}; "
                             f"allowed: ({self.n_features},)")
        return trajectory

    def all_trajectories(self) -> Sequence[np.ndarray]:
        """The sample, in its drawn order (the demonstration's alternatives)."""
        return list(self._features)

    def deformations(self, trajectory: np.ndarray) -> list[np.ndarray]:
        """``trajectory``, then every trajectory of the sample but itself, in the drawn order."""
        trajectory = self.trajectory_features(trajectory)
        others = ~(self._features == trajectory).all(axis=1)
        return [trajectory, *self._features[others]]

    def optimal_trajectory(self, reward: np.ndarray) -> np.ndarray:
        """The trajectory optimal for ``reward``: features ``reward`` itself, not normalised.

        ``LinearCombination.optimal_trajectory_from_w``; the sphere's best point in the
        direction of ``reward``, scaled by its norm, which :func:`performance` relies on.
        """
        return self.trajectory_features(reward).copy()


# -- the teacher --

class LinearTeacher:
    """INQUIRE's ``OptimalTeacher`` in this domain: deterministic answers from the true reward.

    ``beta`` does not enter: it is the learner's model only. Rewards are ``w* . phi``.

    - **preference** (:meth:`preference`): the shown trajectory of highest reward, the first of
      ties (``np.argmax``).
    - **binary** (:meth:`binary`): +1 when the shown trajectory's reward is at least
      :attr:`threshold`, the reward at the 0.75 quantile of the teacher's own pool of ``N``
      fresh trajectories (``RandomState(0)``), read off INQUIRE's CDF: the pool's rewards
      sorted, ``cdf = np.linspace(0, 1, N)``, the threshold the sorted reward at the first
      index with ``cdf >= 0.75``. For ``N = 1000`` that is index 750, ``np.percentile(...,
      75, method="higher")``, above numpy's default (linear) 75th percentile.
    - **correction** (:meth:`correction`): from a pool of trajectories at least as good as the
      shown one (:meth:`correction_pool`), the one of highest ratio of scaled reward gain to
      scaled distance to the shown one (INQUIRE's ``alpha = 1``): not simply the pool's best.
      None when the shown trajectory is already optimal or nothing in the pool beats it.
    - **demonstration** (:meth:`demonstration`): the optimal trajectory, features ``w*``.

    Parameters
    ----------
    reward : array, shape (feature,)
        The true reward ``w*``.
    n_samples : int, >= 1
        ``N`` of the teacher's pools, INQUIRE's ``-N`` (1000).
    quantile : float in [0, 1]
        The binary teacher's quantile, INQUIRE's 0.75.
    seed : int
        The seed of the pools' ``RandomState``, INQUIRE's 0.
    max_batches : int, >= 1
        A correction pool draws batches of ``N`` until ``N`` are at least as good as the shown
        trajectory; INQUIRE has no bound (a shown trajectory near the optimum makes it loop for
        very long). Past ``max_batches`` batches this raises a RuntimeError.

    Examples
    --------
    >>> import numpy as np
    >>> from pipelines.linear_domain.domain import LinearTeacher, sample_trajectories, true_reward
    >>> reward = true_reward()
    >>> teacher = LinearTeacher(reward)
    >>> shown = sample_trajectories(3, np.random.RandomState(1))
    >>> teacher.preference(shown) == int(np.argmax(shown @ reward))
    True
    >>> [teacher.binary(xi) == bool(xi @ reward >= teacher.threshold) for xi in shown]
    [True, True, True]
    >>> corrected = teacher.correction(shown[0])
    >>> bool(corrected @ reward > shown[0] @ reward)
    True
    """

    def __init__(self, reward: np.ndarray, n_samples: int = N_SAMPLES,
                 quantile: float = BINARY_QUANTILE, seed: int = TEACHER_SEED,
                 max_batches: int = 100_000):
        self.reward = np.array(check_vector(reward, "reward"))  # a copy: it is made read-only
        if self.reward.ndim != 1 or not self.reward.any():
            raise ValueError(f"reward: got shape {self.reward.shape}; allowed: a non-zero "
                             "vector (feature,)")
        self.reward.setflags(write=False)
        self.n_samples = check_count(n_samples)
        if not 0.0 <= quantile <= 1.0:
            raise ValueError(f"quantile: got {quantile!r}; allowed: a number in [0, 1]")
        self.quantile = float(quantile)
        self.seed = int(seed)
        self.max_batches = check_count(max_batches)
        self._best: list[tuple[np.ndarray, np.ndarray, float]] = []  # _best_of_batch
        self._stream = None

    @property
    def n_features(self) -> int:
        return self.reward.shape[0]

    def _shown(self, trajectories: np.ndarray, name: str) -> np.ndarray:
        return check_vector(trajectories, name, self.n_features)

    def rewards(self, features: np.ndarray) -> np.ndarray:
        """``w* . phi`` of trajectories ``features[..., feature]``: shape (...)."""
        return np.dot(self._shown(features, "features"), self.reward)

    # -- the pools --

    def _batches(self, size: int):
        """The pools' stream: batches of ``N`` trajectories from ``RandomState(seed)``, in order.

        Drawn ``size`` batches per call at most; the uniforms are one stream, so the batches are
        those of INQUIRE's successive ``uniform_sampling`` calls on the one generator.
        """
        rng = np.random.RandomState(self.seed)
        drawn, chunk = 0, 1
        while drawn < size:
            chunk = min(chunk, size - drawn)
            actions = rng.uniform(-1.0, 1.0, size=(chunk, self.n_features, self.n_samples))
            yield from action_features(actions.transpose(0, 2, 1))
            drawn += chunk
            chunk = min(2 * chunk, 64)

    @cached_property
    def binary_pool(self) -> np.ndarray:
        """The binary teacher's pool: the first batch, ``features[trajectory, feature]``."""
        return next(self._batches(1))

    @cached_property
    def threshold(self) -> float:
        """The binary threshold: the pool's reward at the quantile, read off INQUIRE's CDF."""
        rewards = np.sort(np.dot(self.binary_pool, self.reward))
        cdf = np.linspace(0, 1, self.n_samples)
        return float(rewards[np.argwhere(cdf >= self.quantile)[0, 0]])

    def correction_pool(self, least_reward: float) -> np.ndarray:
        """The correction teacher's pool for a shown trajectory of reward ``least_reward``.

        ``OptimalTeacher.correction`` draws batches of ``N`` trajectories from one fresh
        ``RandomState(seed)`` and keeps every trajectory with reward ``>= least_reward``, until
        ``N`` or more are kept at the end of a batch: so the pool holds the kept trajectories of
        whole batches, between ``N`` and ``2 N - 1`` of them, in the drawn order. The first
        batch is :attr:`binary_pool`.

        Every call draws the same batches, so the teacher keeps each batch's
        :data:`POOL_BEST` best trajectories (with their rewards, in the drawn order) as it draws
        them, for its first :data:`POOL_KEPT_BATCHES` batches: a pool whose every batch keeps
        only trajectories among its best is taken from them (the same rows in the same order),
        any other is drawn again.

        Returns
        -------
        pool : ndarray, shape (trajectory, feature)
        """
        pool = self._kept_pool(least_reward)
        return self._drawn_pool(least_reward) if pool is None else pool

    def _drawn_pool(self, least_reward: float) -> np.ndarray:
        """:meth:`correction_pool`, its batches drawn again."""
        kept, count = [], 0
        for batch in self._batches(self.max_batches):
            good = batch[np.dot(batch, self.reward) >= least_reward]
            kept.append(good)
            count += len(good)
            if count >= self.n_samples:
                return np.concatenate(kept)
        raise RuntimeError(
            f"correction: fewer than {self.n_samples} of {self.max_batches} x {self.n_samples} "
            f"trajectories reach the shown reward {least_reward:.6g}; raise max_batches")

    def _kept_pool(self, least_reward: float) -> np.ndarray | None:
        """:meth:`correction_pool` from the batches' kept best trajectories; None where a batch
        may keep one that is not among them, or past the batches kept."""
        kept, count = [], 0
        for index in range(min(self.max_batches, POOL_KEPT_BATCHES)):
            rewards, rows, floor = self._best_of_batch(index)
            if least_reward <= floor:  # a trajectory not kept may reach the shown reward
                return None
            good = rewards >= least_reward
            kept.append(rows[good])
            count += int(good.sum())
            if count >= self.n_samples:
                return np.concatenate(kept)
        return None

    def _best_of_batch(self, index: int) -> tuple[np.ndarray, np.ndarray, float]:
        """Batch ``index``'s best trajectories: their rewards, their features (in the drawn
        order), and the best reward among the others (-inf when none is left out)."""
        while len(self._best) <= index:
            if self._stream is None:
                self._stream = self._batches(self.max_batches)
            batch = next(self._stream)
            rewards = np.dot(batch, self.reward)  # as :meth:`_drawn_pool` computes them
            if len(batch) > POOL_BEST:
                order = np.argpartition(rewards, -(POOL_BEST + 1))
                floor, best = float(rewards[order[-(POOL_BEST + 1)]]), np.sort(order[-POOL_BEST:])
            else:
                floor, best = -np.inf, np.arange(len(batch))
            self._best.append((rewards[best], batch[best], floor))
        return self._best[index]

    # -- the answers --

    def preference(self, trajectories: np.ndarray) -> int:
        """The index of the best of the shown ``trajectories[option, feature]`` (first of ties).

        ``OptimalTeacher.preference``.
        """
        trajectories = self._shown(trajectories, "trajectories")
        if trajectories.ndim != 2:
            raise ValueError(f"trajectories: got shape {trajectories.shape}; "
                             "allowed: (option, feature)")
        return int(np.argmax(self.rewards(trajectories)))

    def binary(self, trajectory: np.ndarray) -> bool:
        """+1 (True) when the shown trajectory's reward reaches :attr:`threshold`, else -1 (False).

        ``OptimalTeacher.binary_feedback``: ``query_reward >= threshold_reward``.
        """
        return bool(self.rewards(self._one(trajectory)) >= self.threshold)

    def correction(self, trajectory: np.ndarray) -> np.ndarray | None:
        """The teacher's correction of the shown trajectory, or None (INQUIRE gives no feedback).

        ``OptimalTeacher.correction``, with ``r_0`` the shown trajectory's reward: None if it
        equals the optimum's ``w* . w*``; else, over :meth:`correction_pool` ``(r_0)`` with
        rewards ``r`` and distances ``d`` to the shown trajectory (the angle over pi, cosine
        clipped), the largest ``((r - r_0) / (max r - r_0)) / (exp(d) / max exp(d))``, the first of
        ties; None if ``max r == r_0``.

        Returns
        -------
        correction : ndarray, shape (feature,), or None
        """
        shown = self._one(trajectory)
        least = self.rewards(shown)
        if least == np.dot(self.reward, self.reward):
            return None
        pool = self.correction_pool(least)
        rewards = np.dot(pool, self.reward)
        best = rewards.max()
        if best == least:
            return None
        gains = (rewards - least) / (best - least)
        cosine = np.dot(pool, shown) / (np.linalg.norm(pool, axis=1) * np.linalg.norm(shown))
        spread = np.exp(np.arccos(np.clip(cosine, -1.0, 1.0)) / np.pi)
        return pool[int(np.argmax(gains / (spread / spread.max())))].copy()

    def demonstration(self) -> np.ndarray:
        """The demonstrated trajectory: the optimum, features ``w*`` (``OptimalTeacher``)."""
        return np.array(self.reward)

    def _one(self, trajectory: np.ndarray) -> np.ndarray:
        trajectory = self._shown(trajectory, "trajectory")
        if trajectory.ndim != 1:
            raise ValueError(f"trajectory: got shape {trajectory.shape}; "
                             f"allowed: ({self.n_features},)")
        if not trajectory.any():
            raise ValueError("trajectory: got the zero vector; allowed: a trajectory's features")
        return trajectory
