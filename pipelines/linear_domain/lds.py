"""INQUIRE's ``linear_dynamical_system`` domain: its tasks, sampler, teacher and metrics, in numpy.

A second INQUIRE domain beside :mod:`pipelines.linear_domain.domain` (issue 30, point 6), read
from INQUIRE's code (HARPLab/inquire): ``inquire/environments/linear_dynamical_system.py`` at
``0730e83e`` (the version with ``Range`` action spaces and ``trajectory_rollout``, of the same
set as the ``linear_combo`` files docs/linear_domain.md lists), configured as
``args_handler.setup_domain`` does for ``--domain linear_system`` (``trajectory_length=15``, the
defaults otherwise) and as ``scripts/run_inquire.sh`` runs it (``-I 1000 -N 1000 --tests 10``).
This module holds what the protocol fixes and no learner, with the same names as the
``linear_combo`` module where the two agree.

The domain
----------
A state is ``x`` in R^4, the dynamics ``x <- x + u`` with a control ``u`` in ``[-1, 1]^4``.
A trajectory is 15 controls, each held for 6 time steps (90 steps in all), from a start state
``x_0``; step ``t`` pairs the state ``x_t`` with the control applied in it. Its 8 features are
the means over the 90 steps of ``exp(-|x_t,i|)`` (4 state features, 1 at the goal, the origin)
and of ``exp(-|u_t,i|)`` (4 control features, 1 for no effort): every feature is in (0, 1]. A
reward is ``w . phi``. INQUIRE's rollout stops early when a state is within ``np.isclose`` of the
origin in every coordinate; a drawn trajectory reaches that with probability 0 (a start state is
``15 U[0, 1)^4`` and controls are continuous), and here it never stops early.

The optimal trajectory for ``w`` at a state is INQUIRE's (``optimal_trajectory_from_w``): the best
for ``w`` of a fixed pool of ``N_OPTIMAL`` trajectories drawn from a fresh ``RandomState(0)`` at
that state, not an optimum over all controls. So "optimal" is relative to that pool, the same
pool for every ``w`` at a state.

The draws, and from which generator
-----------------------------------
- :func:`draw_tasks`: one ``np.random.RandomState(0)`` (``run``'s ``test_state_rand``) for every
  task, in task order: the task's query states (``runs x queries`` of them), its test states,
  then its reward: ``[1, 1, 1, 1]`` for the states and ``normal(0, 0.25)`` for the controls,
  normalised (``generate_random_reward``). Every true reward values being near the goal.
- :func:`sample_controls`: ``TrajectorySampling.uniform_sampling`` over the ``Range`` action
  space: for each state coordinate ``i`` in order, one ``rng.uniform(-1, 1, (n, 15))`` block.
- :class:`LDSTeacher`: INQUIRE's ``OptimalTeacher``; its pools come from a fresh
  ``RandomState(0)`` at the query's start state, so they are the same for every answer there.
- The learner's weight samples are the domain's own: :func:`initial_weight_samples` and
  :func:`restart_weight_samples` are those of the ``linear_combo`` module.

Array conventions: ``controls[trajectory, control, coordinate]``, ``states[trajectory, step,
coordinate]`` and ``actions[trajectory, step, coordinate]`` (step = time step, 90 of them),
``features[trajectory, feature]``, ``state[coordinate]``, ``reward[feature]``.

Examples
--------
>>> import numpy as np
>>> from pipelines.linear_domain.lds import LDSSample, LDSTeacher, draw_tasks
>>> task = draw_tasks(1, n_query_states=2)[0]
>>> sample = LDSSample.draw(50, np.random.RandomState(0), task.query_states[0])
>>> sample.features.shape, bool(((sample.features > 0) & (sample.features <= 1)).all())
((50, 8), True)
>>> teacher = LDSTeacher(task.reward, n_samples=50, n_optimal=50).at(sample)
>>> first, second = sample.features[:2]
>>> teacher.preference([first, second]) == int(second @ task.reward > first @ task.reward)
True
"""

from __future__ import annotations

import copy
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from pipelines.linear_domain.domain import (
    BINARY_QUANTILE,
    TEACHER_SEED,
    LinearSample,
    LinearTeacher,
    RandomSource,
    check_random_source,
    check_vector,
    distance,
    initial_weight_samples,
    restart_weight_samples,
)
from rrc.reward_space import check_count

