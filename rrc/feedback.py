"""The feedback types of the paper's Table 1, each a choice set C plus a grounding psi.

Every type reduces to the same object, a :class:`Feedback`: the matrix
``choice_features[choice, feature]`` holding, for each choice c in C, the feature vector of its
grounding psi(c) (or the feature expectation ``E_{xi ~ psi(c)}[phi(xi)]`` of a stochastic
grounding), the human's answer (an index into the choices) and the rationality beta. With linear
rewards ``r(xi) = w . phi(xi)`` the likelihood over a reward space ``rewards[reward, feature]``
is Eq. 1 on ``values[reward, choice] = rewards @ choice_features.T``; beta = +inf gives the hard
constraint ``r(psi(c*)) >= r(psi(c))`` for all c (log-likelihood 0 on the rewards that satisfy
it, -inf elsewhere).

Array convention: ``values[reward, choice]``, ``rewards[reward, feature]``,
``choice_features[choice, feature]``; the log-likelihood of an answer is ``[reward]``.

The environment supplies what is specific to it through :class:`FeedbackEnvironment`; each
constructor calls only the methods it needs, so an environment implements those of the feedback
types it supports. Trajectories are whatever the environment uses (arrays, tuples of states...);
:func:`Feedback.credit_assignment` also needs them to support slicing.
"""

from __future__ import annotations

import numbers
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np

from rrc import answers
from rrc._checks import check_integer, is_integer
from rrc.answers import (
    CHOICE,
    AnswerModel,
    Ordinal,
    Ranking,
    Scale,
    SetValued,
    WeakComparison,
    Weighted,
    is_answer_model,
)
from rrc.kinds import BUILT_IN_KINDS, check_kind_model, kind_spec, known_kinds

Trajectory = Any

KINDS = BUILT_IN_KINDS
"""The ten types of Table 1, ``custom`` for a choice set built by hand, and the kinds beyond
Table 1 whose answers follow another model than one pick (:mod:`rrc.answers`): ``ranking``,
``rating``, ``binary`` (a good/bad label), ``weak_comparison`` (with "about equal"),
``scale`` ("how much better"), ``edit`` (edited > chosen > rejected) and ``set_valued``: the
built-in kinds of :mod:`rrc.kinds`' table, which chooses each kind's answer model
(:func:`rrc.register_kind` adds a kind)."""


class FeaturesEnvironment(Protocol):
    """The one method every kind of feedback needs: phi, the features of a trajectory.

    The methods of the other kinds come each in its own protocol, which extends this one, so
    that an environment matches a constructor's ``env`` with only the methods of the kinds it
    grounds (:class:`FeedbackEnvironment` lists them all).
    """

    def trajectory_features(self, trajectory: Trajectory) -> np.ndarray:
        """phi(xi), shape (feature,)."""


class DemonstrationEnvironment(FeaturesEnvironment, Protocol):
    """An environment that grounds demonstrations over its whole trajectory set."""

    def all_trajectories(self) -> Sequence[Trajectory]:
        """The trajectory set Xi a demonstration is chosen from."""


class CorrectionEnvironment(FeaturesEnvironment, Protocol):
    """An environment that grounds corrections."""

    def deformations(self, trajectory: Trajectory) -> Sequence[Trajectory]:
        """The corrections a human can make to the robot's trajectory."""


class OffEnvironment(FeaturesEnvironment, Protocol):
    """An environment that grounds turning the robot off."""

    def stopped(self, trajectory: Trajectory, time: int) -> Trajectory:
        """The trajectory stopped at ``time`` and held at that state until its end."""


class LanguageEnvironment(FeaturesEnvironment, Protocol):
    """An environment that grounds language."""

    def trajectories_for(self, utterance: Hashable) -> Sequence[Trajectory]:
        """The trajectories consistent with an utterance (its grounding is uniform over them)."""


class ProxyRewardEnvironment(FeaturesEnvironment, Protocol):
    """An environment that grounds proxy rewards."""

    def optimal_trajectory(self, reward: np.ndarray) -> Trajectory:
        """The trajectory the robot plans with reward weights ``reward`` (feature,)."""


