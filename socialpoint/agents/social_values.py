"""Stage 4 of the developmental controller (paper §I.A.4, §IV.E): acting on objects near
others, valued from pooled experience.

Once "others" lifts, a reach for an object has a context of its own — the object's field,
where the finger starts and the other's hand (or another robot's finger) nearest the
object — and most contexts are new. A reach is valued by its own schema pulled towards the
reaches it made that looked alike (the finger's start and the other's hand, relative to the
object), those pulled in turn towards its reaches for objects near there (in task mode,
which way to act on an object is valued with them pulled towards what reaching there was
worth before others were seen instead: ``approach_task_prior``),
and a move beside an object by the reach it leads to — a move whose way, by the
robot's reckoning of its own body, would pass through the object is a push, not a move
beside it, and is not offered as one (``sweep_radius``). Which remembered reaches are
nearest is geometry alone: it is kept per candidate as reaches join. The values are kept
per kind of object until a change of the memory may have moved them (``_sync_values``).

:class:`SocialValues` is a part of :class:`~socialpoint.agents.developmental.DevelopmentalAgent`
(a mixin over its memory, motor-vision map and caches); it knows nothing of pointing or
giving — only objects, fields, hands and rewards.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from socialpoint.agents.actions import MotorAction, TargetAction
from socialpoint.agents.choice import Choice
from socialpoint.agents.conditions import Condition, effector, obj
from socialpoint.agents.perception import Percept
from socialpoint.agents.schema import Schema

if TYPE_CHECKING:                                   # the agent this is a part of
    from socialpoint.agents.developmental import DevelopmentalAgent  # noqa: F401

#: Lift (rad, joint 3) above which the robot feels a pose as raised: on the pointing plane.
LIFT_FELT = 0.05
#: Condition kinds of others (their hands and effectors), seen once "others" lifts.
_OTHERS = frozenset({"hand", "other_effector"})


class SocialValues:
    """Stage-4 contexts, pooled reach priors and the candidates near others (see the module
    docstring); mixed into the developmental agent, whose state it reads."""

    def social_context(self, kind: str, f: int, eff: int | None, other: Condition | None
                       ) -> frozenset[Condition]:
        """Pre-conditions of acting on an object once others are seen: {Object kind in field
        f, End effector in field eff, the other's hand (or effector) nearest the object}, each
        where it is seen."""
        made = self._made_conditions
        o = made.get((kind, f))
        if o is None:
            o = made[(kind, f)] = obj(kind, f)
        conds = {o}
        if eff is not None:
            e = made.get(eff)
            if e is None:
                e = made[eff] = effector(eff)
            conds.add(e)
        if other is not None:
            conds.add(other)
        return frozenset(conds)

    def _goto(self, f: int) -> TargetAction:
        """The target action "End effector in field f" (made once per field)."""
        got = self._gotos.get(f)
        if got is None:
            got = self._gotos[f] = TargetAction(frozenset({effector(f)}))
        return got

    def _nearest_other(self, percept: Percept, f: int, *, besides: Condition | None = None
                       ) -> Condition | None:
        """The hand or other robot's effector seen nearest to visual field ``f`` (other than
        ``besides``)."""
        vf = self.memory.visual_fields
        cu, cv = vf.centre(f)
        best, best_key = None, None
        for c in percept.conditions:
            if c.kind in _OTHERS and c != besides:
                hu, hv = vf.centre(int(c.args[0]))
                key = ((hu - cu) ** 2 + (hv - cv) ** 2, c.kind, int(c.args[0]))
                if best_key is None or key < best_key:
                    best, best_key = c, key
        return best

    def _note_approach(self, pre: frozenset[Condition], action: TargetAction) -> None:
        """Remember a context the robot reached for an object from (its pooled prior)."""
        kind, f, eff, other = _social_parts(pre)
        (target,) = action.conditions
        if int(target.args[0]) != f:
            return                                  # a move beside the object, not a reach
        self._remember_approach(kind, (f, -1 if eff is None else eff, other))

    def _remember_approach(self, kind: str, row: tuple[int, int, Condition | None]) -> int:
        """The index of ``row`` among the remembered reaches for ``kind`` (added if new)."""
        i = self._approach_seen.get((kind, row))
        if i is None:
            rows = self._approaches.setdefault(kind, [])
            i = self._approach_seen[(kind, row)] = len(rows)
            rows.append(row)
            self._values_dirty.add(kind)
            self._join_near(kind, row[0])
        return i

    def watch_outcome(self, before: Percept, after: Percept) -> None:
        """Mirror valuing (``watch_weight`` > 0): a scene in which someone else's hand, seen
        nearest an object, moved it while another's hand was near counts towards the robot's
        pool of reaches as if its own finger had started where that hand was — valued by what
        the robot's own success signal would have said of the outcome: a give (the object,
        near a hand, left the table at the next look: 2) or a touch alone (1)."""
        w = self.cfg.watch_weight
        if w <= 0:
            return
        pending, self._watch_pending = self._watch_pending, None
        if pending is not None:
            kind, i, field = pending
            gone = (kind, field) in before.objects and all(k != kind for k, _ in after.objects)
            got = self._watched.setdefault((kind, i), [0.0, 0.0])
            got[0] += w * (2.0 if gone else 1.0)
            got[1] += w
            self._values_dirty.add(kind)
            self._forget_row(kind, i)
        if after.touching:
            return
        for kind, a in before.objects:
            now = [f for k, f in after.objects if k == kind]
            if len(now) != 1 or now[0] == a or sum(k == kind for k, _ in before.objects) != 1:
                continue
            actor = self._nearest_other(before, a)
            other = None if actor is None else self._nearest_other(before, a, besides=actor)
            if other is None:
                return                                  # nobody else there to give to
            i = self._remember_approach(kind, (a, int(actor.args[0]), other))
            self._watch_pending = (kind, i, now[0])
            return

    def _approach_arrays_of(self, kind: str) -> tuple[np.ndarray, ...] | None:
        """For every remembered reach for ``kind``, in the order they joined: the image
        centre of its object's field, its finger's and its other's centre relative to that
        (NaN where absent) and whether each is absent; extended as reaches join (a field's
        centre never moves)."""
        rows = self._approaches.get(kind)
        if not rows:
            return None
        got = self._approach_arrays.get(kind)
        if got is None or len(got[0]) < len(rows):
            vf = self.memory.visual_fields

            def centre(g: int | None) -> tuple[float, float]:
                return (np.nan, np.nan) if g is None or g < 0 else vf.centre(g)

            done = 0 if got is None else len(got[0])
            new = rows[done:]
            a_c = np.array([centre(r[0]) for r in new]).reshape(-1, 2)
            e_c = np.array([centre(r[1]) for r in new]).reshape(-1, 2)
            o_c = np.array([centre(None if r[2] is None else int(r[2].args[0]))
                            for r in new]).reshape(-1, 2)
            # with the finger's and the other's place relative to the object, and whether
            # each is missing
            add = (a_c, e_c - a_c, o_c - a_c, np.isnan(e_c[:, 0]), np.isnan(o_c[:, 0]))
            got = self._approach_arrays[kind] = (
                add if got is None else tuple(np.concatenate([a, b]) for a, b in zip(got, add, strict=True)))
        return got

    def _values_of(self, kind: str) -> dict:
        """The memo of ``kind``'s stage-4 values made from its reaches' (their pools, the
        values of its candidates; the reaches' own values and those near places are kept
        apart: :meth:`_row_stats`, :meth:`_reward_near`), kept while they hold
        (:meth:`_sync_values`; synced once for a whole decision, :meth:`_social_targets`)."""
        if not self._values_held:
            self._sync_values()
        got = self._kind_values.get(kind)
        if got is None:
            got = self._kind_values[kind] = {}
        return got

    def _sync_values(self) -> None:
        """Forget the kept stage-4 values that the memory's changes since they were kept
        may have moved, keep the rest.

        A kind's values are made of its remembered reaches (which only join), what was
        watched of them, the schemas of reaching for it from a context of its own
        (:func:`_is_social`), the values near the places of the kinds its reaches moved, and
        the target values of the stages before (made of plain reaches and general schemas,
        and of the pool of a plane, refreshed every ``plane_every`` steps while learning).
        So a changed stage-4 schema forgets its object's kind's values (and, kept apart, the
        values of that reach and near the places whose reaches it is among, and what read
        those: :meth:`_stamp_row`), as a reach joining does (and the values near the places
        it would be among the nearest reaches of: :meth:`_join_near`); motor
        schemas and perceptual ones forget nothing; any other change, the motor-vision map
        changing, a constraint lifting, a new ``plane_every`` epoch or learning starting or
        stopping forgets them all. The words heard after a kind's reaches
        (:meth:`_heard_counts`) are counted again when its reaches join or their schemas
        change, whatever else changes."""
        mem = self.memory
        epoch = (id(mem), self._map_version, self._learning, len(self.staging.lifted),
                 self.steps // self.cfg.plane_every if self._learning else None)
        sync = self._values_sync
        version = mem.version
        if sync[0] is None or sync[0][0] != id(mem) or sync[1] > version:
            self._heard_kept.clear()            # another memory: count every reach afresh
            self._heard_all = None
            self._forget_values()
            sync[0], sync[1] = epoch, version
            return
        dirty = self._values_dirty
        if sync[0] == epoch and sync[1] == version and not dirty:
            return
        every = sync[0] != epoch
        for sid in mem.changed_since(sync[1]):
            kind = _kind_changed(mem[sid])
            if kind is _EVERY_KIND:
                every = True
            elif kind is not None:
                dirty.add(kind)
                self._stamp_changed(kind, mem[sid])
                row = self._row_by_id.get(sid)          # its reach's words to count again
                if row is not None and row[0] in self._heard_kept:
                    self._heard_kept[row[0]].stale.add(row[1])
        sync[0], sync[1] = epoch, version
        if dirty:                       # their reaches joined or their schemas changed
            self._heard_all = None
            for k in dirty:
                if k in self._heard_kept:
                    self._heard_kept[k].counted = None
        if every:
            self._forget_values()
            return
        if not dirty:
            return
        for k in dirty:
            self._kind_values.pop(k, None)
        dirty.clear()

    def _forget_values(self) -> None:
        """Forget every kept stage-4 value."""
        self._kind_values.clear()
        self._values_dirty.clear()
        self._near_kept.clear()
        self._near_at.clear()
        self._near_readers.clear()
        self._near_users.clear()
        self._row_kept.clear()

    def _forget_row(self, kind: str, i: int) -> None:
        """Forget the kept value of the ``i``-th reach remembered for ``kind``, and so the
        values of ``kind`` made from it."""
        if self._row_kept.pop((kind, i), None) is not None:
            self._values_dirty.add(kind)

    def _forget_near(self, kind: str, f: int) -> None:
        """Forget the kept value near field ``f`` for ``kind``, and what read it (reaches'
        values, and values of kinds made from it)."""
        if self._near_kept.pop((kind, f), None) is None:
            return
        self._near_at[kind].discard(f)
        for user, i in self._near_users.pop((kind, f), ()):
            if i < 0:
                self._values_dirty.add(user)
            else:
                self._forget_row(user, i)

    def _stamp_row(self, kind: str, i: int) -> None:
        """The schema of the ``i``-th reach remembered for ``kind`` changed: forget its kept
        value and the values near places that read it (:meth:`_forget_near`)."""
        self._forget_row(kind, i)
        for f in self._near_readers.pop((kind, i), ()):
            self._forget_near(kind, f)

    def _join_near(self, kind: str, a: int) -> None:
        """A reach for ``kind`` with its object in field ``a`` joined: forget the kept values
        near the places whose nearest reaches it may now be among (within
        ``neighbour_radius``, and nearer than the farthest of a full selection; a hair's
        breadth wider, so that a tie can only forget)."""
        at = self._near_at.get(kind)
        if not at:
            return
        vf = self.memory.visual_fields
        u, v = vf.centre(a)
        unit = self.cfg.neighbour_radius * self.scale
        cap, slack = self.cfg.neighbours, 1e-9
        for f in list(at):
            cu, cv = vf.centre(f)
            d = math.sqrt((u - cu) * (u - cu) + (v - cv) * (v - cv)) / unit
            if d > 1.0 + slack:
                continue
            sel = self._near_rows.get((kind, f))
            if sel is not None and len(sel[2]) >= cap and d > sel[2][-1][0] + slack:
                continue
            self._forget_near(kind, f)

    def _stamp_changed(self, kind: str, s: Schema) -> None:
        """Stamp the reach whose schema ``s`` (a changed stage-4 schema of ``kind``) is, if
        it is one the robot remembers (:meth:`_stamp_row`): by its id once found, else by its
        context (a schema made for a reach remembered before it had one)."""
        row = self._row_by_id.get(s.id)
        if row is None:
            if not isinstance(s.action, TargetAction) or len(s.action.conditions) != 1:
                return
            _, f, eff, other = _social_parts(s.pre)
            (target,) = s.action.conditions
            if target.kind != "effector" or int(target.args[0]) != f:
                return                                  # a move beside, not a reach
            i = self._approach_seen.get((kind, (f, -1 if eff is None else eff, other)))
            if i is None:
                return
            row = (kind, i)
        self._stamp_row(*row)

    def approach_value(self, kind: str, f: int, eff: int | None, other: Condition | None) -> float:
        """Predicted (chained) reward of reaching for an object of ``kind`` in field ``f`` with
        the finger in ``eff`` and ``other`` (hand or effector) nearest: that context's own
        schema, pulled towards the prior of the most similar reaches the robot made (see
        :meth:`_approach_prior`)."""
        return self._approach(kind, f, eff, other)[0]

    def approach_familiar(self, kind: str, f: int, eff: int | None, other: Condition | None) -> bool:
        """Whether the robot has made a reach like this one (see :meth:`_approach_prior`):
        a reach unlike any it made is novel."""
        return self._approach(kind, f, eff, other)[1]

    def _approach(self, kind: str, f: int, eff: int | None, other: Condition | None, *,
                  before_others: bool = False) -> tuple[float, bool, float]:
        """(value, familiar, evidence): the estimate, whether any reach alike was made, and
        how many activations (real and pseudo) stand behind the estimate. ``before_others``:
        the reaches alike pulled towards what reaching there was worth before others were
        seen (:meth:`_approach_prior`)."""
        memo = self._values_of(kind)
        key = ("approach_before_others" if before_others else "approach", f, eff, other)
        hit = memo.get(key)
        if hit is not None:
            return hit
        prior, familiar, evidence = self._approach_prior(kind, f, eff, other,
                                                         before_others=before_others)
        s = self.memory.lookup(self.social_context(kind, f, eff, other), self._goto(f))
        if s is None:
            value = prior
        else:
            n, n0 = s.activations, self.cfg.prior_weight
            value = (n * self._social_value(s, (kind, -1)) + n0 * prior) / (n + n0)
            familiar = True
            evidence += n
        memo[key] = got = (value, familiar, evidence)
        return got

    def _social_value(self, s: Schema, owner: tuple[str, int] | None = None) -> float:
        """A stage-4 schema's value: its mean reward, or the discounted value of reaching
        again for the objects it moved, where they went (from what the robot's reaches for
        objects near there have brought since others were seen). ``owner``: whose kept value
        this one is ((kind, reach), or (kind, -1) for a value of that kind's): it then holds
        only while the values near places it read do (:meth:`_forget_near`)."""
        r = s.mean_reward
        chain = 0.0
        for st in s.post:
            c = st.condition
            if c.kind == "object" and c not in s.pre:
                moved, where = str(c.args[0]), int(c.args[1])
                if owner is not None:
                    users = self._near_users.get((moved, where))
                    if users is None:
                        self._near_users[(moved, where)] = {owner}
                    else:
                        users.add(owner)
                chain += st.probability * self._reward_near(moved, where)
        return max(r, self.cfg.discount * min(1.0, chain))

    def _reward_near(self, kind: str, f: int) -> float:
        """Mean reward of the robot's reaches (since others were seen) for objects of ``kind``
        within ``neighbour_radius`` of field ``f``, activation-weighted over the nearest
        ``neighbours``; with none, what it knew of reaching there before (unchained). Kept
        until one of those reaches changes or another joins them (:meth:`_stamp_row`,
        :meth:`_join_near`)."""
        if not self._values_held:
            self._sync_values()
        kept = self._near_kept.get((kind, f))
        if kept is not None:
            return kept[0]
        value = None
        if self._approaches.get(kind):
            rows = self._nearest(self._near_rows, (kind, f), kind, self.cfg.neighbours,
                                 lambda start: self._distance_near(kind, f, start))
            total = acts = 0.0
            readers = self._near_readers
            for i in rows:
                n = self._row_schema(kind, i)
                if n is not None:
                    total += n.total_reward
                    acts += n.activations
                got = readers.get((kind, i))    # a change of any of them forgets it
                if got is None:
                    readers[(kind, i)] = {f}
                else:
                    got.add(f)
            if acts:
                value = total / acts
        if value is None:
            value = self.target_value(kind, f, 0)
        self._near_kept[(kind, f)] = (value,)
        at = self._near_at.get(kind)
        if at is None:
            self._near_at[kind] = {f}
        else:
            at.add(f)
        return value

    def _approach_prior(self, kind: str, f: int, eff: int | None, other: Condition | None, *,
                        before_others: bool = False) -> tuple[float, bool, float]:
        """The pooled value of the most similar reaches the robot made, and whether there were
        any: similar in how they looked from the object — where the finger started and where
        the other's hand was, relative to the object in the image, each within
        ``approach_similarity`` px plus ``approach_weber`` of its distance from the object (a
        far hand need not be placed as precisely as a near one), into the same plane of its
        motor space wherever the object lay (``approach_anywhere``; off: the object itself
        within ``neighbour_radius``) — weighted by activations, and pulled towards a baseline: its
        reaches for objects near there with the other where it is now (from anywhere),
        else all its reaches for objects near there, else what it knew of reaching for the
        object there before others were seen. Returned with whether there were reaches alike and the
        activations behind the estimate (with ``approach_shrinkage`` pseudo-activations).
        ``before_others``: the baseline is what it knew of reaching for the object there
        before others were seen (task mode, ``approach_task_prior``): the reaches near there
        are mostly those it chose to make, from where reaching had given.

        Which reaches are nearest is geometry alone: it is kept per candidate as reaches join
        (and redone when the motor-vision map changes); the values with ``kind``'s."""
        k = self.cfg.approach_shrinkage
        if not self._approaches.get(kind):
            return self.target_value(kind, f), False, k
        own = self._approach_seen.get((kind, (f, -1 if eff is None else eff, other)))
        g = None if other is None else int(other.args[0])
        wide = 4 * self.cfg.neighbours
        base = None if before_others else (
            self._pool(self._baseline_rows(kind, f, g), own, wide)
            or self._pool(self._baseline_rows(kind, f, None, near=True), own, wide))
        baseline = self.target_value(kind, f) if base is None else base[0] / base[1]
        alike = self._pool(self._valued(kind, self._alike_rows(kind, f, g, eff)), own,
                           self.cfg.neighbours)
        if alike is None:
            return baseline, False, k
        # a few lucky reaches say little: they are pulled towards the baseline
        return (alike[0] + k * baseline) / (alike[1] + k), True, alike[1] + k

    def _baseline_rows(self, kind: str, f: int, g: int | None, *, near: bool = False
                       ) -> list[tuple[int, float, int]]:
        """The reaches behind the baseline of :meth:`_approach_prior`, valued
        (:meth:`_valued`): for objects near field ``f`` with the other in ``g``, from
        anywhere (``near``: every reach for objects near ``f``). Kept with ``kind``'s
        values: every candidate for the object shares them."""
        memo = self._values_of(kind)
        key = ("baseline", f, g, near)
        got = memo.get(key)
        if got is None:
            rows = self._pool_rows.fresh(self._map_version)
            wide = 4 * self.cfg.neighbours
            if near:
                nearest = self._nearest(rows, ("near", kind, f), kind, wide + 1,
                                        lambda start: self._distance_near(kind, f, start))
            else:
                nearest = self._nearest(rows, ("with", kind, f, g), kind, wide + 1,
                                        lambda start: self._distance_with(kind, f, g, start))
            got = memo[key] = self._valued(kind, nearest)
        return got

    def _valued(self, kind: str, nearest: list[int]) -> list[tuple[int, float, int]]:
        """(index, value, activations) of each of the ``nearest`` reaches for ``kind`` whose
        schema is there (:meth:`_row_stats`), in order."""
        if not self._values_held:
            self._sync_values()
        kept = self._row_kept
        out = []
        for i in nearest:
            got = kept.get((kind, i))
            stats = self._row_stats(kind, i) if got is None else got[0]
            if stats is not None:
                out.append((i, stats[0], stats[1]))
        return out

    def _alike_rows(self, kind: str, f: int, g: int | None, eff: int | None) -> list[int]:
        """The (at most ``neighbours`` + 1) reaches for ``kind`` most alike a reach for field
        ``f`` with the finger in ``eff`` and the other in ``g``, nearest first (see
        :meth:`_approach_prior`). Geometry alone: kept per map version and extended as
        reaches join, for the moves beside the object (:meth:`_beside`) together with it."""
        store = self._alike_store.fresh(self._map_version)
        n = len(self._approaches[kind])
        key = (kind, f, g, eff)
        got = store.get(key)
        if got is not None and got[0] == n:
            return got[1]
        effs = [eff, *(e for e in self._beside(f) if e != eff)]
        kept = []
        for e in effs:
            x = store.get((kind, f, g, e))
            if x is None:
                x = store[(kind, f, g, e)] = _nearest_entry()
            kept.append(x)
        stale = [j for j, x in enumerate(kept) if x[0] < n]
        effs, kept = [effs[j] for j in stale], [kept[j] for j in stale]
        start = min(x[0] for x in kept)                 # measure the reaches joined since
        # how unlike each reach is in its object's place and the other's (kept, extended)
        seen = store.get((kind, f, g))
        if seen is None or len(seen) < n:
            done = 0 if seen is None else len(seen)
            if self.cfg.approach_anywhere:      # alike wherever, in the same plane of reach
                more = np.where(self._row_planes(kind)[done:] == _plane_code(self._reach_plane(f)),
                                self._distance_offset(kind, 2, f, g, done), np.inf)
            else:
                more = self._distance_with(kind, f, g, done)
            seen = store[(kind, f, g)] = more if seen is None else np.concatenate([seen, more])
        # only reaches alike in their object's place and the other's can be alike at all
        rows = np.flatnonzero(seen[start:] <= 1.0) + start
        dist = np.maximum(seen[rows, None], self._distance_offsets(kind, 1, f, effs, rows=rows))
        _extend_nearest_many(kept, rows, dist, n, self.cfg.neighbours + 1)
        return store[key][1]

    def _distance_offsets(self, kind: str, column: int, f: int, gs: list[int | None],
                          start: int = 0, *, rows: np.ndarray | None = None) -> np.ndarray:
        """:meth:`_distance_offset` of every remembered reach from the ``start``-th on (or of
        the reaches ``rows``, by index) for each field in ``gs`` (columns)."""
        arrays = self._approach_arrays_of(kind)
        pick = slice(start, None) if rows is None else rows
        rel = arrays[column][pick]
        out = np.empty((len(rel), len(gs)))
        known = [j for j, g in enumerate(gs) if g is not None]
        if len(known) < len(gs):
            missing = np.where(arrays[column + 2][pick], 0.0, np.inf)
            for j, g in enumerate(gs):
                if g is None:
                    out[:, j] = missing
        if known:
            vf = self.memory.visual_fields
            hu, hv = vf.centre(f)
            centres = np.array([vf.centre(gs[j]) for j in known])
            ou, ov = centres[:, 0] - hu, centres[:, 1] - hv
            tolerance = (self.cfg.approach_similarity * self.scale
                         + self.cfg.approach_weber * np.hypot(ou, ov))
            du = rel[:, 0, None] - ou[None, :]
            dv = rel[:, 1, None] - ov[None, :]
            d = np.sqrt(du * du + dv * dv)               # NaN where the reach had none
            out[:, known] = np.where(np.isnan(d), np.inf, d) / tolerance
        return out

    def _nearest(self, store: dict, key: tuple, kind: str, cap: int,
                 distance: Callable[[int], np.ndarray | list[float]]) -> list[int]:
        """The (at most ``cap``) remembered reaches for ``kind`` nearest by ``distance`` (ties
        by the order they joined) among those within distance 1, as indices. ``distance(start)``
        gives the distances of the reaches from the ``start``-th on; the selection is kept
        under ``key`` in ``store`` and only the reaches that joined since are measured."""
        n = len(self._approaches[kind])
        got = store.get(key)
        if got is None:
            got = store[key] = _nearest_entry()
        if got[0] < n:
            _extend_nearest(got, distance(got[0]), n, cap)
        return got[1]

    def _row_planes(self, kind: str) -> np.ndarray:
        """For every remembered reach for ``kind``: the plane of the robot's motor space its
        object's field is reached in (:func:`_plane_code`; kept until the motor-vision map
        changes or a reach joins)."""
        rows = self._approaches[kind]
        memo = self._planes_of_rows.fresh(self._map_version)
        got = memo.get(kind, np.empty(0))
        if len(got) < len(rows):                   # reaches only join: code the new ones
            got = memo[kind] = np.concatenate(
                [got, [_plane_code(self._reach_plane(r[0])) for r in rows[len(got):]]])
        return got

    def _distance_near(self, kind: str, f: int, start: int) -> np.ndarray | list[float]:
        """How far the object of each remembered reach for ``kind`` (from the ``start``-th on)
        was from field ``f``, in units of ``neighbour_radius`` (a list for the few that
        joined since a kept selection was extended: the same numbers, without numpy's cost
        on one or two rows)."""
        a_c = self._approach_arrays_of(kind)[0][start:]
        cu, cv = self.memory.visual_fields.centre(f)
        if len(a_c) <= 4:
            unit = self.cfg.neighbour_radius * self.scale
            return [math.sqrt((u - cu) * (u - cu) + (v - cv) * (v - cv)) / unit
                    for u, v in a_c.tolist()]
        du, dv = a_c[:, 0] - cu, a_c[:, 1] - cv
        # (the squares summed as two columns: the same bytes as np.sum over axis 1, at a
        # fraction of its cost on the few reaches joined since)
        return np.sqrt(du * du + dv * dv) / (self.cfg.neighbour_radius * self.scale)

    def _distance_with(self, kind: str, f: int, g: int | None, start: int) -> np.ndarray:
        """How unlike each remembered reach for ``kind`` (from the ``start``-th on) is in
        where its object was (against field ``f``) and its other (against field ``g``
        relative to ``f``), whichever is further, in units of each's tolerance."""
        return np.maximum(np.asarray(self._distance_near(kind, f, start), dtype=float),
                          self._distance_offset(kind, 2, f, g, start))

    def _distance_offset(self, kind: str, column: int, f: int, g: int | None, start: int
                         ) -> np.ndarray:
        """How unlike each remembered reach for ``kind`` (from the ``start``-th on) is in where
        its finger (``column`` 1) or its other (2) lay relative to its object, against field
        ``g`` relative to field ``f`` now: in units of the tolerance (1 = just alike); a
        missing one matches only a missing one."""
        return self._distance_offsets(kind, column, f, [g], start)[:, 0]

    @staticmethod
    def _pool(valued: list[tuple[int, float, int]], own: int | None, limit: int
              ) -> tuple[float, float] | None:
        """(sum of value x activations, activations) over the ``limit`` first of the
        ``valued`` reaches (:meth:`_valued`) other than the ``own``-th, or None if there are
        none."""
        total = acts = 0.0
        found = 0
        for i, v, n in valued:
            if found >= limit:
                break
            if i == own:
                continue
            total += v * n
            acts += n
            found += 1
        return (total, acts) if found else None

    def _row_stats(self, kind: str, i: int) -> tuple[float, int] | None:
        """(value, activations) of the ``i``-th reach remembered for ``kind``, or None if its
        schema is gone; kept until its schema or what was watched of it changes, or a value
        near a place it read does (:meth:`_forget_row`, :meth:`_forget_near`)."""
        if not self._values_held:
            self._sync_values()
        kept = self._row_kept.get((kind, i))
        if kept is not None:
            return kept[0]
        n = self._row_schema(kind, i)
        got = None if n is None else (self._social_value(n, (kind, i)), n.activations)
        seen = self._watched.get((kind, i))
        if seen is not None:                       # watched, valued by its outcome
            own_v, own_n = got if got is not None else (0.0, 0)
            total = own_v * own_n + seen[0]
            got = (total / (own_n + seen[1]), own_n + seen[1])
        self._row_kept[(kind, i)] = (got,)
        return got

    def _row_schema(self, kind: str, i: int) -> Schema | None:
        """The schema of the ``i``-th reach remembered for ``kind`` (as the memory has it now;
        once found, by its id: a schema keeps its id and is never removed)."""
        keys = self._approach_keys.setdefault(kind, [])
        rows = self._approaches[kind]
        while len(keys) < len(rows):                     # the schema keys of new reaches
            a, e, o = rows[len(keys)]
            keys.append((self.social_context(kind, a, None if e < 0 else e, o), self._goto(a)))
        key = keys[i]
        if isinstance(key, int):
            return self.memory[key]
        s = self.memory.lookup(*key)
        if s is not None:
            keys[i] = s.id
            self._row_by_id[s.id] = (kind, i)
        return s

    def word_goal(self, kind: str, heard: frozenset[Condition]) -> float:
        """What the words in ``heard`` say of ``kind``, from the robot's own experience: each
        word is a goal of its own (:meth:`_word_share`), and what they say is the sum — so
        a word that follows every kind alike (a request word said with every request) adds
        nothing, and does not drown the one beside it that names a kind."""
        return sum(self._word_share(kind, str(c.args[0]))
                   for c in sorted(heard, key=lambda c: str(c.args[0])))

    def _word_share(self, kind: str, word: str) -> float:
        """What hearing ``word`` says of ``kind``: of how often its reaches for each kind of
        object were followed by hearing it, the share that falls to ``kind`` — an estimate
        of "which kind brings this word", 1 when only reaches for ``kind`` ever did, 1 /
        kinds when it follows every kind alike. How often is counted over every reach it
        made since others were seen, from anywhere and for the object anywhere (``$x`` over
        places): its schemas' post-condition probabilities, activation-weighted.

        A word is relied on only where its experience says it goes with that kind: 0 unless
        reaches for ``kind`` were followed by it more often than reaches for the other kinds
        by at least ``word_reliability`` standard errors (a two-proportion z over the
        activations) — words that follow every kind alike, as shuffled ones do, say
        nothing, not whatever their noise favours. 0 if no reach was ever followed by it."""
        counts = {k: (hits.get(word, 0.0), acts) for k, (hits, acts) in self._heard_counts().items()}
        hits, acts = counts.get(kind, (0.0, 0.0))
        all_hits = sum(h for h, _ in counts.values())
        all_acts = sum(a for _, a in counts.values())
        if not hits or all_acts <= acts:
            return 0.0                      # never followed by it, or no other kind
        rest = (all_hits - hits) / (all_acts - acts)
        pooled = all_hits / all_acts
        se = math.sqrt(max(pooled * (1.0 - pooled), 0.0) * (1.0 / acts + 1.0 / (all_acts - acts)))
        if se <= 0 or (hits / acts - rest) / se < self.cfg.word_reliability:
            return 0.0
        return (hits / acts) / sum(h / a for h, a in counts.values() if a > 0)

    def _heard_counts(self) -> dict[str, tuple[dict[str, float], float]]:
        """Per kind, over every reach for it since others were seen: (per word heard after
        them, its activation-weighted post-condition probability summed over the reaches;
        their activations). A kind's count is kept until its reaches join or their schemas
        change (:meth:`_sync_values`), shared by every word and set of words asked about
        (``word_goal``, ``name_of``)."""
        self._sync_values()
        got = self._heard_all
        if got is None:
            got = self._heard_all = {k: self._count_heard(k, rows)
                                     for k, rows in self._approaches.items()}
        return got

    def _count_heard(self, k: str, rows: list) -> tuple[dict[str, float], float]:
        """:meth:`_heard_counts` of kind ``k`` (its reaches ``rows``): what each reach's
        schema adds is kept by reach (:class:`_HeardCount`), and only the reaches that
        joined, whose schema changed or that have none yet are looked at again; the sums run
        over the reaches in order (a cumulative sum adds one after another, as a loop
        would)."""
        kept = self._heard_kept.get(k)
        if kept is None:
            kept = self._heard_kept[k] = _HeardCount()
        if kept.counted is not None:
            return kept.counted
        n = len(rows)
        look = sorted(kept.stale | kept.unresolved | set(range(kept.n, n)))
        kept.grow(n)
        for i in look:
            s = self._row_schema(k, i)
            if s is None:
                kept.unresolved.add(i)
                continue
            kept.unresolved.discard(i)
            if s is kept.schemas[i]:
                continue
            old = kept.schemas[i]
            if old is not None:
                for st in old.post:
                    if st.condition.kind == "heard":
                        kept.words[str(st.condition.args[0])][i] = 0.0
            kept.schemas[i] = s
            kept.acts[i] = s.activations
            for st in s.post:
                if st.condition.kind == "heard":
                    w = str(st.condition.args[0])
                    if w not in kept.words:
                        kept.words[w] = np.zeros(len(kept.acts))
                    kept.words[w][i] = s.activations * st.probability
        kept.stale.clear()
        hits = {w: float(np.cumsum(a[:n])[-1]) for w, a in kept.words.items()} if n else {}
        kept.counted = (hits, float(int(kept.acts[:n].sum())))
        return kept.counted

    def _beside(self, f: int) -> tuple[int, ...]:
        """Mapped table-plane fields within ``approach_radius`` of field ``f`` (nearest
        first, at most ``approach_fields``): where the finger may go before a reach."""
        got = self._near_fields.get(f)
        if got is not None:
            return got
        out: list[int] = []
        if len(self._eff_fields):
            c = np.asarray(self.memory.visual_fields.centre(f))
            d = np.sqrt(np.sum((self._eff_centres - c) ** 2, axis=1))
            radius = self.cfg.approach_radius * self.scale
            for i in np.argsort(d, kind="stable"):
                if d[i] > radius or len(out) >= self.cfg.approach_fields:
                    break
                g = int(self._eff_fields[i])
                if g != f and self._reach_plane(g) is False:
                    out.append(g)
        self._near_fields[f] = got = tuple(out)
        return got

    def _social_targets(self, percept: Percept, *, learn: bool, current: int | None,
                        task: bool = False) -> list[Choice]:
        """See :meth:`_social_candidates`: the kept values are synced once for the whole
        decision (nothing it does changes the memory, the map or what is dirty)."""
        self._sync_values()
        self._values_held = True
        try:
            return self._social_candidates(percept, learn=learn, current=current, task=task)
        finally:
            self._values_held = False

    def _social_candidates(self, percept: Percept, *, learn: bool, current: int | None,
                           task: bool = False) -> list[Choice]:
        """Once others are seen: for each object, reaching for it from where the finger is, or
        first moving the finger beside it (valued by the reach it leads to, discounted; not
        where the way there would pass through the object, :meth:`_sweeping`). In
        task mode a detour counts for the lower confidence bound of the reach it leads to
        (``caution`` standard errors below it, the spread bounded by the largest reward the
        robot has had): it goes round only when it knows that is better, not on a few lucky
        reaches. ``approach_task_prior`` (task mode): with ``"before_others"`` every
        reach's reaches alike are pulled towards what it knew of reaching there before
        others were seen; with ``"per_object"`` which object is acted on is what acting on
        it is worth as in play, and how, among the ways to act on it, by those values."""
        cfg = self.cfg
        eff = percept.effector_field
        out = []
        rule = cfg.approach_task_prior if task else "pooled"

        top = max(self.max_reward, 1.0)

        def sure(v: float, evidence: float) -> float:
            # the Bhatia-Davis bound on the spread of rewards in [0, top] with mean v
            if not task:
                return v
            return v - cfg.caution * math.sqrt(max(v * (top - v), 0.0) / max(evidence, 1.0))

        def worth(x: float, discount: float, own: float | None, said: float) -> float:
            # a candidate's value: the reach it is (or leads to, discounted), or what its own
            # schema brought if more, and the words heard (which say which object, not how:
            # the same for every way, unless word_goal_discounted)
            spoken = discount * said if cfg.word_goal_discounted else said
            return (discount * x if own is None else max(discount * x, own)) + spoken

        heard_now = percept.heard_conditions() if task else frozenset()
        start = current if current is not None else (None if eff is None else self.resolve(eff))
        for kind, f in percept.objects:
            # a word heard is a goal: acting on a kind that brought those words counts more
            said = cfg.word_goal * self.word_goal(kind, heard_now) if heard_now else 0.0
            h = self._nearest_other(percept, f)
            pre = self.social_context(kind, f, eff, h)
            # the reach from where the finger is, then each move beside the object first
            # (goal field, where the finger starts the reach), each with its motor field;
            # those not offered (below) are not valued
            ways = [(f, eff), *((g, g) for g in self._beside(f))]
            reach = self.resolve(f)
            ks = [reach, *(self.resolve(g) for g, _ in ways[1:])]
            swept = np.zeros(len(ks), dtype=bool)     # (ways[0] is the reach itself)
            if cfg.sweep_radius > 0 and len(ks) > 1:
                swept[1:] = self._sweeping(start, ks[1:], f)
            mine = []
            for (g, start_at), k, through in zip(ways, ks, swept, strict=True):
                if k is None or k == current or (g != f and k == reach):
                    continue                  # (a "move beside" that is the reach itself)
                if g != f and through:
                    continue                  # its way would pass through the object
                v, familiar, evidence = self._approach(kind, f, start_at, h,
                                                       before_others=rule == "before_others")
                way = None
                if rule == "per_object":
                    way, _, way_evidence = self._approach(kind, f, start_at, h, before_others=True)
                discount = 1.0
                if g != f:                    # a detour counts for its lower bound
                    v = sure(v, evidence)
                    way = None if way is None else sure(way, way_evidence)
                    discount = cfg.discount
                novel = learn and not familiar
                act = self._goto(g)
                s = self.memory.lookup(pre, act)
                own = self._social_value(s) if s is not None and g != f else None
                # a move beside the object is as exciting as the reach it leads to, one step
                # later: its novelty is that reach's
                mine.append((Choice("target", k, pre, act, novel, worth(v, discount, own, said),
                                    0 if s is None else s.activations,
                                    discount * (cfg.novelty_weight * novel + cfg.reward_weight * v)),
                             None if way is None else worth(way, discount, own, said)))
            if rule == "per_object" and mine:
                # the object is worth its best value; each way falls short of it by as much
                # as it falls short of the best way, before others
                best = max(c.value for c, _ in mine)
                best_way = max(w for _, w in mine)
                mine = [(replace(c, value=best - (best_way - w)), w) for c, w in mine]
            out += [c for c, _ in mine]
        return out

    def _body_arrays(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Joint angles (paper order) of every motor field it has run whose effector it has
        seen, and the mean image position it put the effector at (kept per map version)."""
        memo = self._body.fresh(self._map_version)
        got = memo.get("body")
        if got is None:
            ks = [k for k in self.joints if self._uv_n[k] > 0]
            if not ks:
                got = (np.zeros((0, 3)), np.zeros((0, 2)))
            else:
                got = (np.array([self.joints[k] for k in ks]),
                       self._uv_sum[ks] / self._uv_n[ks][:, None])
            memo["body"] = got
        return got if len(got[0]) else None

    def _body_norms(self, joints: np.ndarray) -> np.ndarray:
        """The squared norm of each row of ``joints`` (:meth:`_body_arrays`), kept with it."""
        memo = self._body.fresh(self._map_version)
        got = memo.get("norms")
        if got is None or got[0] is not joints:
            got = memo["norms"] = (joints, np.sum(joints ** 2, axis=1))
        return got[1]

    def _sweeping(self, start: int | None, goals: list[int | None], f: int) -> np.ndarray:
        """For each motor field in ``goals``: whether moving the finger there from motor field
        ``start`` would, by its own body's reckoning, pass within ``sweep_radius`` px of
        visual field ``f`` on its way or at its end — every joint at one speed (lowered and
        straightened first when leaving the raised plane), each point of the way where the
        nearest motor field it ran put its effector. False where it cannot tell. Kept, as
        the body it reckons from is, per motor-vision map (and motor fields it has run);
        read-only."""
        out = np.zeros(len(goals), dtype=bool)
        body = self._body_arrays()
        if start is None or start not in self.joints or body is None:
            return out
        memo = self._body.fresh(self._map_version)
        key = ("sweeping", start, tuple(goals), f, len(self.joints))
        got = memo.get(key)
        if got is not None:
            return got
        joints, uv = body
        idx = [i for i, k in enumerate(goals) if k is not None and k in self.joints]
        if not idx:
            return out
        q1 = np.asarray(self.joints[start])
        if self.cfg.straight_ways and q1[2] <= LIFT_FELT:
            hit = self._straight_sweeping(start, [goals[i] for i in idx], f)
            if hit is not None:
                out[idx] = hit
                out.flags.writeable = False
                memo[key] = out
                return out
        # where each way puts the effector, kept per start and goal (the same ways recur
        # from one decision to the next; only the field they must keep clear of changes)
        ways = memo.setdefault(("ways", start, len(self.joints)), {})
        new = [goals[i] for i in idx if goals[i] not in ways]
        if new:
            ways.update(zip(new, self._way_seen(q1, new, joints, uv), strict=True))
        at = [ways[goals[i]] for i in idx]
        flat = np.concatenate(at)
        cu, cv = self.memory.visual_fields.centre(f)
        r = self.cfg.sweep_radius * self.scale
        du, dv = flat[:, 0] - cu, flat[:, 1] - cv
        within = du * du + dv * dv <= r * r
        starts = np.cumsum([0, *(len(a) for a in at[:-1])])   # (every way has points)
        out[idx] = np.logical_or.reduceat(within, starts)
        out.flags.writeable = False                          # kept: read, never written
        memo[key] = out
        return out

    def _way_seen(self, q1: np.ndarray, goals: list[int], joints: np.ndarray, uv: np.ndarray
                    ) -> list[np.ndarray]:
        """For each motor field in ``goals``: the image points (px) of moving the finger there
        from joint angles ``q1`` by the body's reckoning (:meth:`_sweeping`): for each point
        of the way that counts, where the nearest motor field it ran (``joints``) put its
        effector (``uv``)."""
        q2 = np.array([self.joints[g] for g in goals])
        t = _WAY_FRACTIONS
        lower = (q1[2] > LIFT_FELT) & (q2[:, 2] <= LIFT_FELT)
        via = np.where(lower[:, None], np.array([q1[0], 0.0, 0.0]), q1)
        pts = np.concatenate([_leg(q1, via, t), _leg(via, q2, t)], axis=1)   # (goals, points, 3)
        # the way down counts only where there is one (else it is the start, where it is)
        valid = np.concatenate([np.repeat(lower[:, None], len(t), axis=1),
                                np.ones((len(goals), len(t)), dtype=bool)], axis=1)
        # the nearest motor field run to each point of the way that counts (not the way
        # down where there is none: half of them from a start on the table plane)
        counts = valid.reshape(-1)
        flat = pts.reshape(-1, 3)[counts]
        # (norms - 2 x.y, written into a kept buffer: the same numbers as the expression,
        # without a fresh array of a few hundred kB each time, which costs page faults)
        d = self._way_buffer
        if d is None or d.shape[0] < len(flat) or d.shape[1] != len(joints):
            d = self._way_buffer = np.empty((max(len(flat), 256), len(joints)))
        d = d[:len(flat)]
        np.matmul(flat, joints.T, out=d)
        d *= -2.0
        d += self._body_norms(joints)[None, :]
        at = uv[d.argmin(axis=1)]
        return np.split(at, np.cumsum(valid.sum(axis=1))[:-1])

    def _straight_sweeping(self, start: int, goals: list[int], f: int) -> np.ndarray | None:
        """:meth:`_sweeping` for a body whose moves over the table keep to a straight line
        (``straight_ways``): whether the segment in its image from where ``start`` put its
        effector to where each goal did passes within ``sweep_radius`` px of field ``f``.
        None where it has not seen its effector at ``start``."""
        if self._uv_n[start] <= 0:
            return None
        a = self._uv_sum[start] / self._uv_n[start]
        seen = np.array([self._uv_n[k] > 0 for k in goals])
        b = np.array([self._uv_sum[k] / self._uv_n[k] if ok else a
                      for k, ok in zip(goals, seen, strict=True)])
        c = np.asarray(self.memory.visual_fields.centre(f))
        d = b - a
        length = np.sum(d * d, axis=1)
        u = np.clip(np.where(length > 0, ((c - a) @ d.T) / np.where(length > 0, length, 1.0), 0.0),
                    0.0, 1.0)
        nearest = a + u[:, None] * d
        r = self.cfg.sweep_radius * self.scale
        return seen & (np.sum((nearest - c) ** 2, axis=1) <= r * r)


#: The fractions of a way's longest joint change at which :meth:`SocialValues._sweeping`
#: looks at each of its legs.
_WAY_FRACTIONS = np.linspace(0.0, 1.0, 9)[1:]


def _leg(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Points of a joint-space move from ``a`` (a row, or one per row of ``b``) to each row of
    ``b`` at fractions ``t`` of its longest joint change, every joint at the same speed (each
    stops when it arrives)."""
    a = np.broadcast_to(a, b.shape)
    d = b - a
    span = np.max(np.abs(d), axis=1)
    step = t[None, :, None] * span[:, None, None]
    return a[:, None, :] + np.sign(d)[:, None, :] * np.minimum(np.abs(d)[:, None, :], step)


def _nearest_entry() -> list:
    """A kept selection of nearest reaches: [reaches measured, the nearest's indices,
    (distance, index) of each] (see :func:`_extend_nearest`)."""
    return [0, [], []]


def _extend_nearest(entry: list, d: np.ndarray | list[float], n: int, cap: int) -> None:
    """Extend a kept selection (:func:`_nearest_entry`) with ``d``, the distances of the
    reaches from its measured-th on, to ``n`` reaches measured: the (at most ``cap``) nearest
    within distance 1, ties by the order they joined (a reach beyond the ``cap`` nearest
    never enters again: reaches only join)."""
    base = entry[0]
    if isinstance(d, list) or len(d) <= 32:     # the few joined since: plain Python is cheaper
        new = [(x, base + j) for j, x in enumerate(d if isinstance(d, list) else d.tolist())
               if x <= 1.0]
        new.sort()
    else:
        idx = (d <= 1.0).nonzero()[0]
        idx = idx[d[idx].argsort(kind="stable")][:cap]
        new = list(zip(d[idx].tolist(), (idx + base).tolist(), strict=True))
    _merge_nearest(entry, new[:cap], n, cap)


def _merge_nearest(entry: list, new: list[tuple[float, int]], n: int, cap: int) -> None:
    """Merge ``new`` (distance, index) pairs into a kept selection, keep the ``cap``
    nearest (ties by the order they joined) and mark ``n`` reaches measured."""
    if new:
        items = entry[2] + new
        items.sort()
        entry[2] = items[:cap]
        entry[1] = [i for _, i in entry[2]]
    entry[0] = n


def _extend_nearest_many(entries: list[list], rows: np.ndarray, dist: np.ndarray, n: int,
                         cap: int) -> None:
    """:func:`_extend_nearest` for each of ``entries`` at once, to ``n`` reaches measured:
    ``rows`` are the indices (ascending) of the reaches that may be within distance 1 of
    any of them (every other reach is not), ``dist`` their distances (a column per entry);
    each entry takes those from its measured-th on. The same selections as extending each
    alone, in one pass over the matrix."""
    firsts = r_l = d_l = None
    if len(rows):
        measured = np.array([x[0] for x in entries])
        r, c = ((dist <= 1.0) & (rows[:, None] >= measured[None, :])).nonzero()
        if len(r):
            d = dist[r, c]
            order = np.lexsort((r, d, c))          # by entry, then distance, then the order joined
            r, c, d = r[order], c[order], d[order]
            firsts = np.searchsorted(c, np.arange(len(entries) + 1)).tolist()
            r_l, d_l = rows[r].tolist(), d.tolist()
    for j, x in enumerate(entries):
        new = []
        if firsts is not None:
            a, b = firsts[j], min(firsts[j + 1], firsts[j] + cap)
            new = list(zip(d_l[a:b], r_l[a:b], strict=True))
        _merge_nearest(x, new, n, cap)


def _plane_code(plane: bool | None) -> float:
    """A reach plane as a number: 1 the raised plane, 0 the table plane, -1 not reachable."""
    return -1.0 if plane is None else float(plane)


class _HeardCount:
    """Per remembered reach for one kind (by index): its schema when counted, its
    activations, and per word heard after it its activation-weighted probability (0 where
    not heard); ``stale``: reaches whose schema has changed since; ``unresolved``: reaches
    with no schema yet; ``counted``: the count (:meth:`SocialValues._heard_counts`), None
    until taken again."""

    def __init__(self) -> None:
        self.n = 0
        self.schemas: list[Schema | None] = []
        self.acts = np.zeros(0, dtype=np.int64)
        self.words: dict[str, np.ndarray] = {}
        self.stale: set[int] = set()
        self.unresolved: set[int] = set()
        self.counted: tuple[dict[str, float], float] | None = None

    def grow(self, n: int) -> None:
        """Make room for ``n`` reaches."""
        if n > len(self.acts):
            size = max(n, 2 * len(self.acts), 64)
            self.acts = np.concatenate([self.acts, np.zeros(size - len(self.acts), dtype=np.int64)])
            self.words = {w: np.concatenate([a, np.zeros(size - len(a))])
                          for w, a in self.words.items()}
        self.schemas.extend([None] * (n - len(self.schemas)))
        self.n = max(self.n, n)


#: :func:`_kind_changed` of a change that may move every kind's values.
_EVERY_KIND = "<every kind>"


def _kind_changed(s: Schema) -> str | None:
    """Whose stage-4 values a change of schema ``s`` may move: the object kind of a
    specific stage-4 target schema, None for a motor schema without pre-conditions or a
    perceptual one (they move none), :data:`_EVERY_KIND` for any other."""
    action = s.action
    if action is None or (isinstance(action, MotorAction) and not s.pre and not s.is_general):
        return None
    if not s.is_general and isinstance(action, TargetAction) and _is_social(s.pre):
        for c in s.pre:
            if c.kind == "object":
                return str(c.args[0])
    return _EVERY_KIND


def _is_social(pre: frozenset[Condition]) -> bool:
    """Whether a target context is a stage-4 one (it names the finger or a hand)."""
    return any(c.kind in _OTHERS or c.kind == "effector" for c in pre)


def _social_parts(pre: frozenset[Condition]) -> tuple[str, int, int | None, Condition | None]:
    """(object kind, object field, effector field, the other's condition) of a stage-4
    context."""
    kind = f = eff = other = None
    for c in pre:
        if c.kind == "object":
            kind, f = str(c.args[0]), int(c.args[1])
        elif c.kind == "effector":
            eff = int(c.args[0])
        else:
            other = c
    assert kind is not None and f is not None
    return kind, f, eff, other
