"""Actions of schemas: motor actions and target actions (paper §IV.F, §V.C).

* :class:`MotorAction` — move to one *motor field* (a discretised joint
  configuration). It may carry the joint angles, used only for printing.
* :class:`TargetAction` — a set of post-conditions to achieve (e.g. "End
  effector in field $x"), resolved at execution time through other schemas.
* ``None`` — perceptual schemas (built from watching others) have no action.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from dataclasses import field as dc_field

import numpy as np

from socialpoint.agents.conditions import (
    Condition,
    UnboundVariableError,
    Value,
    condition_sort_key,
    variables_of,
)

__all__ = ["Action", "MotorAction", "TargetAction", "action_variables", "substitute_action"]


def _fmt_angle(x: float) -> str:
    r = round(float(x), 2)
    if r == 0:
        return "0"
    return f"{r:g}"


@dataclass(frozen=True, slots=True)
class MotorAction:
    """Move the arm to motor field ``field``.

    Two motor actions are equal when their fields are equal; ``joints`` is
    display information only (the motor field determines the joint angles).

    Args:
        field: Motor field index, a non-negative int.
        joints: Optional joint angles (radians), printed as
            ``joint1=0.69 joint2=0.87 joint3=0``.

    Raises:
        TypeError: ``field`` is not an int, ``joints`` is not a sequence (a string, a
            single number) or a joint is not a number.
        ValueError: ``field`` is negative or a joint is not finite.
    """

    field: int
    joints: tuple[float, ...] | None = dc_field(default=None, compare=False)

    def __post_init__(self) -> None:
        f = self.field
        if isinstance(f, bool) or not isinstance(f, (int, np.integer)):
            raise TypeError(f"MotorAction field must be an int, got {f!r} ({type(f).__name__})")
        if f < 0:
            raise ValueError(f"MotorAction field must be non-negative, got {f!r}")
        object.__setattr__(self, "field", int(f))
        if self.joints is not None:
            if isinstance(self.joints, str | bytes) or not isinstance(self.joints, Iterable):
                raise TypeError(f"MotorAction joints must be a sequence of numbers or None, "
                                f"got {self.joints!r}")
            joints = []
            for j in self.joints:
                if isinstance(j, bool) or not isinstance(j, (int, float, np.number)):
                    raise TypeError(f"MotorAction joint angle must be a number, got {j!r}")
                if not np.isfinite(j):
                    raise ValueError(f"MotorAction joint angle must be finite, got {j!r}")
                joints.append(float(j))
            object.__setattr__(self, "joints", tuple(joints))

    def __str__(self) -> str:
        if self.joints:
            return "Motor action " + " ".join(
                f"joint{i}={_fmt_angle(j)}" for i, j in enumerate(self.joints, start=1)
            )
        return f"Motor action {self.field}"


@dataclass(frozen=True, slots=True)
class TargetAction:
    """Achieve the set of post-conditions ``conditions`` (paper §V.C).

    Args:
        conditions: The target post-conditions; may hold variables in general
            schemas. Any iterable is accepted and stored as a frozenset.

    Raises:
        TypeError: ``conditions`` is not an iterable of conditions (a single one, a
            string) or an item is not a :class:`Condition`.
        ValueError: The set is empty.
    """

    conditions: frozenset[Condition]

    def __post_init__(self) -> None:
        conds = self.conditions
        if not isinstance(conds, frozenset):
            if isinstance(conds, Condition | str | bytes) or not isinstance(conds, Iterable):
                raise TypeError(
                    f"TargetAction needs an iterable of Condition, got {conds!r}"
                )
            conds = frozenset(conds)
            object.__setattr__(self, "conditions", conds)
        for c in conds:
            if not isinstance(c, Condition):
                raise TypeError(f"TargetAction condition must be a Condition, got {c!r}")
        if not conds:
            raise ValueError("TargetAction needs at least one condition")

    def __str__(self) -> str:
        return "Target action: " + ", ".join(
            str(c) for c in sorted(self.conditions, key=condition_sort_key)
        )

    def lines(self) -> list[str]:
        """Printable lines: the first names the action, one condition each."""
        conds = sorted(self.conditions, key=condition_sort_key)
        return [f"Target action: {conds[0]}"] + [f"  {c}" for c in conds[1:]]


#: What a schema does: a motor action, a target action, or ``None`` (perceptual).
Action = MotorAction | TargetAction | None


def action_variables(action: Action) -> frozenset[str]:
    """Names of the variables in ``action``."""
    if isinstance(action, TargetAction):
        return variables_of(action.conditions)
    return frozenset()


def substitute_action(action: Action, binding: Mapping[str, Value], *, ground: bool = False) -> Action:
    """Substitute ``binding`` into ``action``.

    Args:
        action: The action.
        binding: Variable values.
        ground: If true, every variable must be bound.

    Raises:
        UnboundVariableError: ``ground`` is true and a variable stays free.
    """
    if not isinstance(action, TargetAction):
        return action
    if not action_variables(action):
        return action
    if ground:
        try:
            return TargetAction(frozenset(c.ground(binding) for c in action.conditions))
        except UnboundVariableError as e:
            raise UnboundVariableError(f"{e} (in {action})") from None
    return TargetAction(frozenset(c.substitute(binding) for c in action.conditions))
