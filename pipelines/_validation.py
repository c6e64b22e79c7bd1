"""Config validation: every pipeline checks its config before doing any work.

Each helper takes the config (an OmegaConf ``DictConfig`` or any nested mapping) and a dotted
key such as ``"reward_space.count"`` or ``"choice_sets[1].kind"``; it returns the value when it
is valid and otherwise raises :class:`ConfigError` with a one-line message of the form
``"<key>: <what is wrong>; allowed: <what is allowed>"``. The pipeline entry turns that into
``error: <message>`` on stderr and exit code 2, with nothing written.
"""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, ListConfig, OmegaConf

BASE_KEYS = ("seed", "n_jobs", "progress", "paths")
"""The top-level keys of conf/base.yaml, which every primary config has."""

_KEY_PART = re.compile(r"([^.\[\]]+)|\[(\d+)\]")
_MISSING = object()


class ConfigError(ValueError):
    """An invalid config value: the message names the key, what is wrong, and what is allowed."""


def _split_key(key: str) -> list[str | int]:
    parts: list[str | int] = []
    for name, index in _KEY_PART.findall(key):
        if index:
            parts.append(int(index))
        elif name.isdigit():
            parts.append(int(name))
        else:
            parts.append(name)
    return parts


def _is_mapping(node: Any) -> bool:
    return isinstance(node, DictConfig | Mapping)


def _is_sequence(node: Any) -> bool:
    return isinstance(node, ListConfig) or (
        isinstance(node, Sequence) and not isinstance(node, str | bytes)
    )


def lookup(cfg: Any, key: str, default: Any = _MISSING) -> Any:
    """Return the value at a dotted ``key`` (``"a.b"``, ``"a[0].b"`` or ``"a.0.b"``).

    Raises ConfigError naming the key when it is missing and no ``default`` is given.
    """
    node = cfg
    for part in _split_key(key):
        if isinstance(part, int) and _is_sequence(node) and part < len(node):
            node = node[part]
        elif isinstance(part, str) and _is_mapping(node) and part in node:
            node = node[part]
        elif default is not _MISSING:
            return default
        else:
            raise ConfigError(f"{key}: missing; allowed: a value must be given")
    return _plain(node)


def _plain(node: Any) -> Any:
    if isinstance(node, DictConfig | ListConfig):
        return OmegaConf.to_container(node, resolve=True)
    return node


def _describe(value: Any) -> str:
    return repr(value) if not isinstance(value, str) else f"'{value}'"


def _is_int(value: Any) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _is_real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def require_int(cfg: Any, key: str, *, minimum: int | None = None) -> int:
    """An integer, optionally at least ``minimum``."""
    value = lookup(cfg, key)
    allowed = "an integer" if minimum is None else f"an integer >= {minimum}"
    if not _is_int(value) or (minimum is not None and value < minimum):
        raise ConfigError(f"{key}: got {_describe(value)}; allowed: {allowed}")
    return int(value)


def require_positive_int(cfg: Any, key: str) -> int:
    """An integer >= 1 (a count or a size)."""
    return require_int(cfg, key, minimum=1)


def require_non_negative_int(cfg: Any, key: str) -> int:
    """An integer >= 0."""
    return require_int(cfg, key, minimum=0)


def require_number(cfg: Any, key: str) -> float:
    """A finite real number."""
    value = lookup(cfg, key)
    if not _is_real(value) or not math.isfinite(value):
        raise ConfigError(f"{key}: got {_describe(value)}; allowed: a finite number")
    return float(value)


def require_positive(cfg: Any, key: str) -> float:
    """A finite real number > 0."""
    value = lookup(cfg, key)
    if not _is_real(value) or not math.isfinite(value) or value <= 0:
        raise ConfigError(f"{key}: got {_describe(value)}; allowed: a finite number > 0")
    return float(value)


def require_range(
    cfg: Any, key: str, low: float, high: float, *, inclusive: bool = True
) -> float:
    """A real number in ``[low, high]`` (or ``(low, high)`` when ``inclusive`` is False)."""
    value = lookup(cfg, key)
    inside = _is_real(value) and (
        low <= value <= high if inclusive else low < value < high
    )
    if not inside:
        interval = f"[{low}, {high}]" if inclusive else f"({low}, {high})"
        raise ConfigError(f"{key}: got {_describe(value)}; allowed: a number in {interval}")
    return float(value)


def require_non_empty(cfg: Any, key: str) -> list | dict | str:
    """A non-empty list, mapping or string."""
    value = lookup(cfg, key)
    if not isinstance(value, list | tuple | dict | str) or len(value) == 0:
        raise ConfigError(f"{key}: got {_describe(value)}; allowed: a non-empty list")
    return value


def require_one_of(cfg: Any, key: str, allowed: Iterable[Any]) -> Any:
    """One of the ``allowed`` values (an environment name, a feedback type, ...)."""
    allowed = list(allowed)
    value = lookup(cfg, key)
    if value not in allowed:
        options = ", ".join(str(option) for option in allowed)
        raise ConfigError(f"{key}: got {_describe(value)}; allowed: one of {options}")
    return value


def require_keys(
    cfg: Any,
    section: str,
    allowed_keys: Iterable[str],
    *,
    required: Iterable[str] = (),
) -> dict:
    """A mapping whose keys are all in ``allowed_keys`` (catches typos) and include ``required``.

    ``section`` is the dotted key of the mapping; ``""`` means the top level of ``cfg``.
    """
    allowed_keys = list(allowed_keys)
    value = _plain(cfg) if section == "" else lookup(cfg, section)
    label = section or "config"
    if not isinstance(value, dict):
        raise ConfigError(f"{label}: got {_describe(value)}; allowed: a mapping")
    options = ", ".join(allowed_keys)
    for name in value:
        if name not in allowed_keys:
            key = f"{section}.{name}" if section else str(name)
            raise ConfigError(f"{key}: unknown key; allowed: {options}")
    for name in required:
        if name not in value:
            key = f"{section}.{name}" if section else name
            raise ConfigError(f"{key}: missing; allowed: a value must be given")
    return value


def require_numbers(cfg: Any, key: str, *, non_empty: bool = True) -> list[float]:
    """A list of finite numbers (a beta grid, an eps list, ...)."""
    value = lookup(cfg, key)
    if (
        not isinstance(value, list | tuple)
        or (non_empty and len(value) == 0)
        or not all(_is_real(item) and math.isfinite(item) for item in value)
    ):
        raise ConfigError(
            f"{key}: got {_describe(value)}; allowed: a non-empty list of finite numbers"
        )
    return [float(item) for item in value]


def validate_base(cfg: Any) -> None:
    """The keys every pipeline shares (conf/base.yaml): seed, n_jobs, paths.outputs."""
    require_non_negative_int(cfg, "seed")
    n_jobs = lookup(cfg, "n_jobs")
    if not _is_int(n_jobs) or (n_jobs < 1 and n_jobs != -1):
        raise ConfigError(f"n_jobs: got {_describe(n_jobs)}; allowed: an integer >= 1, or -1")
    outputs = lookup(cfg, "paths.outputs")
    if not isinstance(outputs, str) or not outputs.strip():
        raise ConfigError(f"paths.outputs: got {_describe(outputs)}; allowed: a directory path")
    existing = Path(outputs).absolute()
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise ConfigError(f"paths.outputs: got {_describe(outputs)}, but {existing} is a file; "
                          "allowed: a directory path")
    progress = lookup(cfg, "progress", default=True)
    if not isinstance(progress, bool):
        raise ConfigError(f"progress: got {_describe(progress)}; allowed: true or false")
