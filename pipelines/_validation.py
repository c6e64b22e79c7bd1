"""Config schemas: typed dataclasses, checked in one place, with one-line errors.

A pipeline declares its config as a dataclass ``Config`` (an OmegaConf structured config,
registered in Hydra's ConfigStore by :func:`register`); :func:`check` merges the composed
config into it, so OmegaConf rejects an unknown key, a value of the wrong type or a missing
one, and then checks the ranges declared next to each field with :func:`at_least`, :func:`number`,
:func:`one_of` and :func:`numbers`. Only what a field cannot say (one key against another)
is written by hand, in the pipeline's ``validate``, after ``check``.

Every error is a :class:`ConfigError` with a one-line message of the form
``"<key>: <what is wrong>; allowed: <what is allowed>"``; the pipeline entry turns it into
``error: <message>`` on stderr and exit code 2, with nothing written. A key renamed when the
figures were given one vocabulary (:data:`RENAMED`, docs/CONFIG.md) is named with its new name.
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
import typing
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, ListConfig, OmegaConf
from omegaconf.errors import ConfigKeyError, OmegaConfBaseException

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
}
"""Old key -> its new name: one name for one idea across the figures (docs/CONFIG.md)."""

_MISSING = object()


class ConfigError(ValueError):
    """An invalid config value: the message names the key, what is wrong, and what is allowed."""


# --- fields with a declared range ----------------------------------------------------------------

def at_least(minimum: int = 1, default: Any = MISSING) -> Any:
    """An integer field >= ``minimum``."""
    return dataclasses.field(default=default, metadata={"min": minimum})


def number(low: float = -math.inf, high: float = math.inf, *, open: bool = False,
           default: Any = MISSING) -> Any:
    """A finite number field in ``[low, high]`` (``(low, high)`` when ``open``)."""
    return dataclasses.field(default=default, metadata={"range": (low, high, open)})


def one_of(*options: str, default: Any = MISSING) -> Any:
    """A string field, one of ``options``."""
    return dataclasses.field(default=default, metadata={"options": options})


def numbers(length: int | None = None, default: Any = MISSING) -> Any:
    """A non-empty list of finite numbers (of ``length`` when given)."""
    if isinstance(default, list):
        return dataclasses.field(default_factory=lambda: list(default),
                                 metadata={"length": length})
    return dataclasses.field(default=default, metadata={"length": length})


def _range_text(low: float, high: float, open_: bool) -> str:
    if math.isinf(high) and math.isinf(low):
        return "a finite number"
    if math.isinf(high):
        return f"a finite number {'>' if open_ else '>='} {low:g}"
    brackets = "()" if open_ else "[]"
    return f"a number in {brackets[0]}{low:g}, {high:g}{brackets[1]}"


def _field_problem(metadata, value) -> str | None:
    """What is allowed, when ``value`` breaks the field's declared range; else None."""
    if value is None:
        return None
    if "min" in metadata and value < metadata["min"]:
        return f"an integer >= {metadata['min']}"
    if "range" in metadata:
        low, high, open_ = metadata["range"]
        inside = low < value < high if open_ else low <= value <= high
        if not (inside and math.isfinite(value)):
            return _range_text(low, high, open_)
    if "options" in metadata and value not in metadata["options"]:
        return f"one of {', '.join(metadata['options'])}"
    if "length" in metadata:
        length = metadata["length"]
        if not value or not all(math.isfinite(item) for item in value):
            return "a non-empty list of finite numbers"
        if length is not None and len(value) != length:
            return f"exactly {length} numbers"
    return None


def options(targets: dict[str, type], *, by: str = "_target_", each: bool = False,
            default: Any = MISSING) -> Any:
    """A field holding an option of a config group (a list or mapping of them when ``each``):
    its ``by`` key (``_target_``, or e.g. ``kind``) picks its schema among ``targets``."""
    return dataclasses.field(default=default,
                             metadata={"targets": targets, "by": by, "each": each})


def check_options(node: Any, targets: dict[str, type], key: str, by: str = "_target_") -> None:
    """``node`` against the schema its ``by`` key picks among ``targets``."""
    chosen = node.get(by) if isinstance(node, DictConfig | dict) else None
    if chosen not in targets:
        raise ConfigError(f"{_join(key, by)}: got {describe(chosen)}; allowed: one of "
                          f"{', '.join(targets)}")
    _check_node(node, targets[chosen], key)


def _check_field_options(value: Any, metadata: dict, key: str) -> None:
    if not metadata["each"]:
        check_options(value, metadata["targets"], key, metadata["by"])
        return
    if isinstance(value, DictConfig | dict) and value:
        for name, item in value.items():
            check_options(item, metadata["targets"], _join(key, name), metadata["by"])
        return
    if not isinstance(value, ListConfig | list) or len(value) == 0:
        raise ConfigError(f"{key}: got {describe(value)}; allowed: a non-empty list")
    for index, item in enumerate(value):
        check_options(item, metadata["targets"], _join(key, index), metadata["by"])


