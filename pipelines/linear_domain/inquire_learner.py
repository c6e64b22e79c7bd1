"""INQUIRE's learner (Fitzgerald et al., CoRL 2022) as a baseline beside rrc's (issue 30, D-37).

The learner of INQUIRE's ``Inquire`` agent, written from its code (``inquire/agents/inquire.py``
and ``inquire/utils/learning.py``, docs/linear_domain.md), vectorised with numpy. It knows no
domain: it takes each query's sample of trajectories as their features, so any domain that
gives a sample ``features[trajectory, feature]`` plugs in (``linear_combo`` and the linear
dynamical system, whose binary answers each redraw their set at their own query state).

The belief
----------
``M`` weight samples on the unit sphere. After each answer, :func:`gradient_ascent` restarts
every sample at a fresh normalised Gaussian and climbs the log-likelihood of all the answers so
far, ``sum_f [log sum_{s in S_f} exp(beta w . s) - log sum_{c in C_f} exp(beta w . c)]``, by
steps ``w <- normalise(w + rate * grad)``. It returns two sets of samples: where each first
moved less than ``sample_threshold`` in a step (``w_dist``, the belief the next query is chosen
with) and where it moved less than ``opt_threshold`` (``w_opt``, whose mean is the estimate).
All samples climb at once; each stops at its own step, so each follows INQUIRE's own sequence
of iterates (to rounding).

An answer is the pair of sets ``(S, C)`` of :class:`Likelihood`:

- preference of ``b`` over ``a``: ``S = {b}``, ``C = {a, b}``;
- correction ``c`` of the shown ``x``, INQUIRE's reading (``pairwise``): ``S = {c}``,
  ``C = {c, x}``, "better than the shown one"; rrc's reading (``sample``): ``C = {c}`` and the
  sample but ``x``, a choice out of the sample;
- binary label of ``x``, INQUIRE's set-valued reading: ``C`` is ``x`` and a fresh sample,
  ``S = {x}`` for +1 and ``C`` without ``x`` for -1.

The query selection
-------------------
Each modality's information gain over its full candidate set, from ``e[m, t] = exp(beta w_m .
phi_t)``, the gain of a query being ``sum_answers sum_m p log(M p / sum_m' p) / M`` (the mutual
information between the answer and a uniform pick of the ``M`` samples):

- :func:`preference_gains`: every pair ``i < j`` of the sample, ``P(j) = e_j / (e_i + e_j)``;
- :func:`correction_gains`, ``pairwise``: every shown ``x``, answer ``y`` (any trajectory of the
  sample, ``x`` included) with probability ``sigma(y beats x) / sum_y' sigma(y' beats x)``;
  ``sample``: every shown ``x``, answer ``y != x`` with probability ``e_y / sum_{y' != x} e_y'``;
- :func:`binary_gains`: every trajectory ``b``, ``P(+1) = p / ((1 - p) / (N - 1) + p)`` with
  ``p = e_b / sum_t e_t``.

The best query of the best modality wins, the first modality and the first query of ties
(``np.argmax``), modalities in the agent's order (``no-demos``: preference, correction, binary).

Array conventions: ``features[trajectory, feature]``, ``weights[sample, feature]`` (unit rows),
``logits[sample, trajectory] = beta * weights @ features.T``.

Examples
--------
>>> import numpy as np
>>> from pipelines.linear_domain.inquire_learner import Likelihood, gradient_ascent
>>> rng = np.random.RandomState(0)
>>> better, worse = np.eye(3)[0], np.eye(3)[1]
>>> answers = [Likelihood.preference(better, worse, beta=20.0)]
>>> w_dist, w_opt = gradient_ascent(answers, 10, 3, rng, rate=0.005)
>>> bool(np.allclose(np.linalg.norm(w_opt, axis=1), 1.0))
True
>>> bool((w_opt @ better > w_opt @ worse).all())
True
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pipelines.linear_domain.teachers import READINGS  # how a correction is read (D-28)

__all__ = [
    "MODALITIES",
    "READINGS",
    "InquireLearner",
    "InquireQuery",
    "Likelihood",
    "binary_gains",
    "correction_gains",
    "ascend",
    "gradient_ascent",
    "modality_gains",
    "preference_gains",
    "select_query",
]

MODALITIES = ("comparison", "correction", "binary")
"""INQUIRE's ``no-demos`` agent's modalities, in its order (ties go to the first)."""
LEARNING_RATE = 0.005
SAMPLE_THRESHOLD = 0.01
OPT_THRESHOLD = 1e-5
MAX_ITERATIONS = 100_000
"""INQUIRE's scripts' ``--alpha 0.005``, ``--convergence_threshold 0.01``; ``run``'s ``1e-5``;
``gradient_descent``'s bound."""