__all__ = [
    "N_CONTROLS",
    "N_FEATURES",
    "N_OPTIMAL",
    "N_TEST_STATES",
    "STATE_SIZE",
    "STEPS_PER_CONTROL",
    "TASK_SEED",
    "LDSSample",
    "LDSTask",
    "LDSTeacher",
    "distance",
    "draw_tasks",
    "dtw_distance",
    "initial_weight_samples",
    "optimal_pool",
    "performance",
    "restart_weight_samples",
    "rollout",
    "sample_controls",
    "sample_trajectories",
    "trajectory_features",
    "true_rewards",
]

STATE_SIZE = 4
"""Coordinates of a state and of a control (``state_vector_size``, default 4)."""
N_FEATURES = 2 * STATE_SIZE
"""Features: one per state coordinate, one per control coordinate (``w_dim``)."""
N_CONTROLS = 15
"""Controls per trajectory (``setup_domain``: ``trajectory_length = 15``)."""
STEPS_PER_CONTROL = 6
"""Time steps each control is held (``timesteps = 90`` over 15 controls)."""
START_SCALE = 15.0
"""A start state is ``START_SCALE * U[0, 1)^4`` (``generate_random_state``)."""
CONTROL_REWARD_SCALE = 0.25
"""The standard deviation of a true reward's control weights (``generate_random_reward``)."""
TASK_SEED = 0
"""Seed of the tasks' ``RandomState`` (``run``: ``test_state_rand = RandomState(0)``)."""
N_OPTIMAL = 1000
"""Trajectories of the optimum's pool (``-I 1000``, ``optimal_trajectory_iterations``)."""
N_TEST_STATES = 10
"""Test states of a task, where performance is measured (``--tests 10``)."""
PROTOCOL_QUERY_STATES = 10 * 20
"""Query states per task in the protocol: ``--runs 10`` x ``--queries 20``."""


# -- tasks --

@dataclass(frozen=True, eq=False)
class LDSTask:
    """One task of INQUIRE's ``Task``: its true reward, query states and test states.

    ``reward[feature]`` (unit norm), ``query_states[state, coordinate]`` (query ``k`` of run ``r``
    starts at ``query_states[r * queries + k]``: INQUIRE's ``state_idx`` runs on across a task's
    runs) and ``test_states[state, coordinate]``.
    """

    reward: np.ndarray
    query_states: np.ndarray
    test_states: np.ndarray


def draw_tasks(n_tasks: int = 1, n_query_states: int = PROTOCOL_QUERY_STATES,
               n_test_states: int = N_TEST_STATES, seed: int = TASK_SEED) -> list[LDSTask]:
    """INQUIRE's ``n_tasks`` tasks, drawn in its order from one ``RandomState(seed)``.

    Each ``Task.__init__`` draws its query states, then its test states (each
    ``15 * rng.random((4, 1))``), then its reward (``rng.normal(0, 0.25, 4)`` after four ones,
    normalised); the next task continues the stream. So a task's reward depends on how many
    states come before it: the protocol's are 200 query states (10 runs x 20 queries) and 10
    test states.

    Returns
    -------
    tasks : list of :class:`LDSTask`

    Examples
    --------
    >>> import numpy as np
    >>> from pipelines.linear_domain.lds import draw_tasks
    >>> task = draw_tasks(1)[0]
    >>> task.query_states.shape, task.test_states.shape, bool(np.all(task.reward[:4] > 0))
    ((200, 4), (10, 4), True)
    """
    n_tasks, n_test_states = check_count(n_tasks, name="n_tasks"), check_count(n_test_states,
                                                                               name="n_test_states")
    n_query_states = check_count(n_query_states, 0, name="n_query_states")
    rng = np.random.RandomState(seed)
    tasks = []
    for _ in range(n_tasks):
        query = [START_SCALE * rng.random_sample((STATE_SIZE, 1))[:, 0]
                 for _ in range(n_query_states)]
        test = [START_SCALE * rng.random_sample((STATE_SIZE, 1))[:, 0]
                for _ in range(n_test_states)]
        reward = np.concatenate([np.ones(STATE_SIZE),
                                 rng.normal(0, CONTROL_REWARD_SCALE, size=(STATE_SIZE,))])
        tasks.append(LDSTask(reward / np.linalg.norm(reward),
                             np.array(query).reshape(n_query_states, STATE_SIZE),
                             np.array(test)))
    return tasks