class InitialStateEnvironment(FeaturesEnvironment, Protocol):
    """An environment that grounds initial states."""

    def trajectories_ending_in(self, state: Hashable) -> Sequence[Trajectory]:
        """The human's trajectories that leave the world in ``state``."""


class FeedbackEnvironment(DemonstrationEnvironment, CorrectionEnvironment, OffEnvironment,
                          LanguageEnvironment, ProxyRewardEnvironment, InitialStateEnvironment,
                          Protocol):
    """What an environment provides to ground feedback. A constructor uses only its own methods:

    - ``trajectory_features``: every type (:class:`FeaturesEnvironment`);
    - ``all_trajectories``: demonstration (when no explicit set is given);
    - ``deformations``: correction; ``stopped``: off; ``trajectories_for``: language;
    - ``optimal_trajectory``: proxy reward; ``trajectories_ending_in``: initial state.

    This protocol is an environment that grounds every kind; a constructor's ``env`` is typed
    with the protocol of its own methods only (:class:`CorrectionEnvironment`,
    :class:`OffEnvironment`, ...), which an environment of fewer kinds matches.

    Examples
    --------
    An environment needs only the methods of the kinds it grounds (here: comparisons):

    >>> import numpy as np
    >>> from rrc import Feedback
    >>> class Line:
    ...     def trajectory_features(self, trajectory):
    ...         return np.array([float(trajectory), 1.0])
    >>> Feedback.comparison(Line(), [3, 1], answer=0).choice_features.tolist()
    [[3.0, 1.0], [1.0, 1.0]]
    """


def check_beta(beta: Any, name: str = "beta", *, infinite: bool = False,
               negative: bool = False) -> float:
    """``beta``, a rationality coefficient, as a float: the one check of every beta in rrc.

    By default a finite number >= 0. ``infinite=True`` also takes ``+inf``, where the constraint
    interpretation is meant (a Feedback's or a QueryBatch's beta); ``negative=True`` also takes
    a beta < 0 (``-inf`` too with ``infinite``), Eq. 1's anti-rational chooser, which a config
    allows only with ``allow_negative_beta``. A wrong type is a TypeError naming ``name``, a
    wrong value a ValueError.

    Examples
    --------
    >>> from rrc.feedback import check_beta
    >>> check_beta(2)
    2.0
    >>> check_beta(float("inf"), infinite=True)
    inf
    >>> check_beta("abc")
    Traceback (most recent call last):
    ...
    TypeError: beta: got 'abc' (str); allowed: a number
    >>> check_beta(-1.0)
    Traceback (most recent call last):
    ...
    ValueError: beta: got -1.0; allowed: a finite number >= 0
    """
    if isinstance(beta, bool) or not isinstance(beta, numbers.Real):
        raise TypeError(f"{name}: got {beta!r} ({type(beta).__name__}); allowed: a number")
    beta = float(beta)
    allowed = ("a finite number" if not infinite else "a number") + (
        "" if negative else " >= 0") + (" or +inf (the constraint)" if infinite and not negative
                                        else " or +/-inf" if infinite else "")
    if np.isnan(beta) or (np.isinf(beta) and not infinite) or (beta < 0 and not negative):
        raise ValueError(f"{name}: got {beta}; allowed: {allowed}")
    return beta


def _features(env: FeaturesEnvironment, trajectories: Sequence[Trajectory]) -> np.ndarray:
    features = [np.asarray(env.trajectory_features(trajectory), dtype=float)
                for trajectory in trajectories]
    if not features:
        raise ValueError("the choice set is empty: need at least one trajectory")
    return np.stack(features)


def _mean_features(
    env: FeaturesEnvironment, trajectories: Sequence[Trajectory], what: str
) -> np.ndarray:
    if len(trajectories) == 0:
        raise ValueError(f"{what} has no trajectories: a stochastic grounding needs at least one")
    return _features(env, trajectories).mean(axis=0)


