"""Answer models: how a human's answer depends on the values of a query's choices.

Eq. 1 is one answer model: the human picks one choice, ``P(c | r) ∝ exp(beta r(psi(c)))``.
Other kinds of feedback answer differently (a ranking is a sequence of picks, a rating places one
trajectory on a scale, a "no" means "one of the others"), but each is still a reward-rational
reading of the same values ``values[..., choice] = r(psi(c))``. An answer model maps those
values to the log-probability of every possible answer,

    log_probabilities(values[..., choice], beta) -> [..., answer],

so that a belief's update (the answer's column) and a scorer's expectation over answers use the
same model. The answer of a :class:`rrc.feedback.Feedback` is an index into its model's answers.

- :class:`Choice`: Eq. 1; the answers are the choices (the default of every kind of Table 1).
- :class:`Ranking`: Plackett-Luce, a ranking as a sequence of Eq. 1 choices among the choices
  not yet ranked (D-24); the answers are the orderings of ``depth`` choices.
- :class:`Ordinal`: a rating of the first choice on a scale of levels whose thresholds are
  quantiles of the other choices' values (a binary good/bad label is two levels); the
  cumulative logit of D-25.
- :class:`WeakComparison`: a comparison of two choices with an "about equal" answer (the kind
  ``weak_comparison``): a three-level ordinal scale of their value difference (D-26).
- :class:`Scale`: "how much better" one of two choices is, a symmetric scale of levels of their
  value difference (D-26).
- :class:`SetValued`: a set-valued answer (the kind ``set_valued``): the human picks one choice,
  but says only which group of choices it is in (a binary "no" meaning "one of the others"),
  ``P(g) = sum_{c in g} P(c)`` (D-27).
- :class:`Weighted`: Eq. 1 with a multiplicity per choice, for an answer normalised over a
  sample of the alternatives standing in for all of them (a correction the human composed,
  D-28).

Every model is finite for every finite beta, and its beta = +inf limit is a constraint (the
answers a perfectly rational human could give share the mass; the others have probability 0).

A model whose kind has a name of its own carries that name (class and JSON form); the former
names ``Indifferent`` and ``Grouped`` stay aliases for a release, and :func:`model_from_json`
reads the former JSON names ``"indifferent"`` and ``"grouped"`` too (:data:`FORMER_NAMES`).
"""

from __future__ import annotations

import functools
import inspect
import itertools
import math
import weakref
from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np
from scipy.special import log_expit

from rrc._checks import check_integer, is_integer
from rrc.choice import TIE_TOLERANCE, log_choice_probabilities

__all__ = ["AnswerModel", "Choice", "Ranking", "Ordinal", "WeakComparison", "Scale", "SetValued",
           "Weighted", "Indifferent", "Grouped", "FORMER_NAMES", "CHOICE", "model_to_json",
           "model_from_json", "register_model", "log_probabilities", "answer_log_probability",
           "MODEL_TOLERANCE", "is_answer_model"]

MAX_ANSWERS = 5040
"""The largest answer space a model enumerates (7! orderings): selection and exact expectations
sum over every answer."""


@runtime_checkable
class AnswerModel(Protocol):
    """What a feedback's answer model provides (see the module docstring)."""

    name: str

    def n_answers(self, n_choices: int) -> int:
        """How many answers a query of ``n_choices`` choices has."""

    def log_probabilities(self, values: np.ndarray, beta) -> np.ndarray:
        """``log P(answer | r)``, shape ``values.shape[:-1] + (n_answers,)``."""

    def labels(self, n_choices: int) -> tuple[str, ...]:
        """A name per answer."""


_MODEL_CLASSES: set[type] = set()  # classes that hold every member of AnswerModel


def is_answer_model(model) -> bool:
    """``isinstance(model, AnswerModel)``, at the cost of a set lookup once the model's class
    has passed (a runtime protocol check reads every member of the protocol at each call).

    A class is remembered only when the protocol's members are attributes of the class itself,
    so that every instance of it passes the check too.

    Examples
    --------
    >>> from rrc.answers import CHOICE, is_answer_model
    >>> is_answer_model(CHOICE), is_answer_model("choice")
    (True, False)
    """
    cls = type(model)
    if cls in _MODEL_CLASSES:
        return True
    if not isinstance(model, AnswerModel):
        return False
    if all(hasattr(cls, member) for member in ("name", "n_answers", "log_probabilities",
                                               "labels")):
        _MODEL_CLASSES.add(cls)
    return True


class Choice:
    """Eq. 1: the human picks one choice (:func:`rrc.choice.log_choice_probabilities`).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.answers import Choice
    >>> np.exp(Choice().log_probabilities(np.array([1.0, 0.0]), 1.0)).round(3).tolist()
    [0.731, 0.269]
    """

    name = "choice"

    def n_answers(self, n_choices: int) -> int:
        return n_choices

    def log_probabilities(self, values: np.ndarray, beta) -> np.ndarray:
        return log_choice_probabilities(values, beta)

    def labels(self, n_choices: int) -> tuple[str, ...]:
        return tuple(str(choice) for choice in range(n_choices))

    def __eq__(self, other) -> bool:
        return type(other) is type(self)

    def __hash__(self) -> int:
        return hash(type(self))

    def __repr__(self) -> str:
        return "Choice()"