# --- checking ------------------------------------------------------------------------------------

def describe(value: Any) -> str:
    if isinstance(value, DictConfig | ListConfig):
        value = OmegaConf.to_container(value, resolve=True)
    return f"'{value}'" if isinstance(value, str) else repr(value)


def _join(prefix: str, key: Any) -> str:
    if isinstance(key, int):
        return f"{prefix}[{key}]"
    return f"{prefix}.{key}" if prefix else str(key)


def _kind(annotation: Any) -> str:
    origin = typing.get_origin(_unwrap_optional(annotation)) or _unwrap_optional(annotation)
    return {int: "an integer", float: "a number", bool: "true or false", str: "a string",
            list: "a list", dict: "a mapping"}.get(origin, "a mapping")


def _unwrap_optional(annotation: Any) -> Any:
    """``X`` of ``X | None``."""
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return next(a for a in typing.get_args(annotation) if a is not type(None))
    return annotation


def renamed(key: str) -> str | None:
    """The one-line error for an old name (``key`` or a key below one), else None."""
    parts = re.sub(r"\[\d+\]", "", key).split(".")
    for end in range(len(parts), 0, -1):
        old = ".".join(parts[:end])
        if old in RENAMED:
            return f"{old}: renamed; allowed: {RENAMED[old]} (docs/CONFIG.md)"
    return None


def unknown_key(key: str, allowed: str) -> str:
    """The message for a key the config does not have (naming the new name of an old one)."""
    return renamed(key) or f"{key}: unknown key; allowed: {allowed}"


def _schema_at(schema: type, path: list[Any]) -> Any:
    """The annotation found by following ``path`` (keys and indices) down from ``schema``."""
    annotation: Any = schema
    for part in path:
        annotation = _unwrap_optional(annotation)
        if dataclasses.is_dataclass(annotation):
            annotation = typing.get_type_hints(annotation).get(part, Any)
        elif typing.get_args(annotation):
            annotation = typing.get_args(annotation)[-1]
        else:
            return Any
    return annotation


def _path(full_key: str) -> list[Any]:
    return [int(index) if index else name
            for name, index in re.findall(r"([^.\[\]]+)|\[(\d+)\]", full_key)]


def _message(error: OmegaConfBaseException, schema: type, prefix: str, node: Any) -> str:
    full_key = str(getattr(error, "full_key", "") or "")
    key = _join(prefix, full_key) if full_key else (prefix or "config")
    if full_key.startswith("["):
        key = prefix + full_key
    path = _path(full_key)
    if isinstance(error, ConfigKeyError) or "not in" in str(error):
        parent = getattr(error, "object_type", None)
        parent = parent if dataclasses.is_dataclass(parent) else _schema_at(schema, path[:-1])
        parent = _unwrap_optional(parent)
        names = [f.name for f in dataclasses.fields(parent)] if dataclasses.is_dataclass(
            parent) else []
        return unknown_key(key, ", ".join(names))
    value = OmegaConf.select(node, full_key, default=None) if full_key else node
    value = getattr(error, "value", None) if value is None else value
    return f"{key}: got {describe(value)}; allowed: {_kind(_schema_at(schema, path))}"


def _walk(node: Any, schema: Any, key: str) -> None:
    """Missing values and declared ranges, field by field, in declaration order."""
    schema = _unwrap_optional(schema)
    if node is None:
        return
    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        for spec in dataclasses.fields(schema):
            here = _join(key, spec.name)
            if OmegaConf.is_missing(node, spec.name):
                raise ConfigError(f"{here}: missing; allowed: a value must be given")
            value = node[spec.name]
            if "targets" in spec.metadata:
                if value is not None:
                    _check_field_options(value, spec.metadata, here)
                continue
            plain = OmegaConf.to_container(value) if isinstance(value, DictConfig | ListConfig) \
                else value
            if "options" in spec.metadata and isinstance(plain, list):  # a list of options
                if not plain:
                    raise ConfigError(f"{here}: got []; allowed: a non-empty list")
                items = [(_join(here, index), item) for index, item in enumerate(plain)]
            else:
                items = [(here, plain)]
            for where, item in items:
                allowed = _field_problem(spec.metadata, item)
                if allowed:
                    raise ConfigError(f"{where}: got {describe(item)}; allowed: {allowed}")
            _walk(value, hints[spec.name], here)
    elif isinstance(node, ListConfig) and typing.get_args(schema):
        for index in range(len(node)):
            _walk(node[index], typing.get_args(schema)[-1], _join(key, index))
    elif isinstance(node, DictConfig) and typing.get_args(schema):
        for name in node:
            _walk(node[name], typing.get_args(schema)[-1], _join(key, name))


