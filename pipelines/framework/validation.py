"""Config schemas (pydantic models) and their errors as one line.

A pipeline declares its config as a model ``Config`` extending :class:`Base`; :func:`check`
validates the composed config against it. Types, unknown keys, missing values, ranges
(``Field(ge=...)``), options (``Literal``) and config-group options (a union of the options'
schemas told apart by ``_target_``) are pydantic's. Only a check of one key against another is
written by hand, in the body of the model it belongs to: :func:`at_most`, :func:`ordered`, or a
``model_validator`` raising :class:`ConfigError` with a message that starts with the key relative
to that model. Why pydantic and not OmegaConf's structured configs: D-23 in docs/DECISIONS.md.

Every error reads ``"<key>: <what is wrong>; allowed: <what is allowed>"``; the pipeline entry
prints ``error: <message>`` and exits 2, with nothing written. A key renamed when the figures
were given one vocabulary (:data:`RENAMED`, docs/CONFIG.md) is named with its new name.
"""

from __future__ import annotations

import functools
import inspect
import re
import typing
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, Literal

from omegaconf import DictConfig, ListConfig, OmegaConf
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from rrc.io import unwritable

RENAMED = {
    "reward_space.count": "reward_space.n",
    "ground_truth_count": "n_ground_truths",
    "soft.ground_truth_count": "soft.n_ground_truths",
    "n_true_rewards": "n_ground_truths",
    "beta0_grid": "robot.beta0_grid",
    "decision_rule": "robot.decision_rule",
    "selection.max_candidates": "max_candidates",
    "soft.enabled": "soft=none (leaves out the soft runs) or soft=appendix_c",
    "env.name": "env=<option> (the option's name; conf/env/)",
    "env.pairs_per_world": "env.n_pairs",
    "lava": "env=lava_paper (env.scenes, env.held_out, env.horizon, env.goal_scale)",
}
"""Old key -> its new name: one name for one idea across the figures (docs/CONFIG.md)."""


class ConfigError(ValueError):
    """An invalid config value: the message names the key, what is wrong, and what is allowed."""


class Schema(BaseModel):
    """A config node: strict types, finite numbers, no unknown key."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        targets = typing.get_args(getattr(cls.model_fields.get("target"), "annotation", None))
        if targets and data.get("_target_") not in targets:  # the option's class, before its keys
            raise ConfigError(f"_target_: got {describe(data.get('_target_'))}; allowed: "
                              f"{_targets(targets)}")
        allowed = [field.alias or name for name, field in cls.model_fields.items()]
        for key in data:
            if key not in allowed:
                raise ConfigError(f"{key}: unknown key; allowed: {', '.join(allowed)}")
        return data


CONF_DIR = Path(__file__).resolve().parents[2] / "conf"


@functools.cache
def _targets(targets: tuple[str, ...]) -> str:
    """``one of <targets> (<group>=<option>,...)``: the targets and the options that have them."""
    options: dict[str, list[str]] = {}
    for path in sorted(CONF_DIR.rglob("*.yaml")):
        found = re.search(r"^_target_: *(\S+)", path.read_text(), re.MULTILINE)
        if found and found.group(1) in targets:
            options.setdefault(path.parent.relative_to(CONF_DIR).as_posix(), []).append(path.stem)
    named = "; ".join(f"{group}={','.join(stems)}" for group, stems in options.items())
    return f"one of {', '.join(targets)}" + (f" (the options {named})" if named else "")


def describe(value: Any) -> str:
    return f"'{value}'" if isinstance(value, str) else repr(value)


def renamed(key: str) -> str | None:
    """The one-line error for an old name (``key`` or a key below one), else None."""
    parts = re.sub(r"\[\d+\]", "", key).split(".")
    for end in range(len(parts), 0, -1):
        old = ".".join(parts[:end])
        if old in RENAMED:
            return f"{old}: renamed; allowed: {RENAMED[old]} (docs/CONFIG.md)"
    return None


def _join(prefix: str, key: Any) -> str:
    if isinstance(key, int):
        return f"{prefix}[{key}]"
    return f"{prefix}.{key}" if prefix else str(key)


def _key(error: dict, data: Any) -> str:
    """The dotted key of an error's location, without the branch names pydantic puts there."""
    key, node, loc = "", data, error["loc"]
    for index, part in enumerate(loc):
        if isinstance(node, dict) and part in node or isinstance(node, list) and isinstance(
                part, int):
            node = node[part]
        elif not (index == len(loc) - 1 and error["type"] == "missing"):
            continue  # a union's branch (a type or a _target_), not a key
        key = _join(key, part)
    return key