CHOICE = Choice()
"""Eq. 1, the answer model of every kind of Table 1."""


@functools.lru_cache(maxsize=64)
def _orderings(n_choices: int, depth: int) -> np.ndarray:
    count = math.perm(n_choices, depth)
    if count > MAX_ANSWERS:
        raise ValueError(f"depth: {depth} of {n_choices} choices gives {count} orderings, too "
                         f"many to list every answer's probability; allowed: at most "
                         f"{MAX_ANSWERS} (an observed ranking of any length updates a belief; "
                         "to score such a query, InformationGain(rng=...) samples orderings)")
    orderings = np.array(list(itertools.permutations(range(n_choices), depth)), dtype=np.intp)
    orderings.flags.writeable = False
    return orderings.reshape(count, depth)


class Ranking:
    """Plackett-Luce: the human ranks the choices, best first, one Eq. 1 choice at a time.

    ``P(c_1, ..., c_d | r) = prod_i exp(beta r(c_i)) / sum_{c not in c_1..c_{i-1}} exp(beta r(c))``
    (D-24). ``depth`` places are ranked (default: every choice but the last, which a full
    ranking of K choices then determines); the answers are the orderings of ``depth`` distinct
    choices, in :func:`itertools.permutations` order (:meth:`orderings`).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.answers import Ranking
    >>> model = Ranking()
    >>> model.orderings(3)[:2].tolist()
    [[0, 1], [0, 2]]
    >>> probabilities = np.exp(model.log_probabilities(np.array([2.0, 1.0, 0.0]), 1.0))
    >>> bool(np.isclose(probabilities.sum(), 1.0)), int(probabilities.argmax())   # 0 > 1 > 2
    (True, 0)
    """

    name = "ranking"

    def __init__(self, depth: int | None = None):
        self.depth = None if depth is None else check_integer(depth, "depth", 1)

    def places(self, n_choices: int) -> int:
        depth = max(1, n_choices - 1) if self.depth is None else self.depth
        if depth > n_choices:
            raise ValueError(f"depth: got {depth}; allowed: at most the {n_choices} choices")
        return depth

    def orderings(self, n_choices: int) -> np.ndarray:
        """``orderings[answer, place]``: the choice ranked at each place by each answer."""
        return _orderings(n_choices, self.places(n_choices))

    def n_answers(self, n_choices: int) -> int:
        return math.perm(n_choices, self.places(n_choices))

    def enumerable(self, n_choices: int) -> bool:
        """Whether the orderings of ``n_choices`` are few enough (:data:`MAX_ANSWERS`) to list:
        every answer's probability at once (a query's score) needs them, one observed
        ranking's (:meth:`log_probability`) does not."""
        return self.n_answers(n_choices) <= MAX_ANSWERS

    def ordering(self, n_choices: int, answer: int) -> tuple[int, ...]:
        """The ranked choices of answer ``answer``, best first, without listing the others
        (``orderings(n_choices)[answer]`` where they can be listed)."""
        places, remaining, ordering = self.places(n_choices), list(range(n_choices)), []
        answer = int(answer)
        for place in range(places):
            block = math.perm(n_choices - place - 1, places - place - 1)
            index, answer = divmod(answer, block)
            ordering.append(remaining.pop(index))
        return tuple(ordering)

    def answer_of(self, n_choices: int, ordering: Sequence[int]) -> int:
        """The answer index of ``ordering`` (its first ``places`` choices, best first): the
        inverse of :meth:`ordering`."""
        places, remaining, answer = self.places(n_choices), list(range(n_choices)), 0
        for place, choice in enumerate(ordering[:places]):
            block = math.perm(n_choices - place - 1, places - place - 1)
            answer += remaining.index(choice) * block
            remaining.remove(choice)
        return answer

    def log_probability(self, values: np.ndarray, beta, answer: int) -> np.ndarray:
        """``log P(answer | r)`` of one answer, ``values.shape[:-1]``: the Plackett-Luce
        product, one Eq. 1 choice per place, with no enumeration of the orderings."""
        values = np.asarray(values, dtype=float)
        beta = np.asarray(beta, dtype=float)
        total = np.zeros(np.broadcast_shapes(values.shape[:-1], beta.shape))
        ranked = np.zeros(values.shape[-1], dtype=bool)
        for choice in self.ordering(values.shape[-1], answer):
            stage = log_choice_probabilities(np.where(ranked, -np.inf, values), beta)
            total = total + stage[..., choice]
            ranked[choice] = True
        return total

    def sample(self, values: np.ndarray, beta: float, rng: np.random.Generator) -> int:
        """An answer drawn from ``P(answer | r)`` for one reward's ``values[choice]``, one place
        at a time (no enumeration)."""
        values = np.asarray(values, dtype=float)
        ranked, ordering = np.zeros(values.shape[-1], dtype=bool), []
        for _ in range(self.places(values.shape[-1])):
            p = np.exp(log_choice_probabilities(np.where(ranked, -np.inf, values), beta))
            choice = int(rng.choice(len(p), p=p / p.sum()))
            ordering.append(choice)
            ranked[choice] = True
        return self.answer_of(values.shape[-1], ordering)

    def sampled_information(self, values: np.ndarray, weights: np.ndarray, beta,
                            rng: np.random.Generator, samples: int) -> np.ndarray:
        """A Monte Carlo estimate of the information gain ``I(answer; r)`` of ranking queries
        whose orderings are too many to list: ``values[reward, query, choice]``,
        ``weights[reward]``; returns ``[query]``, nats.

        Draws ``samples`` pairs ``r_s ~ weights``, ``a_s ~ P(. | r_s)`` per query and averages
        ``log P(a_s | r_s) - log sum_r w_r P(a_s | r)`` (each term exact, so the estimate is
        unbiased; its standard error falls as ``1 / sqrt(samples)``).
        """
        values = np.asarray(values, dtype=float)
        weights = np.asarray(weights, dtype=float)
        log_w = np.log(np.where(weights > 0, weights, 1.0)) + np.where(weights > 0, 0.0,
                                                                         -np.inf)
        out = np.zeros(values.shape[1])
        for query in range(values.shape[1]):
            total = 0.0
            for reward in rng.choice(len(weights), size=samples, p=weights / weights.sum()):
                answer = self.sample(values[reward, query], beta, rng)
                log_p = self.log_probability(values[:, query], beta, answer)  # [reward]
                finite = log_w + log_p
                top = finite.max()
                total += log_p[reward] - (top + np.log(np.exp(finite - top).sum()))
            out[query] = total / samples
        return out

    def log_probabilities(self, values: np.ndarray, beta) -> np.ndarray:
        values = np.asarray(values, dtype=float)
        orderings = self.orderings(values.shape[-1])  # [answer, place]
        stage_values = np.broadcast_to(values[..., None, :],
                                       values.shape[:-1] + (len(orderings), values.shape[-1]))
        beta = np.asarray(beta, dtype=float)[..., None]
        total = np.zeros(stage_values.shape[:-1])
        ranked = np.zeros((len(orderings), values.shape[-1]), dtype=bool)
        for place in range(orderings.shape[1]):
            remaining = np.where(ranked, -np.inf, stage_values)
            stage = log_choice_probabilities(remaining, beta)  # [..., answer, choice]
            total = total + stage[..., np.arange(len(orderings)), orderings[:, place]]
            ranked[np.arange(len(orderings)), orderings[:, place]] = True
        return total

    def labels(self, n_choices: int) -> tuple[str, ...]:
        return tuple(" > ".join(str(c) for c in ordering) for ordering in self.orderings(n_choices))

    def __eq__(self, other) -> bool:
        return type(other) is type(self) and other.depth == self.depth

    def __hash__(self) -> int:
        return hash((type(self), self.depth))

    def __repr__(self) -> str:
        return f"Ranking(depth={self.depth})"


