"""Teachers not shaped like either learner, and the readings of a correction (issue 30, D-37).

A teacher answers three kinds of query with the methods of the domain's teacher
(:class:`pipelines.linear_domain.domain.LinearTeacher`): ``preference(trajectories) -> index``,
``binary(trajectory) -> bool`` and ``correction(trajectory) -> features or None``. Each works on
features alone (``reward . phi``) and on a pool of trajectories the domain draws, so a domain
other than ``linear_combo`` plugs in by giving its reward, its pool and its optimal teacher.

- ``optimal``: INQUIRE's ``OptimalTeacher`` (the domain's own, today's).
- ``boltzmann``: every answer drawn from the model the learners assume, with their beta: a
  preference by Eq. 1 over the pair; a binary label by INQUIRE's set-valued model against the
  teacher's pool (``p = e_x / (e_x + sum_pool e)``, ``P(+1) = p / ((1 - p) / N + p)``); a
  correction by Eq. 1 over the teacher's pool and the shown trajectory (the form of rrc's
  reading), None when the draw is the shown trajectory.
- ``local_edit``: preferences and labels as ``optimal``; a correction is the best trajectory of
  a bounded neighbourhood of the shown one, the ``neighbours`` trajectories of the teacher's
  pool nearest to it (in feature space, or by the domain's own distance between trajectories
  where it gives one: the linear dynamical system's, :meth:`LDSTeacher.pool_distances
  <pipelines.linear_domain.lds.LDSTeacher.pool_distances>`), as a person's edit would be; None
  when none of them is better than the shown one.

In a domain whose every query has its own start state (the linear dynamical system), the pool
is the teacher's pool at that state (its first batch there, as the query's sample is drawn
there), a teacher made for each query; the Boltzmann teacher's generator runs on across them.

INQUIRE's ``SuboptimalTeacher`` (``inquire/teachers/suboptimal.py``) answers demonstrations only,
by Q-iteration over a discrete action set; this domain has continuous actions and its agents ask
no demonstrations, so it does not fit and is not offered.

The two readings of a correction, for rrc's learner (INQUIRE's learner reads them in
:mod:`pipelines.linear_domain.inquire_learner`):

- ``sample`` (rrc's, D-28): the correction is a choice out of the sample, Eq. 1 over it and the
  sample's other trajectories;
- ``pairwise`` (INQUIRE's): the correction is better than the shown one. In the update, rrc's
  ``Feedback.improvement(env, corrected, shown)``; in selection, the query of a shown ``x``
  answers ``y`` with probability ``sigmoid(beta (r(y) - r(x))) / sum_y' sigmoid(beta (r(y') -
  r(x)))``, :class:`BetterThanShown`, the kind ``pairwise_correction``.

Examples
--------
>>> import numpy as np
>>> from pipelines.linear_domain.domain import sample_trajectories, true_reward
>>> from pipelines.linear_domain.teachers import LocalEditTeacher
>>> reward, pool = true_reward(), sample_trajectories(1000, np.random.RandomState(0))
>>> teacher = LocalEditTeacher(reward, pool, neighbours=20)
>>> shown = sample_trajectories(1, np.random.RandomState(5))[0]
>>> edit = teacher.correction(shown)
>>> edit is None or bool(edit @ reward > shown @ reward)
True
"""

from __future__ import annotations

import numpy as np

import rrc
from rrc.answers import Choice, register_model
from rrc.choice import log_choice_probabilities

__all__ = [
    "PAIRWISE_KIND",
    "READINGS",
    "TEACHERS",
    "BetterThanShown",
    "BoltzmannTeacher",
    "LocalEditTeacher",
    "make_teacher",
]

TEACHERS = ("optimal", "boltzmann", "local_edit")
READINGS = ("sample", "pairwise")
PAIRWISE_KIND = "pairwise_correction"


@register_model
class BetterThanShown(Choice):
    """INQUIRE's correction model: choice 0 is shown, answer ``a`` (any choice, 0 included)
    with probability ``sigmoid(beta (v_a - v_0)) / sum_a' sigmoid(beta (v_a' - v_0))``.

    Examples
    --------
    >>> import numpy as np
    >>> from pipelines.linear_domain.teachers import BetterThanShown
    >>> p = np.exp(BetterThanShown().log_probabilities(np.array([0.0, 0.0, 10.0]), 1.0))
    >>> bool(np.isclose(p.sum(), 1.0)), bool(p[2] > p[1] == p[0])
    (True, True)

    Its labels, equality and hash are :class:`rrc.answers.Choice`'s (a model equals only a model
    of its own class); the kinds' model checks compare exact classes, so it is no Choice to them.
    """

    name = "better_than_shown"

    def n_answers(self, n_choices: int) -> int:
        if n_choices < 2:
            raise ValueError(f"n_choices: got {n_choices}; allowed: at least 2 (the shown "
                             "trajectory first)")
        return n_choices

    def log_probabilities(self, values: np.ndarray, beta) -> np.ndarray:
        values = np.asarray(values, dtype=float)
        beta = np.asarray(beta, dtype=float)
        if not np.isfinite(beta).all():
            raise ValueError(f"beta: got {beta!r}; allowed: finite numbers")
        gain = beta[..., None] * (values - values[..., :1])
        log_better = -np.logaddexp(0.0, -gain)
        return log_choice_probabilities(log_better, 1.0)

    def __repr__(self) -> str:
        return "BetterThanShown()"


rrc.register_kind(PAIRWISE_KIND, BetterThanShown)


def _vector(vector: np.ndarray) -> np.ndarray:
    return np.asarray(vector, dtype=float)