_CHUNK = 200_000
"""Entries (sample x candidate x answer) per block of the gains: bounds the memory, and keeps a
block's buffers in the processor's cache (the gains do not depend on it)."""


def _check_reading(reading: str) -> str:
    if reading not in READINGS:
        raise ValueError(f"reading: got {reading!r}; allowed: {', '.join(READINGS)}")
    return reading


def _logits(weights: np.ndarray, features: np.ndarray, beta: float) -> np.ndarray:
    weights, features = np.asarray(weights, dtype=float), np.asarray(features, dtype=float)
    if weights.ndim != 2 or features.ndim != 2 or weights.shape[1] != features.shape[1]:
        raise ValueError(f"weights, features: got shapes {weights.shape}, {features.shape}; "
                         "allowed: (sample, feature) and (trajectory, feature)")
    if len(features) < 2:
        raise ValueError(f"features: got {len(features)} trajectories; allowed: at least 2")
    return float(beta) * (weights @ features.T)


def _binary_entropy(logit: np.ndarray) -> np.ndarray:
    """``H(sigmoid(logit))`` in nats, stably: ``log(1 + t) + |x| t / (1 + t)``, ``t = e^-|x|``
    (in the precision of ``logit``; an infinite logit has entropy 0)."""
    magnitude = np.abs(logit)
    t = np.exp(-magnitude)
    one_plus = 1.0 + t
    with np.errstate(invalid="ignore"):
        terms = np.log(one_plus) + np.where(t > 0, magnitude * t / one_plus, 0.0)
    return terms


def _entropy(probabilities: np.ndarray, axis: int = -1) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(probabilities > 0, probabilities * np.log(probabilities), 0.0)
    return -terms.sum(axis=axis)