def _log1mexp(x: np.ndarray) -> np.ndarray:
    """``log(1 - exp(x))`` for ``x <= 0``, accurate on the whole range (-inf at x = 0)."""
    x = np.minimum(x, 0.0)
    with np.errstate(divide="ignore"):
        return np.where(x > -math.log(2.0), np.log(-np.expm1(x)), np.log1p(-np.exp(x)))


def _interval_log_probabilities(z: np.ndarray, thresholds: np.ndarray, beta) -> np.ndarray:
    """Cumulative logit: ``P(level k) = s(beta (z - t_k)) - s(beta (z - t_{k+1}))`` with the
    logistic ``s``, ``t_0 = -inf`` and ``t_K = +inf``; ``z[...]``, ``thresholds[..., K - 1]``
    (non-decreasing). Returns ``[..., K]``, in log space, finite for finite beta."""
    beta = np.asarray(beta, dtype=float)
    if (beta < 0).any():
        raise ValueError(f"beta: got {beta.min():g}; allowed: a number >= 0 for a rating, an "
                         "'about equal' comparison or a scale (their levels' probabilities sum "
                         "to 1 only at beta >= 0)")
    if np.isinf(beta).any():
        if not np.isinf(beta).all():
            raise ValueError("beta: got finite and +inf values together; allowed: a rating's "
                             "beta >= 0, all finite or all +inf")
        return _interval_limit(z, thresholds)
    gaps = beta[..., None] * (z[..., None] - thresholds)  # [..., K - 1], non-increasing in k
    above = log_expit(gaps)  # log P(z beyond threshold k)
    below = log_expit(-gaps)  # log P(z short of threshold k)
    lower = np.concatenate([np.zeros(gaps.shape[:-1] + (1,)), above], axis=-1)
    upper = np.concatenate([above, np.full(gaps.shape[:-1] + (1,), -np.inf)], axis=-1)
    lower_c = np.concatenate([np.full(gaps.shape[:-1] + (1,), -np.inf), below], axis=-1)
    upper_c = np.concatenate([below, np.zeros(gaps.shape[:-1] + (1,))], axis=-1)
    # P = s(a) - s(b) = s(-b) - s(-a): each in the form whose terms are not both near 1
    with np.errstate(invalid="ignore"):
        direct = lower + _log1mexp(upper - lower)
        complement = upper_c + _log1mexp(lower_c - upper_c)
    use_direct = (lower + upper) < (lower_c + upper_c)
    return np.where(use_direct, direct, complement)