class LocalEditTeacher:
    """Optimal preferences and labels; a correction from a bounded neighbourhood of the shown.

    Parameters
    ----------
    reward : array, shape (feature,)
    pool : array, shape (trajectory, feature)
        The teacher's own trajectories (INQUIRE's teacher pool: the first batch of its
        ``RandomState(0)``).
    neighbours : int, >= 1
        The neighbourhood's size: the pool's trajectories nearest to the shown one.
    optimal : object, optional
        The domain's optimal teacher, whose preferences and labels this one gives.
    distances : callable, optional
        ``distances(trajectory) -> [pool]``, the domain's distance from a shown trajectory to
        each trajectory of ``pool``; default the Euclidean distance of their features.
    """

    def __init__(self, reward: np.ndarray, pool: np.ndarray, neighbours: int = 20,
                 optimal=None, distances=None):
        self.reward = _vector(reward)
        self.pool = np.asarray(pool, dtype=float)
        if self.pool.ndim != 2 or self.pool.shape[1] != self.reward.shape[0]:
            raise ValueError(f"pool: got shape {self.pool.shape}; allowed: (trajectory, "
                             f"{self.reward.shape[0]})")
        if isinstance(neighbours, bool) or not isinstance(neighbours, int | np.integer) or not (
                1 <= neighbours <= len(self.pool)):
            raise ValueError(f"neighbours: got {neighbours!r}; allowed: an integer from 1 to "
                             f"{len(self.pool)}")
        if distances is not None and not callable(distances):
            raise TypeError(f"distances: got {type(distances).__name__}; allowed: a callable "
                            "trajectory -> distances[pool], or None")
        self.neighbours, self.optimal, self.distances = int(neighbours), optimal, distances

    def preference(self, trajectories: np.ndarray) -> int:
        if self.optimal is not None:
            return self.optimal.preference(trajectories)
        return int(np.argmax(np.asarray(trajectories) @ self.reward))

    def binary(self, trajectory: np.ndarray) -> bool:
        if self.optimal is None:
            raise ValueError("binary: got no optimal teacher; allowed: LocalEditTeacher(..., "
                             "optimal=the domain's teacher)")
        return self.optimal.binary(trajectory)

    def neighbourhood(self, trajectory: np.ndarray) -> np.ndarray:
        """The ``neighbours`` pool trajectories nearest to ``trajectory``, nearest first."""
        if self.distances is None:
            distances = np.linalg.norm(self.pool - np.asarray(trajectory, dtype=float), axis=1)
        else:
            distances = np.asarray(self.distances(trajectory), dtype=float)
            if distances.shape != (len(self.pool),):
                raise ValueError(f"distances: got shape {distances.shape}; allowed: "
                                 f"({len(self.pool)},), one per pool trajectory")
        return self.pool[np.argsort(distances, kind="stable")[:self.neighbours]]

    def correction(self, trajectory: np.ndarray) -> np.ndarray | None:
        near = self.neighbourhood(trajectory)
        rewards = near @ self.reward
        best = int(np.argmax(rewards))
        if rewards[best] <= np.asarray(trajectory, dtype=float) @ self.reward:
            return None
        return near[best].copy()


class BoltzmannTeacher:
    """Every answer drawn from the learners' model with their beta (module docstring).

    Parameters
    ----------
    reward : array, shape (feature,)
    pool : array, shape (trajectory, feature)
    beta : float
    rng : numpy.random.Generator
        The teacher's own draws (not the learner's).
    """

    def __init__(self, reward: np.ndarray, pool: np.ndarray, beta: float,
                 rng: np.random.Generator):
        self.reward, self.pool = _vector(reward), np.asarray(pool, dtype=float)
        self.beta = rrc.feedback.check_beta(beta, "beta")
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng: got {type(rng).__name__}; allowed: a numpy Generator")
        self.rng = rng
        self._pool_logits = self.beta * (self.pool @ self.reward)

    def _pick(self, logits: np.ndarray) -> int:
        p = np.exp(logits - logits.max())
        return int(self.rng.choice(len(p), p=p / p.sum()))

    def preference(self, trajectories: np.ndarray) -> int:
        return self._pick(self.beta * (np.asarray(trajectories) @ self.reward))

    def binary(self, trajectory: np.ndarray) -> bool:
        own = self.beta * float(np.asarray(trajectory) @ self.reward)
        top = max(own, self._pool_logits.max())
        e, rest = np.exp(own - top), np.exp(self._pool_logits - top).sum()
        p = e / (e + rest)
        yes = p / ((1 - p) / len(self.pool) + p)
        return bool(self.rng.random() < yes)

    def correction(self, trajectory: np.ndarray) -> np.ndarray | None:
        trajectory = np.asarray(trajectory, dtype=float)
        own = self.beta * float(trajectory @ self.reward)
        pick = self._pick(np.append(self._pool_logits, own))
        return None if pick == len(self.pool) else self.pool[pick].copy()


def make_teacher(name: str, reward: np.ndarray, optimal, pool: np.ndarray, *, beta: float,
                 rng: np.random.Generator, neighbours: int, distances=None):
    """The teacher ``name`` (one of :data:`TEACHERS`) for ``reward``: ``optimal`` is the
    domain's own optimal teacher, ``pool`` the teacher's trajectories (``distances``: the
    domain's distance to them, for ``local_edit``)."""
    if name == "optimal":
        return optimal
    if name == "boltzmann":
        return BoltzmannTeacher(reward, pool, beta, rng)
    if name == "local_edit":
        return LocalEditTeacher(reward, pool, neighbours, optimal, distances)
    raise ValueError(f"teacher: got {name!r}; allowed: {', '.join(TEACHERS)}")