# eq=False: fields are arrays, whose == has no single truth value; compare the arrays.
@dataclass(frozen=True, eq=False)
class Feedback:
    """One piece of human feedback: a choice set grounded in features, an answer, a beta.

    Attributes
    ----------
    kind : str
        One of :data:`KINDS`, or a kind of :func:`rrc.register_kind`.
    choice_features : array, shape (choice, feature)
        ``phi(psi(c))`` (or its expectation) for each choice c.
    answer : int or None
        Index of the human's answer among the answer model's answers (for one pick, Eq. 1's
        model, the choice c*); None for a query not yet answered.
    beta : float
        Rationality of Eq. 1 (+inf: the hard constraint; < 0 an anti-rational chooser, which the
        configs allow only with ``allow_negative_beta``).
    labels : tuple of str or None
        A name per choice (e.g. ``("off", "continue")``).
    source : hashable or None
        Where the query comes from (a query set, an environment): kept when it is answered and
        reported by :func:`rrc.learning.active_learning`; rrc does not read it otherwise.
    shown : tuple of int or None
        The rows of the table the choices were taken from, when the query came from a
        :class:`rrc.selection.QueryBatch` (which trajectories a comparison shows, say).
    model : AnswerModel
        How the answer depends on the choices' values (:mod:`rrc.answers`): Eq. 1's one pick by
        default; a ranking, a rating, "about equal" or a set-valued answer otherwise. The
        belief's update and every scorer use this same model. The kind chooses which models it
        takes (:mod:`rrc.kinds`; another kind's model is an error naming both). Any object of
        the :class:`rrc.answers.AnswerModel` protocol is a custom likelihood, for the kind
        ``custom`` or a kind of :func:`rrc.register_kind`; it is checked on its first use
        (:func:`rrc.answers.log_probabilities`).

    An unanswered Feedback is a query: :func:`rrc.selection.best_query` returns one, a human
    answers it (:meth:`answered`), and a belief updates with the answered one.

    Examples
    --------
    A comparison of two trajectories by their features, read softly and as a constraint:

    >>> import numpy as np
    >>> from rrc import Feedback, circle
    >>> rewards = circle(4)                                      # rewards[reward, feature]
    >>> shown = Feedback("comparison", np.eye(2), answer=0, beta=1.0)
    >>> np.exp(shown.log_likelihood(rewards)).round(3).tolist()  # P(answer 0 | r)
    [0.731, 0.269, 0.269, 0.731]
    >>> kept = shown.log_likelihood(rewards, beta=np.inf) > -np.inf   # r(xi_0) >= r(xi_1)
    >>> kept.tolist()
    [True, False, False, True]
    >>> shown.answered(1).answer
    1
    """

    kind: str
    choice_features: np.ndarray
    answer: int | None = None
    beta: float = 1.0
    labels: tuple[str, ...] | None = None
    source: Hashable | None = None
    shown: tuple[int, ...] | None = None
    model: AnswerModel = CHOICE

    def __post_init__(self) -> None:
        if self.kind not in known_kinds():
            raise ValueError(f"kind: got {self.kind!r}, an unknown feedback kind; allowed: "
                             f"{', '.join(known_kinds())} (rrc.register_kind adds one)")
        features = np.array(self.choice_features, dtype=float)
        if features.ndim != 2 or features.shape[0] == 0 or not np.isfinite(features).all():
            raise ValueError(
                f"{self.kind}: choice_features: got shape {features.shape} (or a value not "
                "finite); allowed: a finite (choice, feature) matrix with at least one choice"
            )
        features.flags.writeable = False
        object.__setattr__(self, "choice_features", features)
        object.__setattr__(self, "beta", check_beta(self.beta, f"{self.kind}: beta",
                                                    infinite=True, negative=True))
        if not is_answer_model(self.model):
            raise TypeError(f"{self.kind}: model: got {type(self.model).__name__}; allowed: an "
                            "answer model (rrc.answers: n_answers, log_probabilities, labels)")
        n_answers = self.model.n_answers(self.n_choices)  # the model takes this many choices
        if not is_integer(n_answers) or n_answers < 1:
            raise ValueError(f"{self.kind}: model: got {type(self.model).__name__}, whose "
                             f"n_answers({self.n_choices}) is {n_answers!r}; allowed: an integer "
                             ">= 1")
        check_kind_model(self.kind, self.model, self.n_choices)
        if self.answer is not None:
            object.__setattr__(self, "answer", self._checked_answer(self.answer))
        if self.labels is not None and len(self.labels) != self.n_choices:
            raise ValueError(
                f"{self.kind}: {len(self.labels)} labels for {self.n_choices} choices"
            )

    @property
    def n_choices(self) -> int:
        return self.choice_features.shape[0]

    @property
    def n_answers(self) -> int:
        """How many answers the query has (its choices, for Eq. 1's one pick)."""
        return self.model.n_answers(self.n_choices)

    @property
    def answer_labels(self) -> tuple[str, ...]:
        """A name per answer: the choices' labels for one pick, else the model's."""
        if self.model == CHOICE and self.labels is not None:
            return tuple(self.labels)
        return tuple(self.model.labels(self.n_choices))

    def _checked_answer(self, answer: Any) -> int:
        if not is_integer(answer):
            raise ValueError(f"{self.kind}: answer: got {answer!r}; allowed: an answer's index")
        if not 0 <= answer < self.n_answers:
            raise ValueError(f"{self.kind}: answer: got {answer}; allowed: an answer's index "
                             f"0..{self.n_answers - 1}")
        return int(answer)

    def values(self, rewards: np.ndarray) -> np.ndarray:
        """``values[reward, choice] = rewards[reward] . choice_features[choice]``.

        ``rewards`` is (reward, feature), or (feature,) for one reward (then (choice,)).
        """
        rewards = np.asarray(rewards, dtype=float)
        if rewards.ndim not in (1, 2) or rewards.shape[-1] != self.choice_features.shape[1]:
            raise ValueError(
                f"{self.kind}: rewards: got shape {rewards.shape}; allowed: (reward, "
                f"{self.choice_features.shape[1]}) or ({self.choice_features.shape[1]},)"
            )
        return rewards @ self.choice_features.T

    def log_probabilities(self, rewards: np.ndarray, beta: float | None = None) -> np.ndarray:
        """``log P(answer | r)`` as ``[reward, answer]`` by the answer model (Eq. 1 for one
        pick: ``log P(c | r, C)``); ``beta`` overrides ``self.beta``."""
        return answers.log_probabilities(self.model, self.values(rewards),
                                         self.beta if beta is None else beta)

    def log_likelihood(
        self, rewards: np.ndarray, answer: int | None = None, beta: float | None = None
    ) -> np.ndarray:
        """``log P(c* | r, C)`` for every reward, shape (reward,).

        ``answer`` defaults to ``self.answer``; with beta = +inf this is the constraint:
        0 where the answer is among the best choices (ties within ``choice.TIE_TOLERANCE``),
        -inf elsewhere.
        """
        answer = self.answer if answer is None else self._checked_answer(answer)
        if answer is None:
            raise ValueError(f"{self.kind}: no answer given and the feedback has none")
        return answers.answer_log_probability(self.model, self.values(rewards),
                                              self.beta if beta is None else beta, answer)

    def answered(self, answer: int) -> Feedback:
        """The same query with the human's answer set.

        An improvement query of more than two choices (every candidate improvement, then the
        robot's trajectory last: :meth:`rrc.selection.QueryBatch.improvements`; a kind whose
        spec is ``answered_as_pair``, :class:`rrc.kinds.KindSpec`) becomes the feedback of Table 1,
        ``C = {xi_improved, xi_R}`` with answer 0.
        """
        answer = self._checked_answer(answer)
        if (kind_spec(self.kind).answered_as_pair and self.n_choices > 2
                and self.model == CHOICE):
            pair = [answer, self.n_choices - 1]
            shown = None if self.shown is None else tuple(self.shown[i] for i in pair)
            return replace(self, choice_features=self.choice_features[pair], answer=0,
                           labels=("improved", "robot"), shown=shown)
        return replace(self, answer=answer)

    def sample_answer(
        self, reward: np.ndarray, rng: np.random.Generator, beta: float | None = None
    ) -> int:
        """Draw the answer of a Boltzmann human with reward weights ``reward`` (feature,)."""
        if isinstance(self.model, Ranking) and not self.model.enumerable(self.n_choices):
            return self.model.sample(self.values(reward), self.beta if beta is None else beta,
                                     rng)
        probabilities = np.exp(self.log_probabilities(reward, beta))
        return int(rng.choice(self.n_answers, p=probabilities / probabilities.sum()))

    # The constructors: one per row of Table 1.

    @classmethod
    def comparison(
        cls,
        env: FeaturesEnvironment,
        trajectories: Sequence[Trajectory],
        answer: int | None = None,
        beta: float = 1.0,
    ) -> Feedback:
        """Best of K (K >= 2): C = the trajectories shown, psi = identity."""
        if len(trajectories) < 2:
            raise ValueError(
                f"comparison: trajectories: got {len(trajectories)}; allowed: at least 2 to "
                "compare"
            )
        return cls("comparison", _features(env, trajectories), answer, beta)

    @classmethod
    def demonstration(
        cls,
        env: DemonstrationEnvironment,
        trajectories: Sequence[Trajectory] | None = None,
        answer: int | None = None,
        beta: float = 1.0,
    ) -> Feedback:
        """C = all trajectories Xi (``env.all_trajectories()`` unless given), psi = identity.

        ``answer`` is the index of the demonstrated trajectory in Xi.
        """
        trajectories = env.all_trajectories() if trajectories is None else trajectories
        return cls("demonstration", _features(env, trajectories), answer, beta)

    @classmethod
    def correction(
        cls,
        env: CorrectionEnvironment,
        robot_trajectory: Trajectory,
        answer: int | None = None,
        beta: float = 1.0,
    ) -> Feedback:
        """C = ``env.deformations(xi_R)``, psi = the deformed trajectory."""
        return cls("correction", _features(env, env.deformations(robot_trajectory)), answer, beta)

    @classmethod
    def improvement(
        cls,
        env: FeaturesEnvironment,
        improved: Trajectory,
        robot_trajectory: Trajectory,
        beta: float = 1.0,
    ) -> Feedback:
        """C = {xi_improved, xi_R} (choices 0 and 1), psi = identity; the answer is 0."""
        features = _features(env, [improved, robot_trajectory])
        return cls("improvement", features, 0, beta, labels=("improved", "robot"))

    @classmethod
    def off(
        cls,
        env: OffEnvironment,
        robot_trajectory: Trajectory,
        stop_time: int,
        answer: int | None = None,
        beta: float = 1.0,
    ) -> Feedback:
        """C = {off, continue} (choices 0 and 1).

        psi(off) = xi_R stopped at ``stop_time`` and held there (``env.stopped``);
        psi(continue) = xi_R.
        """
        stopped = env.stopped(robot_trajectory, stop_time)
        features = _features(env, [stopped, robot_trajectory])
        return cls("off", features, answer, beta, labels=("off", "continue"))

    @classmethod
    def language(
        cls,
        env: LanguageEnvironment,
        utterances: Sequence[Hashable],
        answer: int | None = None,
        beta: float = 1.0,
    ) -> Feedback:
        """C = utterances g; psi(g) uniform over ``env.trajectories_for(g)`` (stochastic).

        The choice's feature is the mean feature of its consistent trajectories, so its value is
        the expected return over the grounding.
        """
        features = np.stack([
            _mean_features(env, env.trajectories_for(utterance), f"utterance {utterance!r}")
            for utterance in utterances
        ]) if len(utterances) else np.empty((0, 0))
        labels = tuple(str(utterance) for utterance in utterances)
        return cls("language", features, answer, beta, labels=labels or None)

    @classmethod
    def proxy_reward(
        cls,
        env: ProxyRewardEnvironment,
        proxy_rewards: np.ndarray,
        answer: int | None = None,
        beta: float = 1.0,
    ) -> Feedback:
        """C = proxy rewards r~ (rows of ``proxy_rewards[proxy, feature]``).

        psi(r~) = ``env.optimal_trajectory(r~)``, the behaviour the proxy produces in the
        training environment ``env``. For several training environments, build one feedback per
        environment (independent evidence, Eq. 6).
        """
        proxy_rewards = np.asarray(proxy_rewards, dtype=float)
        if proxy_rewards.ndim != 2:
            raise ValueError(
                f"proxy_reward: proxy_rewards: got shape {proxy_rewards.shape}; allowed: "
                "(proxy, feature)"
            )
        trajectories = [env.optimal_trajectory(proxy) for proxy in proxy_rewards]
        return cls("proxy_reward", _features(env, trajectories), answer, beta)

    @classmethod
    def reward_punishment(
        cls,
        env: FeaturesEnvironment,
        robot_trajectory: Trajectory,
        expected_trajectories: Sequence[Trajectory],
        sign: int | None = None,
        beta: float = 1.0,
        weights: np.ndarray | None = None,
    ) -> Feedback:
        """C = {+1, -1} (choices 0 and 1).

        psi(+1) = xi_R; psi(-1) = the trajectory the human expected, a distribution over
        ``expected_trajectories`` (uniform, or ``weights``), grounded in its feature expectation.
        ``sign`` is the human's +1 (reward) or -1 (punishment).
        """
        expected = _features(env, expected_trajectories)
        if weights is None:
            expected_features = expected.mean(axis=0)
        else:
            weights = np.asarray(weights, dtype=float)
            if weights.shape != (len(expected),) or (weights < 0).any() or weights.sum() <= 0:
                raise ValueError(
                    f"reward_punishment: weights: got {weights.tolist()!r:.60}; allowed: "
                    f"non-negative weights, one per expected trajectory ({len(expected)}), with "
                    "a positive sum"
                )
            expected_features = weights @ expected / weights.sum()
        features = np.stack([_features(env, [robot_trajectory])[0], expected_features])
        if sign not in (None, 1, -1):
            raise ValueError(f"reward_punishment: sign: got {sign!r}; allowed: +1 or -1")
        answer = None if sign is None else (0 if sign == 1 else 1)
        return cls("reward_punishment", features, answer, beta, labels=("+1", "-1"))

    @classmethod
    def initial_state(
        cls,
        env: InitialStateEnvironment,
        states: Sequence[Hashable],
        answer: int | None = None,
        beta: float = 1.0,
    ) -> Feedback:
        """The state s0 the human left the world in, read as a choice.

        C = the candidate states; psi(s) uniform over ``env.trajectories_ending_in(s)``, the
        human's trajectories that end in s (stochastic, grounded in their mean feature). The
        answer is the index of the observed s0.
        """
        features = np.stack([
            _mean_features(env, env.trajectories_ending_in(state), f"state {state!r}")
            for state in states
        ]) if len(states) else np.empty((0, 0))
        labels = tuple(str(state) for state in states)
        return cls("initial_state", features, answer, beta, labels=labels or None)

    @classmethod
    def credit_assignment(
        cls,
        env: FeaturesEnvironment,
        robot_trajectory: Trajectory,
        length: int,
        answer: int | None = None,
        beta: float = 1.0,
    ) -> Feedback:
        """C = all length-k segments ``xi_R[i : i + k]`` (choice i), psi = identity.

        Each segment is scored as a trajectory (``env.trajectory_features(segment)``).
        """
        horizon = len(robot_trajectory)
        check_integer(length, "credit_assignment: length", 1, horizon,
                      allowed=f"an integer from 1 to {horizon} (the trajectory's length)")
        segments = [robot_trajectory[start : start + length]
                    for start in range(horizon - length + 1)]
        return cls("credit_assignment", _features(env, segments), answer, beta)

    # Beyond Table 1: kinds whose answer is not one pick (rrc.answers; D-24 ... D-28).

    @classmethod
    def ranking(
        cls,
        env: FeaturesEnvironment,
        trajectories: Sequence[Trajectory],
        ordering: Sequence[int] | None = None,
        beta: float = 1.0,
        depth: int | None = None,
        kind: str = "ranking",
    ) -> Feedback:
        """A ranking of the trajectories shown, best first: Plackett-Luce, a sequence of Eq. 1
        picks among those not yet ranked (:class:`rrc.answers.Ranking`, D-24).

        ``ordering`` is the ranked choices (indices into ``trajectories``), best first, its
        first ``depth`` places (default: all but the last, which the others determine; a full
        ordering is also accepted). The answer is its index among the model's orderings.

        Examples
        --------
        >>> import numpy as np
        >>> from rrc import Feedback
        >>> class Points:
        ...     def trajectory_features(self, trajectory):
        ...         return np.asarray(trajectory, dtype=float)
        >>> ranked = Feedback.ranking(Points(), [[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]], [2, 0, 1])
        >>> ranked.n_answers, ranked.answer_labels[ranked.answer]
        (6, '2 > 0')
        """
        if len(trajectories) < 2:
            raise ValueError(f"{kind}: trajectories: got {len(trajectories)}; allowed: at least 2 "
                             "to rank")
        model = Ranking(depth)
        features = _features(env, trajectories)
        return cls(kind, features, _ordering_answer(model, len(features), ordering, kind), beta,
                   model=model)

    @classmethod
    def edit(
        cls,
        env: FeaturesEnvironment,
        edited: Trajectory,
        chosen: Trajectory,
        rejected: Trajectory,
        beta: float = 1.0,
    ) -> Feedback:
        """An edit read as a ranking: the human edited the trajectory it chose over the one it
        rejected, so edited > chosen > rejected (choices 0, 1, 2; D-24)."""
        return cls.ranking(env, [edited, chosen, rejected], [0, 1, 2], beta, kind="edit")

    @classmethod
    def rating(
        cls,
        env: FeaturesEnvironment,
        trajectory: Trajectory,
        references: Sequence[Trajectory],
        level: int | None = None,
        beta: float = 1.0,
        quantiles: Sequence[float] = (0.2, 0.4, 0.6, 0.8),
    ) -> Feedback:
        """A rating of ``trajectory`` on ``len(quantiles) + 1`` levels (0 the worst): the level
        says which quantiles of the ``references``' values under the reward it passes
        (:class:`rrc.answers.Ordinal`, D-25). Choice 0 is the rated trajectory, the others
        the references."""
        features = _features(env, [trajectory, *references])
        return cls("rating", features, level, beta, model=Ordinal(quantiles))

    @classmethod
    def binary(
        cls,
        env: FeaturesEnvironment,
        trajectory: Trajectory,
        references: Sequence[Trajectory],
        good: bool | None = None,
        beta: float = 1.0,
        quantile: float = 0.75,
    ) -> Feedback:
        """A good/bad label of ``trajectory``: good when its value is above the ``quantile``
        of the ``references``' values (a rating of two levels, D-25; answer 1 is good)."""
        features = _features(env, [trajectory, *references])
        if good is not None and not isinstance(good, bool | np.bool_):
            raise ValueError(f"good: got {good!r}; allowed: True (good), False (bad) or None "
                             "(a query)")
        answer = None if good is None else int(bool(good))
        return cls("binary", features, answer, beta, model=Ordinal([quantile]))

    @classmethod
    def weak_comparison(
        cls,
        env: FeaturesEnvironment,
        trajectories: Sequence[Trajectory],
        answer: int | str | None = None,
        beta: float = 1.0,
        margin: float = 0.5,
    ) -> Feedback:
        """A comparison of two trajectories that may be answered "about equal" (answers 0
        first, 1 second, 2 about equal, or their names; :class:`rrc.answers.WeakComparison`,
        D-26): about equal when their values differ by less than ``margin``."""
        model = WeakComparison(margin)
        return cls("weak_comparison", _features(env, trajectories),
                   _named_answer(answer, model.labels(2), "weak_comparison"), beta, model=model)

    @classmethod
    def scale(
        cls,
        env: FeaturesEnvironment,
        trajectories: Sequence[Trajectory],
        level: int | str | None = None,
        beta: float = 1.0,
        margins: Sequence[float] = (0.5, 2.0),
    ) -> Feedback:
        """How much better the first of two trajectories is, on a symmetric scale
        (:class:`rrc.answers.Scale`, D-26): the level, or its name."""
        model = Scale(margins)
        return cls("scale", _features(env, trajectories),
                   _named_answer(level, model.labels(2), "scale"), beta, model=model)

    @classmethod
    def one_of(
        cls,
        env: FeaturesEnvironment,
        trajectories: Sequence[Trajectory],
        groups: Sequence[Sequence[int]],
        group: int | None = None,
        beta: float = 1.0,
    ) -> Feedback:
        """A set-valued answer: the human picks by Eq. 1 but says only the group its pick is
        in (:class:`rrc.answers.SetValued`, D-27); ``groups`` partition the choices. A "no" to
        "is it this one?" is ``groups=[[0], [1, ..., n - 1]]`` and group 1."""
        return cls("set_valued", _features(env, trajectories), group, beta,
                   model=SetValued(groups))

    @classmethod
    def composed(
        cls,
        env: FeaturesEnvironment,
        composed: Trajectory,
        alternatives: Sequence[Trajectory],
        beta: float = 1.0,
        population: int | None = None,
        kind: str = "correction",
    ) -> Feedback:
        """A trajectory the human made up (a correction drawn by hand, not picked from a list),
        normalised over a sample of the alternatives (D-28).

        The choice set is the composed trajectory (choice 0, the answer) and ``alternatives``,
        a sample of the trajectories it could have been. With ``population`` (the number of
        trajectories the sample stands for, the composed one included) each alternative counts
        ``(population - 1) / len(alternatives)`` times (:class:`rrc.answers.Weighted`), so the
        normaliser is an unbiased estimate of Eq. 1's; without it, Eq. 1 over the sample.
        """
        if len(alternatives) == 0:
            raise ValueError(f"{kind}: alternatives: got none; allowed: a sample of at least "
                             "one trajectory")
        features = _features(env, [composed, *alternatives])
        if population is None:
            return cls(kind, features, 0, beta)
        check_integer(population, "population", len(alternatives) + 1, _EXACT_COUNT,
                      allowed=f"an integer from {len(alternatives) + 1} (the composed trajectory "
                      f"and the {len(alternatives)} alternatives) to 2**53")
        weight = (population - 1) / len(alternatives)
        return cls(kind, features, 0, beta,
                   model=Weighted([1.0] + [weight] * len(alternatives)))


_EXACT_COUNT = 2**53
"""The largest population a float weight counts exactly."""


def _ordering_answer(model: Ranking, n_choices: int, ordering, kind: str) -> int | None:
    """The answer index of a ranked ``ordering`` (best first) among the model's orderings."""
    if ordering is None:
        return None
    places = model.places(n_choices)
    given = list(ordering) if isinstance(ordering, Sequence | np.ndarray) else None
    integers = given is not None and all(
        is_integer(c) for c in given)
    if given is None or not integers \
            or len(set(map(int, given))) != len(given) \
            or not all(0 <= c < n_choices for c in given) or len(given) not in (places, n_choices):
        raise ValueError(f"{kind}: ordering: got {ordering!r}; allowed: {places} distinct integer "
                         f"choice indices in 0..{n_choices - 1}, best first")
    return model.answer_of(n_choices, [int(choice) for choice in given])


def _named_answer(answer, labels: Sequence[str], kind: str) -> int | None:
    """An answer given by its index or by its label."""
    if isinstance(answer, str):
        if answer not in labels:
            raise ValueError(f"{kind}: answer: got {answer!r}; allowed: one of "
                             f"{', '.join(labels)}")
        return list(labels).index(answer)
    return answer