def true_rewards(n_tasks: int = 1, n_query_states: int = PROTOCOL_QUERY_STATES,
                 n_test_states: int = N_TEST_STATES, seed: int = TASK_SEED) -> np.ndarray:
    """The true rewards of :func:`draw_tasks`: ``rewards[task, feature]``, unit rows."""
    return np.array([task.reward for task in draw_tasks(n_tasks, n_query_states, n_test_states,
                                                        seed)])


# -- trajectories --

def _check_state(state: np.ndarray) -> np.ndarray:
    state = check_vector(state, "state", STATE_SIZE)
    if state.ndim != 1:
        raise ValueError(f"state: got shape {state.shape}; allowed: ({STATE_SIZE},)")
    return state


def sample_controls(n: int, rng: RandomSource, n_controls: int = N_CONTROLS) -> np.ndarray:
    """``n`` random control sequences, uniform on ``[-1, 1]``, drawn as INQUIRE draws them.

    ``uniform_sampling`` fills coordinate ``i`` of every trajectory's controls with one
    ``rng.uniform(-1, 1, size=(n, n_controls))`` call, coordinate 0 first (the bounds are
    inclusive: no redraw). One call of shape ``(4, n, n_controls)`` takes the same doubles in the
    same order.

    Returns
    -------
    controls : ndarray, shape (trajectory, control, coordinate), entries in [-1, 1)

    Examples
    --------
    >>> import numpy as np
    >>> from pipelines.linear_domain.lds import sample_controls
    >>> controls = sample_controls(3, np.random.RandomState(0))
    >>> controls.shape, bool(np.allclose(controls[:, :, 0],
    ...                                  np.random.RandomState(0).uniform(-1, 1, (3, 15))))
    ((3, 15, 4), True)
    """
    n, n_controls = check_count(n), check_count(n_controls, name="n_controls")
    draw = check_random_source(rng).uniform(-1.0, 1.0, size=(STATE_SIZE, n, n_controls))
    return draw.transpose(1, 2, 0)