def _interval_limit(z: np.ndarray, thresholds: np.ndarray) -> np.ndarray:
    """beta = +inf: the level whose interval holds z; at a threshold (within TIE_TOLERANCE of
    its own scale) the two levels it separates share the mass."""
    scale = np.maximum(np.abs(z[..., None]), np.abs(thresholds))
    tie = np.abs(z[..., None] - thresholds) <= TIE_TOLERANCE * scale  # [..., K - 1]
    beyond = (z[..., None] > thresholds) & ~tie
    level = beyond.sum(axis=-1)  # the level z falls in, below any tied threshold
    n_levels = thresholds.shape[-1] + 1
    mass = np.zeros(z.shape + (n_levels,))
    np.put_along_axis(mass, level[..., None], 1.0, axis=-1)
    tied_any = tie.any(axis=-1)
    if tied_any.any():  # z on a threshold: it and the next level share (first tie only)
        first = np.argmax(tie, axis=-1)
        shared = np.zeros_like(mass)
        np.put_along_axis(shared, first[..., None], 0.5, axis=-1)
        np.put_along_axis(shared, first[..., None] + 1, 0.5, axis=-1)
        mass = np.where(tied_any[..., None], shared, mass)
    with np.errstate(divide="ignore"):
        return np.log(mass)


def _quantiles(values: np.ndarray, levels: np.ndarray) -> np.ndarray:
    """``quantile_q(values[..., reference])`` for every q of ``levels``: ``[..., len(levels)]``."""
    return np.moveaxis(np.quantile(values, levels, axis=-1), 0, -1)


class Ordinal:
    """A rating of the first choice on a scale of ``len(quantiles) + 1`` levels (D-25).

    The other choices are the reference: the thresholds between levels are the ``quantiles`` of
    their values under r, so a level says "better than that share of the references" (INQUIRE's
    binary label is one threshold at the 0.75 quantile). With ``z = r(c_0)`` and thresholds
    ``t_1 <= ... <= t_{K-1}``, the cumulative logit ``P(level >= k | r) = s(beta (z - t_k))``
    (``s`` the logistic function) gives ``P(k) = s(beta (z - t_k)) - s(beta (z - t_{k+1}))``.
    At beta = +inf the level is the interval holding z (the constraint); at beta -> 0 every
    threshold is passed with probability 1/2, so the mass goes to the two extreme levels.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.answers import Ordinal
    >>> binary = Ordinal([0.75])                      # bad, good
    >>> values = np.array([3.0, 0.0, 1.0, 2.0, 4.0])  # the rated trajectory, then the references
    >>> np.exp(binary.log_probabilities(values, np.inf)).tolist()   # 3 is above the 0.75 quantile
    [0.0, 1.0]
    """

    name = "ordinal"

    def __init__(self, quantiles: Sequence[float]):
        array = np.asarray(quantiles, dtype=float)
        if array.ndim != 1 or array.size == 0 or not (
            np.all((array > 0) & (array < 1)) and np.all(np.diff(array) > 0)
        ):
            raise ValueError(f"quantiles: got {array.tolist()}; allowed: increasing numbers "
                             "in (0, 1), at least one")
        self.quantiles = tuple(float(q) for q in array)

    def n_answers(self, n_choices: int) -> int:
        if n_choices < 2:
            raise ValueError(f"n_choices: got {n_choices}; allowed: a rating's rated choice and at "
                             "least one reference (>= 2)")
        return len(self.quantiles) + 1

    def log_probabilities(self, values: np.ndarray, beta) -> np.ndarray:
        values = np.asarray(values, dtype=float)
        self.n_answers(values.shape[-1])
        thresholds = _quantiles(values[..., 1:], np.array(self.quantiles))
        return _interval_log_probabilities(values[..., 0], thresholds, beta)

    def labels(self, n_choices: int) -> tuple[str, ...]:
        if len(self.quantiles) == 1:
            return ("bad", "good")
        return tuple(f"level {k}" for k in range(len(self.quantiles) + 1))

    def __eq__(self, other) -> bool:
        return type(other) is type(self) and other.quantiles == self.quantiles

    def __hash__(self) -> int:
        return hash((type(self), self.quantiles))

    def __repr__(self) -> str:
        return f"Ordinal(quantiles={list(self.quantiles)})"


