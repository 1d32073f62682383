"""Perceptual schemas and mirror links (paper §IV.E).

A perceptual schema has no action: it records what was seen when watching
another agent. It is *linked* to one of the robot's own schemas when both
bring about the same *goal* — the world change: post-conditions of
:data:`WORLD_KINDS` with probability >= the link threshold that are not among
the pre-conditions. Body conditions and words never count, so a pantomime (a
hand moving, no object changing) gets no link. General own schemas link when
their goal pattern matches. Links follow the probabilities: a schema whose goal
becomes unreliable loses them.

Internal to :class:`~socialpoint.agents.memory.SchemaMemory`; use its methods.
"""

from __future__ import annotations

from collections.abc import Collection, Iterable, Mapping

from socialpoint.agents.conditions import Condition, match
from socialpoint.agents.schema import Schema

__all__ = ["WORLD_KINDS", "MirrorIndex", "world_change"]

#: Condition kinds describing the world (not an actor's body). Mirror links are
#: decided on changes of these only.
WORLD_KINDS: frozenset[str] = frozenset({"object"})

_EMPTY: frozenset[Condition] = frozenset()


def world_change(
    pre: Iterable[Condition], post: Iterable[Condition]
) -> frozenset[Condition]:
    """The goal of an action: world conditions in ``post`` not in ``pre``.

    Body conditions (effector, hand, other effector, touch) and words are not
    part of the world; a pantomime (a hand moving, no object changing) has an
    empty world change.
    """
    pre_s = pre if isinstance(pre, (set, frozenset)) else frozenset(pre)
    return frozenset(c for c in post if c.kind in WORLD_KINDS and c not in pre_s)



def goal_fits(general: frozenset[Condition], ground: frozenset[Condition]) -> bool:
    """Whether a general goal, under some binding of its variables, is the ground goal
    itself — condition for condition (two patterns grounding to one condition would
    describe a smaller goal: {block $x, block 9} is not {block 9, ball 3})."""
    if len(general) != len(ground):
        return False
    return any(frozenset(c.ground(b) for c in general) == ground for b in match(general, ground))

class MirrorIndex:
    """Perceptual schemas (by condition), every schema's goal, and the links.

    Args:
        schemas: The memory's schema id -> current snapshot (shared, live).
        general_ids: The ids of the general schemas (shared, live).

    Attributes:
        perceptual: Ids of the perceptual schemas.
        by_condition: Condition -> perceptual schemas with it in pre or post.
        goal_of: Schema id -> its goal.
        links: ``(perceptual_id, own_id)`` pairs.
    """

    def __init__(self, schemas: Mapping[int, Schema], general_ids: Collection[int]) -> None:
        self._schemas = schemas
        self._general = general_ids
        self.perceptual: set[int] = set()
        self.by_condition: dict[Condition, set[int]] = {}
        self.goal_of: dict[int, frozenset[Condition]] = {}
        self._own_by_goal: dict[frozenset[Condition], set[int]] = {}
        self._percept_by_goal: dict[frozenset[Condition], set[int]] = {}
        self.links: set[tuple[int, int]] = set()
        # schema id -> the links it is a side of (so a schema's links drop without a scan)
        self._links_of: dict[int, set[tuple[int, int]]] = {}

    def add_perceptual(self, s: Schema) -> None:
        """Index a new perceptual schema by its conditions."""
        self.perceptual.add(s.id)
        self.index_conditions(s, s.pre)
        self.index_conditions(s, s.post_conditions)

    def index_conditions(self, s: Schema, conds: Iterable[Condition]) -> None:
        """Note that perceptual schema ``s`` mentions ``conds``."""
        for c in conds:
            self.by_condition.setdefault(c, set()).add(s.id)

    @staticmethod
    def goal_for(s: Schema, threshold: float) -> frozenset[Condition]:
        """The goal of ``s``: reliable world post-conditions not among its pre-conditions."""
        return frozenset(
            p.condition
            for p in s.post
            if p.condition.kind in WORLD_KINDS
            and p.condition not in s.pre
            and p.probability >= threshold
        )

    def update(self, s: Schema, threshold: float) -> None:
        """Recompute the goal of (new or changed) ``s`` and its links."""
        goal = self.goal_for(s, threshold)
        old = self.goal_of.get(s.id, _EMPTY)
        if goal == old and s.id in self.goal_of:
            return
        self.goal_of[s.id] = goal
        perceptual = s.action is None
        index = self._percept_by_goal if perceptual else self._own_by_goal
        if old:
            ids = index.get(old)
            if ids:
                ids.discard(s.id)
                if not ids:
                    del index[old]
        # drop old links of s (a schema is a link's perceptual side or its own, never both)
        if old:
            for link in self._links_of.pop(s.id, ()):
                self.links.discard(link)
                other = self._links_of.get(link[1] if perceptual else link[0])
                if other is not None:
                    other.discard(link)
        if not goal:
            return
        index.setdefault(goal, set()).add(s.id)
        if perceptual:
            for oid in self.own_for_goal(goal):
                self._link(s.id, oid)
        else:
            if s.is_general:
                for pgoal, pids in self._percept_by_goal.items():
                    if goal_fits(goal, pgoal):
                        for pid in pids:
                            self._link(pid, s.id)
            else:
                for pid in self._percept_by_goal.get(goal, ()):
                    self._link(pid, s.id)

    def _link(self, perceptual_id: int, own_id: int) -> None:
        link = (perceptual_id, own_id)
        self.links.add(link)
        self._links_of.setdefault(perceptual_id, set()).add(link)
        self._links_of.setdefault(own_id, set()).add(link)

    def own_for_goal(self, goal: frozenset[Condition]) -> list[int]:
        """Own schemas with goal ``goal``: specific ones (id order), then matching general ones."""
        out = sorted(i for i in self._own_by_goal.get(goal, ()) if i not in self._general)
        for gid in sorted(self._general):
            g = self.goal_of.get(gid, _EMPTY)
            if g and goal_fits(g, goal):
                out.append(gid)
        return out

    def linked(self, schema_id: int) -> set[int]:
        """Ids joined to ``schema_id`` by a link (either side)."""
        return {o if p == schema_id else p for p, o in self._links_of.get(schema_id, ())}
