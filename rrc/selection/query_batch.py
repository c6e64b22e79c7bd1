"""Many queries of one kind over one table of groundings: :class:`QueryBatch`.

A query is an unanswered :class:`rrc.feedback.Feedback`. Selection often weighs thousands of them
at once (every pair of a trajectory set, say), whose choice sets all index one table of
groundings; a batch holds that table once and the queries as rows of indices into it, so the
scorers can score them together. ``batch[q]`` (or iterating) gives each query as its
``Feedback``; nothing else is a query record.
"""

from __future__ import annotations

import numbers
from collections.abc import Hashable, Iterator, Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from rrc import answers
from rrc._checks import check_integer
from rrc.answers import CHOICE, AnswerModel, is_answer_model
from rrc.feedback import Feedback, check_beta
from rrc.kinds import check_kind_model, kind_spec, known_kinds
from rrc.selection.kernels import pair_indices

__all__ = ["QueryBatch"]


def _check_indices(candidates, count: int, name: str) -> np.ndarray:
    """``candidates`` as integer indices into a table of ``count`` rows (a TypeError for a
    number, which is a beta given where the indices go)."""
    if isinstance(candidates, numbers.Number) or isinstance(candidates, bool):
        raise TypeError(
            f"{name}: got {candidates!r}, a number; allowed: integer indices of the groundings "
            "(give beta=... by keyword)"
        )
    candidates = np.asarray(candidates)
    if candidates.ndim != 1 or (candidates.size and candidates.dtype.kind not in "iu") or (
        candidates.size and (candidates.min() < 0 or candidates.max() >= count)
    ):
        raise ValueError(
            f"{name}: allowed: a 1-D array of integer indices into the {count} groundings; got "
            f"shape {candidates.shape}, dtype {candidates.dtype}"
        )
    return candidates.astype(np.intp)


