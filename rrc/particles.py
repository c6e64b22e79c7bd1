"""A particle belief over rewards on the unit sphere, for any number of features.

A fixed grid of n rewards (:func:`rrc.reward_space.fibonacci_sphere`, or n samples from
:func:`rrc.reward_space.sphere_samples`) loses its resolution as the posterior concentrates:
after enough feedback only a few grid points carry weight, and the belief cannot say more than
which of them is closest. A particle belief keeps its resolution by moving its points.

It holds n particles (unit vectors) with normalized log-weights and the feedback observed so
far. Each update (Eq. 6) multiplies the weights by the new feedback's likelihood; when the
effective sample size ``ESS = 1 / sum_i w_i^2`` falls below ``ess_threshold * n``, the
particles are resampled (systematic resampling) and then moved by Metropolis-Hastings steps on
the sphere whose target is the posterior under *all* the feedback so far (a uniform prior on the
sphere times the product of the likelihoods). The proposal is ``normalize(x + s * z)`` with a
standard Gaussian ``z``; its density depends only on the angle between the two points, so it is
symmetric and the acceptance ratio is the likelihood ratio. The step ``s`` follows the
particles' spread (half their weighted standard deviation, at least ``min_step``), so moves stay
local as the posterior narrows.

Array convention: ``particles[particle, feature]``; ``log_weights[particle]``.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.special import logsumexp

from rrc._checks import check_count, check_rng
from rrc.belief import weights_above
from rrc.feedback import Feedback
from rrc.reward_space import sphere_samples

__all__ = ["ParticleBelief", "child_generator"]


_NORM_TOLERANCE = 1e-6  # how far from 1 a particle's norm may be (rounding, not a scale)


def _is_number(value) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(value,
                                                                                         bool)


def child_generator(rng: np.random.Generator) -> np.random.Generator:
    """A new generator derived from ``rng``'s current state, without drawing from it: the same
    state gives the same child. Its bit generator jumps ahead (``jumped()``, far past any
    stream a run draws), or, for one without jumps, is seeded from a digest of the state.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.particles import child_generator
    >>> rng = np.random.default_rng(0)
    >>> child_generator(rng).random() == child_generator(rng).random()
    True
    """
    bit_generator = check_rng(rng).bit_generator
    if hasattr(bit_generator, "jumped"):
        return np.random.Generator(bit_generator.jumped())
    digest = hashlib.sha256(repr(bit_generator.state).encode()).digest()
    return np.random.Generator(type(bit_generator)(int.from_bytes(digest, "little")))


def _systematic_resample(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Indices of n draws from ``weights`` with one uniform offset (low variance)."""
    n = len(weights)
    positions = (rng.random() + np.arange(n)) / n
    cumulative = np.cumsum(weights)
    cumulative[-1] = 1.0
    return np.searchsorted(cumulative, positions, side="right")


