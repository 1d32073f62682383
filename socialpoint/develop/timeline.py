"""The training record, stored by column.

A development run keeps one row per step for every robot (its stage, schema count, choice
and a few ground-truth flags). As a list of dicts that costs ~300 bytes a step, more than
the robot's own schema memory adds late in a long run. :class:`Timeline` stores each key
as a typed array (a byte for a flag, 8 for a count, a small code for a word), about 30
bytes a step, and gives rows back as dicts: it reads like the list of dicts it replaces.
"""

from __future__ import annotations

import numbers
from array import array
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any, overload

import numpy as np


def _is_bool(v: Any) -> bool:
    return isinstance(v, bool | np.bool_)


def _is_int(v: Any) -> bool:
    return isinstance(v, numbers.Integral) and not _is_bool(v)


def _is_float(v: Any) -> bool:
    return isinstance(v, numbers.Real) and not _is_bool(v)


#: Per array type code: the type's name, which values fit, and how they are stored.
_TYPES: dict[str, tuple[str, Callable[[Any], bool], Callable[[Any], Any]]] = {
    "b": ("bool", _is_bool, bool), "q": ("int", _is_int, int), "d": ("float", _is_float, float)}


def _code_of(value: Any) -> str | None:
    """The array type code of a first row's value (None: not storable)."""
    if isinstance(value, str):
        return "H"
    if _is_bool(value):
        return "b"
    if _is_int(value):
        return "q"
    if _is_float(value):
        return "d"
    return None


class Timeline(Sequence[dict[str, Any]]):
    """Rows of equal keys, stored by column.

    The first row fixes the keys and each key's type (bool, int, float or str); every later
    row must have the same keys, with values of the same types. Reading a row (``t[i]``,
    iteration, slices) builds a fresh dict, so changing it does not change the record.
    """

    def __init__(self, rows: Sequence[Mapping[str, Any]] = ()) -> None:
        self._keys: tuple[str, ...] = ()
        self._columns: list[Any] = []
        self._words: list[list[str] | None] = []       # per str column: code -> word
        self._codes: list[dict[str, int] | None] = []  # per str column: word -> code
        self._n = 0
        for row in rows:
            self.append(row)

    def _start(self, row: Mapping[str, Any]) -> None:
        codes = []
        for key, value in row.items():              # checked whole before any is kept
            code = _code_of(value)
            if code is None:
                raise TypeError(f"timeline value {key!r} must be a bool, int, float or str, "
                                f"got {value!r}")
            codes.append(code)
        self._keys = tuple(row)
        for code in codes:
            if code == "H":
                self._columns.append(array("H"))
                self._words.append([])
                self._codes.append({})
            else:
                self._columns.append(array(code))
                self._words.append(None)
                self._codes.append(None)

    def append(self, row: Mapping[str, Any]) -> None:
        """Add one row.

        Raises:
            ValueError: Its keys differ from the first row's.
            TypeError: A value's type differs from that key's in the first row.
        """
        if not self._keys:
            self._start(row)
        if len(row) != len(self._keys) or any(k not in row for k in self._keys):
            raise ValueError(f"timeline row has keys {sorted(row)}, expected {sorted(self._keys)}")
        stored: list[Any] = []                       # checked whole before any is stored
        for i, key in enumerate(self._keys):
            value = row[key]
            if self._codes[i] is not None:
                if not isinstance(value, str):
                    raise TypeError(f"timeline value {key!r} must be a str, got {value!r}")
                stored.append(str(value))
            else:
                name, fits, convert = _TYPES[self._columns[i].typecode]
                if not fits(value):
                    raise TypeError(f"timeline value {key!r} must be a {name}, got {value!r}")
                stored.append(convert(value))
        for i, value in enumerate(stored):
            codes = self._codes[i]
            if codes is not None:
                code = codes.get(value)
                if code is None:
                    words = self._words[i]
                    assert words is not None
                    if len(words) >= 2**16:
                        raise ValueError(f"timeline value {self._keys[i]!r}: more than 65,536 words")
                    code = codes[value] = len(words)
                    words.append(value)
                value = code
            self._columns[i].append(value)
        self._n += 1

    def _row(self, j: int) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for i, key in enumerate(self._keys):
            v = self._columns[i][j]
            words = self._words[i]
            if words is not None:
                out[key] = words[v]
            elif self._columns[i].typecode == "b":
                out[key] = bool(v)
            else:
                out[key] = v
        return out

    def __len__(self) -> int:
        return self._n

    @overload
    def __getitem__(self, index: int) -> dict[str, Any]: ...

    @overload
    def __getitem__(self, index: slice) -> list[dict[str, Any]]: ...

    def __getitem__(self, index: int | slice) -> dict[str, Any] | list[dict[str, Any]]:
        if isinstance(index, slice):
            return [self._row(j) for j in range(*index.indices(self._n))]
        j = index + self._n if index < 0 else index
        if not 0 <= j < self._n:
            raise IndexError(f"timeline index {index} out of range ({self._n} rows)")
        return self._row(j)

    def __iter__(self) -> Iterator[dict[str, Any]]:
        return (self._row(j) for j in range(self._n))

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Timeline | list | tuple):
            return len(self) == len(other) and all(a == b for a, b in zip(self, other, strict=True))
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"Timeline({self._n} rows, keys {list(self._keys)})"