class WeakComparison:
    """A comparison of two choices that may be answered "about equal" (D-26).

    The answers are first, second and about equal: a three-level scale of the value difference
    ``d = r(c_0) - r(c_1)`` with thresholds ``-margin`` and ``+margin``, ``P(first) =
    s(beta (d - margin))``, ``P(second) = s(beta (-d - margin))`` and about equal the rest. With
    ``margin = 0`` it is Eq. 1 on the pair (never "equal"); at beta = +inf "about equal" is the
    constraint ``|d| <= margin``.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.answers import WeakComparison
    >>> model = WeakComparison(margin=0.5)
    >>> np.exp(model.log_probabilities(np.array([1.0, 0.8]), np.inf)).tolist()
    [0.0, 0.0, 1.0]
    """

    name = "weak_comparison"

    def __init__(self, margin: float):
        margin = float(margin)
        if not (np.isfinite(margin) and margin >= 0):
            raise ValueError(f"margin: got {margin!r}; allowed: a finite number >= 0")
        self.margin = margin

    def n_answers(self, n_choices: int) -> int:
        if n_choices != 2:
            raise ValueError(f"n_choices: got {n_choices}; allowed: 2 (an 'about equal' "
                             "comparison)")
        return 3

    def log_probabilities(self, values: np.ndarray, beta) -> np.ndarray:
        values = np.asarray(values, dtype=float)
        self.n_answers(values.shape[-1])
        difference = values[..., 0] - values[..., 1]
        thresholds = np.broadcast_to(np.array([-self.margin, self.margin]),
                                     difference.shape + (2,))
        second, equal, first = np.moveaxis(
            _interval_log_probabilities(difference, thresholds, beta), -1, 0)
        return np.stack([first, second, equal], axis=-1)

    def labels(self, n_choices: int) -> tuple[str, ...]:
        return ("first", "second", "about equal")

    def __eq__(self, other) -> bool:
        return type(other) is type(self) and other.margin == self.margin

    def __hash__(self) -> int:
        return hash((type(self), self.margin))

    def __repr__(self) -> str:
        return f"WeakComparison(margin={self.margin})"


Indifferent = WeakComparison
"""The former name of :class:`WeakComparison`, kept as an alias for a release."""


class Scale:
    """How much better the first of two choices is: ``2 len(margins) + 1`` levels (D-26).

    The levels, in order, go from "the second is better by more than the largest margin" to
    "the first is better by more than the largest margin", the middle one being "about equal":
    the cumulative logit of the value difference ``d = r(c_0) - r(c_1)`` with the thresholds
    ``-margins[::-1]`` and ``+margins``. A single margin gives :class:`WeakComparison`'s three
    answers (in another order).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.answers import Scale
    >>> model = Scale([0.5, 2.0])
    >>> model.labels(2)
    ('second much better', 'second better', 'about equal', 'first better', 'first much better')
    >>> np.exp(model.log_probabilities(np.array([3.0, 0.5]), np.inf)).tolist()   # d = 2.5
    [0.0, 0.0, 0.0, 0.0, 1.0]
    """

    name = "scale"

    def __init__(self, margins: Sequence[float]):
        array = np.asarray(margins, dtype=float)
        if array.ndim != 1 or array.size == 0 or not (
            np.all(np.isfinite(array)) and array[0] >= 0 and np.all(np.diff(array) > 0)
        ):
            raise ValueError(f"margins: got {array.tolist()}; allowed: increasing finite "
                             "numbers >= 0, at least one")
        self.margins = tuple(float(m) for m in array)

    def n_answers(self, n_choices: int) -> int:
        if n_choices != 2:
            raise ValueError(f"n_choices: got {n_choices}; allowed: 2 (a scale compares two)")
        return 2 * len(self.margins) + 1

    def log_probabilities(self, values: np.ndarray, beta) -> np.ndarray:
        values = np.asarray(values, dtype=float)
        self.n_answers(values.shape[-1])
        difference = values[..., 0] - values[..., 1]
        thresholds = np.array([-m for m in self.margins[::-1]] + list(self.margins))
        return _interval_log_probabilities(
            difference, np.broadcast_to(thresholds, difference.shape + thresholds.shape), beta)

    def labels(self, n_choices: int) -> tuple[str, ...]:
        if len(self.margins) == 2:
            return ("second much better", "second better", "about equal", "first better",
                    "first much better")
        k = len(self.margins)
        return tuple(f"level {level - k}" for level in range(2 * k + 1))

    def __eq__(self, other) -> bool:
        return type(other) is type(self) and other.margins == self.margins

    def __hash__(self) -> int:
        return hash((type(self), self.margins))

    def __repr__(self) -> str:
        return f"Scale(margins={list(self.margins)})"


