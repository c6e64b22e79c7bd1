"""Timing helper: a fast kernel beside its straightforward reference, same inputs, same run."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np


def results_agree(
    fast_result: Any, reference_result: Any, rtol: float = 1e-7, atol: float = 1e-9
) -> bool:
    """True when two results are equal up to tolerance, infinities (of the same sign) included."""
    fast_array = np.asarray(fast_result, dtype=float)
    reference_array = np.asarray(reference_result, dtype=float)
    if fast_array.shape != reference_array.shape:
        return False
    return bool(np.allclose(fast_array, reference_array, rtol=rtol, atol=atol, equal_nan=False))


def best_time(function: Callable[[], Any], repeats: int = 1) -> tuple[float, Any]:
    """The shortest of ``repeats`` timed calls of ``function()`` and its (last) result."""
    best, result = np.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


def compare(
    name: str,
    fast: Callable[[], Any],
    reference: Callable[[], Any],
    repeats: int = 3,
    check: Callable[[Any, Any], bool] = results_agree,
) -> dict[str, Any]:
    """Time ``fast()`` and ``reference()`` (best of ``repeats``) and check they agree.

    Both callables take no arguments: close them over the same inputs. The reference runs once
    fewer than asked when it is slow (over 10 s for one call), so a benchmark stays bounded.

    Returns
    -------
    dict with keys name, fast_seconds, reference_seconds, ratio (reference / fast), agree.

    Raises
    ------
    AssertionError
        If ``check(fast_result, reference_result)`` is false: a fast kernel that disagrees with
        its reference has no meaningful time.
    """
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1; got {repeats}")
    fast_seconds, fast_result = best_time(fast, repeats)
    reference_seconds, reference_result = best_time(reference, 1)
    if reference_seconds < 10.0 and repeats > 1:
        more_seconds, reference_result = best_time(reference, repeats - 1)
        reference_seconds = min(reference_seconds, more_seconds)
    agree = bool(check(fast_result, reference_result))
    ratio = reference_seconds / fast_seconds if fast_seconds > 0 else np.inf
    print(
        f"{name}: fast {fast_seconds:.4f} s, reference {reference_seconds:.4f} s, "
        f"ratio {ratio:.1f} x" + ("" if agree else "  (RESULTS DISAGREE)")
    )
    if not agree:
        raise AssertionError(f"{name}: the fast kernel and the reference disagree")
    return {
        "name": name,
        "fast_seconds": fast_seconds,
        "reference_seconds": reference_seconds,
        "ratio": ratio,
        "agree": agree,
    }
