"""The active learning loop: select a query, a simulated human answers, update, measure.

One loop serves every experiment that learns from a sequence of feedback (Figure 4 with hard
constraints and its soft variant, Figure 2's improvement and comparison stages) and any user's
own: its parts are plain callables, so an experiment supplies only what is specific to it.

- ``select(belief) -> Query``: which query to ask next (:mod:`rrc.active`); the query's
  ``feedback`` is the unanswered :class:`rrc.feedback.Feedback` (its choice set and beta).
- ``respond(query) -> Feedback``: the simulated human's answered feedback. :class:`RationalHuman`
  and :class:`BoltzmannHuman` answer the query's own choice set; a human whose answer changes the
  choice set (an improvement: ``C = {xi_improved, xi_R}``) returns a new ``Feedback``.
- The update is Eq. 6 with the answered feedback's likelihood over ``rewards[reward, feature]``:
  :meth:`rrc.belief.Belief.update` with the feedback's own beta for a soft belief, and
  :meth:`rrc.belief.FeasibleSet.constrain` with the constraint (beta = +inf, the constraint
  interpretation) for a feasible set; :meth:`rrc.particles.ParticleBelief.update` (which may
  move its particles) for a particle belief.
- ``measure(belief) -> dict``: the metrics recorded after every update (and for the prior).

:func:`active_learning` returns plain records, one dict per iteration, iteration 0 being the
prior: ``iteration``, ``feedback`` (the kind asked, ``"none"`` for the prior), ``query_set``,
``score`` and the metrics.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from rrc.active import Query
from rrc.belief import Belief, FeasibleSet
from rrc.feedback import Feedback
from rrc.particles import ParticleBelief

__all__ = ["RationalHuman", "BoltzmannHuman", "LearningRun", "active_learning"]


def _query_feedback(query: Query) -> Feedback:
    if query.feedback is None:
        raise ValueError(
            f"the {query.kind} query carries no feedback to answer; allowed: a Query whose "
            "feedback is the unanswered Feedback (or a respond function that builds one)"
        )
    return query.feedback


@dataclass(frozen=True, eq=False)
class RationalHuman:
    """A perfectly rational human (Eq. 1 at beta = +inf) with reward weights ``reward``.

    Answers the first of the best choices (ties within :data:`rrc.choice.TIE_TOLERANCE`), the
    answered feedback keeping the query's beta.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Feedback, RationalHuman
    >>> from rrc.active import Query
    >>> shown = Feedback("comparison", np.array([[0.0, 1.0], [1.0, 0.0]]), beta=np.inf)
    >>> RationalHuman(np.array([1.0, 0.0]))(Query("comparison", 0, (0, 1), feedback=shown)).answer
    1
    """

    reward: np.ndarray

    def __call__(self, query: Query) -> Feedback:
        feedback = _query_feedback(query)
        best = feedback.log_probabilities(self.reward, np.inf) > -np.inf
        return feedback.answered(int(np.argmax(best)))


@dataclass(eq=False)
class BoltzmannHuman:
    """A Boltzmann-rational human (Eq. 1) with reward weights ``reward`` and rationality ``beta``.

    Draws its answers from ``rng``, so a seeded generator gives a reproducible sequence.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import BoltzmannHuman, Feedback
    >>> from rrc.active import Query
    >>> shown = Feedback("comparison", np.array([[0.0, 1.0], [1.0, 0.0]]), beta=2.0)
    >>> human = BoltzmannHuman(np.array([1.0, 0.0]), beta=2.0, rng=np.random.default_rng(0))
    >>> human(Query("comparison", 0, (0, 1), feedback=shown)).answer in (0, 1)
    True
    """

    reward: np.ndarray
    beta: float
    rng: np.random.Generator

    def __call__(self, query: Query) -> Feedback:
        feedback = _query_feedback(query)
        return feedback.answered(feedback.sample_answer(self.reward, self.rng, self.beta))


@dataclass
class LearningRun:
    """What :func:`active_learning` returns.

    Attributes
    ----------
    records : list of dict
        One per iteration (0: the prior): ``iteration``, ``feedback`` (kind), ``query_set``,
        ``score`` and the metrics of ``measure``.
    beliefs : list
        The belief (or feasible set) after each iteration, ``beliefs[0]`` the prior.
    feedback : list of Feedback
        The answered feedback of iterations 1, 2, ...

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Belief, Feedback, RationalHuman, active_learning, circle
    >>> from rrc.active import Query
    >>> ask = lambda belief: Query("comparison", 0, (0, 1),
    ...                            feedback=Feedback("comparison", np.eye(2), beta=2.0))
    >>> run = active_learning(Belief.uniform(8), circle(8), ask, RationalHuman(circle(8)[0]), 3)
    >>> len(run.records), len(run.beliefs), [f.answer for f in run.feedback]
    (4, 4, [0, 0, 0])
    """

    records: list[dict] = field(default_factory=list)
    beliefs: list = field(default_factory=list)
    feedback: list[Feedback] = field(default_factory=list)

    @property
    def belief(self):
        """The final belief (or feasible set)."""
        return self.beliefs[-1]


def _updated(belief, feedback: Feedback, rewards: np.ndarray | None):
    if isinstance(belief, ParticleBelief):
        return belief.update(feedback)
    if isinstance(belief, FeasibleSet):
        return belief.constrain(feedback.log_likelihood(rewards, beta=np.inf))
    return belief.update(feedback.log_likelihood(rewards))


def active_learning(
    belief: Belief | FeasibleSet,
    rewards: np.ndarray,
    select: Callable[[Belief | FeasibleSet], Query],
    respond: Callable[[Query], Feedback],
    iterations: int,
    measure: Callable[[Belief | FeasibleSet], dict] | None = None,
) -> LearningRun:
    """Ask ``iterations`` queries greedily, updating the belief after every answer (Eq. 6).

    Parameters
    ----------
    belief : Belief, FeasibleSet or ParticleBelief
        The prior over the rows of ``rewards`` (a particle belief carries its own points).
    rewards : ndarray, shape (reward, feature), or None for a ParticleBelief
        The reward space the belief is over (linear rewards ``r(xi) = w . phi(xi)``).
    select : callable
        ``select(belief) -> Query``, the next query given the current belief.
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
    Learn a 2-D reward from comparisons of the two unit trajectories, hard constraints:

    >>> import numpy as np
    >>> from rrc import FeasibleSet, Feedback, RationalHuman, active_learning, circle
    >>> from rrc.active import Query
    >>> rewards = circle(8)                                # rewards[reward, feature]
    >>> ask = lambda belief: Query("comparison", 0, (0, 1), feedback=Feedback(
    ...     "comparison", np.eye(2), beta=np.inf))
    >>> run = active_learning(FeasibleSet.full(8), rewards, ask, RationalHuman(rewards[2]),
    ...                       iterations=1, measure=lambda feasible: {"kept": feasible.count})
    >>> [record["kept"] for record in run.records]
    [8, 5]
    """
    if isinstance(iterations, bool) or not isinstance(iterations, int | np.integer) or (
        iterations < 0
    ):
        raise ValueError(f"iterations must be an integer >= 0; got {iterations!r}")
    if isinstance(belief, ParticleBelief):
        rewards = None  # the particles are the rewards, and they move
    else:
        rewards = np.asarray(rewards, dtype=float)
    if rewards is not None and (rewards.ndim != 2 or rewards.shape[0] != len(belief)):
        raise ValueError(
            f"rewards must be (reward, feature) with one row per belief entry ({len(belief)}); "
            f"got shape {rewards.shape}"
        )
    measure = measure if measure is not None else (lambda _: {})
    run = LearningRun()
    run.beliefs.append(belief)
    run.records.append({"iteration": 0, "feedback": "none", "query_set": -1, "score": np.nan,
                        **measure(belief)})
    for iteration in range(1, int(iterations) + 1):
        query = select(belief)
        answered = respond(query)
        belief = _updated(belief, answered, rewards)
        run.beliefs.append(belief)
        run.feedback.append(answered)
        run.records.append({"iteration": iteration, "feedback": query.kind,
                            "query_set": query.query_set, "score": query.score,
                            **measure(belief)})
    return run