class Weighted:
    """Eq. 1 with a multiplicity per choice: ``P(c) ∝ m_c exp(beta r(c))`` (D-28).

    A sampled set of alternatives can stand in for a large (or continuous) set: with the
    answer first (multiplicity 1) and M alternatives drawn uniformly from the N - 1 others, each
    of multiplicity ``(N - 1) / M``, the normaliser is an unbiased estimate of the sum over all
    N choices (the log-likelihood itself is biased, by Jensen's inequality, and the bias falls
    as M grows: tests/test_kinds.py measures it on an enumerable case). At beta = +inf the
    multiplicities do not matter: the constraint is that the answer is among the best.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.answers import Weighted
    >>> model = Weighted([1.0, 3.0])                  # the second stands for three
    >>> np.exp(model.log_probabilities(np.zeros(2), 1.0)).round(6).tolist()
    [0.25, 0.75]
    """

    name = "weighted"

    def __init__(self, multiplicities: Sequence[float]):
        array = np.asarray(multiplicities, dtype=float)
        if array.ndim != 1 or array.size == 0 or not (
            np.all(np.isfinite(array)) and np.all(array > 0)
        ):
            raise ValueError(f"multiplicities: got {array.tolist()}; allowed: finite "
                             "numbers > 0, one per choice")
        self.multiplicities = tuple(float(m) for m in array)
        self._log = np.log(np.array(self.multiplicities))

    def n_answers(self, n_choices: int) -> int:
        if n_choices != len(self.multiplicities):
            raise ValueError(f"n_choices: got {n_choices}; allowed: "
                             f"{len(self.multiplicities)}, one per multiplicity of the model")
        return n_choices

    def log_probabilities(self, values: np.ndarray, beta) -> np.ndarray:
        values = np.asarray(values, dtype=float)
        self.n_answers(values.shape[-1])
        beta = np.asarray(beta, dtype=float)
        if np.isinf(beta).any():
            return log_choice_probabilities(values, beta)
        # Eq. 1 on beta v + log m, the logits at beta = 1 (finite: the multiplicities are > 0)
        return log_choice_probabilities(beta[..., None] * values + self._log, 1.0)

    def labels(self, n_choices: int) -> tuple[str, ...]:
        return tuple(str(choice) for choice in range(n_choices))

    def __eq__(self, other) -> bool:
        return type(other) is type(self) and other.multiplicities == self.multiplicities

    def __hash__(self) -> int:
        return hash((type(self), self.multiplicities))

    def __repr__(self) -> str:
        return f"Weighted({list(self.multiplicities)})"


class SetValued:
    """A set-valued answer: the human picks a choice by Eq. 1 and says which group it is in.

    ``groups`` partition the choices (each choice in exactly one group); ``P(g | r) = sum_{c in
    g} P(c | r)`` (D-27). A binary "yes / no, one of the others" answer to "is it this one?" is
    ``SetValued.first_or_rest(n)``.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.answers import SetValued
    >>> model = SetValued.first_or_rest(3)
    >>> np.exp(model.log_probabilities(np.zeros(3), 1.0)).round(3).tolist()    # 1/3, 2/3
    [0.333, 0.667]
    """

    name = "set_valued"

    def __init__(self, groups: Sequence[Sequence[int]]):
        groups = tuple(tuple(int(c) for c in group) for group in groups)
        members = sorted(c for group in groups for c in group)
        if not groups or any(len(group) == 0 for group in groups) or (
            members != list(range(len(members)))
        ):
            raise ValueError(f"groups: got {groups}; allowed: non-empty groups that partition "
                             "the choices 0 .. n-1")
        self.groups = groups
        self._membership = np.zeros((len(members), len(groups)), dtype=bool)
        for index, group in enumerate(groups):
            self._membership[list(group), index] = True

    @classmethod
    def first_or_rest(cls, n_choices: int) -> SetValued:
        """Two answers: the first choice, or one of the others."""
        n_choices = check_integer(n_choices, "n_choices", 2)
        return cls([[0], list(range(1, n_choices))])

    def n_answers(self, n_choices: int) -> int:
        if n_choices != len(self._membership):
            raise ValueError(f"n_choices: got {n_choices}; allowed: {len(self._membership)}, the "
                             "choices the groups partition")
        return len(self.groups)

    def log_probabilities(self, values: np.ndarray, beta) -> np.ndarray:
        values = np.asarray(values, dtype=float)
        self.n_answers(values.shape[-1])
        log_p = log_choice_probabilities(values, beta)[..., None]  # [..., choice, 1]
        masked = np.where(self._membership, log_p, -np.inf)  # [..., choice, group]
        top = masked.max(axis=-2)
        safe = np.where(np.isfinite(top), top, 0.0)
        with np.errstate(divide="ignore"):
            return safe + np.log(np.exp(masked - safe[..., None, :]).sum(axis=-2))

    def labels(self, n_choices: int) -> tuple[str, ...]:
        return tuple("{" + ", ".join(str(c) for c in group) + "}" for group in self.groups)

    def __eq__(self, other) -> bool:
        return type(other) is type(self) and other.groups == self.groups

    def __hash__(self) -> int:
        return hash((type(self), self.groups))

    def __repr__(self) -> str:
        return f"SetValued({[list(group) for group in self.groups]})"


