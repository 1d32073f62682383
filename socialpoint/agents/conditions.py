"""Conditions, variables and bindings: the discrete sensorimotor vocabulary.

A :class:`Condition` is one discrete sensorimotor item (paper §IV.A), e.g. "an
object of kind *block* is seen in visual field 3" or "the end effector is in
visual field 7". Conditions are immutable and hashable; they are the keys of every
index in the schema memory.

Vocabulary (``kind`` and its arguments):

============== ===================== =========================================
kind           arguments             printed as
============== ===================== =========================================
object         (kind: str, field)    ``Object block in field 3``
effector       (field,)              ``End effector in field 7``
touching       () or (sensor,)       ``Touching`` / ``Touching front``
heard          (word: str,)          ``Heard "ball"``
other_effector (field,)              ``Other effector in field 4``
hand           (field,)              ``Hand in field 4``
present        ()                    ``Someone present``
attending      ()                    ``Someone attending``
============== ===================== =========================================

``field`` is a non-negative ``int`` (a visual-field id); ``sensor`` is one of
:data:`SENSORS`. ``touching()`` with no sensor means "touching on any sensor";
:func:`normalise_state` adds it to any state holding a ``touching(sensor)``.
Reward is *not* a condition: it is a number kept per schema (see
:mod:`socialpoint.agents.schema`).

Any argument may be a :class:`Var` (printed ``$x``). A *binding* is a mapping
from variable names to values; :func:`match` finds every binding under which a
set of patterns is contained in a ground state.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "BindingError",
    "CONDITION_KINDS",
    "Condition",
    "SENSORS",
    "StateIndex",
    "UnboundVariableError",
    "UnknownVariableError",
    "Value",
    "Var",
    "as_condition_set",
    "binding_sort_key",
    "condition_sort_key",
    "effector",
    "ground_all",
    "attending",
    "hand",
    "heard",
    "is_ground",
    "match",
    "normalise_state",
    "obj",
    "other_effector",
    "present",
    "substitute_all",
    "touching",
    "unify",
    "variables_of",
]

#: Touch sensors on the finger (paper §III).
SENSORS: frozenset[str] = frozenset({"front", "back", "left", "right"})

_VAR_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


class BindingError(ValueError):
    """Base class for errors about variables and bindings."""


class UnboundVariableError(BindingError):
    """Grounding was asked of something that still holds a free variable."""


class UnknownVariableError(BindingError):
    """A binding names a variable that the bound object does not contain."""


@dataclass(frozen=True, slots=True)
class Var:
    """A variable in a condition or action, printed ``$name``.

    Args:
        name: An identifier (letters, digits, underscore; not starting with a
            digit).

    Raises:
        ValueError: If ``name`` is not a valid identifier.
    """

    name: str

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _VAR_NAME.match(self.name):
            raise ValueError(f"invalid variable name {self.name!r}: must be an identifier")

    def __str__(self) -> str:
        return f"${self.name}"

    def __repr__(self) -> str:
        return f"${self.name}"


#: A ground argument value (a field id or a label) or a variable.
Value = int | str
Arg = int | str | Var

# Argument slot types per kind. "field": int >= 0, "label": non-empty str,
# "sensor": one of SENSORS.
_SPECS: dict[str, tuple[tuple[str, str], ...]] = {
    "object": (("kind", "label"), ("field", "field")),
    "effector": (("field", "field"),),
    "touching": (("sensor", "sensor"),),  # arity 0 or 1
    "heard": (("word", "label"),),
    "other_effector": (("field", "field"),),
    "hand": (("field", "field"),),
    "present": (),
    "attending": (),
}

#: Every condition kind the memory understands.
CONDITION_KINDS: frozenset[str] = frozenset(_SPECS)

_KIND_ORDER = {
    "object": 0,
    "effector": 1,
    "touching": 2,
    "other_effector": 3,
    "hand": 4,
    "heard": 5,
    "present": 6,
    "attending": 7,
}


def _check_arg(kind: str, slot: str, slot_type: str, value: Any) -> Arg:
    """Validate and normalise one argument; returns the stored value."""
    if isinstance(value, Var):
        return value
    if slot_type == "field":
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise TypeError(
                f"{kind}: {slot} must be a non-negative int or Var, got {value!r} "
                f"({type(value).__name__})"
            )
        value = int(value)
        if value < 0:
            raise ValueError(f"{kind}: {slot} must be a non-negative int, got {value!r}")
        return value
    if not isinstance(value, str):
        raise TypeError(
            f"{kind}: {slot} must be a str or Var, got {value!r} ({type(value).__name__})"
        )
    if slot_type == "sensor":
        if value not in SENSORS:
            raise ValueError(
                f"{kind}: unknown touch sensor {value!r}; expected one of {sorted(SENSORS)}"
            )
    elif not value:
        raise ValueError(f"{kind}: {slot} must be a non-empty str, got {value!r}")
    return value


@dataclass(frozen=True)
class Condition:
    """One discrete sensorimotor item, possibly holding variables.

    Prefer the factory functions (:func:`obj`, :func:`effector`,
    :func:`touching`, :func:`heard`, :func:`other_effector`, :func:`hand`, :func:`present`,
    :func:`attending`).

    Args:
        kind: One of :data:`CONDITION_KINDS`.
        args: The arguments, see the module docstring. NumPy integers are
            accepted for fields and stored as ``int``.

    Raises:
        ValueError: Unknown kind, wrong arity, negative field, unknown sensor,
            empty label.
        TypeError: An argument of the wrong type (e.g. a field that is a str).
    """

    kind: str
    args: tuple[Arg, ...] = ()
    _hash: int = field(init=False, repr=False, compare=False)
    _ground: bool = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        spec = _SPECS.get(self.kind) if isinstance(self.kind, str) else None
        if spec is None:
            raise ValueError(
                f"unknown condition kind {self.kind!r}; expected one of {sorted(CONDITION_KINDS)}"
            )
        args = self.args
        if not isinstance(args, tuple):
            if isinstance(args, (str, bytes)) or not isinstance(args, Iterable):
                raise TypeError(f"{self.kind}: args must be a tuple, got {args!r}")
            args = tuple(args)
        allowed = (0, 1) if self.kind == "touching" else (len(spec),)
        if len(args) not in allowed:
            raise ValueError(
                f"{self.kind} takes {' or '.join(map(str, allowed))} argument(s), "
                f"got {len(args)}: {args!r}"
            )
        ground = True
        fast = True
        for (_, slot_type), value in zip(spec, args, strict=False):
            t = type(value)
            if t is Var:
                ground = False
            elif not (
                (t is int and slot_type == "field" and value >= 0)
                or (t is str and slot_type == "label" and value)
            ):
                fast = False
        if not fast:
            args = tuple(
                _check_arg(self.kind, slot, slot_type, value)
                for (slot, slot_type), value in zip(spec, args, strict=False)
            )
        object.__setattr__(self, "args", args)
        object.__setattr__(self, "_hash", hash((self.kind, args)))
        object.__setattr__(self, "_ground", ground)

    def __hash__(self) -> int:
        return self._hash

    def __eq__(self, other: object) -> bool:
        if self is other:
            return True
        if not isinstance(other, Condition):
            return NotImplemented
        return self._hash == other._hash and self.kind == other.kind and self.args == other.args

    def __repr__(self) -> str:
        return f"{self.kind}({', '.join(repr(a) for a in self.args)})"

    def __str__(self) -> str:
        a = self.args
        if self.kind == "object":
            return f"Object {a[0]} in field {a[1]}"
        if self.kind == "effector":
            return f"End effector in field {a[0]}"
        if self.kind == "touching":
            return "Touching" if not a else f"Touching {a[0]}"
        if self.kind == "heard":
            return f'Heard "{a[0]}"' if not isinstance(a[0], Var) else f"Heard {a[0]}"
        if self.kind == "other_effector":
            return f"Other effector in field {a[0]}"
        if self.kind == "present":
            return "Someone present"
        if self.kind == "attending":
            return "Someone attending"
        return f"Hand in field {a[0]}"

    @property
    def is_ground(self) -> bool:
        """True if no argument is a variable."""
        return self._ground

    def variables(self) -> frozenset[str]:
        """Names of the variables in this condition."""
        if self._ground:
            return _NO_VARS
        return frozenset(a.name for a in self.args if isinstance(a, Var))

    def substitute(self, binding: Mapping[str, Value]) -> Condition:
        """Replace bound variables by their values; free variables stay.

        Raises:
            TypeError / ValueError: If a bound value does not fit its slot.
        """
        if self._ground:
            return self
        spec = _SPECS[self.kind]
        new = []
        ground = True
        for (slot, slot_type), a in zip(spec, self.args, strict=False):
            if type(a) is Var:
                v = binding.get(a.name, a)
                if type(v) is Var:
                    ground = False
                elif not (type(v) is int and slot_type == "field" and v >= 0):
                    v = _check_arg(self.kind, slot, slot_type, v)
                new.append(v)
            else:
                new.append(a)
        return _make(self.kind, tuple(new), ground)

    def ground(self, binding: Mapping[str, Value]) -> Condition:
        """Like :meth:`substitute` but every variable must be bound.

        Raises:
            UnboundVariableError: Naming the first free variable.
        """
        out = self.substitute(binding)
        if not out.is_ground:
            free = sorted(out.variables())
            raise UnboundVariableError(f"unbound variable ${free[0]} in {self!r}")
        return out

    @property
    def shape(self) -> tuple[str, tuple[Value | None, ...]]:
        """The condition with every variable replaced by ``None``.

        General schemas are indexed by the shapes of their patterns; a ground
        condition has several shapes (see :func:`shapes_of`).
        """
        return (self.kind, tuple(None if isinstance(a, Var) else a for a in self.args))

    @property
    def slot(self) -> tuple[str, ...]:
        """What this condition describes, for the planner's frame rule.

        Objects are slotted by kind (``("object", "block")``); everything else
        by condition kind. A schema whose post-conditions mention a slot is
        taken to replace every prior condition of that slot.
        """
        if self.kind == "object":
            return ("object", str(self.args[0]))
        return (self.kind,)


def _make(kind: str, args: tuple[Arg, ...], ground: bool) -> Condition:
    """Build a Condition whose arguments are already validated."""
    c = object.__new__(Condition)
    object.__setattr__(c, "kind", kind)
    object.__setattr__(c, "args", args)
    object.__setattr__(c, "_hash", hash((kind, args)))
    object.__setattr__(c, "_ground", ground)
    return c


def shapes_of(cond: Condition) -> list[tuple[str, tuple[Value | None, ...]]]:
    """Every shape a pattern matching the ground ``cond`` could have."""
    args = cond.args
    if not args:
        return [(cond.kind, ())]
    if len(args) == 1:
        return [(cond.kind, args), (cond.kind, (None,))]
    a, b = args[0], args[1]
    return [
        (cond.kind, (a, b)),
        (cond.kind, (None, b)),
        (cond.kind, (a, None)),
        (cond.kind, (None, None)),
    ]


def condition_sort_key(cond: Condition) -> tuple[int, tuple[tuple[int, str], ...]]:
    """Sort key printing conditions as the paper does (objects, effector, touch)."""
    return (
        _KIND_ORDER[cond.kind],
        tuple(
            (1, str(a)) if isinstance(a, Var) else (0, f"{a:09d}" if isinstance(a, int) else a)
            for a in cond.args
        ),
    )


# --- factories -------------------------------------------------------------


def obj(kind: Arg, field: Arg) -> Condition:
    """An object of ``kind`` seen in visual ``field`` (``Object block in field 3``)."""
    return Condition("object", (kind, field))


def effector(field: Arg) -> Condition:
    """Own end effector seen in visual ``field`` (``End effector in field 7``)."""
    return Condition("effector", (field,))


def touching(sensor: Arg | None = None) -> Condition:
    """Touch on ``sensor``; with no sensor, "touching on any sensor"."""
    return Condition("touching", () if sensor is None else (sensor,))


def heard(word: Arg) -> Condition:
    """Heard the word token ``word``."""
    return Condition("heard", (word,))


def other_effector(field: Arg) -> Condition:
    """Another robot's end effector seen in visual ``field``."""
    return Condition("other_effector", (field,))