_KINDS = {"int": "an integer", "float": "a number", "bool": "true or false", "string": "a string",
          "list": "a list", "dict": "a mapping", "model": "a mapping", "finite": "a finite number"}
_SIGNS = {"ge": ">=", "gt": ">", "le": "<=", "lt": "<"}


def _allowed(error: dict) -> str:
    context = error.get("ctx") or {}
    for name, sign in _SIGNS.items():
        if name in context:
            kind = "an integer" if isinstance(context[name], int) else "a number"
            return f"{kind} {sign} {context[name]:g}"
    if "expected_tags" in context and "_target_" in context["discriminator"]:
        return _targets(tuple(re.findall(r"'([^']+)'", context["expected_tags"])))
    if "expected" in context or "expected_tags" in context:
        names = context.get("expected", context.get("expected_tags"))
        return "one of " + names.replace("'", "").replace(" or ", ", ")
    for name, bound in (("min_length", "at least"), ("max_length", "at most")):
        if name in context:
            return f"{bound} {context[name]} {'entry' if context[name] == 1 else 'entries'}"
    return _KINDS.get(error["type"].split("_")[0], error["msg"].removeprefix("Input should be "))


def _group_targets(schema: type[BaseModel], loc: tuple) -> tuple[str, ...]:
    """The ``_target_`` values of the options of the config group at ``loc`` in ``schema``."""
    models: list[type[BaseModel]] = [schema]
    for part in loc:
        fields = [model.model_fields[part] for model in models if part in model.model_fields]
        models = [option for field in fields for option in _models_in(field.annotation)]
    return tuple(target for model in models
                 for target in typing.get_args(getattr(model.model_fields.get("target"),
                                                       "annotation", None)))


def _models_in(annotation: Any) -> list[type[BaseModel]]:
    """The models a field's annotation names (a model, a union or an optional of them)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [model for argument in typing.get_args(annotation) for model in _models_in(argument)]


def _one_line(error: ValidationError, data: Any, schema: type[BaseModel]) -> str:
    errors, stem = error.errors(), _key(error.errors()[0], data)
    first = max((e for e in errors if _key(e, data).startswith(stem)),  # of a union's branches,
                key=lambda e: len(_key(e, data)))                       # the one that got furthest
    key = _key(first, data)
    allowed = dict.fromkeys(_allowed(e) for e in errors if _key(e, data) == key)
    if first["type"] == "value_error":  # a model's check (from a key relative to the model)
        text = str(first["ctx"]["error"])  # or a field's ("got ...") or the library's
        message = _join(key, text) if " " not in text.split(":")[0] else f"{key}: {text}"
        return renamed(message.split(":")[0]) if "unknown key" in message and renamed(
            message.split(":")[0]) else message
    if first["type"] == "missing":
        return f"{key}: missing; allowed: a value must be given"
    targets = _group_targets(schema, first["loc"])
    if first["type"] == "union_tag_not_found" and targets:  # the group removed (~group)
        return f"{key}: no option of the group (no _target_); allowed: {_targets(targets)}"
    got = first["input"]
    if first["type"] == "union_tag_invalid":
        key, got = _join(key, re.findall(r"'([^']+)'", first["ctx"]["discriminator"])[-1]), \
            first["ctx"]["tag"]
    return f"{key}: got {describe(got)}; allowed: {' or '.join(allowed)}"


def check(cfg: Any, schema: type[BaseModel]) -> BaseModel:
    """The composed config (its ``hydra`` node aside) validated by ``schema``; a ConfigError
    (one line) on an unknown key, a wrong type, a missing value or a value out of range."""
    data = {name: OmegaConf.to_container(cfg[name], resolve=True)
            if isinstance(cfg[name], DictConfig | ListConfig) else cfg[name]
            for name in cfg if name != "hydra"}
    try:
        return schema.model_validate(data)
    except ValidationError as error:
        raise ConfigError(_one_line(error, data, schema)) from None


# --- checks of one key against another, declared in the model's body (``name = check(...)``) --


def at_most(*pairs: tuple[str, str]) -> Any:
    """Each dotted ``key`` of a pair at most its ``limit``; a pair naming a node the config
    leaves out (``soft=none``) is skipped."""
    def check_sizes(model):
        for key, limit in pairs:
            value, bound = (functools.reduce(lambda node, name: getattr(node, name, None),
                                             dotted.split("."), model) for dotted in (key, limit))
            if value is not None and bound is not None and value > bound:
                raise ConfigError(f"{key}: got {value}; allowed: at most {limit} = {bound}")
        return model
    return model_validator(mode="after")(check_sizes)


def ordered(low: str, high: str, *, strict: bool = False) -> Any:
    """``high >= low`` (``>`` when ``strict``), two keys of the model."""
    def check_order(model):
        first, second = getattr(model, low), getattr(model, high)
        if second < first or strict and second == first:
            raise ConfigError(f"{high}: got {second}; allowed: a number {'>' if strict else '>='} "
                              f"{low} ({first})")
        return model
    return model_validator(mode="after")(check_order)


def distinct(values: list) -> list:
    """A list's check (``Annotated[list[...], AfterValidator(distinct)]``): no entry twice."""
    if len(set(values)) < len(values):
        raise ConfigError(f"got {values}; allowed: each entry at most once")
    return values