def _check_raw(node: Any, schema: Any, key: str) -> None:
    """What OmegaConf's merge would let through or misplace: a string for a boolean (it reads
    "yes" as true), and the items of a list of dataclasses, checked one by one so that an error
    names the item's index (OmegaConf merges a list's items without their place)."""
    if not (dataclasses.is_dataclass(schema) and isinstance(node, DictConfig | dict)):
        return
    for name, annotation in typing.get_type_hints(schema).items():
        if name not in node:
            continue
        item, value = _unwrap_optional(annotation), node[name]
        arguments = typing.get_args(item)
        here = _join(key, name)
        if item is bool and value is not None and not isinstance(value, bool):
            raise ConfigError(f"{here}: got {describe(value)}; allowed: true or false")
        if dataclasses.is_dataclass(item):
            _check_raw(value, item, here)
        elif typing.get_origin(item) is list and arguments and dataclasses.is_dataclass(
                arguments[0]) and isinstance(value, ListConfig | list):
            for index, element in enumerate(value):
                _check_node(element, arguments[0], _join(here, index))


def check(cfg: Any, schema: type, key: str = "") -> DictConfig:
    """The config (or its node at ``key``) merged into ``schema``, every field checked.

    Raises ConfigError (one line) on an unknown key, a wrong type, a missing value or a value
    outside its field's declared range. Returns the typed config (checking only: pipelines
    read the composed config).
    """
    if key == "" and "hydra" in cfg:  # a config composed with its hydra node
        return _check_node({name: lookup(cfg, name) for name in cfg if name != "hydra"},
                           schema, key)
    return _check_node(lookup(cfg, key), schema, key)  # resolved: a node checks on its own


def _check_node(node: Any, schema: type, key: str) -> DictConfig:
    _check_raw(node, schema, key)
    if isinstance(node, dict | list):
        node = OmegaConf.create(node)  # OmegaConf reports errors of its own nodes only
    try:
        typed = OmegaConf.merge(OmegaConf.structured(schema), node)
    except OmegaConfBaseException as error:
        raise ConfigError(_message(error, schema, key, node)) from None
    _walk(typed, schema, key)
    return typed


def register(name: str, schema: type) -> type:
    """Store ``schema`` in Hydra's ConfigStore as ``schema/<name>`` and return it (checking
    happens in :func:`check`, after composition, so that an error in a file, a preset or an
    override has the same one-line form)."""
    ConfigStore.instance().store(group="schema", name=name, node=schema)
    return schema


# --- reading -------------------------------------------------------------------------------------

def lookup(cfg: Any, key: str, default: Any = _MISSING, *, plain: bool = True) -> Any:
    """The value at a dotted ``key`` (``"a.b"``, ``"a[0].b"``), a plain container unless
    ``plain=False``; ConfigError naming the key when it is missing and no ``default`` given."""
    node = cfg
    for part in _path(key):
        if isinstance(node, ListConfig | list) and isinstance(part, int) and part < len(node):
            node = node[part]
        elif isinstance(node, DictConfig | dict) and str(part) in node:
            node = node[str(part)]
        elif default is not _MISSING:
            return default
        else:
            raise ConfigError(f"{key}: missing; allowed: a value must be given")
    if plain and isinstance(node, DictConfig | ListConfig):
        return OmegaConf.to_container(node, resolve=True)
    return node


# --- the keys every pipeline shares (conf/base.yaml) ----------------------------------------------

@dataclasses.dataclass
class Paths:
    outputs: str = MISSING


@dataclasses.dataclass
class Base:
    """conf/base.yaml: every pipeline's schema extends it."""

    seed: int = at_least(0)
    n_jobs: int = MISSING
    progress: bool = True
    paths: Paths = dataclasses.field(default_factory=Paths)


BASE_KEYS = ("seed", "n_jobs", "progress", "paths")


def validate_base(cfg: Any) -> None:
    """The keys every pipeline shares (conf/base.yaml): seed, n_jobs, progress, paths.outputs."""
    check({name: lookup(cfg, name) for name in BASE_KEYS if name in cfg}, Base)
    n_jobs = lookup(cfg, "n_jobs")
    if n_jobs < 1 and n_jobs != -1:
        raise ConfigError(f"n_jobs: got {n_jobs}; allowed: an integer >= 1, or -1")
    outputs = lookup(cfg, "paths.outputs")
    existing = Path(outputs).absolute()
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not outputs.strip() or not existing.is_dir():
        raise ConfigError(f"paths.outputs: got {describe(outputs)}; allowed: a directory path")
