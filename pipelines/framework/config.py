"""A config as plain values: the validated model or the composed config, and a key in it."""

from __future__ import annotations

import re
from typing import Any

from omegaconf import DictConfig, ListConfig, OmegaConf
from pydantic import BaseModel

from pipelines.framework.validation import ConfigError

_MISSING = object()


def lookup(cfg: Any, key: str, default: Any = _MISSING, *, plain: bool = True) -> Any:
    """The value at a dotted ``key`` (``"a.b"``, ``"a[0].b"``), a plain container unless
    ``plain=False``; ConfigError naming the key when it is missing and no ``default`` given."""
    node = cfg
    for name, index in re.findall(r"([^.\[\]]+)|\[(\d+)\]", key):
        if isinstance(node, ListConfig | list) and index and int(index) < len(node):
            node = node[int(index)]
        elif isinstance(node, DictConfig | dict) and name and name in node:
            node = node[name]
        elif default is not _MISSING:
            return default
        else:
            raise ConfigError(f"{key}: missing; allowed: a value must be given")
    return plain_config(node) if plain else node


def plain_config(cfg: Any) -> Any:
    """The config as plain Python containers: a validated config model's content (its group
    options with their ``_target_``), or a composed config with its interpolations resolved."""
    if isinstance(cfg, BaseModel):
        return cfg.model_dump(mode="json", by_alias=True)
    if isinstance(cfg, DictConfig | ListConfig):
        return OmegaConf.to_container(cfg, resolve=True)
    return cfg