@dataclass(frozen=True, eq=False)
class ParticleBelief:
    """A weighted particle approximation of the belief over unit reward vectors.

    Attributes
    ----------
    particles : ndarray, shape (particle, feature), unit norm
    log_weights : ndarray, shape (particle,), normalized (logsumexp = 0)
    feedback : tuple of Feedback
        The answered feedback observed so far (the target of the moves).
    rng : numpy.random.Generator
        Drives resampling and moves (explicit, so a seeded run is reproducible). An update never
        draws from it: it draws from a generator of its own, by default derived from this one
        (:func:`child_generator`, a jump ahead of its state), which the updated belief holds; so
        the same update of one belief gives the same particles every time.
    ess_threshold : float
        Resample and move when the effective sample size falls below this fraction of n.
    mh_steps : int
        Metropolis-Hastings steps per particle after each resampling.
    min_step : float
        The smallest proposal step.
    moves : int
        How many times the particles have been resampled and moved.
    acceptance : float
        The acceptance rate of the last moves (nan before any).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Feedback, ParticleBelief
    >>> belief = ParticleBelief.uniform(500, 4, np.random.default_rng(0))
    >>> prefer_first = Feedback("comparison", np.eye(4)[:2], answer=0, beta=20.0)
    >>> for _ in range(10):
    ...     belief = belief.update(prefer_first)
    >>> mean = belief.mean()
    >>> bool(mean[0] > mean[1])                  # the first feature is preferred
    True
    >>> belief.map().shape, belief.hard           # a point estimate; a soft belief
    ((4,), False)
    >>> belief.moves > 0, len(belief)             # the particles moved, n is kept
    (True, 500)
    """

    particles: np.ndarray
    log_weights: np.ndarray
    rng: np.random.Generator
    feedback: tuple[Feedback, ...] = ()
    ess_threshold: float = 0.5
    mh_steps: int = 10
    min_step: float = 0.01
    moves: int = 0
    acceptance: float = field(default=float("nan"))

    hard = False

    def __post_init__(self) -> None:
        particles = np.asarray(self.particles, dtype=float)
        if particles.ndim != 2 or 0 in particles.shape:
            raise ValueError(f"particles: got shape {particles.shape}; allowed: a non-empty "
                             "(particle, feature) array of unit vectors")
        if not np.isfinite(particles).all():
            raise ValueError("particles: got a non-finite entry; allowed: finite unit vectors")
        norms = np.linalg.norm(particles, axis=1)
        if np.abs(norms - 1.0).max() > _NORM_TOLERANCE:
            raise ValueError(
                f"particles: got rows of norm {norms.min():.6g} to {norms.max():.6g}; allowed: "
                "unit vectors (divide each row by its norm)"
            )
        log_weights = np.asarray(self.log_weights, dtype=float)
        if log_weights.shape != (len(particles),):
            raise ValueError(f"log_weights: got shape {log_weights.shape}; allowed: "
                             f"({len(particles)},), one per particle")
        if np.isnan(log_weights).any() or np.isposinf(log_weights).any() or not (
                log_weights > -np.inf).any():
            raise ValueError("log_weights: got nan, +inf or only -inf; allowed: finite numbers or "
                             "-inf, at least one finite")
        check_rng(self.rng)
        if not _is_number(self.ess_threshold) or not 0.0 < self.ess_threshold <= 1.0:
            raise ValueError(f"ess_threshold: got {self.ess_threshold!r}; allowed: a number in "
                             "(0, 1]")
        check_count(self.mh_steps, 0, "mh_steps")
        if not _is_number(self.min_step) or not 0.0 < self.min_step < np.inf:
            raise ValueError(f"min_step: got {self.min_step!r}; allowed: a number > 0")
        object.__setattr__(self, "particles", particles)
        object.__setattr__(self, "log_weights", log_weights - logsumexp(log_weights))

    @classmethod
    def uniform(cls, n: int, dimension: int, rng: np.random.Generator, **options):
        """n particles drawn uniformly on the sphere of ``dimension`` features, equal weights."""
        check_count(n, 1, "n")
        check_count(dimension, 1, "dimension")
        particles = sphere_samples(n, dimension, check_rng(rng))
        return cls(particles, np.full(len(particles), -np.log(len(particles))), rng, **options)

    def __len__(self) -> int:
        return len(self.particles)

    @property
    def rewards(self) -> np.ndarray:
        """The particles, ``rewards[particle, feature]``: the rewards the belief is over now
        (they move when the belief resamples)."""
        return self.particles

    @property
    def probabilities(self) -> np.ndarray:
        """The particle weights, shape (particle,), summing to one."""
        return np.exp(self.log_weights)

    weights = probabilities

    def support(self, min_weight: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """``(kept[particle], weights[kept])``: particles heavier than ``min_weight``,
        renormalized."""
        return weights_above(self.probabilities, min_weight)

    def effective_sample_size(self) -> float:
        """``1 / sum_i w_i^2``: n for equal weights, 1 when one particle holds all."""
        return float(1.0 / np.square(self.probabilities).sum())

    def entropy(self) -> float:
        """Entropy of the weights (nats); not of the continuous posterior."""
        weights = self.log_weights[self.log_weights > -np.inf]
        return float(-(np.exp(weights) * weights).sum())

    def expectation(self, quantity: np.ndarray) -> np.ndarray | float:
        """``sum_i w_i quantity[i]`` for ``quantity[particle, ...]``."""
        result = np.tensordot(self.probabilities, np.asarray(quantity, dtype=float), axes=1)
        return float(result) if np.ndim(result) == 0 else result

    def mean(self) -> np.ndarray:
        """The posterior mean reward ``sum_i w_i particles[i]``, shape (feature,) (inside the
        unit ball: normalize it for a direction)."""
        return np.asarray(self.expectation(self.particles))

    def map(self) -> np.ndarray:
        """The heaviest particle (the first of ties), shape (feature,)."""
        return self.particles[int(np.argmax(self.log_weights))].copy()

    def _mean_direction(self) -> np.ndarray:
        mean = self.mean()
        norm = np.linalg.norm(mean)
        return mean / norm if norm > 0 else mean

    def log_likelihood(self, points: np.ndarray) -> np.ndarray:
        """``sum_k log P(c*_k | r)`` of all feedback so far at ``points[point, feature]``."""
        total = np.zeros(len(points))
        for observed in self.feedback:
            total += observed.log_likelihood(points)
        return total

    def update(self, feedback: Feedback | Sequence[Feedback],
               rng: np.random.Generator | None = None) -> ParticleBelief:
        """Eq. 6 with answered feedback; resample and move when the ESS falls too low.

        The resampling and the moves draw from ``rng``, by default
        ``child_generator(self.rng)`` (``self.rng`` itself is left as it is); the updated
        belief holds that generator.
        """
        rng = child_generator(self.rng) if rng is None else check_rng(rng)
        observed = (feedback,) if isinstance(feedback, Feedback) else tuple(feedback)
        for item in observed:
            if not isinstance(item, Feedback):
                raise TypeError(f"feedback: got {type(item).__name__}; allowed: an answered "
                                "rrc.Feedback (or a sequence of them)")
            if item.answer is None:
                raise ValueError(f"feedback: the {item.kind} query has no answer to update "
                                 "with; allowed: an answered Feedback")
        log_weights = self.log_weights.copy()
        for item in observed:
            log_weights += item.log_likelihood(self.particles)
        if not np.isfinite(logsumexp(log_weights)):
            raise ValueError(
                "the feedback rules out every particle (likelihood 0 everywhere); allowed: "
                "feedback with positive likelihood at some particle (a finite beta)"
            )
        belief = replace(self, log_weights=log_weights, feedback=self.feedback + observed,
                         rng=rng)
        if belief.effective_sample_size() < self.ess_threshold * len(self):
            belief = belief._resample_and_move()
        return belief

    def _step(self) -> float:
        deviations = np.square(self.particles - self._mean_direction())
        spread = np.sqrt(np.sum(self.expectation(deviations)))
        return max(self.min_step, 0.5 * float(spread))

    def _resample_and_move(self) -> ParticleBelief:
        rng = self.rng
        particles = self.particles[_systematic_resample(self.probabilities, rng)]
        step = self._step()
        current = self.log_likelihood(particles)
        accepted = 0
        for _ in range(self.mh_steps):
            proposal = particles + step * rng.standard_normal(particles.shape)
            proposal /= np.linalg.norm(proposal, axis=1, keepdims=True)
            proposed = self.log_likelihood(proposal)
            with np.errstate(invalid="ignore"):  # -inf - -inf: neither is possible, reject
                log_ratio = proposed - current
            accept = np.log(rng.random(len(particles))) < np.nan_to_num(log_ratio, nan=-np.inf)
            particles = np.where(accept[:, None], proposal, particles)
            current = np.where(accept, proposed, current)
            accepted += int(accept.sum())
        rate = accepted / max(1, self.mh_steps * len(particles))
        return replace(self, particles=particles,
                       log_weights=np.full(len(particles), -np.log(len(particles))),
                       moves=self.moves + 1, acceptance=rate)