def hand(field: Arg) -> Condition:
    """A human hand seen in visual ``field``."""
    return Condition("hand", (field,))


def present() -> Condition:
    """Someone (a human's body) is seen at a seat."""
    return Condition("present", ())


def attending() -> Condition:
    """Someone is seen turned towards the table (a face)."""
    return Condition("attending", ())


_ANY_TOUCH = Condition("touching", ())
_NO_VARS: frozenset[str] = frozenset()


# --- sets of conditions ----------------------------------------------------


def as_condition_set(conditions: Iterable[Condition], *, name: str) -> frozenset[Condition]:
    """``conditions`` as a frozenset of :class:`Condition`, or an error naming ``name``.

    Args:
        conditions: An iterable of conditions (a set, list, generator, ...).
        name: The argument's name, for error messages (``"state"``, ``"goal"``).

    Raises:
        TypeError: ``conditions`` is not an iterable (e.g. ``None``), is a
            single condition or a string, or holds something else than a
            :class:`Condition`.
    """
    if isinstance(conditions, frozenset):
        s = conditions
    else:
        if isinstance(conditions, Condition):
            raise TypeError(f"{name} must be a set of Condition, got a single {conditions!r}")
        if isinstance(conditions, (str, bytes)):
            raise TypeError(f"{name} must be a set of Condition, got the string {conditions!r}")
        try:
            s = frozenset(conditions)
        except TypeError:
            raise TypeError(
                f"{name} must be an iterable of Condition, got {conditions!r} "
                f"({type(conditions).__name__})"
            ) from None
    for c in s:
        if not isinstance(c, Condition):
            raise TypeError(f"{name}: expected Condition, got {c!r} ({type(c).__name__})")
    return s