Grouped = SetValued
"""The former name of :class:`SetValued`, kept as an alias for a release."""


_MODELS: dict[str, tuple[type, tuple[str, ...]]] = {}
"""Every answer model that has a JSON form: ``name -> (class, parameters)``, the parameters
being the constructor's arguments, read back from the model's attributes of the same names."""


def register_model(cls: type | None = None, *, parameters: Sequence[str] | None = None):
    """Give an answer model class a JSON form (:func:`model_to_json`), so that a feedback with
    it round-trips through :mod:`rrc.io`; usable as a decorator.

    The class needs a ``name`` (its JSON name, unique) and the :class:`AnswerModel` methods;
    ``parameters`` (default: its constructor's arguments) are attributes of its instances
    holding JSON values (numbers, strings, lists; tuples are written as lists) from which
    ``cls(**parameters)`` builds the same model back. A kind other than ``custom`` that answers
    with it is :func:`rrc.register_kind`'s.

    docs/snippets/add_a_feedback_kind.py registers a model and a kind, and saves and reads a
    feedback with them.
    """
    if cls is None:
        return functools.partial(register_model, parameters=parameters)
    if not isinstance(cls, type):
        raise TypeError(f"cls: got {type(cls).__name__}; allowed: an answer model class")
    name = getattr(cls, "name", None)
    missing = [method for method in ("n_answers", "log_probabilities", "labels")
               if not callable(getattr(cls, method, None))]
    if not isinstance(name, str) or not name or missing:
        raise ValueError(f"cls: got {cls.__name__}, without "
                         f"{'a name' if not isinstance(name, str) or not name else ''}"
                         f"{' and ' if missing and not (isinstance(name, str) and name) else ''}"
                         f"{', '.join(missing)}; allowed: a class with a name (a string) and "
                         "n_answers, log_probabilities, labels")
    if parameters is None:
        parameters = tuple(parameter.name for parameter in
                           list(inspect.signature(cls).parameters.values())
                           if parameter.kind in (parameter.POSITIONAL_OR_KEYWORD,
                                                 parameter.KEYWORD_ONLY))
    parameters = tuple(parameters)
    if not all(isinstance(parameter, str) and parameter.isidentifier() and parameter != "name"
               for parameter in parameters):
        raise ValueError(f"parameters: got {parameters!r}; allowed: the names of the "
                         "constructor's arguments (not 'name')")
    known = _MODELS.get(name)
    if known is not None and known[0] is not cls and (
            known[0].__module__, known[0].__qualname__) != (cls.__module__, cls.__qualname__):
        raise ValueError(f"cls: got {cls.__name__} named {name!r}, the name of "
                         f"{known[0].__name__}; allowed: a name no other model has")
    _MODELS[name] = (cls, parameters)
    return cls