def rollout(start_state: np.ndarray, controls: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The states and the held controls of trajectories from ``start_state``.

    ``trajectory_rollout``: each control is repeated ``STEPS_PER_CONTROL`` times; step ``t``
    records the state, then adds its control (sums in INQUIRE's order, the start state first).

    Parameters
    ----------
    start_state : array, shape (coordinate,)
    controls : array, shape (trajectory, control, coordinate)

    Returns
    -------
    states, actions : ndarray, shape (trajectory, step, coordinate)
    """
    start = _check_state(start_state)
    controls = check_vector(controls, "controls", STATE_SIZE)
    if controls.ndim != 3:
        raise ValueError(f"controls: got shape {controls.shape}; "
                         f"allowed: (trajectory, control, {STATE_SIZE})")
    actions = controls.repeat(STEPS_PER_CONTROL, axis=1)
    steps = np.concatenate([np.broadcast_to(start, (len(actions), 1, STATE_SIZE)),
                            actions[:, :-1]], axis=1)
    return np.cumsum(steps, axis=1), actions


def trajectory_features(states: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """The features of trajectories: the means over steps of ``exp(-|x|)`` and ``exp(-|u|)``.

    ``features_from_trajectory(use_mean=True)`` over ``features(action, state)``.

    Parameters
    ----------
    states, actions : array, shape (..., step, coordinate)

    Returns
    -------
    features : ndarray, shape (..., feature), entries in (0, 1]

    Examples
    --------
    >>> import numpy as np
    >>> from pipelines.linear_domain.lds import trajectory_features
    >>> trajectory_features(np.zeros((1, 2, 4)), np.ones((1, 2, 4))).round(3).tolist()
    [[1.0, 1.0, 1.0, 1.0, 0.368, 0.368, 0.368, 0.368]]
    """
    states, actions = np.asarray(states, dtype=float), np.asarray(actions, dtype=float)
    if states.shape != actions.shape or states.ndim < 2:
        raise ValueError(f"states, actions: got shapes {states.shape}, {actions.shape}; "
                         "allowed: the same shape (..., step, coordinate)")
    return np.concatenate([np.exp(-np.abs(states)).mean(axis=-2),
                           np.exp(-np.abs(actions)).mean(axis=-2)], axis=-1)


_DTW_CHUNK = 256


def dtw_distance(paths: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Dynamic time warping distances of ``paths`` to ``reference``, normalised by ``n + m``.

    INQUIRE's ``distance_between_trajectories`` for this domain: ``dtw.dtw`` (dtw-python's
    defaults: Euclidean local distance, the ``symmetric2`` step pattern, whose diagonal step
    costs twice) between the sequences of the first two state coordinates, its
    ``normalizedDistance`` (the total cost over ``n + m``). Vectorised over ``paths`` and along
    the anti-diagonals of the cost matrix.

    Parameters
    ----------
    paths : array, shape (path, step, dim)
    reference : array, shape (step', dim)

    Returns
    -------
    distances : ndarray, shape (path,), >= 0, 0 for ``reference`` itself

    Examples
    --------
    >>> import numpy as np
    >>> from pipelines.linear_domain.lds import dtw_distance
    >>> line = np.arange(4.0)[:, None]
    >>> dtw_distance(np.stack([line, line + 1]), line).tolist()
    [0.0, 0.25]
    """
    paths = check_vector(paths, "paths")
    reference = check_vector(reference, "reference", paths.shape[-1])
    if paths.ndim != 3 or reference.ndim != 2:
        raise ValueError(f"paths, reference: got shapes {paths.shape}, {reference.shape}; "
                         "allowed: (path, step, dim), (step', dim)")
    if len(paths) > _DTW_CHUNK:  # a bound on the (path, step, step') cost matrices' memory
        return np.concatenate([dtw_distance(paths[start:start + _DTW_CHUNK], reference)
                               for start in range(0, len(paths), _DTW_CHUNK)])
    n, m = paths.shape[1], reference.shape[0]
    local = np.sqrt(sum((paths[:, :, None, k] - reference[None, None, :, k]) ** 2
                        for k in range(paths.shape[-1])))  # (path, step, step'), Euclidean
    cost = np.full((len(paths), n, m), np.inf)
    for diagonal in range(n + m - 1):
        i = np.arange(max(0, diagonal - m + 1), min(n, diagonal + 1))
        j = diagonal - i
        d = local[:, i, j]
        if diagonal == 0:
            cost[:, 0, 0] = d[:, 0]
            continue
        best = np.full_like(d, np.inf)
        ok = (i > 0) & (j > 0)
        best[:, ok] = cost[:, i[ok] - 1, j[ok] - 1] + 2 * d[:, ok]
        ok = i > 0
        best[:, ok] = np.minimum(best[:, ok], cost[:, i[ok] - 1, j[ok]] + d[:, ok])
        ok = j > 0
        best[:, ok] = np.minimum(best[:, ok], cost[:, i[ok], j[ok] - 1] + d[:, ok])
        cost[:, i, j] = best
    return cost[:, n - 1, m - 1] / (n + m)


# -- the environment of one sample --

class LDSSample(LinearSample):
    """Trajectories from one start state, as a :class:`rrc.feedback.FeedbackEnvironment`.

    A :class:`pipelines.linear_domain.domain.LinearSample` of the trajectories' features (a
    trajectory is its feature vector, with the same groundings: the demonstration's alternatives
    are the sample; a correction's deformations are the shown trajectory, then the sample's
    others), which also keeps the start state, the controls and the states (for the teacher's
    distances). The optimal trajectory for a reward is INQUIRE's: the best of
    :func:`optimal_pool` at the sample's start state.

    Parameters
    ----------
    start_state : array, shape (coordinate,)
    controls : array, shape (trajectory, control, coordinate)
    n_optimal : int, >= 1
        The optimum pool's size (INQUIRE's ``-I``).
    """

    def __init__(self, start_state: np.ndarray, controls: np.ndarray,
                 n_optimal: int = N_OPTIMAL):
        self.start_state = np.array(_check_state(start_state))
        self.controls = np.array(controls, dtype=float)
        self.states, actions = rollout(self.start_state, self.controls)
        super().__init__(trajectory_features(self.states, actions))
        for array in (self.start_state, self.controls, self.states):
            array.setflags(write=False)
        self.n_optimal = check_count(n_optimal, name="n_optimal")

    @classmethod
    def draw(cls, n: int, rng: RandomSource, start_state: np.ndarray,
             n_optimal: int = N_OPTIMAL) -> LDSSample:
        """``n`` fresh trajectories from ``start_state``, controls from ``rng``."""
        return cls(start_state, sample_controls(n, rng), n_optimal)

    def index(self, trajectory: np.ndarray) -> int:
        """The index of ``trajectory`` (its features) in the sample; a ValueError if absent."""
        found = np.flatnonzero((self.features == self.trajectory_features(trajectory)).all(1))
        if not len(found):
            raise ValueError("trajectory: got features not in the sample; allowed: a row of "
                             "the sample's features")
        return int(found[0])

    def optimal_trajectory(self, reward: np.ndarray) -> np.ndarray:
        """INQUIRE's optimal trajectory for ``reward`` here: the best of the optimum pool."""
        return self.optimal_trajectories(check_vector(reward, "reward", N_FEATURES)[None])[0]

    def optimal_trajectories(self, rewards: np.ndarray) -> np.ndarray:
        """The optimal trajectories' features for ``rewards[reward, feature]``: shape
        (reward, feature), each the first best of the optimum pool."""
        pool = optimal_pool(self.start_state, self.n_optimal)
        rewards = check_vector(rewards, "rewards", N_FEATURES)
        return pool[np.argmax(rewards @ pool.T, axis=-1)]


_POOLS: dict[tuple[bytes, int, int], np.ndarray] = {}
_MAX_POOLS = 1024
"""Optimum pools kept (64 KB each at 1000 trajectories): a run's test states and recent query
states; past it the cache starts afresh."""


def _pool_batches(start_state: np.ndarray, n: int, seed: int, n_optimal: int,
                  max_batches: int) -> Iterator[LDSSample]:
    """Batches of ``n`` trajectories from ``start_state``, one fresh ``RandomState(seed)``."""
    rng = np.random.RandomState(seed)
    for _ in range(max_batches):
        yield LDSSample(start_state, sample_controls(n, rng), n_optimal)


def optimal_pool(start_state: np.ndarray, n_optimal: int = N_OPTIMAL,
                 seed: int = TEACHER_SEED) -> np.ndarray:
    """The features of the pool ``optimal_trajectory_from_w`` maximises over at ``start_state``.

    ``n_optimal`` trajectories drawn from a fresh ``RandomState(seed)``: the same pool for every
    reward at a state, and, for ``n_optimal`` equal to the teacher's ``N``, the teacher's first
    batch there. Cached per state (features only, read-only).

    Returns
    -------
    features : ndarray, shape (trajectory, feature)
    """
    start = _check_state(start_state)
    key = (start.tobytes(), check_count(n_optimal, name="n_optimal"), int(seed))
    if key not in _POOLS:
        if len(_POOLS) >= _MAX_POOLS:  # a bound on memory: a long run's old states leave
            _POOLS.clear()
        _POOLS[key] = next(_pool_batches(start, n_optimal, seed, n_optimal, 1)).features
    return _POOLS[key]


def sample_trajectories(n: int, rng: RandomSource, start_state: np.ndarray) -> np.ndarray:
    """``n`` fresh trajectories from ``start_state``: their features (trajectory, feature)."""
    return LDSSample.draw(n, rng, start_state).features


# -- the metrics --

def performance(estimate: np.ndarray, task: LDSTask, n_optimal: int = N_OPTIMAL) -> np.ndarray:
    """INQUIRE's performance: the true reward of the estimate's plan, worst to best, over tests.

    ``run``: at each test state, the robot plans with ``w_hat`` (the best of the optimum pool
    for ``w_hat``) and earns ``w* . phi``; the best is the pool's best for ``w*``, the worst the
    pool's best for ``-w*``; the score is ``(earned - worst) / (best - worst)``, in [0, 1]. This
    returns the mean over the task's test states (INQUIRE records each).

    Parameters
    ----------
    estimate : array, shape (..., feature)
    task : LDSTask

    Returns
    -------
    performance : ndarray, shape (...), in [0, 1]
    """
    estimate = check_vector(estimate, "estimate", N_FEATURES)
    scores = []
    for state in task.test_states:
        pool = optimal_pool(state, n_optimal)
        values = pool @ task.reward
        best, worst = values.max(), values[np.argmax(pool @ -task.reward)]
        earned = values[np.argmax(estimate @ pool.T, axis=-1)]
        scores.append((earned - worst) / (best - worst))
    return np.mean(scores, axis=0)


# -- the teacher --

class LDSTeacher(LinearTeacher):
    """INQUIRE's ``OptimalTeacher`` in this domain: deterministic answers from the true reward.

    The rules are those of :class:`pipelines.linear_domain.domain.LinearTeacher` (preference:
    the best shown; binary: at least the 0.75 quantile of the teacher's own pool; correction:
    the best ratio of scaled reward gain to scaled ``exp(distance)`` over a pool at least as good
    as the shown trajectory; demonstration: the optimum), with this domain's pools and distance:
    every pool is drawn from a fresh ``RandomState(seed)`` *at the query's start state*, the
    optimum is the best of :func:`optimal_pool` there, and the distance between trajectories is
    :func:`dtw_distance` on their first two state coordinates.

    An answer needs the query's sample: :meth:`at` gives the teacher of one sample, whose
    ``binary``, ``correction`` and ``demonstration`` have ``LinearTeacher``'s signatures (a
    shown trajectory is a row of the sample's features).

    Parameters
    ----------
    reward, n_samples, quantile, seed, max_batches
        As :class:`~pipelines.linear_domain.domain.LinearTeacher`.
    n_optimal : int, >= 1
        The optimum pool's size (INQUIRE's ``-I``, 1000).

    Examples
    --------
    >>> import numpy as np
    >>> from pipelines.linear_domain.lds import LDSSample, LDSTeacher, draw_tasks
    >>> task = draw_tasks(1, n_query_states=1)[0]
    >>> sample = LDSSample.draw(100, np.random.RandomState(3), task.query_states[0])
    >>> teacher = LDSTeacher(task.reward, n_samples=100, n_optimal=100).at(sample)
    >>> shown = sample.features[0]
    >>> corrected = teacher.correction(shown)
    >>> bool(corrected @ task.reward >= shown @ task.reward)
    True
    """

    def __init__(self, reward: np.ndarray, n_samples: int = 1000,
                 quantile: float = BINARY_QUANTILE, seed: int = TEACHER_SEED,
                 max_batches: int = 100_000, n_optimal: int = N_OPTIMAL):
        super().__init__(reward, n_samples, quantile, seed, max_batches)
        if self.n_features != N_FEATURES:
            raise ValueError(f"reward: got shape {self.reward.shape}; allowed: ({N_FEATURES},)")
        self.n_optimal = check_count(n_optimal, name="n_optimal")
        self.sample: LDSSample | None = None

    def at(self, sample: LDSSample) -> LDSTeacher:
        """This teacher, answering the queries of ``sample`` (a shallow copy)."""
        if not isinstance(sample, LDSSample):
            raise TypeError(f"sample: got {type(sample).__name__}; allowed: an LDSSample")
        bound = copy.copy(self)
        bound.sample = sample
        return bound

    def _sample(self) -> LDSSample:
        if self.sample is None:
            raise RuntimeError("teacher: got no sample; allowed: the teacher of one sample, "
                               "LDSTeacher.at(sample)")
        return self.sample

    def _pools(self, max_batches: int) -> Iterator[LDSSample]:
        return _pool_batches(self._sample().start_state, self.n_samples, self.seed,
                             self.n_optimal, max_batches)

    @property
    def binary_pool(self) -> np.ndarray:
        """The binary teacher's pool at the sample's start state: features (trajectory, feature)."""
        return next(self._pools(1)).features

    @property
    def threshold(self) -> float:
        """The binary threshold at the sample's start state (INQUIRE's CDF reading)."""
        rewards = np.sort(self.binary_pool @ self.reward)
        cdf = np.linspace(0, 1, self.n_samples)
        return float(rewards[np.argwhere(cdf >= self.quantile)[0, 0]])

    def optimum(self) -> np.ndarray:
        """The optimal trajectory for the true reward at the sample's start state (features)."""
        return self._sample().optimal_trajectory(self.reward)

    def correction_pool(self, least_reward: float) -> np.ndarray:
        """The kept trajectories (reward ``>= least_reward``) of whole batches until ``N`` are
        kept, as their states' first two coordinates ``(trajectory, step, 2)`` and features."""
        return self._correction_pool(least_reward)[1]

    def _correction_pool(self, least_reward: float) -> tuple[np.ndarray, np.ndarray]:
        paths, kept, count = [], [], 0
        for batch in self._pools(self.max_batches):
            good = batch.features @ self.reward >= least_reward
            paths.append(batch.states[good, :, :2])
            kept.append(batch.features[good])
            count += int(good.sum())
            if count >= self.n_samples:
                return np.concatenate(paths), np.concatenate(kept)
        raise RuntimeError(
            f"correction: fewer than {self.n_samples} of {self.max_batches} x {self.n_samples} "
            f"trajectories reach the shown reward {least_reward:.6g}; raise max_batches")

    def pool_distances(self, trajectory: np.ndarray) -> np.ndarray:
        """This domain's distance (:func:`dtw_distance` on the first two state coordinates)
        from ``trajectory`` (a row of the sample) to each trajectory of :attr:`binary_pool`,
        shape (trajectory,): a local edit's neighbourhood (issue 30's ``local_edit`` teacher)."""
        sample = self._sample()
        path = sample.states[sample.index(self._one(trajectory)), :, :2]
        return dtw_distance(next(self._pools(1)).states[:, :, :2], path)

    def binary(self, trajectory: np.ndarray) -> bool:
        """+1 (True) when the shown trajectory's reward reaches :attr:`threshold`, else -1."""
        return bool(self.rewards(self._one(trajectory)) >= self.threshold)

    def correction(self, trajectory: np.ndarray) -> np.ndarray | None:
        """The correction of the shown trajectory (a row of the sample), or None.

        None when the shown trajectory's reward equals the optimum's, or when nothing in the
        pool beats it. Returns the corrected trajectory's features, shape (feature,).
        """
        sample = self._sample()
        shown = self._one(trajectory)
        path = sample.states[sample.index(shown), :, :2]
        least = self.rewards(shown)
        if least == self.rewards(self.optimum()):
            return None
        paths, pool = self._correction_pool(least)
        rewards = pool @ self.reward
        best = rewards.max()
        if best == least:
            return None
        gains = (rewards - least) / (best - least)
        spread = np.exp(dtw_distance(paths, path))
        return pool[int(np.argmax(gains / (spread / spread.max())))].copy()

    def demonstration(self) -> np.ndarray:
        """The demonstrated trajectory: the optimum at the sample's start state."""
        return self.optimum()


def agent_samples(task: LDSTask, run: int, n_queries: int, n_samples: int,
                  n_weight_samples: int, n_optimal: int = N_OPTIMAL,
                  with_restarts: bool = False) -> Iterator[LDSSample]:
    """The query samples of run ``run``: INQUIRE's ``pref-only`` / ``corr-only`` agent's stream.

    One ``RandomState(0)`` per task (``Inquire.reset``), the runs in sequence; per query, the
    sample of ``n_samples`` trajectories from that query's state (``query_states[run * n_queries
    + query]``), then the ``n_weight_samples`` restarts of its update (dropped, or with
    ``with_restarts`` yielded beside the sample: ``(sample, restarts[sample, feature])``).
    """
    agent = np.random.RandomState(0)
    for _ in range(run * n_queries):
        sample_controls(n_samples, agent)
        restart_weight_samples(n_weight_samples, agent, N_FEATURES)
    index = run * n_queries
    while True:
        if index >= len(task.query_states):
            raise ValueError(f"run: got {run} with {n_queries} queries; allowed: runs whose "
                             f"queries fit the task's {len(task.query_states)} query states")
        sample = LDSSample(task.query_states[index], sample_controls(n_samples, agent), n_optimal)
        restarts = restart_weight_samples(n_weight_samples, agent, N_FEATURES)
        index += 1
        yield (sample, restarts) if with_restarts else sample