def normalise_state(conditions: Iterable[Condition], *, name: str = "state") -> frozenset[Condition]:
    """Return a ground state as a frozenset, adding implied conditions.

    ``touching()`` ("touching on any sensor") is added when any
    ``touching(sensor)`` is present.

    Args:
        conditions: The state's conditions.
        name: The argument's name, for error messages.

    Raises:
        TypeError: Not an iterable of :class:`Condition` (naming ``name``).
        UnboundVariableError: If an item holds a variable (states are ground).
    """
    state = as_condition_set(conditions, name=name)
    touch = False
    for c in state:
        if not c.is_ground:
            raise UnboundVariableError(
                f"{name} condition {c!r} holds free variable ${sorted(c.variables())[0]}"
            )
        if c.kind == "touching" and c.args:
            touch = True
    if touch and _ANY_TOUCH not in state:
        state = state | {_ANY_TOUCH}
    return state


def variables_of(conditions: Iterable[Condition]) -> frozenset[str]:
    """Names of all variables in ``conditions``."""
    out: set[str] = set()
    for c in conditions:
        if not c._ground:
            out |= c.variables()
    return frozenset(out) if out else _NO_VARS


def is_ground(conditions: Iterable[Condition]) -> bool:
    """True if no condition holds a variable."""
    return all(c.is_ground for c in conditions)