def preference_gains(weights: np.ndarray, features: np.ndarray, beta: float) -> np.ndarray:
    """The information gain of every pair ``i < j`` of the sample, in ``np.triu_indices`` order.

    ``gain = H(mean_m p_m) - mean_m H(p_m)`` with ``p_m = sigmoid(beta w_m . (phi_j - phi_i))``,
    INQUIRE's ``sum p log(M p / sum p) / M`` over both answers.

    Returns
    -------
    gains : ndarray, shape (pair,), >= 0
    """
    # [trajectory, sample]: a pair's entries are contiguous, so each mean over the samples is
    # numpy's pairwise sum of one row (the order these gains' bits depend on)
    logits = np.ascontiguousarray(_logits(weights, features, beta).astype(np.float32).T)
    n, n_samples = logits.shape
    first, second = np.triu_indices(n, 1)
    gains = np.empty(len(first))
    step = max(1, _CHUNK // n_samples)
    difference, magnitude, t, one_plus = np.empty((4, min(step, len(first)), n_samples),
                                                  dtype=np.float32)
    below = np.empty(difference.shape, dtype=bool)
    for start in range(0, len(first), step):
        i, j = first[start:start + step], second[start:start + step]
        d, m, e, o = difference[:len(i)], magnitude[:len(i)], t[:len(i)], one_plus[:len(i)]
        np.take(logits, j, axis=0, out=d)
        np.take(logits, i, axis=0, out=m)
        np.subtract(d, m, out=d)                                   # [pair, sample]
        np.abs(d, out=m)
        np.negative(m, out=e)
        np.exp(e, out=e)
        np.add(e, 1.0, out=o)
        m *= e                                                     # |x| t / (1 + t)
        m /= o
        own = np.log(o)
        own += m
        # sigmoid(x) (1 + t): t where x < 0, else 1, as t * [x < 0] + [x >= 0] (exact, and
        # several times as fast as np.where or a masked copy)
        b = below[:len(i)]
        np.multiply(e, np.less(d, 0, out=b), out=e)
        np.add(e, np.greater_equal(d, 0, out=b), out=e)
        e /= o
        mean = e.mean(axis=1, dtype=np.float64)
        with np.errstate(divide="ignore"):
            pooled = _binary_entropy(np.log(mean) - np.log1p(-mean))
        gains[start:start + len(i)] = pooled - own.mean(axis=1, dtype=np.float64)
    return np.maximum(gains, 0.0)


def correction_gains(weights: np.ndarray, features: np.ndarray, beta: float,
                     reading: str = "pairwise") -> np.ndarray:
    """The information gain of a correction of every shown trajectory ``x`` of the sample.

    ``pairwise`` (INQUIRE's): answer ``y`` of the sample (``x`` included) with probability
    ``sigma(beta w . (phi_y - phi_x)) / sum_y' sigma(...)``; ``sample`` (rrc's): answer ``y != x``
    with probability ``e_y / sum_{y' != x} e_y'``, Eq. 1 over the sample but the shown one.

    Returns
    -------
    gains : ndarray, shape (trajectory,), >= 0
    """
    reading = _check_reading(reading)
    logits = _logits(weights, features, beta)
    n_samples, n = logits.shape
    gains = np.empty(n)
    if reading == "sample":
        top = logits.max(axis=1, keepdims=True)
        e = np.exp(logits - top)                                   # [sample, trajectory]
        total = e.sum(axis=1, keepdims=True)
        rest = total - e                                           # [sample, shown]: sum y != x
        e_log_e = e * (logits - top)
        own = np.log(rest) - (e_log_e.sum(axis=1, keepdims=True) - e_log_e) / rest
        mean = ((1.0 / rest).T @ e) / n_samples                    # [shown, answer]
        np.fill_diagonal(mean, 0.0)
        return np.maximum(_entropy(mean) - own.mean(axis=0), 0.0)
    logits = logits.astype(np.float32)
    step = max(1, _CHUNK // (n_samples * n))
    # [shown, sample, answer]: each sum over the answers is a contiguous row, each mean over
    # the samples runs over rows in order (the orders these gains' bits depend on)
    t, log_better = np.empty((2, min(step, n), n_samples, n), dtype=np.float32)
    # the clamp at 80 (exp's float32 range) binds only where logits lie that far apart
    clamp = float(logits.max()) - float(logits.min()) > 79.0
    for start in range(0, n, step):
        shown = np.arange(start, min(start + step, n))
        e, log_e = t[:len(shown)], log_better[:len(shown)]
        # -(phi_y - phi_x) . beta w, exactly the negated difference, then -max(d, -80)
        np.subtract(logits.T[shown, :, None], logits[None, :, :], out=e)
        if clamp:
            np.minimum(e, 80.0, out=e)
        np.exp(e, out=e)
        e += 1.0
        np.log(e, out=log_e)                                       # -log sigma(y beats x)
        better = np.reciprocal(e, out=e)                           # sigma(y beats x)
        total = better.sum(axis=2, dtype=np.float64)               # [shown, sample]
        log_e *= better
        own = np.log(total) + log_e.sum(axis=2, dtype=np.float64) / total
        better /= total[..., None].astype(np.float32)
        mean = better.mean(axis=1, dtype=np.float64)               # [shown, answer]
        gains[shown] = _entropy(mean) - own.mean(axis=1)
    return np.maximum(gains, 0.0)


def binary_gains(weights: np.ndarray, features: np.ndarray, beta: float) -> np.ndarray:
    """The information gain of a binary label of every trajectory of the sample.

    INQUIRE's set-valued model: ``p = e_b / sum_t e_t`` (Eq. 1 over the sample) and
    ``P(+1) = p / ((1 - p) / (N - 1) + p)``.

    Returns
    -------
    gains : ndarray, shape (trajectory,), >= 0
    """
    logits = _logits(weights, features, beta)
    n = logits.shape[1]
    top = logits.max(axis=1, keepdims=True)
    e = np.exp(logits - top)
    p = e / e.sum(axis=1, keepdims=True)
    yes = p / ((1.0 - p) / (n - 1) + p)
    with np.errstate(divide="ignore"):
        own = _binary_entropy(np.log(yes) - np.log1p(-yes)).mean(axis=0)
        mean = yes.mean(axis=0)
        return np.maximum(_binary_entropy(np.log(mean) - np.log1p(-mean)) - own, 0.0)


def modality_gains(modality: str, weights: np.ndarray, features: np.ndarray, beta: float,
                   reading: str = "pairwise") -> np.ndarray:
    """The gains of every candidate of ``modality`` (one of :data:`MODALITIES`)."""
    if modality == "comparison":
        return preference_gains(weights, features, beta)
    if modality == "correction":
        return correction_gains(weights, features, beta, reading)
    if modality == "binary":
        return binary_gains(weights, features, beta)
    raise ValueError(f"modality: got {modality!r}; allowed: {', '.join(MODALITIES)}")


@dataclass(frozen=True)
class InquireQuery:
    """The chosen query: its modality, the sample's rows it shows and its gain.

    ``shown`` is ``(i, j)`` for a preference (INQUIRE's ``np.triu_indices`` pair) and ``(x,)``
    for a correction or a binary label.
    """

    modality: str
    shown: tuple[int, ...]
    gain: float


def select_query(weights: np.ndarray, features: np.ndarray, beta: float,
                 modalities: Sequence[str] = MODALITIES,
                 reading: str = "pairwise") -> InquireQuery:
    """INQUIRE's ``generate_query``: the best query of the best modality over the full sets.

    Ties go to the first modality of ``modalities`` and to the first query (``np.argmax``).
    """
    best = None
    for modality in modalities:
        gains = modality_gains(modality, weights, features, beta, reading)
        index = int(np.argmax(gains))
        if best is None or gains[index] > best[2]:
            best = (modality, index, float(gains[index]))
    modality, index, gain = best
    if modality == "comparison":
        first, second = np.triu_indices(len(features), 1)
        return InquireQuery(modality, (int(first[index]), int(second[index])), gain)
    return InquireQuery(modality, (index,), gain)


# -- the likelihood of the answers --

@dataclass(frozen=True, eq=False)
class Likelihood:
    """One answer as INQUIRE's update reads it: ``log sum_S exp(beta w.s) - log sum_C exp(beta
    w.c)``, with ``S`` the rows of ``rows`` where ``selected`` and ``C`` all the rows (distinct,
    as INQUIRE's ``np.unique``).

    Attributes
    ----------
    rows : ndarray, shape (row, feature)
    selected : ndarray of bool, shape (row,)
    beta : float
    """

    rows: np.ndarray
    selected: np.ndarray
    beta: float

    @classmethod
    def of(cls, selected: np.ndarray, options: np.ndarray, beta: float) -> Likelihood:
        """``S`` the rows of ``selected``, ``C`` the distinct rows of both."""
        selected = np.atleast_2d(np.asarray(selected, dtype=float))
        options = np.atleast_2d(np.asarray(options, dtype=float))
        rows = np.unique(np.concatenate([selected, options]), axis=0)
        chosen = (rows[:, None, :] == selected[None, :, :]).all(axis=2).any(axis=1)
        return cls(rows, chosen, float(beta))

    @classmethod
    def preference(cls, preferred, other, beta: float) -> Likelihood:
        return cls.of(preferred, np.stack([preferred, other]), beta)

    @classmethod
    def correction(cls, corrected, shown, sample, beta: float,
                   reading: str = "pairwise") -> Likelihood:
        """``pairwise``: ``C = {corrected, shown}``; ``sample``: ``C`` = ``corrected`` and the
        sample's rows other than ``shown``."""
        if _check_reading(reading) == "pairwise":
            return cls.of(corrected, np.stack([corrected, shown]), beta)
        sample = np.asarray(sample, dtype=float)
        others = sample[~(sample == np.asarray(shown)).all(axis=1)]
        return cls.of(corrected, others, beta)

    @classmethod
    def binary(cls, shown, label: bool, fresh, beta: float) -> Likelihood:
        """``C`` = ``shown`` and the ``fresh`` sample; ``S = {shown}`` for +1, else ``C`` but it."""
        shown = np.asarray(shown, dtype=float)
        rows = np.unique(np.concatenate([shown[None], np.asarray(fresh, dtype=float)]), axis=0)
        is_shown = (rows == shown).all(axis=1)
        return cls(rows, is_shown if label else ~is_shown, float(beta))

    def log_likelihood(self, weights: np.ndarray) -> np.ndarray:
        """``[sample]``, for ``weights[sample, feature]``."""
        logits = self.beta * np.asarray(weights) @ self.rows.T
        top = logits.max(axis=1, keepdims=True)
        e = np.exp(logits - top)
        return np.log(e[:, self.selected].sum(axis=1)) - np.log(e.sum(axis=1))


class _Packed:
    """All the answers' rows in one table, for the gradient of every sample at once."""

    def __init__(self, answers: Sequence[Likelihood]):
        # an answer of two rows, one selected, is a logistic term: its own fast path
        pairs = [a for a in answers if len(a.rows) == 2 and a.selected.sum() == 1]
        n_features = answers[0].rows.shape[1]
        self.difference = np.array([a.beta * (a.rows[a.selected][0] - a.rows[~a.selected][0])
                                    for a in pairs]).reshape(len(pairs), n_features)
        answers = [a for a in answers if not (len(a.rows) == 2 and a.selected.sum() == 1)]
        self.general = bool(answers)
        if not answers:
            return
        rows = np.concatenate([a.rows for a in answers])
        sizes = [len(a.rows) for a in answers]
        betas = np.repeat([a.beta for a in answers], sizes)
        self.scaled = betas[:, None] * rows                           # beta_f * row
        self.starts = np.cumsum([0] + sizes[:-1])
        self.segments = [slice(start, start + size) for start, size in zip(self.starts, sizes,
                                                                           strict=True)]
        self.segment = np.repeat(np.arange(len(answers)), sizes)
        self.selected = np.concatenate([a.selected for a in answers])[:, None]
        # an answer of one selected row (a correction, a +1 label): its selected sum is that
        # row's own term, so its share of the selected part is 1 there and 0 elsewhere
        self.single = [int(start + np.flatnonzero(a.selected)[0]) if a.selected.sum() == 1
                       else None for start, a in zip(self.starts, answers, strict=True)]
        # a bound on every logit of a segment (the samples are unit vectors): exp(logit - bound)
        # is at most 1; the segment's maximum is taken instead where the bound is loose
        norms = np.linalg.norm(self.scaled, axis=1)
        self.bound = np.maximum.reduceat(norms, self.starts)[self.segment][:, None]
        self.exact = bool((self.bound > 300).any())

    def gradient(self, weights: np.ndarray) -> np.ndarray:
        """The log-likelihood's gradient at every row of ``weights[sample, feature]``: per answer
        ``sum_rows (e_S / sum_S e - e / sum_C e) beta row``, ``e`` the rows' exponentiated
        logits and ``e_S`` those of the selected rows (0 elsewhere)."""
        # d/dw log sigmoid(w . delta) = sigmoid(-w . delta) delta
        gradient = (1.0 / (1.0 + np.exp(weights @ self.difference.T))) @ self.difference
        if not self.general:
            return gradient
        logits = self.scaled @ weights.T                              # [row, sample]
        if self.exact:
            logits -= np.maximum.reduceat(logits, self.starts, axis=0)[self.segment]
        else:
            logits -= self.bound
        e = np.exp(logits, out=logits)
        totals = np.add.reduceat(e, self.starts, axis=0)              # [answer, sample]
        coefficient = np.empty_like(e)
        for segment, total, single in zip(self.segments, totals, self.single, strict=True):
            np.divide(e[segment], total, out=coefficient[segment])     # e / sum_C e
            if single is None:  # the selected part's own sums
                selected = e[segment] * self.selected[segment]
                selected /= np.add.reduceat(selected, [0], axis=0)  # reduceat's order
                np.subtract(selected, coefficient[segment], out=coefficient[segment])
            else:  # 0 - e / C, and 1 - e / C at the selected row (e_S / sum_S e = 1 there)
                np.subtract(0.0, coefficient[segment], out=coefficient[segment])
                coefficient[single] = 1.0 - e[single] / total
        return gradient + coefficient.T @ self.scaled                 # [sample, feature]


def gradient_ascent(answers: Sequence[Likelihood], n_samples: int, n_features: int,
                    rng: np.random.RandomState | np.random.Generator, *,
                    rate: float = LEARNING_RATE, sample_threshold: float = SAMPLE_THRESHOLD,
                    opt_threshold: float = OPT_THRESHOLD,
                    max_iterations: int = MAX_ITERATIONS,
                    starts: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """INQUIRE's ``Learning.gradient_descent``: ``(w_dist, w_opt)``, each ``[sample, feature]``.

    Every sample starts at ``rng.normal(0, 1, d)`` normalised (one sample after the other, as
    INQUIRE draws them; or at the rows of ``starts``) and steps ``w <- normalise(w + rate *
    grad)`` until a step is shorter than ``opt_threshold`` (or past ``max_iterations``, with a
    ``RuntimeWarning``; :func:`ascend` says how many samples were stopped there).
    ``w_dist`` holds each sample where a step was first shorter than ``sample_threshold``.
    With no answers both are the starts.
    """
    w_dist, w_opt, capped = ascend(answers, n_samples, n_features, rng, rate=rate,
                                   sample_threshold=sample_threshold,
                                   opt_threshold=opt_threshold,
                                   max_iterations=max_iterations, starts=starts)
    if capped:
        warnings.warn("gradient_ascent: maximum iterations reached", RuntimeWarning,
                      stacklevel=2)
    return w_dist, w_opt


def ascend(answers: Sequence[Likelihood], n_samples: int, n_features: int,
           rng: np.random.RandomState | np.random.Generator, *,
           rate: float = LEARNING_RATE, sample_threshold: float = SAMPLE_THRESHOLD,
           opt_threshold: float = OPT_THRESHOLD, max_iterations: int = MAX_ITERATIONS,
           starts: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """:func:`gradient_ascent`, silent, with the number of samples that ``max_iterations``
    stopped before a step fell below ``opt_threshold``: ``(w_dist, w_opt, capped)``."""
    if not 0 < opt_threshold <= sample_threshold:
        raise ValueError(f"opt_threshold: got {opt_threshold!r}; allowed: a number in (0, "
                         f"sample_threshold = {sample_threshold!r}]")
    if starts is None:
        starts = rng.normal(0, 1, (n_samples, n_features))
    current = np.asarray(starts, dtype=float)
    current = current / np.linalg.norm(current, axis=1, keepdims=True)
    if not answers:
        return current.copy(), current.copy(), 0
    packed = _Packed(answers)
    dist = np.full_like(current, np.nan)
    # the climbing samples: their rows of `current`, their iterates and whether each still
    # lacks its w_dist; a sample's row of `current` is written once, when it stops
    active, w = np.arange(len(current)), current.copy()
    undecided = np.ones(len(current), dtype=bool)
    iteration = capped = 0
    while len(active):
        new = w + rate * packed.gradient(w)
        new /= np.sqrt(np.einsum("ij,ij->i", new, new))[:, None]
        change = new - w
        step = np.sqrt(np.einsum("ij,ij->i", change, change))
        if undecided.any():
            first = (step < sample_threshold) & undecided
            dist[active[first]] = w[first]
            undecided &= ~first
        done = step < opt_threshold
        if iteration > max_iterations:
            capped = int((~done).sum())
            done[:] = True
        if done.any():
            current[active[done]] = new[done]
            going = ~done
            active, new, undecided = active[going], new[going], undecided[going]
        w = new
        iteration += 1
    missing = np.isnan(dist[:, 0])
    dist[missing] = current[missing]
    return dist, current, capped


# -- the learner --

class InquireLearner:
    """INQUIRE's agent between queries: its samples, the answers so far, its update.

    Parameters
    ----------
    initial : array, shape (sample, feature)
        The starting samples (INQUIRE's ``initialize_weights``): both ``w_dist`` and ``w_opt``
        before the first answer.
    beta : float
    modalities : sequence of str
        A subset of :data:`MODALITIES`, in the order ties are broken.
    reading : str
        How a correction is read in selection and in the update (:data:`READINGS`).
    **ascent
        Keyword arguments of :func:`gradient_ascent` (rate, thresholds).

    Examples
    --------
    >>> import numpy as np
    >>> from pipelines.linear_domain.inquire_learner import InquireLearner
    >>> rng = np.random.RandomState(0)
    >>> features = rng.normal(size=(50, 4))
    >>> learner = InquireLearner(rng.normal(size=(20, 4)), beta=5.0, modalities=["comparison"])
    >>> query = learner.query(features)
    >>> i, j = query.shown
    >>> learner.record_preference(features[i], features[j])
    >>> learner.update(rng).shape
    (20, 4)
    """

    def __init__(self, initial: np.ndarray, beta: float, modalities: Sequence[str] = MODALITIES,
                 reading: str = "pairwise", **ascent):
        initial = np.asarray(initial, dtype=float)
        if initial.ndim != 2 or len(initial) == 0:
            raise ValueError(f"initial: got shape {initial.shape}; allowed: (sample, feature)")
        unknown = [m for m in modalities if m not in MODALITIES]
        if unknown or not modalities:
            raise ValueError(f"modalities: got {list(modalities)}; allowed: a non-empty subset "
                             f"of {', '.join(MODALITIES)}")
        self.w_dist = self.w_opt = initial / np.linalg.norm(initial, axis=1, keepdims=True)
        self.beta, self.modalities = float(beta), tuple(modalities)
        self.reading, self.ascent = _check_reading(reading), ascent
        self.capped = 0  # the samples that the last update's max_iterations stopped (ascend)
        self._answers: list[Likelihood | tuple[np.ndarray, bool, object]] = []

    @property
    def n_answers(self) -> int:
        return len(self._answers)

    def estimate(self) -> np.ndarray:
        """INQUIRE's ``w_hat``: the mean of ``w_opt``, ``(feature,)``."""
        return self.w_opt.mean(axis=0)

    def query(self, features: np.ndarray) -> InquireQuery:
        """The next query over this query's sample ``features[trajectory, feature]``."""
        return select_query(self.w_dist, features, self.beta, self.modalities, self.reading)

    def record_preference(self, preferred: np.ndarray, other: np.ndarray) -> None:
        self._answers.append(Likelihood.preference(preferred, other, self.beta))

    def record_correction(self, corrected: np.ndarray, shown: np.ndarray,
                          sample: np.ndarray) -> None:
        self._answers.append(Likelihood.correction(corrected, shown, sample, self.beta,
                                                   self.reading))

    def record_binary(self, shown: np.ndarray, label: bool, fresh=None) -> None:
        """A binary label; its comparison set is drawn afresh at every update (INQUIRE's), by
        ``fresh(rng)`` (this answer's own, where its query was), else by :meth:`update`'s."""
        self._answers.append((np.asarray(shown, dtype=float), bool(label), fresh))

    def update(self, rng, fresh=None, starts: np.ndarray | None = None) -> np.ndarray:
        """INQUIRE's ``update_weights``: first a fresh sample for every binary answer so far, in
        order (the answer's own ``fresh``, else this ``fresh``, called with ``rng``), then
        :func:`gradient_ascent` from ``starts`` (default: restarts drawn from ``rng``). Returns
        the new ``w_opt``."""
        answers = []
        for answer in self._answers:
            if isinstance(answer, Likelihood):
                answers.append(answer)
                continue
            shown, label, own = answer
            draw = own or fresh
            if draw is None:
                raise ValueError("fresh: got None with a binary answer; allowed: a callable "
                                 "fresh(rng) -> features[trajectory, feature]")
            answers.append(Likelihood.binary(shown, label, draw(rng), self.beta))
        m, d = self.w_opt.shape
        self.w_dist, self.w_opt, self.capped = ascend(answers, m, d, rng, starts=starts,
                                                      **self.ascent)
        return self.w_opt
