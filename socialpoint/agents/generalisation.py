"""Generalisation (paper §IV.D, §V.C): general ``$x`` schemas from specific ones.

Specific schemas are grouped by a *template*: the schema with one visual-field
value replaced by ``$x`` throughout the pre-conditions, the action and the
reliable post-conditions. Motor actions are first *lifted* to the target action
"End effector in field f" when their context-free schema reliably puts the
effector there. A template with ``min_examples`` distinct values becomes a
general schema. Each specific schema also offers a *reduced* template that
leaves out reliable side effects naming another field (see
``docs/schema_memory.md``).

Incremental: only schemas marked dirty since the last call are re-examined.

Internal to :class:`~socialpoint.agents.memory.SchemaMemory`; use its methods.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from socialpoint.agents.actions import MotorAction, TargetAction
from socialpoint.agents.conditions import Condition, Value, Var, abstract, iter_values
from socialpoint.agents.general_index import GeneralIndex
from socialpoint.agents.schema import Origin, PostConditionStats, Schema

__all__ = ["Generaliser"]

_X = Var("x")
_EMPTY: frozenset[Condition] = frozenset()


class Generaliser:
    """Templates of specific schemas, grouped by template; motor-action lifts.

    Args:
        schemas: The memory's schema id -> current snapshot (shared, live).
        general: The memory's general index (its templates and general ids).
        by_motor: Motor field -> ids of specific schemas with that motor
            action (shared, live).

    Attributes:
        lift: Motor field -> the effector condition it reliably brings about.
        dirty: Ids of schemas to re-examine at the next call.
    """

    def __init__(
        self, schemas: Mapping[int, Schema], general: GeneralIndex, by_motor: Mapping[int, set[int]]
    ) -> None:
        self._schemas = schemas
        self._general = general
        self._by_motor = by_motor
        self.lift: dict[int, frozenset[Condition]] = {}
        self.dirty: set[int] = set()
        self._of: dict[int, list[tuple[Any, Value]]] = {}
        # template -> value -> the specific schemas that fit it there (each value's example
        # is the lowest id: what a memory restored from scratch would pick)
        self._buckets: dict[Any, dict[Value, set[int]]] = {}
        self._touched: set[Any] = set()

    def refresh_lift(self, s: Schema, lift_threshold: float) -> None:
        """Update what motor action ``s.action`` reliably does (context-free)."""
        k = s.action.field  # type: ignore[union-attr]
        # the effector can be in one field only: lift to the reliable effector
        # condition with the most successes (none if that is ambiguous)
        cands = sorted(
            (p for p in s.post if p.condition.kind == "effector" and p.probability >= lift_threshold),
            key=lambda p: -p.successes,
        )
        lift: frozenset[Condition] = _EMPTY
        if cands and (len(cands) == 1 or cands[0].successes > cands[1].successes):
            lift = frozenset({cands[0].condition})
        if self.lift.get(k, _EMPTY) != lift:
            if lift:
                self.lift[k] = lift
            else:
                self.lift.pop(k, None)
            self.dirty.update(self._by_motor.get(k, ()))

    def templates_for(self, s: Schema, general_threshold: float) -> list[tuple[Any, Value]]:
        """Candidate general templates of specific schema ``s``, with the abstracted value."""
        if not s.pre:
            return []
        actions: list[TargetAction] = []
        if isinstance(s.action, TargetAction):
            actions.append(s.action)
        elif isinstance(s.action, MotorAction):
            lift = self.lift.get(s.action.field)
            if lift:
                actions.append(TargetAction(lift))
        if not actions:
            return []  # the variable must occur in the action too
        # the value to abstract must occur in pre-conditions and action
        values = set(iter_values(s.pre, "field"))
        in_action = set()
        for a in actions:
            in_action.update(iter_values(a.conditions, "field"))
        values &= in_action
        if not values:
            return []
        # touch is generalised over sensors: only touching() ("any sensor") is
        # kept, so examples touching with different sensors still group.
        reliable = frozenset(
            p.condition
            for p in s.post
            if p.probability >= general_threshold
            and not (p.condition.kind == "touching" and p.condition.args)
        )
        post_values = set(iter_values(reliable, "field"))
        # The reduced pattern leaves out reliable post-conditions that name another field
        # (an object pushed elsewhere, the finger beside the object): side effects that
        # say nothing general about $x. It keeps what covaries with $x and what names no
        # field (touching, heard words), so examples with noisy side effects still group.
        field_free = frozenset(c for c in reliable if next(iter_values([c], "field"), None) is None)
        out = []
        for v in sorted(values):
            pre_p = frozenset(abstract(c, v, _X) for c in s.pre)
            post_p = frozenset(abstract(c, v, _X) for c in reliable)
            reduced = frozenset(abstract(c, v, _X) for c in reliable
                                if c in field_free or v in set(iter_values([c], "field")))
            for a in actions:
                if v not in set(iter_values(a.conditions, "field")):
                    continue
                a_p = TargetAction(frozenset(abstract(c, v, _X) for c in a.conditions))
                if v in post_values:
                    out.append(((pre_p, a_p, post_p), v))
                if reduced != post_p and field_free:
                    out.append(((pre_p, a_p, reduced, _REDUCED), v))
        return out

    def _refresh(self, general_threshold: float) -> None:
        for sid in sorted(self.dirty):
            s = self._schemas.get(sid)
            old = self._of.pop(sid, [])
            for t, v in old:
                b = self._buckets.get(t)
                if b is not None and sid in b.get(v, ()):
                    b[v].discard(sid)
                    if not b[v]:
                        del b[v]
                    self._touched.add(t)
            if s is None or s.is_general or s.action is None:
                continue
            new = self.templates_for(s, general_threshold)
            self._of[sid] = new
            for t, v in new:
                self._buckets.setdefault(t, {}).setdefault(v, set()).add(sid)
                self._touched.add(t)
        self.dirty.clear()

    def pending(self) -> dict[str, list]:
        """What the next call will re-examine, as schema ids: the dirty schemas, and each
        touched template that still has a member, as (a member's id, its place in that
        member's templates). With :meth:`set_pending` a restored memory generalises next
        exactly as the saved one would have."""
        where: dict[Any, tuple[int, int]] = {}
        for sid in sorted(self._of):
            for i, (t, _) in enumerate(self._of[sid]):
                where.setdefault(t, (sid, i))
        touched = sorted(where[t] for t in self._touched if t in where and self._buckets.get(t))
        return {"dirty": sorted(self.dirty), "touched": [list(x) for x in touched]}

    def set_pending(self, pending: Mapping[str, Any], general_threshold: float) -> None:
        """Restore :meth:`pending` (after every schema was installed).

        Raises:
            ValueError: A reference to a schema or template that does not exist.
        """
        self._refresh(general_threshold)            # every schema's templates, as installed
        touched = set()
        for sid, i in pending["touched"]:
            of = self._of.get(int(sid))
            if of is None or not 0 <= int(i) < len(of):
                raise ValueError(f"pending generalisation names template {i} of schema {sid}, "
                                 "which does not exist")
            touched.add(of[int(i)][0])
        dirty = {int(x) for x in pending["dirty"]}
        if not dirty <= set(self._schemas):
            raise ValueError("pending generalisation names schemas that do not exist")
        self._touched = touched
        self.dirty = dirty

    def generalise(
        self,
        *,
        min_examples: int,
        general_threshold: float,
        new_id: Callable[[], int],
        install: Callable[[Schema], None],
        replace: Callable[[Schema], None],
    ) -> list[Schema]:
        """Make general schemas from the groups of specific ones (see
        :meth:`SchemaMemory.generalise <socialpoint.agents.memory.SchemaMemory.generalise>`).

        Args:
            min_examples: Specific schemas needed per general one.
            general_threshold: Reliable post-conditions take part.
            new_id: Gives the id of a new schema.
            install: Adds a new general schema to the memory.
            replace: Replaces the snapshot of an existing general schema
                (when more examples join it).

        Returns:
            The general schemas created, in id order.
        """
        self._refresh(general_threshold)
        schemas, general = self._schemas, self._general
        created = []
        # Full patterns first; a reduced pattern only gathers specific schemas that no
        # full-pattern general schema was made from.
        order = sorted(self._touched, key=lambda t: (len(t) > 3, _template_sort_key(t)))
        for t in order:
            bucket = self._buckets.get(t)
            if not bucket:
                continue
            members = {v: min(sids) for v, sids in bucket.items()}
            if len(t) > 3:
                covered = {e for gid in general.info for e in schemas[gid].examples}
                members = {v: sid for v, sid in members.items() if sid not in covered
                           or general.templates.get(t[:3]) in general.info}
            existing = general.templates.get(t[:3])   # a reduced pattern is a plain one by then
            if existing is not None:
                ex = tuple(sorted(set(schemas[existing].examples) | set(members.values())))
                if ex != schemas[existing].examples:
                    replace(schemas[existing].with_changes(examples=ex))
                continue
            if len(members) < min_examples:
                continue
            g = self._make_general(t, members, new_id())
            install(g)
            created.append(g)
        self._touched.clear()
        return created

    def _make_general(self, template: Any, members: Mapping[Value, int], gid: int) -> Schema:
        pre_p, a_p, post_p = template[:3]
        stats = []
        for c in post_p:
            succ = trials = 0
            for v, sid in members.items():
                st = self._schemas[sid].stats(c.substitute({"x": v}))
                if st is not None:
                    succ += st.successes
                    trials += st.trials
            stats.append(PostConditionStats(c, succ, trials))
        ex = [self._schemas[sid] for sid in members.values()]
        g = Schema(
            id=gid,
            pre=pre_p,
            action=a_p,
            post=tuple(stats),
            activations=sum(s.activations for s in ex),
            total_reward=sum(s.total_reward for s in ex),
            rewarded=sum(s.rewarded for s in ex),
            origin=Origin.GENERALISED,
            examples=tuple(sorted(members.values())),
        )
        return g


#: Tag of a reduced generalisation pattern (see ``Generaliser.templates_for``).
_REDUCED = "reduced"


def _template_sort_key(t: Any) -> str:
    pre, a, post = t[:3]
    return repr((sorted(map(repr, pre)), str(a), sorted(map(repr, post))))