def _json_value(value):
    """A parameter as JSON: tuples and arrays as lists (nested), numpy scalars as numbers."""
    if isinstance(value, tuple | list | np.ndarray):
        return [_json_value(item) for item in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def model_to_json(model: AnswerModel) -> dict:
    """The answer model as JSON (its ``name`` and parameters), for a feedback record.

    Examples
    --------
    >>> from rrc.answers import Ranking, model_from_json, model_to_json
    >>> model_to_json(Ranking(2))
    {'name': 'ranking', 'depth': 2}
    >>> model_from_json({'name': 'ranking', 'depth': 2}) == Ranking(2)
    True
    """
    name = getattr(model, "name", None)
    if name not in _MODELS or type(model) is not _MODELS[name][0]:
        raise ValueError(f"model: got {type(model).__name__}, which has no JSON form; allowed: "
                         f"a registered model ({', '.join(_MODELS)}; rrc.register_model adds "
                         "one)")
    out: dict = {"name": name}
    for parameter in _MODELS[name][1]:
        out[parameter] = _json_value(getattr(model, parameter))
    return out


FORMER_NAMES = {"indifferent": "weak_comparison", "grouped": "set_valued"}
"""The JSON names models had before they took their kinds' names: read as the new ones."""


def model_from_json(record) -> AnswerModel:
    """The answer model of :func:`model_to_json`'s JSON (a ValueError naming what is wrong); a
    former name (:data:`FORMER_NAMES`) reads as the model's name now.

    Examples
    --------
    >>> from rrc.answers import model_from_json
    >>> model_from_json({"name": "indifferent", "margin": 0.5})        # written before the rename
    WeakComparison(margin=0.5)
    """
    if isinstance(record, dict) and record.get("name") in FORMER_NAMES.keys() - _MODELS.keys():
        record = {**record, "name": FORMER_NAMES[record["name"]]}
    if not isinstance(record, dict) or record.get("name") not in _MODELS:
        raise ValueError(f"model: got {record!r:.60}; allowed: an object whose name is one of "
                         f"{', '.join(_MODELS)}")
    name = record["name"]
    cls, parameters = _MODELS[name]
    expected = {"name", *parameters}
    if set(record) != expected:
        raise ValueError(f"model: got the members {sorted(record)}; allowed: {sorted(expected)}")
    if cls is Choice:
        return CHOICE
    return cls(**{parameter: record[parameter] for parameter in parameters})


for _class in (Choice, Ranking, Ordinal, WeakComparison, Scale, SetValued, Weighted):
    register_model(_class)
BUILT_IN_MODELS = (Choice, Ranking, Ordinal, WeakComparison, Scale, SetValued, Weighted)
"""rrc's own answer models, trusted without :func:`log_probabilities`' check."""

MODEL_TOLERANCE = 1e-6
"""How far a custom model's probabilities may sum from 1, and its log-probabilities rise above
0, by rounding (checked on its first use, :func:`log_probabilities`)."""
_CHECKED: dict[int, weakref.ref] = {}


def _checked_already(model) -> bool:
    entry = _CHECKED.get(id(model))
    return entry is not None and entry() is model


def _mark_checked(model) -> None:
    key = id(model)
    try:
        def forget(_reference: weakref.ref, key: int = key) -> None:
            _CHECKED.pop(key, None)

        _CHECKED[key] = weakref.ref(model, forget)
    except TypeError:  # no weak references (__slots__): checked at every use
        pass


def log_probabilities(model: AnswerModel, values: np.ndarray, beta) -> np.ndarray:
    """``model.log_probabilities(values, beta)``, a custom model's checked on its first use.

    rrc's own models are trusted. The first output of any other model is checked: one column
    per answer (``n_answers``), no nan nor +inf, log-probabilities at most 0 and probabilities
    summing to 1 (both within :data:`MODEL_TOLERANCE`); a ValueError names what is wrong.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.answers import log_probabilities
    >>> class Half:
    ...     name = "half"
    ...     def n_answers(self, n_choices):
    ...         return n_choices
    ...     def log_probabilities(self, values, beta):
    ...         return np.log(np.full(np.shape(values), 0.25))
    ...     def labels(self, n_choices):
    ...         return ("a", "b")
    >>> log_probabilities(Half(), np.zeros((3, 2)), 1.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: model: got Half, whose probabilities sum to 0.5 to 0.5; allowed: ...
    """
    out = model.log_probabilities(values, beta)
    if type(model) in BUILT_IN_MODELS or _checked_already(model):
        return out
    _check_output(model, np.shape(values), beta, out)
    _mark_checked(model)
    return out


def answer_log_probability(model: AnswerModel, values: np.ndarray, beta,
                           answer: int) -> np.ndarray:
    """``log P(answer | r)``, ``broadcast(values.shape[:-1], beta.shape)``: the answer's column
    of :func:`log_probabilities`, or, for a ranking too long to list its orderings, its
    Plackett-Luce product (:meth:`Ranking.log_probability`)."""
    if isinstance(model, Ranking) and not model.enumerable(np.shape(values)[-1]):
        return model.log_probability(values, beta, answer)
    return log_probabilities(model, values, beta)[..., answer]


def _check_output(model, shape: tuple, beta, out) -> None:
    name = type(model).__name__
    n_answers = model.n_answers(shape[-1])
    if not is_integer(n_answers) or n_answers < 1:
        raise ValueError(f"model: got {name}, whose n_answers({shape[-1]}) is {n_answers!r}; "
                         "allowed: an integer >= 1")
    expected = np.broadcast_shapes(shape[:-1], np.shape(beta)) + (int(n_answers),)
    out = np.asarray(out)
    if out.shape != expected:
        raise ValueError(f"model: got {name}, whose log_probabilities have shape {out.shape} "
                         f"for values of shape {shape}; allowed: {expected}, one column per "
                         f"answer (n_answers({shape[-1]}) = {n_answers})")
    if not np.issubdtype(out.dtype, np.number):
        raise ValueError(f"model: got {name}, whose log_probabilities are {out.dtype}; "
                         "allowed: numbers")
    out = out.astype(float)
    if np.isnan(out).any() or np.isposinf(out).any():
        raise ValueError(f"model: got {name}, whose log_probabilities hold nan or +inf; "
                         "allowed: numbers <= 0, or -inf for an impossible answer")
    if out.size and out.max() > MODEL_TOLERANCE:
        raise ValueError(f"model: got {name}, whose log_probabilities reach {out.max():.6g}; "
                         f"allowed: log-probabilities <= 0 (within {MODEL_TOLERANCE:g})")
    with np.errstate(divide="ignore"):
        totals = np.exp(out).sum(axis=-1)
    if totals.size and np.abs(totals - 1.0).max() > MODEL_TOLERANCE:
        raise ValueError(f"model: got {name}, whose probabilities sum to {totals.min():.6g} to "
                         f"{totals.max():.6g}; allowed: an answer model whose probabilities sum "
                         f"to 1 (within {MODEL_TOLERANCE:g}) at every reward")
