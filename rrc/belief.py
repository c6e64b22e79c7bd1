"""Beliefs over a discretized reward space: soft (log-weights) and hard (feasible-set masks).

Array convention: ``[..., reward]``, the last axis enumerates the points of the reward space
(the rows of a ``points[reward, dim]`` array from :mod:`rrc.reward_space`).

Eq. 6, combining feedback: independent choices multiply,
``b_{t+1}(r) ∝ P(c*_{t+1} | r, C_{t+1}) b_t(r)``; in log space
``log b_{t+1} = log b_t + log P(c* | r) - logsumexp(log b_t + log P(c* | r))``.
The beta = +inf limit of Eq. 1 turns each factor into an indicator of the rewards that satisfy
the constraint, so the hard belief is a feasible set: a boolean mask.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import logsumexp

from rrc import metrics

_NORMALIZATION_TOLERANCE = 1e-9


def _as_log_vector(log_values: np.ndarray, name: str) -> np.ndarray:
    log_values = np.asarray(log_values, dtype=float)
    if log_values.ndim != 1 or log_values.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D array (reward,); got {log_values.shape}")
    if np.isnan(log_values).any() or (log_values == np.inf).any():
        raise ValueError(f"{name} must be finite or -inf (zero mass); got nan or +inf")
    return log_values


def _read_only(array: np.ndarray) -> np.ndarray:
    array = np.array(array, copy=True)
    array.flags.writeable = False
    return array


def kl_divergence(log_p: np.ndarray, log_q: np.ndarray) -> np.ndarray | float:
    """Kullback-Leibler divergence ``KL(p || q) = sum_r p(r) (log p(r) - log q(r))``.

    Batched over leading axes; the last axis is the distribution's support. ``0 log 0 = 0``
    (entries where p has no mass contribute nothing) and the result is ``+inf`` when p has mass
    where q has none, however small that mass (a finite ``log p`` below about -745, whose
    ``exp`` underflows to 0, still counts as mass).

    Parameters
    ----------
    log_p, log_q : arrays, shape (..., reward), broadcastable; each a normalized log-distribution

    Returns
    -------
    float or array of shape (...), in ``[0, +inf]``, never nan

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import kl_divergence
    >>> kl_divergence(np.log([0.5, 0.5]), np.log([0.5, 0.5]))
    0.0
    >>> round(kl_divergence(np.log([1.0, 1e-300]), np.log([0.5, 0.5])), 6)   # ~ log 2
    0.693147
    >>> kl_divergence(np.array([0.0, -800.0]), np.array([0.0, -np.inf]))  # mass where q has none
    inf
    """
    log_p = np.asarray(log_p, dtype=float)
    log_q = np.asarray(log_q, dtype=float)
    if np.isnan(log_p).any() or np.isnan(log_q).any():
        raise ValueError("log_p and log_q must not contain nan")
    log_p, log_q = np.broadcast_arrays(log_p, log_q)
    has_mass = log_p > -np.inf
    # Mass where q has none gives +inf, also when p's mass underflows exp (log p < -745), where
    # exp(log_p) * (log_p - log_q) would be 0 * inf = nan.
    ruled_out = has_mass & (log_q == -np.inf)
    log_ratio = np.where(has_mass, log_p, 0.0) - np.where(has_mass & ~ruled_out, log_q, 0.0)
    terms = np.where(ruled_out, np.inf, np.exp(log_p) * log_ratio)
    divergence = terms.sum(axis=-1)
    # Rounding can leave a tiny negative sum for p == q; KL is non-negative by Gibbs' inequality.
    divergence = np.maximum(divergence, 0.0)
    return float(divergence) if np.ndim(divergence) == 0 else divergence


# eq=False: fields are arrays, whose == has no single truth value; compare the arrays.
@dataclass(frozen=True, eq=False)
class Belief:
    """A discrete belief over rewards, held as normalized log-weights.

    Attributes
    ----------
    log_weights : array, shape (reward,)
        ``log b(r)``; ``logsumexp(log_weights) == 0``; ``-inf`` for rewards ruled out.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Belief, Feedback, circle
    >>> rewards = circle(4)
    >>> belief = Belief.uniform(4).update(Feedback("comparison", np.eye(2), answer=0,
    ...                                            beta=np.inf).log_likelihood(rewards))
    >>> belief.probabilities.round(3).tolist()           # rewards preferring trajectory 0 remain
    [0.5, 0.0, 0.0, 0.5]
    >>> round(belief.entropy(), 6) == round(float(np.log(2)), 6)
    True
    """

    log_weights: np.ndarray

    def __post_init__(self) -> None:
        log_weights = _as_log_vector(self.log_weights, "log_weights")
        total = logsumexp(log_weights)
        if not abs(total) <= _NORMALIZATION_TOLERANCE:
            raise ValueError(
                f"log_weights must be normalized (logsumexp = 0); got logsumexp = {total}; "
                "use Belief.from_log_weights to normalize"
            )
        object.__setattr__(self, "log_weights", _read_only(log_weights))

    @classmethod
    def uniform(cls, n: int) -> Belief:
        """The uniform belief over n rewards."""
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise ValueError(f"the number of rewards must be an integer >= 1; got {n!r}")
        return cls(np.full(int(n), -np.log(n)))

    @classmethod
    def from_log_weights(cls, log_weights: np.ndarray) -> Belief:
        """Normalize unnormalized log-weights ``(reward,)`` into a belief."""
        log_weights = _as_log_vector(log_weights, "log_weights")
        if not (log_weights > -np.inf).any():
            raise ValueError("log_weights put no mass on any reward (all -inf)")
        return cls(log_weights - logsumexp(log_weights))

    def __len__(self) -> int:
        return self.log_weights.size

    def update(self, log_likelihood: np.ndarray) -> Belief:
        """Bayes' rule (Eq. 6): ``b'(r) ∝ P(c* | r) b(r)``, normalized in log space.

        Parameters
        ----------
        log_likelihood : array, shape (reward,)
            ``log P(c* | r, C)``; ``-inf`` where the answer is impossible under r.

        Raises
        ------
        ValueError
            If the shapes differ or the update leaves no reward with mass (the evidence is
            impossible under every reward the belief allows).
        """
        log_likelihood = _as_log_vector(log_likelihood, "log_likelihood")
        if log_likelihood.shape != self.log_weights.shape:
            raise ValueError(
                f"log_likelihood has shape {log_likelihood.shape}; the belief is over "
                f"{self.log_weights.shape} rewards"
            )
        posterior = self.log_weights + log_likelihood
        if not (posterior > -np.inf).any():
            raise ValueError(
                "the update leaves no mass: the observed answer is impossible under every reward "
                "the belief allows"
            )
        return Belief(posterior - logsumexp(posterior))

    @property
    def probabilities(self) -> np.ndarray:
        """``b(r)``, shape (reward,), summing to one."""
        return np.exp(self.log_weights)

    def entropy(self) -> float:
        """Shannon entropy (nats), ``-sum_r b(r) log b(r)`` with ``0 log 0 = 0``."""
        has_mass = self.log_weights > -np.inf
        weights = self.log_weights[has_mass]
        return float(-(np.exp(weights) * weights).sum())

    def kl(self, other: Belief) -> float:
        """``KL(self || other)``; ``+inf`` when self has mass where other has none."""
        if len(other) != len(self):
            raise ValueError(f"beliefs over different spaces: {len(self)} and {len(other)} rewards")
        return kl_divergence(self.log_weights, other.log_weights)

    def expectation(self, quantity: np.ndarray) -> np.ndarray | float:
        """``E_b[q] = sum_r b(r) quantity[r, ...]``.

        Parameters
        ----------
        quantity : array, shape (reward, ...)
            Rewards without mass are skipped, so their entries may be anything (even inf).

        Returns
        -------
        float or array of shape (...)
        """
        quantity = np.asarray(quantity, dtype=float)
        if quantity.shape[:1] != self.log_weights.shape:
            raise ValueError(
                f"quantity's first axis must be the reward axis ({len(self)}); "
                f"got shape {quantity.shape}"
            )
        has_mass = self.log_weights > -np.inf
        result = np.tensordot(np.exp(self.log_weights[has_mass]), quantity[has_mass], axes=1)
        return float(result) if np.ndim(result) == 0 else result


# eq=False: fields are arrays, whose == has no single truth value; compare the arrays.
@dataclass(frozen=True, eq=False)
class FeasibleSet:
    """The hard-constraint belief: the rewards consistent with every feedback so far.

    Attributes
    ----------
    mask : bool array, shape (reward,)
        True for the rewards kept.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import FeasibleSet, Feedback, circle
    >>> rewards = circle(8)
    >>> constraint = Feedback("comparison", np.eye(2), answer=1, beta=np.inf)
    >>> feasible = FeasibleSet.full(8).constrain(constraint.log_likelihood(rewards))
    >>> feasible.count, feasible.volume                  # ties (45 and 225 degrees) are kept
    (5, 0.625)
    """

    mask: np.ndarray

    def __post_init__(self) -> None:
        mask = np.asarray(self.mask)
        if mask.dtype != bool or mask.ndim != 1 or mask.size == 0:
            raise ValueError(
                f"mask must be a non-empty 1-D boolean array (reward,); got dtype {mask.dtype}, "
                f"shape {mask.shape}"
            )
        object.__setattr__(self, "mask", _read_only(mask))

    @classmethod
    def full(cls, n: int) -> FeasibleSet:
        """Every one of n rewards feasible."""
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise ValueError(f"the number of rewards must be an integer >= 1; got {n!r}")
        return cls(np.ones(int(n), dtype=bool))

    def __len__(self) -> int:
        return self.mask.size

    def constrain(self, log_likelihood: np.ndarray) -> FeasibleSet:
        """Keep the rewards under which the observed answer has positive likelihood.

        Parameters
        ----------
        log_likelihood : array, shape (reward,)
            Typically the beta = +inf log-likelihood: 0 where the answer is among the best,
            ``-inf`` elsewhere. Any log-likelihood works: its support (``> -inf``) is kept.

        Returns
        -------
        FeasibleSet
            May be empty (count 0) when the constraint contradicts every kept reward.
        """
        log_likelihood = np.asarray(log_likelihood, dtype=float)
        if log_likelihood.shape != self.mask.shape:
            raise ValueError(
                f"log_likelihood has shape {log_likelihood.shape}; the feasible set is over "
                f"{self.mask.shape} rewards"
            )
        if np.isnan(log_likelihood).any():
            raise ValueError("log_likelihood must not contain nan")
        return FeasibleSet(self.mask & (log_likelihood > -np.inf))

    @property
    def count(self) -> int:
        """Number of rewards kept."""
        return int(self.mask.sum())

    @property
    def volume(self) -> float:
        """Fraction of the reward points kept, in [0, 1]."""
        return metrics.volume(self.mask)

    def diameter(self, points: np.ndarray) -> float:
        """Largest distance between two kept points; ``points[reward, dim]``."""
        return metrics.diameter(points, self.mask)

    def as_belief(self) -> Belief:
        """The uniform belief over the kept rewards (raises if the set is empty)."""
        return Belief.from_log_weights(np.where(self.mask, 0.0, -np.inf))
