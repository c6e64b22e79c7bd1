"""The active learning loop: select a query, a simulated human answers, update, measure.

One loop serves every experiment that learns from a sequence of feedback (Figure 4 with hard
constraints and its soft variant, Figure 2's improvement and comparison stages) and any user's
own: its parts are plain callables, so an experiment supplies only what is specific to it.

- ``select(belief)``: the next query, an unanswered :class:`rrc.feedback.Feedback`, or the
  :class:`rrc.selection.ScoredQuery` ``(query, score)`` that :func:`rrc.selection.best_query`
  returns.
- ``respond(query) -> Feedback``: the human's answered feedback, as APReL's
  ``user.respond(query)``. :class:`RationalHuman` and :class:`BoltzmannHuman` answer the query's
  own choice set (:meth:`rrc.feedback.Feedback.answered`).
- The update is the belief's own (Eq. 6, :class:`rrc.belief.BeliefProtocol`): a soft belief
  reads the feedback with its beta, a feasible set as a constraint, a particle belief may move
  its particles.
- ``measure(belief) -> dict``: the metrics recorded after every update (and for the prior).

:func:`active_learning` returns plain records, one dict per iteration, iteration 0 being the
prior: ``iteration``, ``feedback`` (the kind asked, ``"none"`` for the prior), ``source`` (the
query's, None for the prior), ``score`` (nan when ``select`` gave no score) and the metrics.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from rrc._checks import check_integer, check_rng
from rrc.feedback import Feedback, check_beta
from rrc.selection.best import ScoredQuery
from rrc.selection.query_batch import check_query

__all__ = ["RationalHuman", "BoltzmannHuman", "LearningRun", "active_learning"]


_ONE_QUERY = "one unanswered Feedback (a QueryBatch holds many queries: batch[i] is one)"


def _reward(reward: np.ndarray) -> np.ndarray:
    reward = np.asarray(reward, dtype=float)
    if reward.ndim != 1 or not np.isfinite(reward).all():
        raise ValueError(f"reward: got shape {reward.shape}; allowed: finite weights (feature,)")
    return reward


@dataclass(frozen=True, eq=False)
class RationalHuman:
    """A perfectly rational human (Eq. 1 at beta = +inf) with reward weights ``reward``.

    Called with an unanswered Feedback, returns it answered with the first of the best choices
    (ties within :data:`rrc.choice.TIE_TOLERANCE`); the answered feedback keeps the query's
    beta.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Feedback, RationalHuman
    >>> query = Feedback("comparison", np.array([[0.0, 1.0], [1.0, 0.0]]), beta=np.inf)
    >>> RationalHuman(np.array([1.0, 0.0]))(query).answer
    1
    """

    reward: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "reward", _reward(self.reward))

    def __call__(self, query: Feedback) -> Feedback:
        query = check_query(query, "query", _ONE_QUERY)
        best = query.log_probabilities(self.reward, np.inf) > -np.inf
        return query.answered(int(np.argmax(best)))


@dataclass(eq=False)
class BoltzmannHuman:
    """A Boltzmann-rational human (Eq. 1) with reward weights ``reward`` and rationality ``beta``.

    Draws its answers from ``rng``, so a seeded generator gives a reproducible sequence.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import BoltzmannHuman, Feedback
    >>> query = Feedback("comparison", np.array([[0.0, 1.0], [1.0, 0.0]]), beta=2.0)
    >>> human = BoltzmannHuman(np.array([1.0, 0.0]), beta=2.0, rng=np.random.default_rng(0))
    >>> human(query).answer in (0, 1)
    True
    """

    reward: np.ndarray
    beta: float
    rng: np.random.Generator

    def __post_init__(self) -> None:
        self.reward = _reward(self.reward)
        self.beta = check_beta(self.beta, negative=True)  # +inf: use RationalHuman
        check_rng(self.rng)

    def __call__(self, query: Feedback) -> Feedback:
        query = check_query(query, "query", _ONE_QUERY)
        return query.answered(query.sample_answer(self.reward, self.rng, self.beta))


@dataclass
class LearningRun:
    """What :func:`active_learning` returns.

    Attributes
    ----------
    records : list of dict
        One per iteration (0: the prior): ``iteration``, ``feedback`` (kind), ``source``,
        ``score`` and the metrics of ``measure``.
    beliefs : list
        The belief after each iteration, ``beliefs[0]`` the prior.
    feedback : list of Feedback
        The answered feedback of iterations 1, 2, ...

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import GridBelief, Feedback, RationalHuman, active_learning, circle
    >>> ask = lambda belief: Feedback("comparison", np.eye(2), beta=2.0)
    >>> run = active_learning(GridBelief.uniform(circle(8)), ask, RationalHuman(circle(8)[0]), 3)
    >>> len(run.records), len(run.beliefs), [f.answer for f in run.feedback]
    (4, 4, [0, 0, 0])
    """

    records: list[dict] = field(default_factory=list)
    beliefs: list = field(default_factory=list)
    feedback: list[Feedback] = field(default_factory=list)

    @property
    def belief(self):
        """The final belief."""
        return self.beliefs[-1]


def _selected(selection) -> tuple[Feedback, float]:
    if isinstance(selection, ScoredQuery):
        return check_query(selection.query, "select(belief).query", _ONE_QUERY), selection.score
    return check_query(selection, "select(belief)",
                       "one unanswered Feedback or a ScoredQuery (a QueryBatch holds many "
                       "queries: best_query([batch], belief, scorer) picks one)"), float("nan")


def active_learning(
    belief,
    select: Callable,
    respond: Callable[[Feedback], Feedback],
    iterations: int,
    measure: Callable[..., dict] | None = None,
) -> LearningRun:
    """Ask ``iterations`` queries greedily, updating the belief after every answer (Eq. 6).

    Parameters
    ----------
    belief : a belief (:class:`rrc.belief.BeliefProtocol`)
        The prior, over its own rewards.
    select : callable
        ``select(belief)`` -> the next query (an unanswered Feedback, or a ScoredQuery).
    respond : callable
        ``respond(query) -> Feedback``, the human's answered feedback.
    iterations : int
        Number of queries, >= 0.
    measure : callable, optional
        ``measure(belief) -> dict`` of metrics, recorded for the prior and after every update.

    Returns
    -------
    LearningRun

    Examples
    --------
    Learn a 2-D reward from comparisons chosen by information gain, hard constraints:

    >>> import numpy as np
    >>> import rrc
    >>> rewards = rrc.circle(8)                              # rewards[reward, feature]
    >>> batch = rrc.QueryBatch.comparisons(np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]))
    >>> select = lambda feasible: rrc.best_query([batch], feasible, rrc.HardVolumeRemoval())
    >>> run = rrc.active_learning(rrc.FeasibleSet.full(rewards), select,
    ...                           rrc.RationalHuman(rewards[2]), iterations=2,
    ...                           measure=lambda feasible: {"kept": feasible.count})
    >>> [record["kept"] for record in run.records], run.records[1]["score"]
    ([8, 5, 4], -5.0)
    """
    check_integer(iterations, "iterations", 0)
    for name, part in (("select", select), ("respond", respond)):
        if not callable(part):
            raise TypeError(f"{name}: got {type(part).__name__}; allowed: a callable")
    measure = measure if measure is not None else (lambda _: {})
    run = LearningRun()
    run.beliefs.append(belief)
    run.records.append({"iteration": 0, "feedback": "none", "source": None, "score": np.nan,
                        **measure(belief)})
    for iteration in range(1, int(iterations) + 1):
        query, score = _selected(select(belief))
        answered = respond(query)
        if not isinstance(answered, Feedback) or answered.answer is None:
            raise ValueError(f"respond: returned {answered!r:.80} for the {query.kind} query; "
                             "allowed: the answered Feedback (query.answered(index))")
        belief = belief.update(answered)
        run.beliefs.append(belief)
        run.feedback.append(answered)
        run.records.append({"iteration": iteration, "feedback": query.kind,
                            "source": query.source, "score": score, **measure(belief)})
    return run
