"""The kinds of feedback, one spec each: the one registry every list of kinds reads.

A kind's name says how its answer reads (:mod:`rrc.answers`): the ten types of the paper's
Table 1 are one pick (Eq. 1's :class:`rrc.answers.Choice`, or :class:`rrc.answers.Weighted`
for a choice the human composed, normalised over a sample, D-28); a ``rating`` is a level of
an :class:`rrc.answers.Ordinal` scale, a ``binary`` label one of its two levels, and so on.
``custom`` takes any answer model (a choice set built by hand, a likelihood of one's own).

Each :class:`KindSpec` holds a kind's name, the answer models it takes, the
:class:`rrc.feedback.Feedback` constructor that builds it, its grounding psi, the JSON form
:mod:`rrc.io` writes its answer model in, and the study form it is asked with.
:data:`rrc.feedback.KINDS`, :data:`TABLE_1`, the kinds a gridworld query set grounds
(:func:`gridworld_kinds`), :mod:`rrc.io` and the study's lists all read this registry;
:func:`register_kind` adds a kind to it.

Examples
--------
>>> from rrc.kinds import kind_models, kind_spec
>>> [model.__name__ for model in kind_models("rating")]
['Ordinal']
>>> kind_models("custom") is None                        # any answer model
True
>>> spec = kind_spec("set_valued")
>>> spec.constructor, spec.json, spec.form
('one_of', ('set_valued',), 'pick')
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from rrc._checks import check_integer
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

__all__ = ["BUILT_IN_KINDS", "FORMS", "TABLE_1", "KindSpec", "check_kind_model",
           "gridworld_kinds", "kind_constructor", "kind_models", "kind_spec", "kinds_where",
           "known_kinds", "register_kind"]

FORMS = ("pick", "draw", "stop", "ranking", "scale")
"""The study forms a kind is asked with: ``pick`` one of the options shown, ``draw`` a path
on the grid, ``stop`` the robot at a time, ``ranking`` (order the options), ``scale`` (a level
of an ordered scale)."""


@dataclass(frozen=True)
class KindSpec:
    """One kind of feedback.

    Attributes
    ----------
    name : str
        The kind's name, a :class:`rrc.feedback.Feedback`'s ``kind``.
    models : tuple of type, or None
        The answer model classes it takes (None: any answer model).
    n_answers : int or None
        Its answer count when fixed (a binary label's 2), else None.
    constructor : str or None
        The :class:`rrc.feedback.Feedback` class method that builds it (None: the plain
        ``Feedback(kind, choice_features, ...)``).
    grounding : str
        Its grounding psi, in words (the paper's Table 1, D-21, D-29).
    form : str or None
        The study form it is asked with (one of :data:`FORMS`; None: not asked in the study).
    table_1 : bool
        One of the ten types of the paper's Table 1.
    answered_as_pair : bool
        Its unanswered query offers every candidate, then the robot's trajectory last; the
        answer becomes Table 1's pair ``{xi_answer, xi_R}`` (an improvement). Such a query has
        no soft score before its answer, and the hard volume counts each reward's improvement.
    gridworld : int or None
        Its place among the kinds a gridworld query set grounds
        (:class:`rrc.envs.gridworld.feedback.GridFeedbackEnvironment`, the order its candidates are
        built in); None when that query set does not ground it.
    """

    name: str
    models: tuple[type, ...] | None
    n_answers: int | None = None
    constructor: str | None = None
    grounding: str = ""
    form: str | None = None
    table_1: bool = False
    answered_as_pair: bool = False
    gridworld: int | None = None

    @property
    def json(self) -> tuple[str, ...] | None:
        """The ``name`` of its answer model's JSON form in a feedback file (:mod:`rrc.io`'s
        ``model`` member), one per model it takes; None for any registered model."""
        return None if self.models is None else tuple(
            getattr(model, "name", model.__name__) for model in self.models)


_ONE_PICK = (Choice, Weighted)


def _table_1(name: str, grounding: str, form: str | None, gridworld: int | None,
             **more) -> KindSpec:
    return KindSpec(name, _ONE_PICK, constructor=name, grounding=grounding, form=form,
                    table_1=True, gridworld=gridworld, **more)


_SPECS: dict[str, KindSpec] = {spec.name: spec for spec in (
    # the ten types of Table 1, in the paper's order
    _table_1("comparison", "identity: the trajectories shown", "pick", 0),
    _table_1("demonstration", "identity: every trajectory", "draw", 1),
    _table_1("correction", "identity: the deformations of the robot's trajectory", "draw", 2),
    _table_1("improvement", "identity: the improved trajectory and the robot's", None, None,
             answered_as_pair=True),
    _table_1("off", "the robot's trajectory stopped at a time, then held", "stop", 3),
    _table_1("language", "uniform over the trajectories consistent with the utterance", "pick",
             6),
    _table_1("proxy_reward", "the trajectory optimal for the proxy reward", "pick", 7),
    _table_1("reward_punishment", "+1: the robot's trajectory; -1: the expected trajectory",
             "pick", 4),
    _table_1("initial_state", "uniform over the trajectories from the initial state", None,
             None),
    _table_1("credit_assignment", "identity: the stretches of the robot's trajectory", "pick",
             5),
    KindSpec("custom", None, grounding="any choice set built by hand"),
    # beyond Table 1 (D-29)
    KindSpec("ranking", (Ranking,), constructor="ranking",
             grounding="identity: the trajectories ranked", form="ranking", gridworld=8),
    KindSpec("rating", (Ordinal,), constructor="rating",
             grounding="a level of the rated trajectory against reference trajectories",
             form="scale", gridworld=9),
    KindSpec("binary", (Ordinal,), n_answers=2, constructor="binary",
             grounding="good or bad: the trajectory against a quantile of references",
             form="pick", gridworld=10),
    KindSpec("weak_comparison", (WeakComparison,), constructor="weak_comparison",
             grounding="identity: two trajectories, with 'about equal'", form="scale",
             gridworld=11),
    KindSpec("scale", (Scale,), constructor="scale",
             grounding="identity: two trajectories, and how much better one is", form="scale",
             gridworld=12),
    KindSpec("edit", (Ranking,), constructor="edit",
             grounding="identity: edited > chosen > rejected", form=None),
    KindSpec("set_valued", (SetValued,), constructor="one_of",
             grounding="the trajectories of the group chosen", form="pick", gridworld=13),
)}

BUILT_IN_KINDS = tuple(_SPECS)
"""The kinds rrc defines, in the order of :data:`rrc.feedback.KINDS`."""

TABLE_1 = tuple(name for name, spec in _SPECS.items() if spec.table_1)
"""The ten types of the paper's Table 1, in its order."""


def _unknown(kind) -> ValueError:
    return ValueError(f"kind: got {kind!r}; allowed: one of {', '.join(_SPECS)} "
                      "(rrc.register_kind adds one)")


def known_kinds() -> tuple[str, ...]:
    """Every kind a Feedback takes: the built-in ones, then the registered ones."""
    return tuple(_SPECS)


def kind_spec(kind: str) -> KindSpec:
    """The spec of ``kind`` (a ValueError naming the known kinds for another name)."""
    if kind not in _SPECS:
        raise _unknown(kind)
    return _SPECS[kind]


def kinds_where(test: Callable[[KindSpec], bool]) -> tuple[str, ...]:
    """The known kinds whose spec passes ``test``, in the order of :func:`known_kinds`.

    >>> kinds_where(lambda spec: spec.form == "draw")
    ('demonstration', 'correction')
    """
    return tuple(name for name, spec in _SPECS.items() if test(spec))


def gridworld_kinds() -> tuple[str, ...]:
    """The kinds a gridworld query set grounds, in the order its candidates are built."""
    places = {spec.gridworld: spec.name for spec in _SPECS.values() if spec.gridworld is not None}
    return tuple(places[place] for place in sorted(places))


def kind_models(kind: str) -> tuple[type, ...] | None:
    """The answer model classes ``kind`` takes (None: any answer model)."""
    return kind_spec(kind).models


def kind_constructor(kind: str) -> str | None:
    """The name of the :class:`rrc.feedback.Feedback` constructor that grounds ``kind`` over an
    environment (None for ``custom`` and registered kinds, built with ``Feedback(kind, ...)``).

    Examples
    --------
    >>> from rrc.kinds import kind_constructor
    >>> kind_constructor("off"), kind_constructor("set_valued"), kind_constructor("custom")
    ('off', 'one_of', None)
    """
    return kind_spec(kind).constructor


def _kinds_of(model_class: type) -> list[str]:
    return [name for name, spec in _SPECS.items() if spec.models and model_class in spec.models]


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
    spec = kind_spec(kind)
    models, n_answers = spec.models, spec.n_answers
    if models is not None and type(model) not in models:
        others = _kinds_of(type(model))
        whose = f", the model of {', '.join(others)}" if others else ""
        builder = (f"; Feedback.{spec.constructor} builds it"
                   if spec.constructor is not None and not spec.table_1 else "")
        raise ValueError(f"{kind}: model: got {model!r}{whose}; allowed: "
                         f"{' or '.join(m.__name__ for m in models)} (a {kind}'s answer "
                         f"model{builder})")
    if n_answers is not None and model.n_answers(n_choices) != n_answers:
        raise ValueError(f"{kind}: model: got {model!r} with {model.n_answers(n_choices)} "
                         f"answers; allowed: a model of {n_answers} answers")


def register_kind(name: str, models: type | Sequence[type] | None = None,
                  n_answers: int | None = None, *, grounding: str = "",
                  form: str | None = None) -> str:
    """Add a kind of feedback: after it, ``Feedback(name, ...)`` takes the answer models
    ``models`` (classes; None for any answer model) and :mod:`rrc.io` saves and reads it.

    ``grounding`` says in words what a choice grounds to, ``form`` names the study form it
    would be asked with (one of :data:`FORMS`, or None). A model class other than rrc's own
    must be registered too (:func:`rrc.register_model`) for the feedback to be saved.
    Registering a kind again with the same spec is allowed; with another, or a built-in kind,
    it is an error.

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
    if n_answers is not None:
        n_answers = check_integer(n_answers, "n_answers", 2, allowed="an integer >= 2, or None")
    if not isinstance(grounding, str):
        raise TypeError(f"grounding: got {grounding!r}; allowed: a string")
    if form is not None and form not in FORMS:
        raise ValueError(f"form: got {form!r}; allowed: one of {', '.join(FORMS)}, or None")
    spec = KindSpec(name, models, n_answers, grounding=grounding, form=form)
    if name in _SPECS and (name in BUILT_IN_KINDS or _SPECS[name] != spec):
        raise ValueError(f"name: got {name!r}, a kind already defined otherwise; "
                         "allowed: a new kind's name")
    _SPECS[name] = spec
    return name