def exactly(length: int):
    """A list's check (``Annotated[list[float], AfterValidator(exactly(3))]``): its length."""
    def check_length(values: list) -> list:
        if len(values) != length:
            raise ConfigError(f"got {values}; allowed: exactly {length} numbers")
        return values
    return check_length


def validator(schema: type[BaseModel]):
    """A pipeline's ``validate(cfg)``: :func:`check` with its ``Config``."""
    return lambda cfg: check(cfg, schema)


# --- config-group options, whose values the library checks -----------------------------------


_KEY = re.compile(r"^([A-Za-z_][A-Za-z_0-9]*)(\[\d+\])?: ")


def library_error(error: Exception) -> ConfigError:
    """A library's ValueError or TypeError (``"<argument>: got ...; allowed: ..."``) as the
    one-line config error of the option's key (its location is added by :func:`check`)."""
    message = str(error).splitlines()[0] if str(error) else type(error).__name__
    if "; allowed:" not in message:
        message += "; allowed: what the library's constructor accepts (its docstring)"
    return ConfigError(message)


class Group(Schema):
    """A config-group option (``reward_space``, ``selection``, ``human``, ``env``): its
    ``_target_``, its keys and their types. Their values are the library's to check, so that a
    rule is written once: after the keys, :meth:`library_check` (the target's own argument
    check, or building the object when that is cheap) runs, and its ValueError or TypeError
    becomes the one-line error naming ``<group>.<argument>``."""

    def node(self) -> dict:
        """The option as ``hydra.utils.instantiate`` takes it (``_target_``, ``_partial_``)."""
        return self.model_dump(by_alias=True)

    def library_check(self) -> None:
        """Check the option's values with the library (a subclass's; default: nothing)."""

    @model_validator(mode="after")
    def _library_accepts(self):
        try:
            self.library_check()
        except (ValueError, TypeError) as error:
            if isinstance(error, ConfigError):
                raise
            raise library_error(error) from None
        return self


def library_default(argument: str, *functions: Callable) -> Any:
    """The default of ``argument`` in the signatures of the library's ``functions`` (classes or
    functions, the targets of an option), which a schema takes instead of restating it
    (``min_weight: float = library_default("min_weight", InformationGain)``); a tuple becomes a
    list, as a config holds it. TypeError when an argument has no default or the functions'
    defaults differ (a schema's error, not a config's)."""
    defaults = []
    for function in functions:
        parameter = inspect.signature(function).parameters.get(argument)
        if parameter is None or parameter.default is inspect.Parameter.empty:
            raise TypeError(f"{argument}: got no default in {function.__qualname__}; allowed: "
                            "an argument with a default")
        defaults.append(parameter.default)
    if not defaults or any(default != defaults[0] for default in defaults):
        raise TypeError(f"{argument}: got the defaults {defaults} of "
                        f"{[function.__qualname__ for function in functions]}; allowed: one "
                        "default the functions share")
    return list(defaults[0]) if isinstance(defaults[0], tuple) else defaults[0]


