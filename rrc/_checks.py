"""The argument checks every rrc module shares, each raising one line in rrc's error form,
``<arg>: got <what>; allowed: <what>``.

Examples
--------
>>> from rrc._checks import check_integer
>>> check_integer(3, "size", 2)
3
>>> check_integer(True, "size", 2)
Traceback (most recent call last):
...
ValueError: size: got True; allowed: an integer >= 2
>>> check_integer(9, "level", 0, 4)
Traceback (most recent call last):
...
ValueError: level: got 9; allowed: an integer from 0 to 4
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["check_count", "check_integer", "check_rng", "is_integer"]


def is_integer(value: Any) -> bool:
    """Whether ``value`` is a Python or numpy integer (a bool is not)."""
    return isinstance(value, int | np.integer) and not isinstance(value, bool)


def _integers(least: int | None, most: int | None) -> str:
    if least is not None and most is not None:
        return f"an integer from {least} to {most}"
    if least is not None:
        return f"an integer >= {least}"
    return "an integer" if most is None else f"an integer <= {most}"


def check_integer(value: Any, name: str, least: int | None = None, most: int | None = None, *,
                  allowed: str | None = None) -> int:
    """``value`` as an int when it is an integer in ``[least, most]`` (either bound optional);
    else a one-line ValueError naming ``name`` (``allowed`` replaces the range's words)."""
    if not is_integer(value) or (least is not None and value < least) or (
            most is not None and value > most):
        raise ValueError(f"{name}: got {value!r}; allowed: {allowed or _integers(least, most)}")
    return int(value)


def check_count(n: Any, least: int = 1, name: str = "n") -> int:
    """``n`` as a count: an integer >= ``least`` (a one-line ValueError naming ``name``).

    Examples
    --------
    >>> from rrc.reward_space import check_count
    >>> check_count(0)
    Traceback (most recent call last):
    ...
    ValueError: n: got 0; allowed: an integer >= 1
    """
    return check_integer(n, name, least)


def check_rng(rng: Any) -> np.random.Generator:
    """``rng`` if it is a ``numpy.random.Generator`` (a one-line TypeError otherwise)."""
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng: got {type(rng).__name__}; allowed: a numpy.random.Generator "
                        "(numpy.random.default_rng(seed))")
    return rng
