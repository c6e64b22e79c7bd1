"""A resource estimate before any work: peak memory and work, from the validated config alone.

Every pipeline defines ``estimate(config) -> Resources``: its peak memory in bytes and its work
(the element operations of its dominant loops, a unit proportional to time), both rough (within
a small factor: the dominant terms of the code, not a measurement) and computed from the keys
alone, in microseconds. Before the first job starts, :func:`check_resources` stops a run

- that would need more memory than the machine has available,
- whose work is more than :data:`WORK_BOUND` times the work of the pipeline's paper config
  (``conf/<pipeline>.yaml`` as it is), or
- one of whose sizes is more than :data:`WORK_BOUND` times the paper config's,

with one line naming the estimate, the key to lower (of the sizes, the one whose value grew most
against the paper config's) and the override ``allow_large=true`` for a run that is meant to be
that large.

The sizes derive from the schemas: every integer key of the validated config (a count of
rewards, worlds, choices, events, a grid's points, a cap on batches ...) is a size, unless it is
declared here as none (:data:`NOT_SIZES`, with the reason), and so is each of the estimate's
keys (a list's length counts there). A key added to a schema is thus bounded without a word
about it in the pipeline's ``estimate``; ``tests/test_reliability_resources.py`` puts every
scalar key of every pipeline at 1000 x + 1 its paper value and expects a refusal.

:func:`check_jobs` validates every job of a command line (each sweep point of ``-m``) and
checks its resources before the first job starts; a sweep first prints how many jobs it has,
then its progress.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

from pipelines.framework.overrides import expand_sweep, job_configs
from pipelines.framework.validation import ConfigError

WORK_BOUND = 1000.0
"""A run may do at most this many times the work of the paper's sizes, unless
``allow_large=true``."""

_GIB = 2.0**30


@dataclass(frozen=True)
class Resources:
    """A run's estimated peak memory (bytes) and work (element operations), and the keys the
    estimate depends on (dotted, in the config's vocabulary: the candidates to lower)."""

    memory: float
    work: float
    keys: Sequence[str]


def available_memory() -> float:
    """The memory available to a new process, in bytes (``MemAvailable`` of /proc/meminfo, else
    the physical memory)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as info:
            for line in info:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


def _value(config, key: str) -> float:
    """A key's size: a number, a list's length (a grid, a list of settings), 1 when absent."""
    node = config
    for name in key.split("."):
        if isinstance(node, list | tuple) and name.isdigit():  # an item of a list
            node = node[int(name)] if int(name) < len(node) else None
        else:
            node = getattr(node, name, None)
        if node is None:
            return 1.0
    if isinstance(node, list | tuple | dict):
        return float(max(1, len(node)))
    return float(abs(node)) if isinstance(node, int | float) and not isinstance(node, bool) else 1.0


NOT_SIZES: dict[str, str] = {
    "seed": "the seed of the run's random streams",
    "env.seed": "the seed the worlds are drawn with",
    "n_jobs": "the workers, checked against the memory by each estimate",
}
"""Integer keys that size no work or memory, each with the reason (dotted, as in a config)."""


def _integer_leaves(node: Any, prefix: str = "") -> Iterator[tuple[str, int]]:
    if isinstance(node, dict):
        for name, value in node.items():
            yield from _integer_leaves(value, f"{prefix}.{name}" if prefix else str(name))
    elif isinstance(node, list | tuple):
        for index, value in enumerate(node):
            yield from _integer_leaves(value, f"{prefix}.{index}")
    elif isinstance(node, int) and not isinstance(node, bool):
        yield prefix, node


def schema_sizes(config) -> dict[str, int]:
    """Every size of a validated config: its integer keys (dotted, below group options too, and
    inside lists with the item's index: ``choice_sets.0.count``) but those of
    :data:`NOT_SIZES` (an item's key counts by its field, ``choice_sets.*.count``)."""
    dump = config.model_dump(mode="python") if hasattr(config, "model_dump") else config
    return {key: value for key, value in _integer_leaves(dump)
            if key not in NOT_SIZES and _field(key) not in NOT_SIZES
            and not key.startswith("paths.")}


def _field(key: str) -> str:
    """A key with the indices of its list items as ``*``: ``choice_sets.0.count`` ->
    ``choice_sets.*.count``."""
    return ".".join("*" if name.isdigit() else name for name in key.split("."))


def _grown(config, paper, key: str, sizes: dict, paper_sizes: dict) -> float:
    """How many times the paper config's value ``key`` has (a size the paper config does not
    have, of another group option, counts as not grown)."""
    if key in sizes:
        reference = paper_sizes.get(key)
        if reference is None and _field(key) != key:
            # an item of a list: against the paper's largest value of that field, whatever
            # the lists' lengths
            same = [abs(value) for name, value in paper_sizes.items()
                    if _field(name) == _field(key)]
            reference = max(same) if same else None
        return 0.0 if reference is None else abs(sizes[key]) / max(abs(reference), 1)
    return _value(config, key) / max(_value(paper, key), 1e-300)


def key_to_lower(config, paper, keys: Sequence[str]) -> str:
    """Of ``keys``, the one whose value grew most against the paper config's."""
    return max(keys, key=lambda key: _value(config, key) / max(_value(paper, key), 1e-300))


def _size(value: float) -> str:
    return f"{value / _GIB:.3g} GiB" if value >= 0.01 * _GIB else f"{value / 2**20:.3g} MiB"


def check_resources(config, estimate, paper) -> Resources:
    """Stop (ConfigError, one line) a run too large for the machine or for the bound.

    Parameters
    ----------
    config : the validated config of the run
    estimate : callable, ``estimate(config) -> Resources``
    paper : the validated paper config of the same pipeline
    """
    needed, reference = estimate(config), _paper_estimate(estimate, paper)
    if getattr(config, "allow_large", False):
        return needed
    available = available_memory()
    ratio = needed.work / max(reference.work, 1.0)
    problems = []
    if needed.memory > available:
        problems.append(f"about {_size(needed.memory)} of memory, more than the "
                        f"{_size(available)} available")
    if ratio > WORK_BOUND:
        problems.append(f"about {ratio:.3g} x the work of the paper's sizes (bound "
                        f"{WORK_BOUND:g} x)")
    sizes, paper_sizes = schema_sizes(config), _paper_sizes(paper)
    keys = list(dict.fromkeys([*needed.keys, *sizes]))
    key = max(keys, key=lambda name: _grown(config, paper, name, sizes, paper_sizes))
    grown = _grown(config, paper, key, sizes, paper_sizes)
    if grown > WORK_BOUND:
        problems.append(f"{key} at {grown:.3g} x the paper's ({_value(paper, key):g}; bound "
                        f"{WORK_BOUND:g} x)")
    if problems:
        raise ConfigError(f"{key}: the run would need {' and '.join(problems)}; allowed: a "
                          f"smaller {key}, or allow_large=true to run it anyway")
    return needed


_PAPER_ESTIMATES: dict[tuple, Resources] = {}
_PAPER_SIZES: dict[str, dict[str, int]] = {}


def _paper_sizes(paper) -> dict[str, int]:
    key = paper.model_dump_json()
    if key not in _PAPER_SIZES:
        _PAPER_SIZES[key] = schema_sizes(paper)
    return _PAPER_SIZES[key]


def _paper_estimate(estimate, paper) -> Resources:
    """The paper config's estimate, computed once per process and pipeline."""
    key = (estimate, paper.model_dump_json())
    if key not in _PAPER_ESTIMATES:
        _PAPER_ESTIMATES[key] = estimate(paper)
    return _PAPER_ESTIMATES[key]


# --- every job of a command line, before the first starts ------------------------------------

_MULTIRUN_FLAGS = ("-m", "--multirun")
PROGRESS_SECONDS = 10.0
"""A sweep's validation prints its progress at most this often (and at its end)."""
REPORTED_SWEEP = 20
"""A sweep of more jobs than this (4 s of validation and more) prints its total and progress;
a smaller one is validated quietly, so that its error is the one line on stderr."""


def _jobs(config_dir: Path, config_name: str, arguments: list[str]) -> Iterator[Any]:
    """The composed config of each job; a sweep's jobs one at a time and, for a sweep of more
    than :data:`REPORTED_SWEEP` jobs, its total printed first and its progress every
    :data:`PROGRESS_SECONDS` (validating a job takes a fifth of a second: a sweep of 10^5
    seeds is hours of it)."""
    overrides = [argument for argument in arguments if argument not in _MULTIRUN_FLAGS]
    if len(overrides) == len(arguments) or any(argument.startswith("-") for argument in
                                               overrides):
        yield from job_configs(config_dir, config_name, arguments)  # a run, or Hydra's flags
        return
    try:
        sweep = expand_sweep(config_dir, overrides)  # a malformed override: ConfigError
    except ValueError:  # a sweep this cannot expand: Hydra's to check
        return
    total, last = len(sweep), time.monotonic()
    reported = total > REPORTED_SWEEP
    if reported:
        print(f"validating the {total} jobs of the sweep before the first starts",
              file=sys.stderr, flush=True)
    for done, job in enumerate(sweep, start=1):
        yield from job_configs(config_dir, config_name, ["-m", *job])
        if reported and (time.monotonic() - last >= PROGRESS_SECONDS or done == total):
            print(f"validated {done} of {total} jobs", file=sys.stderr, flush=True)
            last = time.monotonic()


def paths_only(arguments: list[str]) -> list[str]:
    """The overrides that keep the paper config valid where the run is: the outputs folder."""
    return [argument for argument in arguments if argument.lstrip("+").startswith("paths.")]


def check_jobs(config_dir: Path, config_name: str, arguments: list[str],
               load: Callable[[], ModuleType]) -> None:
    """Validate every job of the command line ``arguments`` with the pipeline module ``load()``
    returns, and check its resources against the paper config's (:func:`check_resources`);
    ConfigError (one line) on the first job that fails. A large sweep prints its number of
    jobs before validating them, then its progress (stderr)."""
    module, paper = None, None
    for cfg in _jobs(config_dir, config_name, arguments):
        module = module or load()
        config = module.validate(cfg)
        estimate = getattr(module, "estimate", None)
        if estimate is not None:  # too large for the machine or the bound: stop here
            paper = paper or module.validate(
                next(iter(job_configs(config_dir, config_name, paths_only(arguments)))))
            check_resources(config, estimate, paper)
