"""Checking the options of a run: one validator per kind of value.

Every public function of the toolkit checks its options on entry and raises the
toolkit's own error naming the option, in one form: ``max_events must be an integer >=
1, got 0``. These functions are that check.

Example
-------
>>> check_integer("workers", 2, minimum=1)
2
>>> check_integer("workers", True, minimum=1)
Traceback (most recent call last):
...
hybrid.errors.OptionError: workers must be an integer >= 1, got True
>>> check_seconds("timeout", float("inf"))
Traceback (most recent call last):
...
hybrid.errors.OptionError: timeout must be a positive number of seconds, got inf
>>> check_number("t_end", -1.0)
Traceback (most recent call last):
...
hybrid.errors.OptionError: t_end must be a finite number >= 0, got -1.0
"""
from __future__ import annotations

import math
from numbers import Real
from typing import Any

from .errors import OptionError

__all__ = ["check_integer", "check_number", "check_seconds"]


def check_integer(name: str, value: Any, *, minimum: int = 0,
                  error: type[Exception] = OptionError) -> int:
    """``value`` when it is an integer (not a bool) of at least ``minimum``, else raise
    ``error`` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise error(f"{name} must be an integer >= {minimum}, got {value!r}")
    return value


def check_seconds(name: str, value: Any, *, what: str = "",
                  error: type[Exception] = OptionError) -> float:
    """``value`` when it is a finite positive number (not a bool), else raise ``error``
    naming ``name`` (or ``what``, a longer description)."""
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value) \
            or not value > 0:
        raise error(f"{what or name} must be a positive number of seconds, got {value!r}")
    return float(value)


def check_number(name: str, value: Any, *, minimum: float = 0,
                 error: type[Exception] = OptionError) -> float:
    """``value`` when it is a finite number (not a bool) of at least ``minimum``, else
    raise ``error`` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value) \
            or value < minimum:
        raise error(f"{name} must be a finite number >= {minimum:g}, got {value!r}")
    return float(value)
