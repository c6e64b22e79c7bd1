"""Beliefs over rewards: one protocol, a soft grid belief, a feasible set (and, in
:mod:`rrc.particles`, a particle belief).

Every belief follows :class:`BeliefProtocol`: it holds its rewards ``rewards[reward, feature]``,
takes answered feedback with ``update(feedback)`` (Eq. 6) and returns a new belief, and says how
much weight each reward has (``probabilities``, ``weights``, ``support()``) and what it believes
(``mean()``, ``map()``, ``entropy()``). Whatever reads a belief (the scorers, the learning loop,
a user's metric) uses only the protocol, so the three implementations are interchangeable:

- :class:`GridBelief`: normalized log-weights over a fixed grid of rewards (soft; each feedback read
  with its own beta);
- :class:`FeasibleSet`: the rewards consistent with every feedback (hard; each feedback read in
  the constraint interpretation, beta = +inf);
- :class:`rrc.particles.ParticleBelief`: weighted particles on the sphere that move as the
  belief concentrates.

The lower-level forms take a log-likelihood or a mask instead of feedback:
:meth:`GridBelief.condition` and :meth:`FeasibleSet.constrain`.

Array convention: ``[..., reward]``, the last axis enumerates the points of the reward space
(the rows of a ``rewards[reward, feature]`` array from :mod:`rrc.reward_space`).

Eq. 6, combining feedback: independent choices multiply,
``b_{t+1}(r) ∝ P(c*_{t+1} | r, C_{t+1}) b_t(r)``; in log space
``log b_{t+1} = log b_t + log P(c* | r) - logsumexp(log b_t + log P(c* | r))``.
The beta = +inf limit of Eq. 1 turns each factor into an indicator of the rewards that satisfy
the constraint, so the hard belief is a feasible set: a boolean mask.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Protocol, runtime_checkable

import numpy as np
from scipy.special import logsumexp

from rrc import metrics, misspecification
from rrc._checks import is_integer
from rrc.answers import answer_log_probability
from rrc.feedback import Feedback

_NORMALIZATION_TOLERANCE = 1e-9


def _as_log_vector(log_values: np.ndarray, name: str) -> np.ndarray:
    log_values = np.asarray(log_values, dtype=float)
    if log_values.ndim != 1 or log_values.size == 0:
        raise ValueError(f"{name}: got shape {log_values.shape}; allowed: a non-empty 1-D array "
                         "(reward,)")
    if np.isnan(log_values).any() or (log_values == np.inf).any():
        raise ValueError(f"{name}: got nan or +inf; allowed: finite or -inf (zero mass)")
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
    for name, array in (("log_p", log_p), ("log_q", log_q)):
        if np.isnan(array).any() or (array == np.inf).any():
            raise ValueError(f"{name}: got nan or +inf; allowed: log-probabilities, each finite "
                             "or -inf (no mass)")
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


def _read_only_rewards(rewards: Any, n: int, owner: str) -> np.ndarray | None:
    if rewards is None:
        return None
    if isinstance(rewards, np.ndarray) and rewards.dtype == float and not rewards.flags.writeable:
        if rewards.ndim == 2 and len(rewards) == n:
            return rewards  # already a frozen copy (a belief's own): share it
    rewards = np.asarray(rewards, dtype=float)
    if rewards.ndim != 2 or len(rewards) != n:
        raise ValueError(f"rewards: got shape {rewards.shape}; allowed: (reward={n}, feature), "
                         f"one row per entry of the {owner}")
    return _read_only(rewards)


def _space(rewards: Any) -> tuple[int, np.ndarray | None]:
    """``(n, rewards)`` from a rewards array (reward, feature) or a count n (no vectors)."""
    if is_integer(rewards):
        if rewards < 1:
            raise ValueError(f"rewards: got {rewards!r}; allowed: an integer >= 1 or a "
                             "(reward, feature) array")
        return int(rewards), None
    array = np.asarray(rewards, dtype=float) if not isinstance(rewards, bool) else None
    if array is None or array.ndim != 2 or len(array) == 0:
        raise ValueError(f"rewards: got {rewards!r:.60}; allowed: a (reward, feature) array "
                         "with at least one row, or a count of rewards")
    return len(array), array


def _require_rewards(belief, feedback, lower_level: str) -> np.ndarray:
    """The rewards ``belief`` reads ``feedback`` with (clear errors for the wrong input)."""
    owner = type(belief).__name__
    if not isinstance(feedback, Feedback):
        raise TypeError(f"feedback: got {type(feedback).__name__}; allowed: an answered "
                        f"rrc.Feedback (for an array, use {owner}.{lower_level})")
    if feedback.answer is None:
        raise ValueError(f"feedback: the {feedback.kind} query has no answer to update with; "
                         "allowed: an answered Feedback (query.answered(index))")
    if belief.rewards is None:
        raise ValueError(f"belief: this {owner} holds no rewards to read feedback with; allowed: "
                         f"one built over rewards (a (reward, feature) array), or {owner}."
                         f"{lower_level} with an array")
    return belief.rewards


@runtime_checkable
class BeliefProtocol(Protocol):
    """What every belief provides (:class:`GridBelief`, :class:`FeasibleSet`,
    :class:`rrc.particles.ParticleBelief`).

    Attributes
    ----------
    rewards : ndarray, shape (reward, feature), or None
        The rewards the belief is over (None for a belief over a bare count of rewards, which
        takes log-likelihoods only).
    hard : bool
        True for a feasible set (every feedback read as a constraint), False for a soft belief.
    """

    rewards: np.ndarray | None
    hard: bool

    def __len__(self) -> int:
        """The number of rewards."""

    @property
    def probabilities(self) -> np.ndarray:
        """``b(r)``, shape (reward,), summing to one."""

    @property
    def weights(self) -> np.ndarray:
        """The same as ``probabilities``."""

    def update(self, feedback) -> BeliefProtocol:
        """Eq. 6 with an answered :class:`rrc.feedback.Feedback`: a new belief."""

    def support(self, min_weight: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """``(kept[reward], weights[kept])``: rewards above ``min_weight``, renormalized."""

    def mean(self) -> np.ndarray:
        """The posterior mean reward ``sum_r b(r) r``, shape (feature,) (not normalized)."""

    def map(self) -> np.ndarray:
        """The most probable reward (the first of ties), shape (feature,)."""

    def entropy(self) -> float:
        """The Shannon entropy of the weights, in nats."""

    def expectation(self, quantity: np.ndarray) -> np.ndarray | float:
        """``sum_r b(r) quantity[r, ...]``."""


def weights_above(probabilities: np.ndarray, min_weight: float) -> tuple[np.ndarray, np.ndarray]:
    """The ``support()`` of a belief with weights ``probabilities[reward]``: the rewards
    carrying weight above ``min_weight``, and their renormalized weights.

    Raises when no reward is above it: the gains over an empty support are all 0, and the
    "selection" would silently be the first query.
    """
    if isinstance(min_weight, bool) or not isinstance(min_weight, int | float | np.floating) or (
        not 0.0 <= min_weight < 1.0
    ):
        raise ValueError(f"min_weight: got {min_weight!r}; allowed: a number in [0, 1)")
    kept = probabilities > min_weight
    if not kept.any():
        raise ValueError(
            f"min_weight: {min_weight} leaves out every reward of the belief (largest weight "
            f"{probabilities.max():.3g}); allowed: below the largest weight, e.g. 0 (exact)"
        )
    weights = probabilities[kept]
    return kept, weights / weights.sum()


def _rewards_of(belief) -> np.ndarray:
    if belief.rewards is None:
        raise ValueError(f"belief: this {type(belief).__name__} holds no rewards; allowed: one "
                         "built over rewards (a (reward, feature) array)")
    return belief.rewards


# eq=False: fields are arrays, whose == has no single truth value; compare the arrays.
@dataclass(frozen=True, eq=False)
class GridBelief:
    """A discrete belief over rewards, held as normalized log-weights.

    Attributes
    ----------
    log_weights : array, shape (reward,)
        ``log b(r)``; ``logsumexp(log_weights) == 0``; ``-inf`` for rewards ruled out.
    rewards : array, shape (reward, feature), optional
        The rewards the weights are over; needed by :meth:`update` (feedback) and
        :meth:`mean`, not by :meth:`condition` (a log-likelihood).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import GridBelief, Feedback, circle
    >>> belief = GridBelief.uniform(circle(4))
    >>> belief = belief.update(Feedback("comparison", np.eye(2), answer=0, beta=np.inf))
    >>> belief.probabilities.round(3).tolist()           # rewards preferring trajectory 0 remain
    [0.5, 0.0, 0.0, 0.5]
    >>> round(belief.entropy(), 6) == round(float(np.log(2)), 6)
    True
    >>> belief.map().round(3).tolist()
    [1.0, 0.0]
    """

    log_weights: np.ndarray
    rewards: np.ndarray | None = None

    hard = False

    def __post_init__(self) -> None:
        log_weights = _as_log_vector(self.log_weights, "log_weights")
        total = logsumexp(log_weights)
        if not abs(total) <= _NORMALIZATION_TOLERANCE:
            raise ValueError(
                f"log_weights: got logsumexp = {total}; allowed: normalized weights "
                "(logsumexp = 0; GridBelief.from_log_weights normalizes)"
            )
        object.__setattr__(self, "log_weights", _read_only(log_weights))
        object.__setattr__(self, "rewards",
                           _read_only_rewards(self.rewards, len(log_weights), "belief"))

    @classmethod
    def uniform(cls, rewards) -> GridBelief:
        """The uniform belief over ``rewards[reward, feature]`` (or over a count of rewards,
        for log-likelihood updates only)."""
        n, points = _space(rewards)
        return cls(np.full(n, -np.log(n)), points)

    @classmethod
    def from_log_weights(cls, log_weights: np.ndarray, rewards=None) -> GridBelief:
        """Normalize unnormalized log-weights ``(reward,)`` into a belief."""
        log_weights = _as_log_vector(log_weights, "log_weights")
        if not (log_weights > -np.inf).any():
            raise ValueError("log_weights: got all -inf; allowed: mass on some reward")
        return cls(log_weights - logsumexp(log_weights), rewards)

    def __len__(self) -> int:
        return self.log_weights.size

    def update(self, feedback) -> GridBelief:
        """Eq. 6 with answered feedback, read with its own beta: :meth:`condition` on
        ``feedback.log_likelihood(self.rewards)``."""
        rewards = _require_rewards(self, feedback, "condition(log_likelihood)")
        return self.condition(feedback.log_likelihood(rewards))

    def condition(self, log_likelihood: np.ndarray) -> GridBelief:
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
                f"log_likelihood: got shape {log_likelihood.shape}; allowed: "
                f"{self.log_weights.shape}, the belief's rewards"
            )
        posterior = self.log_weights + log_likelihood
        if not (posterior > -np.inf).any():
            raise ValueError(
                "the update leaves no mass: the observed answer is impossible under every reward "
                "the belief allows"
            )
        try:
            return GridBelief(posterior - logsumexp(posterior), self.rewards)
        except ValueError as error:  # the normalisation check of GridBelief's constructor
            if not str(error).startswith("log_weights: got logsumexp"):
                raise
            raise ValueError(
                f"log_likelihood: got at most {log_likelihood.max():.3g} at every reward, too far "
                "below 0 to normalise in double precision; allowed: an answer with a "
                "log-likelihood above about -1e15 at some reward (a smaller beta, or margin)"
            ) from None

    @property
    def probabilities(self) -> np.ndarray:
        """``b(r)``, shape (reward,), summing to one."""
        return np.exp(self.log_weights)

    weights = probabilities

    def support(self, min_weight: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """``(kept[reward], weights[kept])``: the rewards heavier than ``min_weight`` and their
        renormalized weights (a ValueError when none is)."""
        return weights_above(self.probabilities, min_weight)

    def mean(self) -> np.ndarray:
        """``sum_r b(r) rewards[r]``, shape (feature,) (not normalized)."""
        return self.probabilities @ _rewards_of(self)

    def map(self) -> np.ndarray:
        """The reward of largest weight (the first of ties), shape (feature,)."""
        return _rewards_of(self)[int(np.argmax(self.log_weights))].copy()

    def entropy(self) -> float:
        """Shannon entropy (nats), ``-sum_r b(r) log b(r)`` with ``0 log 0 = 0``."""
        has_mass = self.log_weights > -np.inf
        weights = self.log_weights[has_mass]
        return float(-(np.exp(weights) * weights).sum())

    def kl(self, other: GridBelief) -> float:
        """``KL(self || other)``; ``+inf`` when self has mass where other has none."""
        if len(other) != len(self):
            raise ValueError(f"beliefs over different spaces: {len(self)} and {len(other)} rewards")
        return float(kl_divergence(self.log_weights, other.log_weights))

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
                f"quantity: got shape {quantity.shape}; allowed: the reward axis "
                f"({len(self)}) first"
            )
        has_mass = self.log_weights > -np.inf
        result = np.tensordot(np.exp(self.log_weights[has_mass]), quantity[has_mass], axes=1)
        return float(result) if np.ndim(result) == 0 else result


Belief = GridBelief
"""The former name of :class:`GridBelief`, kept as an alias for one release (the same class:
``Belief.uniform(rewards)`` builds a :class:`GridBelief`)."""


# eq=False: fields are arrays, whose == has no single truth value; compare the arrays.
@dataclass(frozen=True, eq=False)
class FeasibleSet:
    """The hard-constraint belief: the rewards consistent with every feedback so far.

    Every feedback is read in the constraint interpretation (Eq. 1 at beta = +inf, whatever
    the feedback's own beta): the rewards under which the answer is among the best choices
    (ties within :data:`rrc.choice.TIE_TOLERANCE`) are kept. As a belief it is uniform over
    the kept rewards.

    Attributes
    ----------
    mask : bool array, shape (reward,)
        True for the rewards kept (at least one).
    rewards : array, shape (reward, feature), optional
        The rewards the mask is over (needed by :meth:`update`).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import FeasibleSet, Feedback, circle
    >>> feasible = FeasibleSet.full(circle(8))
    >>> feasible = feasible.update(Feedback("comparison", np.eye(2), answer=1, beta=5.0))
    >>> feasible.count, feasible.volume                  # ties (45 and 225 degrees) are kept
    (5, 0.625)
    """

    mask: np.ndarray
    rewards: np.ndarray | None = None

    hard = True

    def __post_init__(self) -> None:
        mask = np.asarray(self.mask)
        if mask.dtype != bool or mask.ndim != 1 or mask.size == 0:
            raise ValueError(
                f"mask: got dtype {mask.dtype}, shape {mask.shape}; allowed: a non-empty 1-D "
                "boolean array (reward,)"
            )
        if not mask.any():
            raise ValueError("mask: keeps no reward; allowed: a mask with at least one True "
                             "(an empty feasible set believes nothing)")
        object.__setattr__(self, "mask", _read_only(mask))
        object.__setattr__(self, "rewards",
                           _read_only_rewards(self.rewards, mask.size, "feasible set"))

    @classmethod
    def full(cls, rewards) -> FeasibleSet:
        """Every reward of ``rewards[reward, feature]`` (or of a count) feasible."""
        n, points = _space(rewards)
        return cls(np.ones(n, dtype=bool), points)

    def __len__(self) -> int:
        return self.mask.size

    def update(self, feedback) -> FeasibleSet:
        """Keep the rewards under which the answer is among the best (beta = +inf)."""
        rewards = _require_rewards(self, feedback, "constrain(keep)")
        return self.constrain(feedback.log_likelihood(rewards, beta=np.inf) > -np.inf)

    def constrain(self, keep: np.ndarray) -> FeasibleSet:
        """Keep the rewards of this set where ``keep[reward]`` is True.

        Raises
        ------
        TypeError
            When ``keep`` is not boolean (a log-likelihood, say: use :meth:`update` with the
            feedback, or ``log_likelihood > -inf`` for a constraint's own array).
        ValueError
            When nothing would be left: the constraint contradicts every kept reward.
        """
        keep = np.asarray(keep)
        if keep.dtype != bool:
            raise TypeError(
                f"keep: got a {keep.dtype} array; allowed: a boolean mask of the rewards to keep "
                "(to read feedback as a constraint, use update(feedback))"
            )
        if keep.shape != self.mask.shape:
            raise ValueError(f"keep: got shape {keep.shape}; allowed: {self.mask.shape}, one "
                             "entry per reward of the set")
        kept = self.mask & keep
        if not kept.any():
            raise ValueError("the constraint keeps no reward: the answer is impossible under "
                             "every reward of the feasible set")
        return FeasibleSet(kept, self.rewards)

    @property
    def count(self) -> int:
        """Number of rewards kept."""
        return int(self.mask.sum())

    @property
    def volume(self) -> float:
        """Fraction of the reward points kept, in (0, 1]."""
        return float(metrics.volume(self.mask))

    def diameter(self, points: np.ndarray | None = None) -> float:
        """Largest distance between two kept points (``points[reward, dim]``, default the
        rewards)."""
        points = self.rewards if points is None else points
        if points is None:
            raise ValueError("points: got None, and the set holds no rewards; allowed: "
                             "points[reward, dim]")
        return metrics.diameter(points, self.mask)

    @property
    def probabilities(self) -> np.ndarray:
        """Uniform over the kept rewards, shape (reward,)."""
        return self.mask / self.count

    weights = probabilities

    def support(self, min_weight: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """``(mask, uniform weights)`` (through :meth:`as_belief`, so a soft scorer sees the
        same weights as on the equivalent :class:`GridBelief`)."""
        return self.as_belief().support(min_weight)

    def mean(self) -> np.ndarray:
        """The mean of the kept rewards, shape (feature,)."""
        return self.probabilities @ _rewards_of(self)

    def map(self) -> np.ndarray:
        """The first kept reward (every kept reward is equally probable), shape (feature,)."""
        return _rewards_of(self)[int(np.argmax(self.mask))].copy()

    def entropy(self) -> float:
        """``log count``, the entropy of the uniform belief over the kept rewards."""
        return float(np.log(self.count))

    def expectation(self, quantity: np.ndarray) -> np.ndarray | float:
        """The mean of ``quantity[reward, ...]`` over the kept rewards."""
        return self.as_belief().expectation(quantity)

    def as_belief(self) -> GridBelief:
        """The uniform :class:`GridBelief` over the kept rewards."""
        return GridBelief.from_log_weights(np.where(self.mask, 0.0, -np.inf), self.rewards)


def _beta_grid(kind: str, grid) -> np.ndarray:
    grid = np.asarray(grid, dtype=float)
    if grid.ndim != 1 or grid.size == 0 or not np.all(np.isfinite(grid)) or np.any(grid < 0):
        raise ValueError(f"grids[{kind!r}]: got {grid.tolist()}; allowed: a non-empty list of "
                         "finite betas >= 0")
    return _read_only(grid)


# eq=False: fields are arrays, whose == has no single truth value; compare the arrays.
@dataclass(frozen=True, eq=False)
class RationalityBelief:
    """A belief over rewards and a rationality per kind of feedback, inferred jointly (D-31).

    Each kind ``k`` of ``grids`` has its own beta, on the grid ``grids[k]`` with a uniform
    prior, independent across kinds given the reward. The joint posterior is held as one table
    per kind, ``log_likelihoods[k][reward, beta]`` (the sum of that kind's answers'
    log-likelihoods at each beta), so that

        p(r, beta_1, ..., beta_K) ∝ p(r) prod_k p(beta_k) L_k(r, beta_k),

    the reward's marginal is ``p(r) prod_k sum_b p(b) L_k(r, b)``, and kind k's beta posterior
    ``p(beta_k | data) ∝ sum_r p(r) prod_{j != k} M_j(r) p(beta_k) L_k(r, beta_k)``. A
    feedback of a kind without a grid is read with its own beta (as :class:`GridBelief` does). As
    a belief (:class:`BeliefProtocol`) it is the reward's marginal. The posteriors are computed by
    the library's one joint posterior over a beta grid,
    :func:`rrc.misspecification.kind_joint_log_posterior` (D-40): with one kind, this belief's
    numbers are those of :func:`rrc.misspecification.joint_log_posterior` to the bit.

    Attributes
    ----------
    prior : GridBelief
        The prior over the rewards (with its ``rewards``).
    grids : dict of str -> ndarray (beta,)
    log_likelihoods : dict of str -> ndarray (reward, beta)
    fixed : ndarray (reward,)
        The summed log-likelihood of the feedback read with its own beta.

    Examples
    --------
    >>> import numpy as np
    >>> import rrc
    >>> rewards = rrc.fibonacci_sphere(200)
    >>> belief = rrc.RationalityBelief.uniform(rewards, {"comparison": [0.5, 2.0, 8.0]})
    >>> shown = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    >>> for _ in range(5):
    ...     belief = belief.update(rrc.Feedback("comparison", shown, answer=0))
    >>> beta = belief.beta_probabilities("comparison")
    >>> bool(np.isclose(beta.sum(), 1.0)), bool(belief.entropy() < np.log(200))
    (True, True)
    """

    prior: GridBelief
    grids: dict
    log_likelihoods: dict
    fixed: np.ndarray

    hard = False

    def __post_init__(self) -> None:
        if self.prior.rewards is None:
            raise ValueError("prior: holds no rewards; allowed: a GridBelief over rewards")
        grids = {str(kind): _beta_grid(str(kind), grid) for kind, grid in self.grids.items()}
        if not grids:
            raise ValueError("grids: got none; allowed: a beta grid for at least one kind")
        tables = {}
        for kind, grid in grids.items():
            table = np.asarray(self.log_likelihoods.get(kind, np.zeros((len(self.prior),
                                                                        grid.size))), float)
            if table.shape != (len(self.prior), grid.size):
                raise ValueError(f"log_likelihoods[{kind!r}]: got shape {table.shape}; allowed: "
                                 f"(reward={len(self.prior)}, beta={grid.size})")
            tables[kind] = _read_only(table)
        object.__setattr__(self, "grids", grids)
        object.__setattr__(self, "log_likelihoods", tables)
        object.__setattr__(self, "fixed", _read_only(np.asarray(self.fixed, dtype=float)))

    @classmethod
    def uniform(cls, rewards, grids: dict) -> RationalityBelief:
        """Uniform over ``rewards[reward, feature]`` and over each kind's beta grid."""
        prior = GridBelief.uniform(np.asarray(rewards, dtype=float))
        return cls(prior, dict(grids), {}, np.zeros(len(prior)))

    def __len__(self) -> int:
        return len(self.prior)

    @property
    def rewards(self) -> np.ndarray:
        rewards = self.prior.rewards
        assert rewards is not None  # the constructor refuses a prior without rewards
        return rewards

    def update(self, feedback) -> RationalityBelief:
        """Eq. 6 on the joint posterior: the feedback's likelihood at every beta of its kind's
        grid (or at its own beta for a kind without a grid)."""
        rewards = _require_rewards(self, feedback, "update(feedback) only")
        if feedback.kind not in self.grids:
            fixed = self.fixed + feedback.log_likelihood(rewards)
            return replace(self, fixed=fixed)._checked()
        grid = self.grids[feedback.kind]
        values = feedback.values(rewards)  # [reward, choice]
        log_p = answer_log_probability(feedback.model, values[None], grid[:, None],
                                       feedback.answer)
        tables = dict(self.log_likelihoods)
        tables[feedback.kind] = tables[feedback.kind] + log_p.T  # [reward, beta]
        return replace(self, log_likelihoods=tables)._checked()

    def _checked(self) -> RationalityBelief:
        if not np.isfinite(self._log_marginal()).any():
            raise ValueError("the update leaves no mass: the answers are impossible under every "
                             "reward and beta the belief allows")
        return self

    def _joint(self, kind: str) -> np.ndarray:
        """The posterior over (``kind``'s beta, reward), ``[beta, reward]``: the one joint
        posterior of :func:`rrc.misspecification.kind_joint_log_posterior` (D-40), each kind's
        beta uniform on its grid, the prior and the fixed-beta feedback as the reward's prior."""
        kinds = list(self.grids)
        tables = [self.log_likelihoods[name].T for name in kinds]  # [beta, reward] each
        log_priors_beta = [np.full(grid.size, -np.log(grid.size)) for grid in self.grids.values()]
        return misspecification.kind_joint_log_posterior(
            tables, log_priors_beta, self.prior.log_weights + self.fixed, kinds.index(kind))

    def _log_marginal(self) -> np.ndarray:
        """The reward's log posterior, ``[reward]``: the joint of the first kind with its beta
        summed out (any kind's gives it; the joint is normalized, so is its marginal)."""
        return misspecification.reward_log_marginal(self._joint(next(iter(self.grids))))

    @property
    def reward_belief(self) -> GridBelief:
        """The reward's marginal as a :class:`GridBelief` (normalized already, as the marginal of
        a normalized joint: no second normalization)."""
        return GridBelief(self._log_marginal(), self.rewards)

    @property
    def probabilities(self) -> np.ndarray:
        return self.reward_belief.probabilities

    weights = probabilities

    def beta_probabilities(self, kind: str) -> np.ndarray:
        """The posterior over ``kind``'s beta grid, shape (beta,)."""
        if kind not in self.grids:
            raise ValueError(f"kind: got {kind!r}; allowed: one of {', '.join(self.grids)}")
        return np.exp(misspecification.beta0_log_marginal(self._joint(kind)))

    def beta_mean(self, kind: str) -> float:
        """The posterior mean of ``kind``'s beta."""
        return float(self.beta_probabilities(kind) @ self.grids[kind])

    def support(self, min_weight: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        return self.reward_belief.support(min_weight)

    def mean(self) -> np.ndarray:
        return self.reward_belief.mean()

    def map(self) -> np.ndarray:
        return self.reward_belief.map()

    def entropy(self) -> float:
        return self.reward_belief.entropy()

    def expectation(self, quantity: np.ndarray) -> np.ndarray | float:
        return self.reward_belief.expectation(quantity)