def substitute_all(
    conditions: Iterable[Condition], binding: Mapping[str, Value]
) -> frozenset[Condition]:
    """Substitute ``binding`` in every condition (free variables stay)."""
    return frozenset(c.substitute(binding) for c in conditions)


def ground_all(
    conditions: Iterable[Condition], binding: Mapping[str, Value]
) -> frozenset[Condition]:
    """Ground every condition.

    Raises:
        UnboundVariableError: Naming a variable left free.
    """
    return frozenset(c.ground(binding) for c in conditions)


_MISSING = object()


def unify(
    pattern: Condition, cond: Condition, binding: dict[str, Value]
) -> dict[str, Value] | None:
    """Extend ``binding`` so that ``pattern`` equals ground ``cond``, or None.

    ``binding`` is not changed (a copy is returned when a variable is bound).
    """
    if pattern.kind != cond.kind or len(pattern.args) != len(cond.args):
        return None
    out = binding
    copied = False
    for p, v in zip(pattern.args, cond.args, strict=True):
        if isinstance(p, Var):
            bound = out.get(p.name, _MISSING)
            if bound is _MISSING:
                if not copied:
                    out = dict(out)
                    copied = True
                out[p.name] = v
            elif bound != v or type(bound) is not type(v):
                return None
        elif p != v:
            return None
    return out


