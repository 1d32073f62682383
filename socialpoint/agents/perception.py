"""From an observation to discrete conditions, in the robot's own camera frame.

The robot sees only its observation: touch bits, joint angles, its camera's
detections (kind, owner, pixel), heard tokens. Detections become visual fields
(:class:`~socialpoint.agents.visual_fields.VisualFields`, created on the fly when
something is seen outside every existing field) and then conditions. Input
constraints (the LCAS scaffolding) hide whole channels: vision, objects, other
agents, words, and who is there (presence: a human's body seen at a seat becomes
"Someone present", her face turned towards the table "Someone attending" — conditions
without a field, since who is there, not where, is what they say).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from socialpoint.agents.conditions import (
    Condition,
    attending,
    effector,
    hand,
    heard,
    obj,
    other_effector,
    present,
    touching,
)
from socialpoint.agents.visual_fields import VisualFields
from socialpoint.contract import (
    DEFAULT_WORDS,
    KINDS,
    NOMINAL_WIDTH,
    OBJECT_KINDS,
    OWNERS,
    PRESENCE_KINDS,
)

#: The constraints: the curriculum's, in the order LCAS lifts them ("voice" and "sentences",
#: stages 6 and 7, are on the robot's output: it says nothing, then no sentence, before), then
#: "presence", which lifts with "objects" for a robot made to see who is there
#: (``StagingConfig.see_presence``) and otherwise stays in force.
CONSTRAINTS: tuple[str, ...] = ("vision", "objects", "others", "words", "voice", "sentences",
                                "presence")
#: What a body and a face seen mean.
_PRESENCE = {"body": present(), "face": attending()}
#: The condition kinds that say who is at the table.
PRESENCE_CONDITION_KINDS: frozenset[str] = frozenset(c.kind for c in _PRESENCE.values())


@dataclass(frozen=True)
class Percept:
    """What the robot perceives at one moment.

    Attributes:
        conditions: Every condition that holds (the state).
        effector_field: The visual field of its own effector, if seen.
        objects: (kind, field) of every object seen.
        touching: Whether any touch sensor fired.
        effector_uv: Where its own effector is seen in its image (px), if seen.
    """

    conditions: frozenset[Condition]
    effector_field: int | None
    objects: tuple[tuple[str, int], ...]
    touching: bool
    effector_uv: tuple[float, float] | None = None

    def object_conditions(self) -> frozenset[Condition]:
        """The object conditions of the state."""
        return frozenset(c for c in self.conditions if c.kind == "object")

    def heard_conditions(self) -> frozenset[Condition]:
        """The words heard (none while "words" is constrained)."""
        return frozenset(c for c in self.conditions if c.kind == "heard")


def field_radius_for(width: int, nominal_radius: float = 10.0) -> float:
    """Visual-field radius (px) for an image ``width`` px wide: the paper's 10 px at 780 px."""
    return nominal_radius * width / NOMINAL_WIDTH


class Perception:
    """Turns observations into conditions, growing the robot's visual fields.

    Args:
        fields: The robot's visual fields (shared with its schema memory).
        words: The word of each token id it can hear (id 0: silence); what the words mean
            is not given (default: the default vocabulary's words).
    """

    def __init__(self, *, fields: VisualFields, words: tuple[str, ...] | None = None) -> None:
        self.fields = fields
        self.words = DEFAULT_WORDS if words is None else tuple(words)

    def _field(self, u: float, v: float, learn: bool) -> int | None:
        if learn:
            return self.fields.observe(u, v)
        f = self.fields.field_of(u, v)
        return f if f is not None else self.fields.nearest(u, v)

    def perceive(self, observation: Mapping[str, np.ndarray], *, constrained: frozenset[str],
                 learn: bool = True) -> Percept:
        """The percept of one observation.

        Args:
            observation: One agent's observation from the env.
            constrained: Names from :data:`CONSTRAINTS` still in force (their input is hidden).
            learn: Create visual fields for things seen outside every field; when False
                (a frozen memory) a detection maps to its containing or nearest field.
        """
        conds: set[Condition] = set()
        touch = bool(np.any(observation["touch"]))
        if touch:
            conds.add(touching())
        eff_field: int | None = None
        eff_uv: tuple[float, float] | None = None
        objects: list[tuple[str, int]] = []
        if "vision" not in constrained:
            mask = observation["det_mask"]
            kinds = observation["det_kind"]
            owners = observation["det_owner"]
            uv = observation["det_uv"]
            seen = np.flatnonzero(mask)
            _check_detections(seen, kinds, owners, uv)
            for i in seen:
                kind = KINDS[int(kinds[i]) - 1]
                if kind in PRESENCE_KINDS:
                    if "presence" not in constrained:
                        conds.add(_PRESENCE[kind])
                    continue
                owner = OWNERS[int(owners[i]) - 1]
                if kind in OBJECT_KINDS and "objects" in constrained:
                    continue
                if owner in ("robot", "human") and "others" in constrained:
                    continue
                f = self._field(float(uv[i, 0]), float(uv[i, 1]), learn)
                if f is None:
                    continue
                if owner == "self":
                    eff_field = f
                    eff_uv = (float(uv[i, 0]), float(uv[i, 1]))
                    conds.add(effector(f))
                elif owner == "robot":
                    conds.add(other_effector(f))
                elif owner == "human":
                    conds.add(hand(f))
                else:
                    objects.append((kind, f))
                    conds.add(obj(kind, f))
        if "words" not in constrained:
            for t in observation["heard"]:
                if t:
                    conds.add(heard(self.words[int(t)]))
        return Percept(frozenset(conds), eff_field, tuple(sorted(set(objects))), touch, eff_uv)


def _check_detections(seen: np.ndarray, kinds: np.ndarray, owners: np.ndarray,
                      uv: np.ndarray) -> None:
    """Refuse a detection slot the env never writes (codes are 1-based; 0 is "none"): a
    negative or out-of-range code would otherwise index another kind or owner.

    Raises:
        ValueError: Naming the first bad slot and its value.
    """
    if not len(seen):
        return
    for name, codes, names in (("det_kind", kinds, KINDS), ("det_owner", owners, OWNERS)):
        c = np.asarray(codes)[seen]
        bad = np.flatnonzero((c < 1) | (c > len(names)))
        if len(bad):
            i = int(seen[bad[0]])
            raise ValueError(f"observation {name}[{i}] = {int(np.asarray(codes)[i])}: a seen "
                             f"detection's code must be 1..{len(names)}")
    pts = np.asarray(uv)[seen]
    bad = np.flatnonzero(~np.isfinite(pts).all(axis=1) | (pts < 0).any(axis=1))
    if len(bad):
        i = int(seen[bad[0]])
        raise ValueError(f"observation det_uv[{i}] = {np.asarray(uv)[i].tolist()}: a seen "
                         f"detection's centroid must be a finite pixel position (>= 0)")
