"""The index of general schemas (holding variables) and of their instances.

* General schemas are indexed by the *shape* of their patterns (the condition
  with variables blanked out), so a ground condition finds the patterns it
  could match in a few dict lookups; schemas sharing one set of pre-condition
  patterns form a *group* and are matched together.
* An *instance* is a general schema grounded under a binding; instances are
  cached per binding.
* *Shadowing* (paper §IV.D, §V.D): an instance is never returned when a
  specific schema holds exactly its grounded context (pre-conditions and
  action); this is how a counter-example overrides the generalisation for its
  field. It is kept up to date when schemas are installed, in either order.

Internal to :class:`~socialpoint.agents.memory.SchemaMemory`; use its methods.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from socialpoint.agents.actions import Action, TargetAction, substitute_action
from socialpoint.agents.conditions import (
    Condition,
    StateIndex,
    Value,
    binding_sort_key,
    match,
    shapes_of,
    unify,
)
from socialpoint.agents.matches import Match
from socialpoint.agents.schema import Schema, freeze_binding
from socialpoint.agents.specific_index import SpecificIndex

__all__ = ["GeneralIndex", "NO_SHAPE", "bind_action"]

#: Index key for general schemas with no pre-conditions.
NO_SHAPE = ("", ())
#: An instance key: (general id, values of its sorted variables).
InstanceKey = tuple[int, tuple[Value, ...]]


class GeneralGroup:
    """General schemas sharing one set of pre-condition patterns."""

    __slots__ = ("pre", "shapes", "members")

    def __init__(self, pre: frozenset[Condition]) -> None:
        self.pre = sorted(pre, key=repr)
        self.shapes = frozenset(c.shape for c in pre)
        self.members: list[int] = []


class GeneralInfo:
    """What the index keeps about one general schema."""

    __slots__ = ("pre_shapes", "post_shapes", "template")

    def __init__(self, schema: Schema) -> None:
        self.pre_shapes = frozenset(c.shape for c in schema.pre)
        self.post_shapes = frozenset(s.condition.shape for s in schema.post)
        self.template = (schema.pre, schema.action, schema.post_conditions)


class GeneralIndex:
    """General schemas by pattern shape and group; cached, shadow-aware instances.

    Args:
        schemas: The memory's schema id -> current snapshot (shared, live).
        contexts: The memory's ``(pre, action)`` -> id of every specific and
            perceptual schema (shared, live).
        specific: The memory's specific index (to find the specific schemas
            that shadow a new general one).
        canon: The memory's canonical conditions (shared, live): grounded
            conditions of instances are taken from it, so they are the objects
            specific schemas hold.

    Attributes:
        info: General id -> :class:`GeneralInfo` (the general ids).
        by_pre_shape / by_post_shape: Pattern shape -> general ids.
        rewarding: Ids of general schemas rewarded at least once.
        templates: Generalisation template -> the general id made from it.
    """

    def __init__(
        self,
        schemas: Mapping[int, Schema],
        contexts: Mapping[tuple[frozenset[Condition], Action], int],
        specific: SpecificIndex,
        canon: dict[Condition, Condition] | None = None,
    ) -> None:
        self._schemas = schemas
        self._canon: dict[Condition, Condition] = {} if canon is None else canon
        self._contexts = contexts
        self._specific = specific
        self.info: dict[int, GeneralInfo] = {}
        self.by_pre_shape: dict[Any, set[int]] = {}
        self.by_post_shape: dict[Any, set[int]] = {}
        self.groups: dict[frozenset[Condition], GeneralGroup] = {}
        self.groups_by_shape: dict[Any, set[frozenset[Condition]]] = {}
        # pattern shape -> (group, pattern) for every pre-condition pattern of a group
        self._patterns_by_shape: dict[Any, list[tuple[GeneralGroup, Condition]]] = {}
        # instance key -> Match (stale when the schema snapshot changed); and
        # the instance keys shadowed by a specific schema with the same context
        self.instances: dict[InstanceKey, Match] = {}
        self.shadowed: set[InstanceKey] = set()
        self._ground_cache: dict[Any, Any] = {}
        self.rewarding: set[int] = set()
        self.templates: dict[Any, int] = {}
        # ground condition -> (general id, post pattern, binding) that could produce it
        self._producer_patterns: dict[Condition, list[tuple[int, Condition, Mapping[str, Value]]]] = {}

    def __bool__(self) -> bool:
        return bool(self.info)

    def __contains__(self, schema_id: object) -> bool:
        return schema_id in self.info

    # -- installing -------------------------------------------------------------------

    def add(self, s: Schema) -> None:
        """Index a new general schema (and shadow its instances specific schemas hold)."""
        info = GeneralInfo(s)
        self.info[s.id] = info
        if not s.pre:
            self.by_pre_shape.setdefault(NO_SHAPE, set()).add(s.id)
        for sh in info.pre_shapes:
            self.by_pre_shape.setdefault(sh, set()).add(s.id)
        for sh in info.post_shapes:
            self.by_post_shape.setdefault(sh, set()).add(s.id)
        self.templates[info.template] = s.id
        self._producer_patterns.clear()
        grp = self.groups.get(s.pre)
        if grp is None:
            grp = self.groups[s.pre] = GeneralGroup(s.pre)
            for sh in grp.shapes or (NO_SHAPE,):
                self.groups_by_shape.setdefault(sh, set()).add(s.pre)
            for p in grp.pre:
                self._patterns_by_shape.setdefault(p.shape, []).append((grp, p))
        grp.members.append(s.id)
        grp.members.sort()
        self.shadow_existing(s)
        if s.rewarded:
            self.rewarding.add(s.id)

    def replace(self, new: Schema) -> None:
        """Note a new snapshot of a general schema (same patterns)."""
        if new.rewarded:
            self.rewarding.add(new.id)

    # -- contexts and shadowing -------------------------------------------------------

    def for_context(
        self, pre: frozenset[Condition], action: Action
    ) -> list[tuple[Schema, dict[str, Value]]]:
        """General schemas whose grounded context equals ``(pre, action)``, with bindings."""
        if not self.info:
            return []
        keys: set[frozenset[Condition]] = set()
        if not pre:
            keys |= self.groups_by_shape.get(NO_SHAPE, set())
        gbs = self.groups_by_shape
        shapes: set[Any] = set()
        for c in pre:
            for sh in shapes_of(c):
                shapes.add(sh)
                g = gbs.get(sh)
                if g:
                    keys |= g
        if not keys:
            return []
        idx: StateIndex | None = None
        out = []
        atype = type(action)
        for grp in sorted((self.groups[k] for k in keys), key=lambda g: g.members[0]):
            if len(grp.pre) != len(pre) or not grp.shapes <= shapes:
                continue
            members = [self._schemas[i] for i in grp.members]
            members = [g for g in members if type(g.action) is atype]
            if not members:
                continue
            if idx is None:
                idx = StateIndex(pre)
            for b in idx.match(grp.pre):
                if frozenset(c.substitute(b) for c in grp.pre) != pre:
                    continue
                for g in members:
                    for b2 in bind_action(g.action, action, b):
                        if not g.variables - b2.keys():
                            out.append((g, b2))
        return out

    def shadow(self, covering: Iterable[tuple[Schema, Mapping[str, Value]]]) -> None:
        """Mark general instances whose context a specific schema now holds."""
        for g, b in covering:
            key = (g.id, tuple([b[v] for v in g._var_order]))
            self.shadowed.add(key)
            self.instances.pop(key, None)

    def shadow_existing(self, g: Schema) -> None:
        """Mark instances of new general ``g`` shadowed by existing specific schemas."""
        pats = list(g.pre)
        if not pats:
            return
        spec = self._specific
        # candidate pre-condition sets: those holding a condition of the
        # first pattern's shape, of the right size
        seen: set[frozenset[Condition]] = set()
        for c in spec.pre_conds_by_shape.get(pats[0].shape, ()):
            for ps in spec.pre_sets_by_cond.get(c, ()):
                if len(ps) != len(pats) or ps in seen:
                    continue
                seen.add(ps)
                for b in match(pats, ps):
                    if frozenset(p.substitute(b) for p in pats) != ps:
                        continue
                    for b2 in self._bind_pattern_action(g, b, ps):
                        self.shadow([(g, b2)])

    def _bind_pattern_action(
        self, g: Schema, b: dict[str, Value], pre: frozenset[Condition]
    ) -> list[dict[str, Value]]:
        """Bindings b' ⊇ b for which a specific schema holds (pre, g.action[b'])."""
        out: list[dict[str, Value]] = []
        bucket = self._specific.buckets.get(pre)
        if bucket is None:
            return out
        if g.variables - b.keys():
            # variables only in the action: try the actions of that bucket
            for m in bucket.matches.values():
                out.extend(bind_action(g.action, m.action, b))
            return out
        try:
            act = substitute_action(g.action, b, ground=True)
        except ValueError:
            return out
        if (pre, act) in self._contexts:
            out.append(b)
        return out

    # -- instances --------------------------------------------------------------------

    def instance(self, gid: int, binding: Mapping[str, Value]) -> Match | None:
        """General schema ``gid`` grounded under ``binding``; None if a variable
        is unbound or a specific schema shadows the instance (cached)."""
        s = self._schemas[gid]
        try:
            key = (gid, tuple([binding[v] for v in s._var_order]))
        except KeyError:
            return None
        hit = self.instances.get(key)
        if hit is not None and hit.schema is s:
            return hit
        if key in self.shadowed:
            return None
        order, vals = s._var_order, key[1]
        cache = self._ground_cache
        canon = self._canon
        # grounded parts are shared by general schemas with the same patterns (and the same
        # variables: the values are in this schema's variable order)
        gk = ("pre", s.pre, order, vals)
        pre = cache.get(gk)
        if pre is None:
            b = dict(zip(order, vals, strict=True))
            pre = cache[gk] = frozenset(canon.setdefault(g, g) for g in (c.ground(b) for c in s.pre))
        if len(pre) != len(s.pre):
            return None      # two patterns on one condition: a scene the schema does not describe
        act = s.action
        if isinstance(act, TargetAction):
            ak = ("action", act, order, vals)
            got = cache.get(ak)
            if got is None:
                b = dict(zip(order, vals, strict=True))
                got = cache[ak] = TargetAction(
                    frozenset(canon.setdefault(g, g) for g in (c.ground(b) for c in act.conditions))
                )
            if len(got.conditions) != len(act.conditions):
                return None
            act = got
        bk = ("binding", order, vals)
        fb = cache.get(bk)
        if fb is None:
            fb = cache[bk] = freeze_binding(dict(zip(order, vals, strict=True)))
        m = self.instances[key] = Match(s, fb, pre, act, canon=canon)
        return m

    def matches(
        self,
        index: StateIndex,
        candidates: Iterable[int] | None = None,
        binding: Mapping[str, Value] | None = None,
    ) -> list[Match]:
        """Unshadowed instances applicable in the indexed state.

        General schemas sharing a pre-condition pattern set are matched once;
        ordered by the group's lowest id, then binding.
        """
        if not self.info:
            return []
        shapes = index.by_shape.keys()
        sel: set[int] | None = None
        if candidates is None:
            keys: set[frozenset[Condition]] = set(self.groups_by_shape.get(NO_SHAPE, ()))
            gbs = self.groups_by_shape
            for sh in shapes:
                g = gbs.get(sh)
                if g:
                    keys |= g
        else:
            sel = set(candidates)
            keys = {self._schemas[gid].pre for gid in sel}
        groups = sorted((self.groups[k] for k in keys), key=lambda g: g.members[0])
        out = []
        for grp in groups:
            if not grp.shapes <= shapes:
                continue
            for b in index.match(grp.pre, binding):
                for gid in grp.members:
                    if sel is not None and gid not in sel:
                        continue
                    m = self.instance(gid, b)
                    if m is not None:  # fully bound and not shadowed
                        out.append(m)
        return out

    def new_matches(self, before: frozenset[Condition], added: frozenset[Condition]) -> list[Match]:
        """Unshadowed instances applicable in ``before | added`` but not in ``before``.

        Each such instance grounds some pre-condition pattern to a condition of
        ``added`` (disjoint from ``before``): only those patterns are unified,
        the rest matched in the whole state. Ordered as :meth:`matches`.
        """
        if not self.info or not added:
            return []
        pbs = self._patterns_by_shape
        full: StateIndex | None = None
        found: dict[tuple[int, tuple[tuple[str, int, str], ...]], tuple[GeneralGroup, dict[str, Value]]] = {}
        for c in added:
            for sh in shapes_of(c):
                pats = pbs.get(sh)
                if not pats:
                    continue
                for grp, p in pats:
                    b0 = unify(p, c, {})
                    if b0 is None:
                        continue
                    if len(grp.pre) == 1:
                        bindings = [b0]
                    else:
                        if full is None:
                            full = StateIndex(before | added)
                        bindings = full.match(grp.pre, b0)
                    for b in bindings:
                        found.setdefault((grp.members[0], binding_sort_key(b)), (grp, b))
        out = []
        for key in sorted(found):
            grp, b = found[key]
            for gid in grp.members:
                m = self.instance(gid, b)
                if m is not None:
                    out.append(m)
        return out

    def goal_matches(self, index: StateIndex, goal: frozenset[Condition]) -> list[Match]:
        """Unshadowed instances applicable in the indexed state achieving ``goal``."""
        if not self.info:
            return []
        cands: set[int] | None = None
        for c in goal:
            ids: set[int] = set()
            for sh in shapes_of(c):
                hit = self.by_post_shape.get(sh)
                if hit:
                    ids |= hit
            cands = ids if cands is None else cands & ids
            if not cands:
                return []
        out = []
        for gid in sorted(cands or ()):
            g = self._schemas[gid]
            for b in _match_into(g, goal):
                out.extend(self.matches(index, [gid], b))
        return out

    # -- producers and consumers ------------------------------------------------------

    def producer_patterns(self, condition: Condition) -> list[tuple[int, Condition, Mapping[str, Value]]]:
        """(general id, post pattern, binding) for every post pattern, not among the
        pre patterns, that grounds to ground ``condition`` (cached; structural)."""
        found = self._producer_patterns.get(condition)
        if found is None:
            gids: set[int] = set()
            for sh in shapes_of(condition):
                hit = self.by_post_shape.get(sh)
                if hit:
                    gids |= hit
            found = []
            for gid in sorted(gids):
                g = self._schemas[gid]
                for p in g.post:
                    if p.condition in g.pre:
                        continue
                    for b in match([p.condition], [condition]):
                        found.append((gid, p.condition, freeze_binding(b)))
            self._producer_patterns[condition] = found
        return found

    def consumers(self, condition: Condition) -> set[int]:
        """General schemas with a pre pattern matching ground ``condition`` (or, for a
        pattern, with a pre pattern of the same shape)."""
        if not condition.is_ground:
            return set(self.by_pre_shape.get(condition.shape, ()))
        ids: set[int] = set()
        for sh in shapes_of(condition):
            for gid in self.by_pre_shape.get(sh, ()):
                pats = self._schemas[gid].pre
                if any(p.shape == sh and match([p], [condition]) for p in pats):
                    ids.add(gid)
        return ids


def _match_into(g: Schema, goal: frozenset[Condition]) -> list[dict[str, Value]]:
    """Bindings under which every goal condition is a post-condition of ``g``."""
    results: list[dict[str, Value]] = [{}]
    post = [p.condition for p in g.post]
    for c in goal:
        nxt = []
        for b in results:
            for p in post:
                got = match([p], [c], b)
                nxt.extend(got)
        results = nxt
        if not results:
            return []
    uniq = {tuple(sorted(b.items())): b for b in results}
    return list(uniq.values())


def bind_action(pattern: Action, action: Action, binding: dict[str, Value]) -> list[dict[str, Value]]:
    """Bindings extending ``binding`` under which ``pattern`` equals ``action``."""
    if isinstance(pattern, TargetAction) and isinstance(action, TargetAction):
        if len(pattern.conditions) != len(action.conditions):
            return []
        out = []
        for b in match(pattern.conditions, action.conditions, binding):
            if substitute_action(pattern, b) == action:
                out.append(b)
        return out
    return [binding] if pattern == action else []