def binding_sort_key(b: Mapping[str, Value]) -> tuple[tuple[str, int, str], ...]:
    """A sort key for bindings: by variable name, then value (numbers before names).

    :func:`match` returns its bindings in this order.
    """
    return tuple(
        (k, 0, f"{v:012d}") if isinstance(v, int) else (k, 1, str(v)) for k, v in sorted(b.items())
    )


class StateIndex:
    """A ground state indexed by condition shape, for repeated matching.

    The conditions are taken as they are (not checked: build it from a ground
    state); the shape index is built on first use.

    Args:
        state: Ground conditions.

    Attributes:
        state: The conditions (a frozenset).
        by_shape: Shape -> the conditions having it among their shapes.
    """

    __slots__ = ("state", "_by_shape")

    def __init__(self, state: Iterable[Condition]) -> None:
        self.state = state if isinstance(state, frozenset) else frozenset(state)
        self._by_shape: dict[tuple[str, tuple[Value | None, ...]], list[Condition]] | None = None

    @property
    def by_shape(self) -> dict[tuple[str, tuple[Value | None, ...]], list[Condition]]:
        """Shape -> the conditions having it among their shapes."""
        by_shape = self._by_shape
        if by_shape is None:
            by_shape = {}
            for c in self.state:
                for sh in shapes_of(c):
                    lst = by_shape.get(sh)
                    if lst is None:
                        by_shape[sh] = [c]
                    else:
                        lst.append(c)
            self._by_shape = by_shape
        return by_shape

    def match(
        self, patterns: Iterable[Condition], binding: Mapping[str, Value] | None = None
    ) -> list[dict[str, Value]]:
        """All bindings under which every pattern is in the state (see :func:`match`)."""
        start = dict(binding) if binding else {}
        pats = [p.substitute(start) for p in patterns] if start else list(patterns)
        state = self.state
        open_pats = []
        for p in pats:
            if p._ground:
                if p not in state:
                    return []
            else:
                open_pats.append(p)
        if not open_pats:
            return [start]
        by_shape = self.by_shape
        cands = []
        for p in open_pats:
            lst = by_shape.get(p.shape)
            if not lst:
                return []
            cands.append(lst)
        if len(open_pats) == 1:
            p = open_pats[0]
            results = [b for c in cands[0] if (b := unify(p, c, start)) is not None]
        else:
            order = sorted(range(len(open_pats)), key=lambda i: len(cands[i]))
            results = []

            def rec(j: int, b: dict[str, Value]) -> None:
                if j == len(order):
                    results.append(b)
                    return
                i = order[j]
                pat = open_pats[i]
                for c in cands[i]:
                    nb = unify(pat, c, b)
                    if nb is not None:
                        rec(j + 1, nb)

            rec(0, start)
        if len(results) > 1:
            uniq = {binding_sort_key(b): b for b in results}
            results = [uniq[k] for k in sorted(uniq)]
        return results


def match(
    patterns: Iterable[Condition],
    state: Iterable[Condition],
    binding: Mapping[str, Value] | None = None,
) -> list[dict[str, Value]]:
    """All bindings under which every pattern is in the ground ``state``.

    Args:
        patterns: Conditions that may hold variables.
        state: Ground conditions.
        binding: Variables already bound (kept in every result).

    Returns:
        Every consistent binding (extending ``binding``), sorted by variable
        values (deterministic); ``[binding]`` if all patterns are ground and
        present; ``[]`` if none.
    """
    return StateIndex(state).match(patterns, binding)


def iter_values(conditions: Iterable[Condition], slot_type: str = "field") -> Iterator[Value]:
    """Ground values in slots of ``slot_type`` ("field", "label", "sensor")."""
    for c in conditions:
        for (_, st), a in zip(_SPECS[c.kind], c.args, strict=False):
            if st == slot_type and not isinstance(a, Var):
                yield a


def abstract(cond: Condition, value: Value, var: Var, slot_type: str = "field") -> Condition:
    """Replace ``value`` by ``var`` in every slot of ``slot_type`` of ``cond``."""
    spec = _SPECS[cond.kind]
    changed = False
    new: list[Arg] = []
    for (_, st), a in zip(spec, cond.args, strict=False):
        if st == slot_type and not isinstance(a, Var) and a == value and type(a) is type(value):
            new.append(var)
            changed = True
        else:
            new.append(a)
    return Condition(cond.kind, tuple(new)) if changed else cond