def _checked(check: Callable[[Any], object], value: Any, key: str) -> None:
    """``check(value)``, a library call; its ValueError or TypeError as the one-line error
    naming ``key`` (the library's argument name replaced by it; ``key`` empty: left to
    :func:`check`, which names the field)."""
    try:
        check(value)
    except (ValueError, TypeError) as error:
        message = str(library_error(error))
        named = _KEY.sub(f"{key}: " if key else "", message, count=1)
        raise ConfigError(named if named != message or not key else f"{key}: {message}") from None


def checked_by(key: str, build) -> Any:
    """A declared check (``name = checked_by("min_weight", InformationGain)``): the library
    checks the value of ``key`` by building ``build(value)``; its error becomes the one-line
    error naming ``key`` (the argument's own name is replaced by the key)."""
    def check_with_library(model):
        _checked(build, getattr(model, key), key)
        return model
    return model_validator(mode="after")(check_with_library)


def library_checked(check: Callable[[Any], object]) -> Callable[[Any], Any]:
    """A field's range as the library's (``Annotated[float,
    AfterValidator(library_checked(check))]``): ``check(value)`` calls the library function
    whose argument the field feeds, and its one-line error becomes the field's, so that a bound
    is written once, in the library, for every schema that uses the type."""
    def check_value(value: Any) -> Any:
        _checked(check, value, "")
        return value
    return check_value


BETA_MAX = 1e4
"""The largest rationality coefficient a config takes: Eq. 1's results stay finite and exact for
|beta| up to this (larger ones are the constraint, beta = inf, written as such where a kind
allows it)."""


class _BetaMarker:
    """Marks a :data:`Beta` field, so :class:`Base` can apply ``allow_negative_beta``."""


Beta = Annotated[float, Field(ge=-BETA_MAX, le=BETA_MAX), _BetaMarker()]
"""Every rationality coefficient of the configs: finite, at most :data:`BETA_MAX` in size, and
>= 0 unless the config sets ``allow_negative_beta: true`` (an anti-rational human)."""


def _negative_betas(model: BaseModel, prefix: str = "") -> list[tuple[str, float]]:
    """The Beta fields of ``model`` (and of its nested models and lists) below 0."""
    found = []
    for name, field in type(model).model_fields.items():
        value = getattr(model, name)
        key = f"{prefix}{field.alias or name}"
        is_beta = any(isinstance(item, _BetaMarker) for item in field.metadata)
        values = value if isinstance(value, list) else [value]
        for index, item in enumerate(values):
            label = f"{key}[{index}]" if isinstance(value, list) else key
            if isinstance(item, BaseModel):
                found += _negative_betas(item, f"{label}.")
            elif (is_beta or _beta_list(field)) and isinstance(item, float | int) and item < 0:
                found.append((label, float(item)))
    return found


def _beta_list(field) -> bool:
    """A ``list[Beta]`` or ``Beta | list[Beta]`` field (its items carry the marker)."""
    def marked(annotation) -> bool:
        if any(isinstance(item, _BetaMarker) for item in getattr(annotation, "__metadata__", ())):
            return True
        return any(marked(argument) for argument in typing.get_args(annotation))
    return marked(field.annotation)


# --- the keys every pipeline shares (conf/base.yaml) ----------------------------------------------


class Paths(Schema):
    outputs: str


class Base(Schema):
    """conf/base.yaml: every pipeline's schema extends it."""

    seed: int = Field(ge=0)
    n_jobs: Literal[-1] | Annotated[int, Field(ge=1)]  # -1: every core
    progress: bool = True
    paths: Paths
    allow_negative_beta: bool = False  # anti-rational humans (a negative Beta) on purpose
    allow_large: bool = False  # past the resource estimate's bounds (resources.py)

    @model_validator(mode="after")
    def _betas_not_negative(self):
        if not self.allow_negative_beta:
            for key, value in _negative_betas(self):
                raise ConfigError(f"{key}: got {value}; allowed: a beta >= 0 (or set "
                                  "allow_negative_beta=true for an anti-rational human)")
        return self

    @model_validator(mode="after")
    def _outputs_is_a_directory(self):
        check_writable_folder("paths.outputs", self.paths.outputs)
        return self


def check_writable_folder(key: str, folder: str) -> None:
    """ConfigError naming ``key`` when ``folder`` cannot be created and written (empty, below
    a file, on a read-only file system, without permission)."""
    problem = unwritable(folder) if folder.strip() else "empty"
    if problem:
        raise ConfigError(f"{key}: got {describe(folder)} ({problem}); allowed: a directory path "
                          "that can be written")
