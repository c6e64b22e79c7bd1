"""A resource estimate before any work: peak memory and work, from the validated config alone.

Every pipeline defines ``estimate(config) -> Resources``: its peak memory in bytes and its work
(the element operations of its dominant loops, a unit proportional to time), both rough (within
a small factor: the dominant terms of the code, not a measurement) and computed from the keys
alone, in microseconds. Before the first job starts, :func:`check_resources` stops a run

- that would need more memory than the machine has available,
- whose work is more than :data:`WORK_BOUND` times the work of the pipeline's paper config
  (``conf/<pipeline>.yaml`` as it is), or
- one of whose sizes (the estimate's keys) is more than :data:`WORK_BOUND` times the paper
  config's,

with one line naming the estimate, the key to lower (of the estimate's keys, the one whose value
grew most against the paper config's) and the override ``allow_large=true`` for a run that is
meant to be that large.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass

from pipelines._validation import ConfigError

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
        node = getattr(node, name, None)
        if node is None:
            return 1.0
    if isinstance(node, list | tuple | dict):
        return float(max(1, len(node)))
    return float(abs(node)) if isinstance(node, int | float) and not isinstance(node, bool) else 1.0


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
    key = key_to_lower(config, paper, needed.keys)
    grown = _value(config, key) / max(_value(paper, key), 1e-300)
    if grown > WORK_BOUND:
        problems.append(f"{key} at {grown:.3g} x the paper's ({_value(paper, key):g}; bound "
                        f"{WORK_BOUND:g} x)")
    if problems:
        raise ConfigError(f"{key}: the run would need {' and '.join(problems)}; allowed: a "
                          f"smaller {key}, or allow_large=true to run it anyway")
    return needed


_PAPER_ESTIMATES: dict[tuple, Resources] = {}


def _paper_estimate(estimate, paper) -> Resources:
    """The paper config's estimate, computed once per process and pipeline."""
    key = (estimate, paper.model_dump_json())
    if key not in _PAPER_ESTIMATES:
        _PAPER_ESTIMATES[key] = estimate(paper)
    return _PAPER_ESTIMATES[key]
