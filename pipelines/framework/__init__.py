"""The pipeline framework: what a figure imports, and nothing a figure needs lies elsewhere.

A figure is a module (or a package) of ``pipelines/`` that defines ``FIGURE``, ``Config``,
``validate``, ``estimate``, ``run``, ``plot`` and ``claims``, its entry in the figure registry
(``GROUP``, optionally ``STEPS`` and ``KNOWN_FAILURES``), and ``main = hydra_entry(...)``;
docs/howto/add-a-figure.md walks through one. Its imports come from here:

Config schemas (:mod:`~pipelines.framework.validation`)
    :class:`Base` (the keys every config has), :class:`Schema` (a node), :class:`Group` (an
    option of a config group), :data:`Beta` (a rationality coefficient), :data:`BETA_MAX`,
    :func:`validator`, :func:`check`, :func:`checked_by`, :func:`at_most`, :func:`ordered`,
    :func:`distinct`, :func:`exactly`, :func:`library_default` (a default from the library's
    signature), :func:`library_checked` (a range from the library's check),
    :func:`library_error`, :class:`ConfigError`, :data:`CONF_DIR`.
Resources (:mod:`~pipelines.framework.resources`)
    :class:`Resources`, what a figure's ``estimate(config)`` returns; :func:`check_resources`.
Tasks (:mod:`~pipelines.framework.runner`, :mod:`~pipelines.framework.cache`)
    :func:`run_tasks` (parallel, seeded, cached, resumable), :func:`task_hash`.
Config access (:mod:`~pipelines.framework.config`)
    :func:`lookup`, :func:`plain_config`.
Claims (:mod:`~pipelines.framework.claims`)
    :class:`Claim`, :func:`verdict`, :class:`Margin` and :func:`margins_of` (what a
    verdict compared), :func:`noise_undefined`, :func:`too_few`, :data:`MIN_SAMPLES`; the
    statistics they rest on are :mod:`rrc.stats`'.
Tables (:mod:`~pipelines.framework.summary`, :mod:`~pipelines.framework.files`)
    :func:`summarize`, :func:`read_csv`, :func:`write_csv_atomic`, :func:`write_text_atomic`.
The entry (:mod:`~pipelines.framework.entry`)
    :func:`hydra_entry`, :func:`execute`.
Imports at first use (:mod:`~pipelines.framework.lazymodule`)
    :func:`lazy` (``pd = lazy("pandas")``).
The figure registry (:mod:`~pipelines.framework.registry`)
    :func:`figures`, :func:`figure`, :func:`group`: each figure's ``make`` group, steps and known
    failures, read from its module.

The modules below these names are public too, for the commands around the figures
(``pipelines.aggregate``, ``pipelines.verify``, ``pipelines.run_steps``, ...):
:mod:`~pipelines.framework.outputs` (results, figures, claims.csv),
:mod:`~pipelines.framework.overrides` (command lines composed before Hydra starts),
:mod:`~pipelines.framework.workers` (joblib's workers die with their parent),
:mod:`~pipelines.framework.pass_rates` (the claims' pass rates over seeds and settings),
:mod:`~pipelines.framework.signals` (SIGTERM as Ctrl-C) and
:mod:`~pipelines.framework.files` (atomic writes, refused writes as one line).

Each name is imported from its module at its first use (PEP 562), so that importing one module
of the framework (the registry, the files) does not import them all.
"""

from __future__ import annotations

import importlib
from typing import Any

_MODULES = {
    "validation": ("BETA_MAX", "CONF_DIR", "Base", "Beta", "ConfigError", "Group", "Schema",
                   "at_most", "check", "checked_by", "distinct", "exactly", "library_checked",
                   "library_default", "library_error", "ordered", "validator"),
    "resources": ("Resources", "check_resources"),
    "runner": ("run_tasks",),
    "cache": ("task_hash",),
    "config": ("lookup", "plain_config"),
    "claims": ("Claim", "MIN_SAMPLES", "Margin", "margins_of", "noise_undefined", "too_few",
               "verdict"),
    "summary": ("summarize",),
    "files": ("read_csv", "write_csv_atomic", "write_text_atomic"),
    "entry": ("execute", "hydra_entry"),
    "registry": ("figure", "figures", "group"),
    "lazymodule": ("lazy",),
}
_HOME = {name: module for module, names in _MODULES.items() for name in names}

__all__ = sorted(_HOME)


def __getattr__(name: str) -> Any:
    if name not in _HOME:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_HOME[name]}"), name)
    globals()[name] = value  # later lookups are plain
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))