@dataclass(frozen=True, eq=False)
class QueryBatch:
    """Unanswered queries of one kind, each a choice set indexing a shared table of groundings.

    Attributes
    ----------
    kind : str
        One of :data:`rrc.feedback.KINDS`.
    choices : ndarray of int, shape (query, choice)
        ``choices[q]``: the rows of ``groundings`` query q offers.
    groundings : ndarray, shape (grounding, feature)
        The feature vector of every grounding (``phi(psi(c))`` or its expectation).
    beta : float
        The rationality the answers are read with (the scorers' human model).
    source : hashable, optional
        Where the queries come from (a query set, an environment); every query's ``source``.
    pair_candidates : ndarray of int, shape (candidate,), optional
        Set when ``choices`` are every pair ``i < j`` of these rows (in the order of
        :func:`rrc.selection.pair_indices`), so the scorers can use the pairwise kernels.
    model : AnswerModel
        The answer model of every query (:mod:`rrc.answers`; Eq. 1's one pick by default).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import QueryBatch
    >>> batch = QueryBatch.comparisons(np.eye(3), beta=2.0)          # every pair of 3 trajectories
    >>> len(batch), batch[0].choice_features.tolist(), batch[0].shown
    (3, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], (0, 1))
    >>> [query.shown for query in batch]
    [(0, 1), (0, 2), (1, 2)]
    """

    kind: str
    choices: np.ndarray
    groundings: np.ndarray
    beta: float = 1.0
    source: Hashable | None = None
    pair_candidates: np.ndarray | None = None
    model: AnswerModel = CHOICE

    def __post_init__(self) -> None:
        if self.kind not in known_kinds():
            raise ValueError(f"kind: unknown feedback kind {self.kind!r}; allowed: "
                             f"{', '.join(known_kinds())}")
        groundings = np.asarray(self.groundings, dtype=float)
        if groundings.ndim != 2 or not np.isfinite(groundings).all():
            raise ValueError(
                f"{self.kind} batch: groundings: got shape {groundings.shape} (or a value not "
                "finite); allowed: a finite (grounding, feature) matrix"
            )
        choices = np.asarray(self.choices)
        if choices.ndim != 2 or choices.shape[1] == 0 or choices.dtype.kind not in "iu" or (
            choices.size and (choices.min() < 0 or choices.max() >= len(groundings))
        ):
            raise ValueError(
                f"{self.kind} batch: choices: got shape {choices.shape}, dtype {choices.dtype}; "
                f"allowed: an integer (query, choice) array indexing the {len(groundings)} "
                "groundings"
            )
        object.__setattr__(self, "groundings", groundings)
        object.__setattr__(self, "choices", choices.astype(np.intp))
        object.__setattr__(self, "beta", check_beta(self.beta, f"{self.kind} batch: beta",
                                                    infinite=True, negative=True))
        if not is_answer_model(self.model):
            raise TypeError(f"{self.kind} batch: model: got {type(self.model).__name__}; "
                            "allowed: an answer model (rrc.answers)")
        self.model.n_answers(choices.shape[1])
        check_kind_model(self.kind, self.model, choices.shape[1])

    def __len__(self) -> int:
        return self.choices.shape[0]

    @property
    def n_features(self) -> int:
        return self.groundings.shape[1]

    def values(self, rewards: np.ndarray) -> np.ndarray:
        """``values[reward, grounding] = rewards @ groundings.T``, ``rewards[reward, feature]``."""
        rewards = np.asarray(rewards, dtype=float)
        if rewards.ndim != 2 or rewards.shape[1] != self.n_features:
            raise ValueError(
                f"rewards: got shape {rewards.shape}; allowed: (reward, {self.n_features}), the "
                f"{self.n_features} features of the {self.kind} batch's groundings"
            )
        return rewards @ self.groundings.T

    def log_probabilities(self, values: np.ndarray, beta: float | None = None) -> np.ndarray:
        """``log P(answer | r)`` of every query, ``[reward, query, answer]``, by the batch's
        answer model, from ``values[reward, grounding]`` (:meth:`values`)."""
        return answers.log_probabilities(self.model, values[:, self.choices],
                                         self.beta if beta is None else beta)

    def __getitem__(self, index: int) -> Feedback:
        """Query ``index`` as an unanswered :class:`Feedback` (``shown``: its rows)."""
        shown = self.choices[index]
        return Feedback(self.kind, self.groundings[shown], beta=self.beta, source=self.source,
                        shown=tuple(int(row) for row in shown), model=self.model)

    def __iter__(self) -> Iterator[Feedback]:
        return (self[index] for index in range(len(self)))

    @classmethod
    def comparisons(
        cls,
        groundings: np.ndarray,
        candidates: np.ndarray | None = None,
        *,
        size: int = 2,
        beta: float = 1.0,
        source: Hashable | None = None,
    ) -> QueryBatch:
        """Every comparison of ``size`` (K >= 2) trajectories among ``candidates`` (default all).

        Examples
        --------
        >>> import numpy as np
        >>> from rrc.selection import QueryBatch
        >>> QueryBatch.comparisons(np.eye(3)).choices.tolist()
        [[0, 1], [0, 2], [1, 2]]
        >>> QueryBatch.comparisons(np.eye(3), 5.0)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        TypeError: candidates: got 5.0, a number; allowed: integer indices of the groundings ...
        """
        groundings = np.asarray(groundings, dtype=float)
        candidates = np.arange(len(groundings)) if candidates is None else _check_indices(
            candidates, len(groundings), "candidates")
        size = check_integer(size, "size", 2)
        if size == 2:
            first, second = pair_indices(len(candidates))
            choices = np.stack([candidates[first], candidates[second]], axis=1)
            pairs = candidates
        else:
            choices = np.array(list(combinations(candidates, size)), dtype=np.intp)
            pairs = None
        choices = choices.reshape(-1, size).astype(np.intp)
        return cls("comparison", choices, groundings, beta, source, pairs)

    @classmethod
    def demonstration(cls, groundings: np.ndarray, *, beta: float = 1.0,
                      source: Hashable | None = None) -> QueryBatch:
        """One demonstration query: the choice set is every trajectory of the table.

        Examples
        --------
        >>> import numpy as np
        >>> from rrc.selection import QueryBatch
        >>> QueryBatch.demonstration(np.eye(3), beta=5.0)[0].n_choices
        3
        """
        groundings = np.asarray(groundings, dtype=float)
        return cls("demonstration", np.arange(len(groundings))[None], groundings, beta, source)

    @classmethod
    def improvements(cls, groundings: np.ndarray, robots: np.ndarray | None = None, *,
                     beta: float = 1.0, source: Hashable | None = None) -> QueryBatch:
        """An improvement query of each robot trajectory ``robots`` (default: every row).

        Query q offers every row of the table as the improvement, then the robot's trajectory
        ``robots[q]`` as the last choice; its answer is the improved trajectory, and the
        answered feedback has the choice set ``{xi_improved, xi_R}`` of Table 1
        (:meth:`rrc.feedback.Feedback.answered`).

        Examples
        --------
        >>> import numpy as np
        >>> from rrc.selection import QueryBatch
        >>> query = QueryBatch.improvements(np.eye(3), robots=[2])[0]
        >>> query.n_choices, query.shown
        (4, (0, 1, 2, 2))
        >>> query.answered(0).choice_features.tolist()           # {xi_improved, xi_R}
        [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
        """
        groundings = np.asarray(groundings, dtype=float)
        count = len(groundings)
        robots = np.arange(count) if robots is None else _check_indices(robots, count, "robots")
        table = np.broadcast_to(np.arange(count), (len(robots), count))
        choices = np.concatenate([table, robots[:, None]], axis=1)
        return cls("improvement", choices, groundings, beta, source)

    @property
    def robots(self) -> np.ndarray:
        """The robot trajectory of each improvement query (its last choice), ``[query]``."""
        if not kind_spec(self.kind).answered_as_pair:
            raise ValueError(f"robots: a {self.kind} batch has none; allowed: an improvement batch")
        return self.choices[:, -1]

    @classmethod
    def from_feedback(cls, queries: Sequence[Feedback]) -> list[QueryBatch]:
        """Group unanswered feedback of the same kind, size, features, beta and source into
        batches (order kept within each batch; batches in the order of their first query).

        Examples
        --------
        >>> import numpy as np
        >>> from rrc import Feedback, QueryBatch
        >>> batches = QueryBatch.from_feedback([Feedback("comparison", np.eye(2)),
        ...                                     Feedback("off", np.eye(2))])
        >>> [(batch.kind, len(batch)) for batch in batches]
        [('comparison', 1), ('off', 1)]
        """
        groups: dict[tuple, list[int]] = {}
        for index, query in enumerate(queries):
            check_query(query, f"candidates[{index}]")
            groups.setdefault(batch_key(query), []).append(index)
        batches = []
        for (kind, n_choices, _, beta, source, model), members in groups.items():
            groundings = np.concatenate([queries[i].choice_features for i in members])
            choices = np.arange(len(groundings)).reshape(len(members), n_choices)
            batches.append(cls(kind, choices, groundings, beta, source, model=model))
        return batches


def batch_key(query: Feedback) -> tuple:
    """What queries share to be held in one batch: kind, choice count, feature count, beta,
    source and answer model."""
    return (query.kind, query.n_choices, query.choice_features.shape[1], query.beta,
            query.source, query.model)


def check_query(query, name: str, allowed: str = "an unanswered Feedback or a QueryBatch"
                ) -> Feedback:
    """``query`` as a query: an unanswered :class:`Feedback` (a clear error for anything else;
    ``allowed`` says what the caller takes)."""
    if not isinstance(query, Feedback):
        raise TypeError(f"{name}: got a {type(query).__name__}; allowed: {allowed}")
    if query.answer is not None:
        raise ValueError(
            f"{name}: the {query.kind} feedback is already answered (answer={query.answer}); "
            "allowed: an unanswered Feedback (a query), e.g. Feedback(..., answer=None)"
        )
    return query
