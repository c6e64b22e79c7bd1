"""Where candidate queries come from at each step: the :class:`CandidateGenerator` protocol.

A generator is called once per query with the current belief and a random generator,

    generator(belief, rng) -> list of QueryBatch and unanswered Feedback,

and returns the candidates :func:`rrc.selection.best_query` (or
:func:`rrc.selection.best_queries`) scores, like any other. Any callable of that signature is
one (a plain function too); three are provided:

- :class:`FixedCandidates`: the same query sets at every step, through
  :func:`rrc.selection.candidate_queries` (the comparison candidates still follow the
  belief's support), or a fixed list of candidates as it is;
- :class:`SampledCandidates`: a fresh sample of trajectories at every step from an
  environment's sampler ``sampler(rng, n) -> features[trajectory, feature]``, as INQUIRE
  (Fitzgerald et al., CoRL 2022) draws new trajectories for each query; the kinds are built
  over the sample by :func:`rrc.selection.candidate_queries` (every pair as comparisons, the
  sample as a demonstration, and every kind a sampled :class:`rrc.selection.QuerySet`
  grounds);
- :class:`OptimizedCandidates`: the query's trajectories optimized over a continuous
  parameter space for the chosen scorer, by the cross-entropy method (Rubinstein, 1999;
  Rubinstein & Kroese, *The Cross-Entropy Method*, 2004): a parameterization
  ``features(theta[..., parameter]) -> features[..., feature]``, a box or a Gaussian over
  theta, and the scorer's score of the resulting comparison (or K-choice query) as the
  objective. Optimizing the query itself is what APReL (Biyik et al., 2022) does over its
  trajectory features and BoTorch's ``optimize_acqf`` does for an acquisition function such
  as qEUBO (Astudillo et al., 2023).

Randomness comes only from the ``rng`` of the call: a seeded run gives the same candidates.

Array convention: ``features[trajectory, feature]``; ``theta[..., choice, parameter]``.

Examples
--------
>>> import numpy as np
>>> import rrc
>>> from rrc.selection import SampledCandidates, best_query
>>> sampler = lambda rng, n: rng.normal(size=(n, 3))
>>> generator = SampledCandidates(sampler, 20, beta=5.0)
>>> belief = rrc.GridBelief.uniform(rrc.fibonacci_sphere(200))
>>> candidates = generator(belief, np.random.default_rng(0))
>>> [(batch.kind, len(batch)) for batch in candidates]           # every pair of 20
[('comparison', 190)]
>>> best_query(candidates, belief, rrc.InformationGain()).query.kind
'comparison'
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from rrc._checks import check_count, check_rng
from rrc.feedback import Feedback, check_beta
from rrc.selection.candidates import candidate_queries
from rrc.selection.query_batch import QueryBatch

__all__ = [
    "CandidateGenerator",
    "FixedCandidates",
    "SampledCandidates",
    "OptimizedCandidates",
]


@runtime_checkable
class CandidateGenerator(Protocol):
    """What a candidate generator is: ``generator(belief, rng) -> candidates``.

    Called once per query; returns a list of :class:`rrc.selection.QueryBatch` and unanswered
    :class:`rrc.Feedback` over the belief's features. It draws its randomness from ``rng``
    only.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.selection import CandidateGenerator, FixedCandidates
    >>> isinstance(FixedCandidates.of([]), CandidateGenerator)
    True
    """

    def __call__(self, belief, rng: np.random.Generator) -> list:
        """The candidate queries for ``belief``."""


class FixedCandidates:
    """The same query sets at every step (today's fixed candidate sets).

    Parameters
    ----------
    query_sets : sequence of ndarray (trajectory, feature) or QuerySet
    kinds : sequence of str
    beta, max_candidates, min_weight, pools
        As :func:`rrc.selection.candidate_queries` takes them; each call returns
        ``candidate_queries(query_sets, kinds, belief, ...)``.

    Examples
    --------
    >>> import numpy as np
    >>> import rrc
    >>> from rrc.selection import FixedCandidates, best_query, candidate_queries
    >>> sets = [np.random.default_rng(0).normal(size=(8, 3))]
    >>> belief = rrc.GridBelief.uniform(rrc.fibonacci_sphere(100))
    >>> generator = FixedCandidates(sets, ["comparison", "demonstration"], beta=5.0,
    ...                             max_candidates=8)
    >>> mine = best_query(generator(belief, np.random.default_rng(0)), belief,
    ...                   rrc.InformationGain())
    >>> today = best_query(candidate_queries(sets, ["comparison", "demonstration"], belief,
    ...                                      beta=5.0, max_candidates=8), belief,
    ...                    rrc.InformationGain())
    >>> mine.score == today.score and mine.query.shown == today.query.shown
    True
    """

    def __init__(self, query_sets: Sequence, kinds: Sequence[str] = ("comparison",), *,
                 beta: float, max_candidates: int, min_weight: float = 0.0,
                 pools: Sequence[np.ndarray] | None = None):
        if isinstance(kinds, str):
            raise TypeError(f"kinds: got the string {kinds!r}; allowed: a list of kinds, e.g. "
                            f"[{kinds!r}]")
        self.query_sets = list(query_sets)
        self.kinds = tuple(kinds)
        self.beta = beta
        self.max_candidates = max_candidates
        self.min_weight = min_weight
        self.pools = pools
        self._fixed: list | None = None

    @classmethod
    def of(cls, candidates: Sequence) -> FixedCandidates:
        """A generator that returns ``candidates`` (QueryBatch and unanswered Feedback) as
        they are, at every step.

        Examples
        --------
        >>> import numpy as np
        >>> from rrc import QueryBatch
        >>> from rrc.selection import FixedCandidates
        >>> batch = QueryBatch.comparisons(np.eye(3))
        >>> FixedCandidates.of([batch])(None, np.random.default_rng(0))[0] is batch
        True
        """
        if isinstance(candidates, QueryBatch | Feedback):
            candidates = [candidates]
        generator = cls([], (), beta=1.0, max_candidates=2)
        generator._fixed = list(candidates)
        return generator

    def __call__(self, belief, rng: np.random.Generator) -> list:
        check_rng(rng)
        if self._fixed is not None:
            return list(self._fixed)
        return candidate_queries(self.query_sets, self.kinds, belief, beta=self.beta,
                                 max_candidates=self.max_candidates,
                                 min_weight=self.min_weight, pools=self.pools)

    def __repr__(self) -> str:
        if self._fixed is not None:
            return f"FixedCandidates.of({len(self._fixed)} candidates)"
        return f"FixedCandidates({len(self.query_sets)} sets, kinds={list(self.kinds)})"


class SampledCandidates:
    """A fresh sample of trajectories at every step, as INQUIRE draws one for each query.

    Parameters
    ----------
    sampler : callable
        ``sampler(rng, n) -> features[n, feature]`` (or a :class:`rrc.selection.QuerySet`
        over n fresh trajectories, which grounds more kinds): the environment's trajectory
        sampler, drawing from ``rng`` only.
    n : int
        Trajectories per sample, >= 2.
    kinds : sequence of str
        Built over the sample by :func:`rrc.selection.candidate_queries`: comparisons (every
        pair of the ``max_candidates`` most often optimal), a demonstration (the whole
        sample), and any kind a sampled QuerySet grounds.
    beta : float
        The rationality the answers are read with.
    max_candidates : int, optional
        Trajectories whose every pair is a comparison candidate; default all n.
    min_weight : float
        As :func:`rrc.selection.candidate_queries`.

    Examples
    --------
    >>> import numpy as np
    >>> import rrc
    >>> from rrc.selection import SampledCandidates
    >>> generator = SampledCandidates(lambda rng, n: rng.uniform(size=(n, 2)), 5,
    ...                               ["comparison", "demonstration"], beta=2.0)
    >>> belief = rrc.GridBelief.uniform(rrc.circle(16))
    >>> first = generator(belief, np.random.default_rng(1))
    >>> again = generator(belief, np.random.default_rng(1))
    >>> [(batch.kind, len(batch)) for batch in first]
    [('comparison', 10), ('demonstration', 1)]
    >>> bool(np.array_equal(first[0].groundings, again[0].groundings))   # seeded: the same
    True
    """

    def __init__(self, sampler: Callable, n: int, kinds: Sequence[str] = ("comparison",), *,
                 beta: float, max_candidates: int | None = None, min_weight: float = 0.0):
        if not callable(sampler):
            raise TypeError(f"sampler: got {type(sampler).__name__}; allowed: a callable "
                            "(rng, n) -> features[n, feature]")
        if isinstance(kinds, str):
            raise TypeError(f"kinds: got the string {kinds!r}; allowed: a list of kinds, e.g. "
                            f"[{kinds!r}]")
        self.sampler = sampler
        self.n = check_count(n, 2, "n")
        self.kinds = tuple(kinds)
        self.beta = check_beta(beta, "beta", infinite=True, negative=True)
        self.max_candidates = self.n if max_candidates is None else check_count(
            max_candidates, 2, "max_candidates")
        self.min_weight = min_weight

    def sample(self, rng: np.random.Generator):
        """One fresh sample: ``sampler(rng, n)``, checked to hold n trajectories."""
        sample = self.sampler(check_rng(rng), self.n)
        features = sample if isinstance(sample, np.ndarray) else getattr(sample, "features",
                                                                         None)
        shape = np.shape(features) if features is not None else None
        if shape is None or len(shape) != 2 or shape[0] != self.n:
            raise ValueError(f"sampler: returned {type(sample).__name__} of shape {shape}; "
                             f"allowed: features ({self.n}, feature) or a QuerySet of {self.n}")
        return sample

    def __call__(self, belief, rng: np.random.Generator) -> list:
        return candidate_queries([self.sample(rng)], self.kinds, belief, beta=self.beta,
                                 max_candidates=self.max_candidates,
                                 min_weight=self.min_weight)

    def __repr__(self) -> str:
        return f"SampledCandidates(n={self.n}, kinds={list(self.kinds)}, beta={self.beta})"


class OptimizedCandidates:
    """Queries whose trajectories are optimized for a scorer by the cross-entropy method.

    A query of ``size`` choices is a point ``theta[choice, parameter]``; its groundings are
    ``features(theta)``. The cross-entropy method (Rubinstein & Kroese, 2004) keeps a Gaussian
    over theta (a mean and a standard deviation per coordinate): each of ``iterations`` rounds
    draws ``population`` queries from it (clipped into the box when there is one), scores them
    all as one :class:`rrc.selection.QueryBatch` with the scorer (the objective: higher is
    better), and refits the Gaussian to the ``elites`` best, smoothed by ``smoothing`` (the
    new mean is ``smoothing * elite mean + (1 - smoothing) * old mean``, likewise the
    standard deviation). The first round draws uniformly in the box, or from the given
    Gaussian. Each call returns one batch of the ``keep`` best distinct queries seen in all
    rounds (``population * iterations`` evaluations), which
    :func:`rrc.selection.best_query` then scores like any other candidate.

    Parameters
    ----------
    features : callable
        ``features(theta[..., parameter]) -> features[..., feature]``, vectorized over the
        leading axes.
    scorer : a :class:`rrc.selection.Scorer`
        The objective (the scorer later given to ``best_query``, typically).
    n_parameters : int
        Parameters per trajectory.
    low, high : float or ndarray (parameter,), optional
        A box over theta (both, or neither).
    mean, scale : float or ndarray (parameter,), optional
        A Gaussian over theta for the first round, when there is no box (default: mean 0,
        scale 1).
    size : int
        Choices per query: 2 for comparisons, K > 2 for K-choice queries.
    beta : float
        The rationality the answers are read with.
    population, elites, iterations : int
        Queries per round, how many of them refit the Gaussian, rounds.
    smoothing : float in (0, 1]
    keep : int
        Queries returned.

    Examples
    --------
    Two points of the unit square to compare, for a reward known only to lie on the circle:
    the most informative pair is a diagonal (the largest difference in every direction).

    >>> import numpy as np
    >>> import rrc
    >>> from rrc.selection import OptimizedCandidates
    >>> scorer = rrc.InformationGain()
    >>> generator = OptimizedCandidates(lambda theta: theta, scorer, 2, low=0.0, high=1.0,
    ...                                 beta=3.0)
    >>> belief = rrc.GridBelief.uniform(rrc.circle(64))
    >>> (batch,) = generator(belief, np.random.default_rng(0))
    >>> query, gain = rrc.best_query([batch], belief, scorer)
    >>> round(float(np.abs(np.diff(query.choice_features, axis=0)).sum()), 3)   # a diagonal
    2.0
    """

    def __init__(self, features: Callable[[np.ndarray], np.ndarray], scorer, n_parameters: int,
                 *, low=None, high=None, mean=None, scale=None, size: int = 2,
                 beta: float = 1.0, population: int = 64, elites: int = 8,
                 iterations: int = 20, smoothing: float = 0.7, keep: int = 1,
                 source="optimized"):
        if not callable(features):
            raise TypeError(f"features: got {type(features).__name__}; allowed: a callable "
                            "theta[..., parameter] -> features[..., feature]")
        self.features = features
        self.scorer = scorer
        self.n_parameters = check_count(n_parameters, 1, "n_parameters")
        self.size = check_count(size, 2, "size")
        self.beta = check_beta(beta, "beta", infinite=True, negative=True)
        self.population = check_count(population, 2, "population")
        self.elites = check_count(elites, 1, "elites")
        if self.elites > self.population:
            raise ValueError(f"elites: got {elites}; allowed: at most the population "
                             f"({population})")
        self.iterations = check_count(iterations, 1, "iterations")
        if not 0.0 < smoothing <= 1.0:
            raise ValueError(f"smoothing: got {smoothing!r}; allowed: a number in (0, 1]")
        self.smoothing = float(smoothing)
        self.keep = check_count(keep, 1, "keep")
        self.source = source
        self.low, self.high, self.mean, self.scale = self._space(low, high, mean, scale)

    def _space(self, low, high, mean, scale):
        shape = (self.n_parameters,)
        if (low is None) != (high is None):
            raise ValueError("low, high: got only one; allowed: both (a box) or neither")
        if low is not None:
            if mean is not None or scale is not None:
                raise ValueError("mean, scale: got them with a box; allowed: a box (low, high) "
                                 "or a Gaussian (mean, scale), not both")
            low, high = (np.broadcast_to(np.asarray(bound, dtype=float), shape).copy()
                         for bound in (low, high))
            if not (np.isfinite(low).all() and np.isfinite(high).all() and (low < high).all()):
                raise ValueError(f"low, high: got {low.tolist()}, {high.tolist()}; allowed: "
                                 "finite bounds with low < high")
            return low, high, (low + high) / 2, (high - low) / 2
        mean = np.broadcast_to(np.asarray(0.0 if mean is None else mean, dtype=float),
                               shape).copy()
        scale = np.broadcast_to(np.asarray(1.0 if scale is None else scale, dtype=float),
                                shape).copy()
        if not (np.isfinite(mean).all() and np.isfinite(scale).all() and (scale > 0).all()):
            raise ValueError(f"mean, scale: got {mean.tolist()}, {scale.tolist()}; allowed: "
                             "finite, scale > 0")
        return None, None, mean, scale

    def _draw(self, rng, mean: np.ndarray, deviation: np.ndarray, first: bool) -> np.ndarray:
        """``theta[query, choice, parameter]`` for one round."""
        shape = (self.population, self.size, self.n_parameters)
        if first and self.low is not None:
            return rng.uniform(self.low, self.high, size=shape)
        theta = mean + deviation * rng.standard_normal(shape)
        return theta if self.low is None else np.clip(theta, self.low, self.high)

    def _batch(self, theta: np.ndarray, n_features: int) -> QueryBatch:
        groundings = np.asarray(self.features(theta), dtype=float)
        if groundings.shape != theta.shape[:-1] + (n_features,):
            raise ValueError(f"features: returned shape {groundings.shape} for theta "
                             f"{theta.shape}; allowed: {theta.shape[:-1] + (n_features,)}, the "
                             "belief's features")
        choices = np.arange(len(theta) * self.size).reshape(len(theta), self.size)
        return QueryBatch("comparison", choices, groundings.reshape(-1, n_features),
                          self.beta, self.source)

    def _scores(self, batch: QueryBatch, support: np.ndarray, weights: np.ndarray):
        self.scorer.start([batch])
        scores = np.asarray(self.scorer(batch, batch.values(support), weights), dtype=float)
        return np.where(np.isnan(scores), -np.inf, scores)

    def optimize(self, belief, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Run the cross-entropy method: every query evaluated, ``(theta[query, choice,
        parameter], scores[query])``, best first."""
        rng = check_rng(rng)
        kept, weights = self.scorer.support(belief)
        support = belief.rewards[kept]
        mean = np.broadcast_to(self.mean, (self.size, self.n_parameters)).copy()
        deviation = np.broadcast_to(self.scale, (self.size, self.n_parameters)).copy()
        thetas, scores = [], []
        for round_ in range(self.iterations):
            theta = self._draw(rng, mean, deviation, first=round_ == 0)
            round_scores = self._scores(self._batch(theta, support.shape[1]), support, weights)
            elite = theta[np.argsort(-round_scores, kind="stable")[: self.elites]]
            mean = self.smoothing * elite.mean(axis=0) + (1 - self.smoothing) * mean
            deviation = self.smoothing * elite.std(axis=0) + (1 - self.smoothing) * deviation
            thetas.append(theta)
            scores.append(round_scores)
        theta, score = np.concatenate(thetas), np.concatenate(scores)
        order = np.argsort(-score, kind="stable")
        return theta[order], score[order]

    def __call__(self, belief, rng: np.random.Generator) -> list:
        theta, _ = self.optimize(belief, rng)
        _, first = np.unique(theta.reshape(len(theta), -1), axis=0, return_index=True)
        distinct = theta[np.sort(first)[: self.keep]]
        return [self._batch(distinct, belief.rewards.shape[1])]

    def __repr__(self) -> str:
        space = (f"box [{self.low.tolist()}, {self.high.tolist()}]" if self.low is not None
                 else f"Gaussian ({self.mean.tolist()}, {self.scale.tolist()})")
        return (f"OptimizedCandidates(size={self.size}, {space}, population={self.population}, "
                f"iterations={self.iterations}, scorer={self.scorer!r})")
