"""One way to check numbers: the shared validator of configs, experiment files and flags.

Every integer that reaches numpy, SQLite or a loop has a documented bound here, checked
where the value is read (a config's ``__post_init__``, an experiment file, a command-line
flag). A bad value raises ``ValueError`` whose message names the value and the bound;
booleans are never numbers, NaN and infinities never pass.

Each check has two forms: ``*_problem(value, ...) -> str | None`` (the problem, phrased to
follow a name: "must be ..., got ...") for callers that prefix their own location, and a
raising form ``integer(name, value, ...)`` / ``number`` / ``probability`` / ``one_of``.

This module imports nothing of socialpoint.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

#: Largest root seed: SQLite's INTEGER (the results store) holds at most 2**63 - 1.
MAX_SEED = 2**63 - 1
#: Most seeds in one experiment file.
MAX_SEEDS = 1000
#: Most training steps of one development (about 10 hours at ~300 steps/s).
MAX_STEPS = 10_000_000
#: Most evaluation trials per measure.
MAX_EVAL_TRIALS = 10_000
#: Longest episode (env steps).
MAX_EPISODE_LENGTH = 100_000
#: Shortest episode of a development (env steps): a developmental robot learns from a step,
#: and counts it towards its stage, at the next step of the same episode, so with one step
#: an episode no constraint ever lifts (the env itself takes episodes of one step).
MIN_DEVELOP_EPISODE = 2
#: Most parallel workers of a backend.
MAX_WORKERS = 256


def _is_int(value: Any) -> bool:
    return isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_)


def _range(lo: Any, hi: Any) -> str:
    if lo is not None and hi is not None:
        return f" in [{lo:,}, {hi:,}]" if isinstance(lo, int) else f" in [{lo:g}, {hi:g}]"
    if lo is not None:
        return f" >= {lo:,}" if isinstance(lo, int) else f" >= {lo:g}"
    if hi is not None:
        return f" <= {hi:,}" if isinstance(hi, int) else f" <= {hi:g}"
    return ""


def integer_problem(value: Any, *, lo: int | None = None, hi: int | None = None) -> str | None:
    """What is wrong with ``value`` as an integer in [lo, hi], or None."""
    if not _is_int(value) or (lo is not None and value < lo) or (hi is not None and value > hi):
        return f"must be an integer{_range(lo, hi)}, got {value!r}"
    return None


def number_problem(value: Any, *, lo: float | None = None, hi: float | None = None,
                   positive: bool = False) -> str | None:
    """What is wrong with ``value`` as a finite number in [lo, hi] (``positive``: > 0), or None."""
    try:
        finite = _is_number(value) and math.isfinite(float(value))
    except OverflowError:               # an int too large for a float (10**400)
        finite = False
    if not finite:
        return f"must be a finite number{_range(lo, hi)}, got {value!r}"
    if positive and not value > 0:
        return f"must be a positive number, got {value!r}"
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        return f"must be a number{_range(lo, hi)}, got {value!r}"
    return None


def integer(name: str, value: Any, *, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as an int, if it is an integer in [lo, hi].

    Raises:
        ValueError: Naming ``name``, the bound and the value.
    """
    problem = integer_problem(value, lo=lo, hi=hi)
    if problem:
        raise ValueError(f"{name} {problem}")
    return int(value)


def number(name: str, value: Any, *, lo: float | None = None, hi: float | None = None,
           positive: bool = False) -> float:
    """``value`` as a float, if it is a finite number in [lo, hi] (``positive``: > 0).

    Raises:
        ValueError: Naming ``name``, the bound and the value.
    """
    problem = number_problem(value, lo=lo, hi=hi, positive=positive)
    if problem:
        raise ValueError(f"{name} {problem}")
    return float(value)


def probability(name: str, value: Any) -> float:
    """``value`` as a float, if it is a probability in [0, 1]."""
    return number(name, value, lo=0.0, hi=1.0)


def one_of(name: str, value: Any, choices: Iterable[str]) -> str:
    """``value``, if it is one of ``choices``.

    Raises:
        ValueError: Naming ``name``, the value and the choices.
    """
    options = tuple(choices)
    if not isinstance(value, str) or value not in options:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, options))}, got {value!r}")
    return value


def flag(name: str, value: Any) -> bool:
    """``value``, if it is a bool."""
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be true or false, got {value!r}")
    return bool(value)


def parts_problem(data: Mapping[Any, Any], parts: Iterable[str], what: str) -> str | None:
    """None if every key of ``data`` is one of ``parts``; else one line naming the first
    unknown key (in sorted order) and the parts ``what`` has."""
    parts = tuple(parts)
    unknown = sorted(str(k) for k in data if k not in parts)
    if not unknown:
        return None
    return f"{unknown[0]!r} is not a part of {what} (its parts: {', '.join(parts)})"
