"""The kinds of feedback and the answer model each kind's name chooses: one table.

A kind's name says how its answer reads (:mod:`rrc.answers`): the ten types of the paper's
Table 1 are one pick (Eq. 1's :class:`rrc.answers.Choice`, or :class:`rrc.answers.Weighted`
for a choice the human composed, normalised over a sample, D-28); a ``rating`` is a level of
an :class:`rrc.answers.Ordinal` scale, a ``binary`` label one of its two levels, and so on.
``custom`` takes any answer model (a choice set built by hand, a likelihood of one's own).
:class:`rrc.feedback.Feedback`, :mod:`rrc.io` and the list :data:`rrc.feedback.KINDS` all read
this table; :func:`register_kind` adds a kind to it.

Examples
--------
>>> from rrc.kinds import kind_models
>>> [model.__name__ for model in kind_models("rating")]
['Ordinal']
>>> kind_models("custom") is None                        # any answer model
True
"""

from __future__ import annotations

from collections.abc import Sequence

from rrc.answers import (
    AnswerModel,
    Choice,
    Ordinal,
    Ranking,
    Scale,
    SetValued,
    WeakComparison,
    Weighted,
)

__all__ = ["BUILT_IN_KINDS", "TABLE_1_KINDS", "kind_models", "kind_constructor", "known_kinds",
           "check_kind_model", "register_kind"]

_ONE_PICK = (Choice, Weighted)
_TABLE_1 = ("comparison", "demonstration", "correction", "improvement", "off", "language",
            "proxy_reward", "reward_punishment", "initial_state", "credit_assignment")
_TABLE: dict[str, tuple[tuple[type, ...] | None, int | None]] = {
    # kind: (the answer model classes it takes, None for any; its answer count, None for any)
    **{kind: (_ONE_PICK, None) for kind in _TABLE_1},
    "custom": (None, None),
    "ranking": ((Ranking,), None),
    "rating": ((Ordinal,), None),
    "binary": ((Ordinal,), 2),
    "weak_comparison": ((WeakComparison,), None),
    "scale": ((Scale,), None),
    "edit": ((Ranking,), None),
    "set_valued": ((SetValued,), None),
}

_BUILDERS = {"ranking": "ranking", "rating": "rating", "binary": "binary", "edit": "edit",
             "weak_comparison": "weak_comparison", "scale": "scale", "set_valued": "one_of"}
"""The :class:`rrc.feedback.Feedback` constructor of each kind whose model has parameters."""

_CONSTRUCTORS = {**{kind: kind for kind in _TABLE_1}, **_BUILDERS}
"""The :class:`rrc.feedback.Feedback` constructor that grounds each built-in kind over an
environment (``Feedback.<constructor>(env, ...)``); ``custom`` has none."""

BUILT_IN_KINDS = tuple(_TABLE)
"""The kinds rrc defines, in the order of :data:`rrc.feedback.KINDS`."""

TABLE_1_KINDS = _TABLE_1
"""The ten kinds of the paper's Table 1 (one pick, Eq. 1), in its order."""


def known_kinds() -> tuple[str, ...]:
    """Every kind a Feedback takes: the built-in ones, then the registered ones."""
    return tuple(_TABLE)


def _unknown(kind) -> ValueError:
    return ValueError(f"kind: got {kind!r}; allowed: one of {', '.join(_TABLE)} "
                      "(rrc.register_kind adds one)")


def kind_models(kind: str) -> tuple[type, ...] | None:
    """The answer model classes ``kind`` takes (None: any answer model)."""
    if kind not in _TABLE:
        raise _unknown(kind)
    return _TABLE[kind][0]


def kind_constructor(kind: str) -> str | None:
    """The name of the :class:`rrc.feedback.Feedback` constructor that grounds ``kind`` over an
    environment (None for ``custom`` and registered kinds, built with ``Feedback(kind, ...)``).

    Examples
    --------
    >>> from rrc.kinds import kind_constructor
    >>> kind_constructor("off"), kind_constructor("set_valued"), kind_constructor("custom")
    ('off', 'one_of', None)
    """
    if kind not in _TABLE:
        raise _unknown(kind)
    return _CONSTRUCTORS.get(kind)


def _kinds_of(model_class: type) -> list[str]:
    return [kind for kind, (models, _) in _TABLE.items() if models and model_class in models]


def check_kind_model(kind: str, model: AnswerModel, n_choices: int) -> None:
    """A ValueError naming the kind and the model when ``kind`` does not take ``model``.

    Examples
    --------
    >>> from rrc.answers import CHOICE
    >>> check_kind_model("rating", CHOICE, 3)
    Traceback (most recent call last):
    ...
    ValueError: rating: model: got Choice(), the model of comparison, demonstration, correction, \
improvement, off, language, proxy_reward, reward_punishment, initial_state, credit_assignment; \
allowed: Ordinal (a rating's answer model; Feedback.rating builds it)
    """
    if kind not in _TABLE:
        raise _unknown(kind)
    models, n_answers = _TABLE[kind]
    if models is not None and type(model) not in models:
        others = _kinds_of(type(model))
        whose = f", the model of {', '.join(others)}" if others else ""
        builder = f"; Feedback.{_BUILDERS[kind]} builds it" if kind in _BUILDERS else ""
        raise ValueError(f"{kind}: model: got {model!r}{whose}; allowed: "
                         f"{' or '.join(m.__name__ for m in models)} (a {kind}'s answer "
                         f"model{builder})")
    if n_answers is not None and model.n_answers(n_choices) != n_answers:
        raise ValueError(f"{kind}: model: got {model!r} with {model.n_answers(n_choices)} "
                         f"answers; allowed: a model of {n_answers} answers")


def register_kind(name: str, models: type | Sequence[type] | None = None,
                  n_answers: int | None = None) -> str:
    """Add a kind of feedback: after it, ``Feedback(name, ...)`` takes the answer models
    ``models`` (classes; None for any answer model) and :mod:`rrc.io` saves and reads it.

    A model class other than rrc's own must be registered too (:func:`rrc.register_model`) for
    the feedback to be saved. Registering a kind again with the same models is allowed; with
    others, or a built-in kind, it is an error.

    docs/snippets/add_a_feedback_kind.py registers a kind and its model, and saves and reads a
    feedback of it.
    """
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"name: got {name!r}; allowed: a kind's name (a Python identifier)")
    if models is not None:
        models = (models,) if isinstance(models, type) else tuple(models)
        if not models or not all(isinstance(m, type) for m in models):
            raise TypeError(f"models: got {models!r}; allowed: answer model classes, or None "
                            "for any answer model")
    if n_answers is not None and (isinstance(n_answers, bool) or not isinstance(n_answers, int)
                                  or n_answers < 2):
        raise ValueError(f"n_answers: got {n_answers!r}; allowed: an integer >= 2, or None")
    entry = (models, n_answers)
    if name in _TABLE and (name in BUILT_IN_KINDS or _TABLE[name] != entry):
        raise ValueError(f"name: got {name!r}, a kind already defined with other models; "
                         "allowed: a new kind's name")
    _TABLE[name] = entry
    return name

