"""SchemaMemory: record experience, look schemas up, generalise, mirror others.

The memory is one class over four indexes, each in its own module:

* :mod:`~socialpoint.agents.specific_index` — specific schemas in buckets by
  exact pre-condition set, a condition -> pre-set inverted index, post-condition
  and producer indexes (``applicable`` costs ~ the pre-condition sets touching
  the state, not the number of schemas);
* :mod:`~socialpoint.agents.general_index` — general schemas by pattern shape
  and group, their cached instances and the shadowing of instances by specific
  schemas;
* :mod:`~socialpoint.agents.generalisation` — templates, motor-action lifts and
  the incremental making of general schemas;
* :mod:`~socialpoint.agents.mirror` — perceptual schemas, goals and mirror
  links.

:class:`~socialpoint.agents.matches.Match` and
:class:`~socialpoint.agents.matches.RecordResult` are what it answers with
(re-exported here). Everything outside the memory (planner, persistence,
tables, controllers) uses the public methods of :class:`SchemaMemory` only.

Preference of specific over general schemas (paper §IV.D, §V.D): a general
schema instantiated under a binding is *shadowed* — never returned — when a
specific schema with exactly that grounded context (pre-conditions and action)
exists; this is how a counter-example overrides the generalisation for its
field. Beyond that, goal lookups (and each step of a plan) rank any applicable
specific schema above any general one.
"""

from __future__ import annotations

import dataclasses
import numbers
from collections.abc import Iterable, Iterator, Mapping
from typing import TYPE_CHECKING, Any

from socialpoint.agents.actions import Action, MotorAction, TargetAction
from socialpoint.agents.conditions import (
    Condition,
    StateIndex,
    Value,
    as_condition_set,
    match,
    normalise_state,
)
from socialpoint.agents.general_index import GeneralIndex
from socialpoint.agents.generalisation import Generaliser
from socialpoint.agents.matches import Match, RecordResult
from socialpoint.agents.mirror import WORLD_KINDS, MirrorIndex, world_change
from socialpoint.agents.schema import (
    Origin,
    PostConditionStats,
    Schema,
    freeze_binding,
)
from socialpoint.agents.specific_index import SpecificIndex
from socialpoint.agents.visual_fields import VisualFields
from socialpoint.validation import flag, integer, number, probability

if TYPE_CHECKING:
    import networkx as nx

    from socialpoint.agents.planning import Plan

__all__ = ["Match", "RecordResult", "SchemaMemory", "WORLD_KINDS", "world_change"]

_EMPTY: frozenset[Condition] = frozenset()


def _check_ground_set(name: str, conds: Iterable[Condition]) -> frozenset[Condition]:
    return as_condition_set(conds, name=name)


def _check_ground_condition(condition: object) -> None:
    """Refuse anything but a ground :class:`Condition` (a query's ``condition``).

    Raises:
        TypeError: Not a Condition.
        ValueError: It holds a variable.
    """
    if not isinstance(condition, Condition):
        raise TypeError(f"condition must be a Condition, got {condition!r}")
    if not condition.is_ground:
        raise ValueError(f"condition must be ground, got {condition!r}")


def _check_recorded(pre: frozenset[Condition], action: Action) -> None:
    """Refuse a context :meth:`SchemaMemory.record` cannot record: a target action or a
    pre-condition holding a variable.

    Raises:
        ValueError: Naming the first one.
    """
    if isinstance(action, TargetAction) and not all(c.is_ground for c in action.conditions):
        raise ValueError(f"recorded action must be ground, got {action}")
    for c in pre:
        if not c.is_ground:
            raise ValueError(f"recorded pre-condition must be ground, got {c!r}")


def _is_id(x: object) -> bool:
    """Whether ``x`` can be a schema id: an integer (numpy's too), never a bool or float."""
    return type(x) is int or (isinstance(x, numbers.Integral) and not isinstance(x, bool))


def _check_action(action: object, *, perceptual: bool) -> Action:
    """``action`` if it is an action (or ``None`` for a perceptual context)."""
    if isinstance(action, (MotorAction, TargetAction)) or (perceptual and action is None):
        return action  # type: ignore[return-value]
    expected = "MotorAction, TargetAction or None" if perceptual else "MotorAction or TargetAction"
    raise TypeError(f"action must be {expected}, got {action!r} ({type(action).__name__})")


def _inconsistency(s: Schema, by_id: Mapping[int, Schema]) -> str | None:
    """What makes a restored schema unlike any the memory makes, or None: its origin
    against what it is (general, perceptual, a counter-example), what it refers to, and
    its statistics."""
    general, perceptual = s.is_general, s.is_perceptual
    if general != (s.origin is Origin.GENERALISED):
        return f"origin {s.origin.value!r} for a {'general' if general else 'specific'} schema"
    if perceptual != (s.origin is Origin.OBSERVATION):
        return f"origin {s.origin.value!r} for a {'perceptual' if perceptual else 'motor'} schema"
    if (s.counter_example_of is not None) != (s.origin is Origin.COUNTER_EXAMPLE):
        return f"origin {s.origin.value!r} with counter_example_of {s.counter_example_of!r}"
    if s.counter_example_of is not None and (
            s.counter_example_of == s.id or not by_id[s.counter_example_of].is_general):
        return f"a counter-example of schema {s.counter_example_of}, which is not a general schema"
    if s.examples and not general:
        return "a specific schema with examples"
    if perceptual and s.pre != normalise_state(s.pre):
        return "a perceptual context without the touching() its sensor's touch implies"
    for st in s.post:
        if st.trials > s.activations:
            return (f"post-condition {st.condition!r} tried {st.trials} times in "
                    f"{s.activations} activations")
    return None


class SchemaMemory:
    """A robot's schema memory (paper §IV).

    Args:
        visual_fields: The robot's visual fields (a new empty set by default);
            saved and loaded with the memory.
        min_examples: Specific schemas needed to make a general one (>= 2).
        predict_threshold: A general schema predicts the post-conditions with
            at least this probability; a missing predicted one is a failure.
        general_threshold: Post-conditions of a specific schema with at least
            this probability take part in generalisation.
        lift_threshold: A motor action is treated as the target action
            "End effector in field f" when its context-free schema gives that
            effector post-condition with at least this probability (and more
            successes than any other effector field that reaches it; the fields
            below it do not count).
        link_threshold: Post-conditions with at least this probability make up
            a schema's goal for mirror links.
        retain_experience: When a general schema predicts an experience correctly,
            also keep (create or update) the specific schema of that context, so
            that the memory knows every place it has acted in, not only the
            places where its generalisation failed. Off by default (the paper
            creates specific schemas only for counter-examples).

    Raises:
        ValueError: A parameter out of range.
    """

    def __init__(
        self,
        *,
        visual_fields: VisualFields | None = None,
        min_examples: int = 3,
        predict_threshold: float = 0.5,
        general_threshold: float = 0.5,
        lift_threshold: float = 0.8,
        link_threshold: float = 0.5,
        retain_experience: bool = False,
    ) -> None:
        min_examples = integer("min_examples", min_examples, lo=2)   # (numpy's too: an int)
        if visual_fields is not None and not isinstance(visual_fields, VisualFields):
            raise TypeError(f"visual_fields must be VisualFields, got {visual_fields!r}")
        self.visual_fields: VisualFields = visual_fields if visual_fields is not None else VisualFields()
        self.min_examples = min_examples
        self.predict_threshold = probability("predict_threshold", predict_threshold)
        self.general_threshold = probability("general_threshold", general_threshold)
        self.lift_threshold = probability("lift_threshold", lift_threshold)
        self.link_threshold = probability("link_threshold", link_threshold)
        self.retain_experience = flag("retain_experience", retain_experience)

        self._next_id = 0
        self._version = 0
        self._version_beyond_motor = 0
        self._changes: list[int] = []          # the id of the schema each version changed
        self._schemas: dict[int, Schema] = {}
        # condition -> the one object of it stored in the memory (see _intern)
        self._canon: dict[Condition, Condition] = {}
        # (pre, action) -> id of every specific and perceptual (action None) schema
        self._by_key: dict[tuple[frozenset[Condition], Action], int] = {}
        self._spec = SpecificIndex()
        self._gen = GeneralIndex(self._schemas, self._by_key, self._spec, self._canon)
        self._generaliser = Generaliser(self._schemas, self._gen, self._spec.by_motor)
        self._mirror = MirrorIndex(self._schemas, self._gen.info)
        self._graph_cache: tuple[int, Any] | None = None

    # ------------------------------------------------------------------ basics

    def __len__(self) -> int:
        return len(self._schemas)

    def __iter__(self) -> Iterator[Schema]:
        return iter(list(self._schemas.values()))

    def __contains__(self, schema_id: object) -> bool:
        # (True == 1 and 1.0 == 1 as dict keys: only integers are ids)
        return _is_id(schema_id) and schema_id in self._schemas

    def __getitem__(self, schema_id: int) -> Schema:
        """The schema with id ``schema_id`` (an int; numpy integers are taken).

        Raises:
            KeyError: No schema with this id (naming it), or not an integer id
                (``True``, ``1.0``); every method taking a schema id raises the same.
        """
        s = self._schemas.get(schema_id) if _is_id(schema_id) else None
        if s is None:
            raise KeyError(f"no schema with id {schema_id!r}")
        return s

    def __repr__(self) -> str:
        return (
            f"SchemaMemory({len(self._schemas)} schemas: {len(self._gen.info)} general, "
            f"{len(self._mirror.perceptual)} perceptual; {len(self.visual_fields)} visual fields)"
        )

    @property
    def version(self) -> int:
        """Increases on every change (for caches)."""
        return self._version

    @property
    def version_beyond_motor(self) -> int:
        """Increases on every change of a schema other than a plain motor schema (no
        pre-conditions, a ground motor action): for caches of what only those decide."""
        return self._version_beyond_motor

    def changed_since(self, version: int) -> list[int]:
        """Ids of the schemas added or changed since ``version`` (one per version, in order;
        an id appears once per change): for caches that can keep what the changes leave
        alone.

        Raises:
            ValueError: ``version`` is not a version this memory has had.
        """
        if isinstance(version, bool) or not isinstance(version, int) or not 0 <= version <= self._version:
            raise ValueError(f"version must be an int in [0, {self._version}], got {version!r}")
        return self._changes[version:]

    def _changed(self, s: Schema) -> None:
        self._version += 1
        self._changes.append(s.id)
        if s.pre or s.is_general or not isinstance(s.action, MotorAction):
            self._version_beyond_motor += 1

    @property
    def next_id(self) -> int:
        """The id the next new schema will get (saved and restored with the memory)."""
        return self._next_id

    def schemas(self) -> list[Schema]:
        """All schemas in id order."""
        return [self._schemas[i] for i in sorted(self._schemas)]

    def specific_schemas(self) -> list[Schema]:
        """Specific (executable, variable-free) schemas in id order."""
        return [self._schemas[i] for i in sorted(self._spec.matches)]

    def general_schemas(self) -> list[Schema]:
        """General schemas in id order."""
        return [self._schemas[i] for i in sorted(self._gen.info)]

    def perceptual_schemas(self) -> list[Schema]:
        """Perceptual schemas (no action) in id order."""
        return [self._schemas[i] for i in sorted(self._mirror.perceptual)]

    def find(self, pre: Iterable[Condition], action: Action) -> Schema | None:
        """The specific or perceptual schema with exactly this context, or None (a
        perceptual context is read as :meth:`record_observation` stores it: with
        ``touching()`` implied by a sensor's touch).

        Raises:
            TypeError: ``pre`` is not a set of conditions, or ``action`` is not
                an action or ``None`` (perceptual).
        """
        pre_s = _check_ground_set("pre", pre)
        act = _check_action(action, perceptual=True)
        if act is None:
            pre_s = normalise_state(pre_s)
        return self.lookup(pre_s, act)

    def lookup(self, pre: frozenset[Condition], action: Action | None) -> Schema | None:
        """:meth:`find` for a context the caller made itself — a frozenset of ground
        conditions and an action (a perceptual context as it is stored) — without checking
        them: the hot path of a controller valuing many candidates a step. Anything else
        gives a wrong answer, not an error; use :meth:`find`."""
        sid = self._by_key.get((pre, action))
        return None if sid is None else self._schemas[sid]

    def counter_examples(self, general_id: int) -> list[Schema]:
        """Counter-examples recorded against general schema ``general_id``, in id order.

        Empty for a schema that is not general.

        Raises:
            KeyError: No schema with this id.
        """
        self[general_id]
        return [self._schemas[i] for i in sorted(self._spec.counter_examples.get(general_id, ()))]

    def config(self) -> dict[str, Any]:
        """Constructor parameters (without visual fields)."""
        return {
            "min_examples": self.min_examples,
            "predict_threshold": self.predict_threshold,
            "general_threshold": self.general_threshold,
            "lift_threshold": self.lift_threshold,
            "link_threshold": self.link_threshold,
            "retain_experience": self.retain_experience,
        }

    def restore(self, schemas: Iterable[Schema], *, next_id: int | None = None) -> None:
        """Put saved schema snapshots back into this empty memory (the load entry point).

        The snapshots are installed in id order exactly as they are (ids,
        statistics, origins, examples); every index, the shadowing of general
        instances and the mirror links are rebuilt from them.

        Args:
            schemas: The snapshots, in any order.
            next_id: The id the next new schema will get; at least one more
                than the highest id (the default).

        Raises:
            TypeError: An item is not a :class:`Schema`.
            ValueError: The memory is not empty, or a schema is invalid here
                (a duplicate id or context, a general perceptual schema, a
                reference to a missing schema), or ``next_id`` is below an
                existing id. The message names the schema.
        """
        if self._schemas:
            raise ValueError(f"restore needs an empty memory; this one holds {len(self._schemas)} schemas")
        items = list(schemas)
        for s in items:
            if not isinstance(s, Schema):
                raise TypeError(f"restore: expected Schema, got {s!r} ({type(s).__name__})")
        by_id = {s.id: s for s in items}
        ordered = sorted(items, key=lambda s: s.id)
        for s in ordered:
            refs = list(s.examples) + ([s.counter_example_of] if s.counter_example_of is not None else [])
            for r in refs:
                if r not in by_id:
                    raise ValueError(f"schema {s.id} refers to missing schema {r}")
            problem = _inconsistency(s, by_id)
            if problem:
                raise ValueError(f"schema {s.id}: {problem}")
        for s in ordered:
            try:
                self._install(self._interned(s))
            except ValueError as e:
                raise ValueError(f"schema {s.id}: {e}") from None
            except TypeError as e:
                raise TypeError(f"schema {s.id}: {e}") from None
        if next_id is not None:
            if isinstance(next_id, bool) or not isinstance(next_id, int):
                raise TypeError(f"next_id must be an int, got {next_id!r}")
            if next_id < self._next_id:
                raise ValueError(f"next_id {next_id} is below an existing schema id")
            self._next_id = next_id

    # ------------------------------------------------------------------ installing

    def _intern(self, conds: frozenset[Condition]) -> frozenset[Condition]:
        """``conds`` made of the memory's canonical condition objects.

        Equal conditions stored anywhere in the memory are one object, so set
        and dict lookups among them stop at the identity test (no ``__eq__``).
        """
        canon = self._canon
        out = []
        same = True
        for c in conds:
            k = canon.get(c)
            if k is None:
                canon[c] = k = c
            elif k is not c:
                same = False
            out.append(k)
        return conds if same else frozenset(out)

    def _intern_action(self, action: Action) -> Action:
        if isinstance(action, TargetAction):
            conds = self._intern(action.conditions)
            if conds is not action.conditions:
                return TargetAction(conds)
        return action

    def _interned(self, s: Schema) -> Schema:
        """``s`` with canonical conditions (an equal snapshot)."""
        canon = self._canon
        pre = self._intern(s.pre)
        action = self._intern_action(s.action)
        post = []
        for st in s.post:
            c = canon.setdefault(st.condition, st.condition)
            post.append(st if c is st.condition else PostConditionStats(c, st.successes, st.trials))
        return dataclasses.replace(s, pre=pre, action=action, post=tuple(post))

    def _new_id(self) -> int:
        i = self._next_id
        self._next_id += 1
        return i

    def _install(
        self, s: Schema, covering: list[tuple[Schema, dict[str, Value]]] | None = None
    ) -> None:
        """Add a new schema to every index.

        ``covering``: the general schemas (with bindings) whose context a new
        specific schema takes over, if already known.
        """
        if s.id in self._schemas:
            raise ValueError(f"duplicate schema id {s.id}")
        self._schemas[s.id] = s
        self._next_id = max(self._next_id, s.id + 1)
        self._changed(s)
        if s.action is None:
            if s.is_general:
                raise ValueError(f"schema {s.id}: perceptual schemas must be ground")
            self._by_key[(s.pre, None)] = s.id
            self._mirror.add_perceptual(s)
            self._mirror.update(s, self.link_threshold)
            return
        if s.is_general:
            self._gen.add(s)
            self._mirror.update(s, self.link_threshold)
            return
        key = (s.pre, s.action)
        if key in self._by_key:
            raise ValueError(f"schema {s.id}: context already held by schema {self._by_key[key]}")
        self._by_key[key] = s.id
        if self._gen:
            self._gen.shadow(self._gen.for_context(s.pre, s.action) if covering is None else covering)
        self._spec.add(s)
        if isinstance(s.action, MotorAction) and not s.pre:
            self._generaliser.refresh_lift(s, self.lift_threshold)
        self._generaliser.dirty.add(s.id)
        self._mirror.update(s, self.link_threshold)

    def _replace(self, new: Schema, new_post: Iterable[Condition] = ()) -> None:
        """Replace the snapshot of an existing schema (same context)."""
        sid = new.id
        self._schemas[sid] = new
        self._changed(new)
        if sid in self._gen:
            self._gen.replace(new)
            self._mirror.update(new, self.link_threshold)
            return
        if new.action is None:
            self._mirror.index_conditions(new, new_post)
            self._mirror.update(new, self.link_threshold)
            return
        self._spec.replace(new, new_post)
        self._generaliser.dirty.add(sid)
        if not new.pre and isinstance(new.action, MotorAction):
            self._generaliser.refresh_lift(new, self.lift_threshold)
        self._mirror.update(new, self.link_threshold)

    # ------------------------------------------------------------------ mirror links

    def mirror_links(self) -> frozenset[tuple[int, int]]:
        """Links ``(perceptual_id, own_id)`` between observed and own schemas."""
        return frozenset(self._mirror.links)

    def goal_of(self, schema_id: int) -> frozenset[Condition]:
        """The world change a schema brings about (its mirror-link goal).

        Raises:
            KeyError: No schema with this id.
        """
        self[schema_id]
        return self._mirror.goal_of.get(schema_id, _EMPTY)

    def linked_schemas(self, schema_id: int) -> list[Schema]:
        """The schemas a mirror link joins to ``schema_id``, in id order.

        For a perceptual schema: the own schemas that achieve what it saw;
        for an own schema: the observations of others achieving its goal.

        Raises:
            KeyError: No schema with this id.
        """
        self[schema_id]
        return [self._schemas[i] for i in sorted(self._mirror.linked(schema_id))]

    def schemas_with_goal(self, goal: Iterable[Condition]) -> list[Schema]:
        """Own (executable) schemas whose mirror-link goal is ``goal``.

        The rule of the mirror links: specific schemas whose goal equals
        ``goal`` (id order), then general schemas whose goal pattern matches it.

        Args:
            goal: Ground world conditions (e.g. a :func:`world_change`).
        """
        goal_s = _check_ground_set("goal", goal)
        if not goal_s:
            return []
        return [self._schemas[i] for i in self._mirror.own_for_goal(goal_s)]

    def perceptual_with(self, condition: Condition) -> list[Schema]:
        """Perceptual schemas with ``condition`` among their pre- or post-conditions.

        E.g. every observation of another agent in which a word was heard:
        ``memory.perceptual_with(heard("ball"))``. Id order.

        Raises:
            TypeError: ``condition`` is not a Condition.
        """
        if not isinstance(condition, Condition):
            raise TypeError(f"condition must be a Condition, got {condition!r}")
        return [self._schemas[i] for i in sorted(self._mirror.by_condition.get(condition, ()))]

    def record_observation(
        self, pre: Iterable[Condition], post: Iterable[Condition]
    ) -> RecordResult:
        """Record watching another agent act: a perceptual schema (no action).

        Args:
            pre: What was seen before (e.g. ``{obj("block", 12), hand(3)}``).
            post: What was seen after.

        Returns:
            What happened (the perceptual schema created or updated).
        """
        pre_s = self._intern(normalise_state(_check_ground_set("pre", pre)))
        post_s = self._intern(normalise_state(_check_ground_set("post", post)))
        sid = self._by_key.get((pre_s, None))
        if sid is None:
            s = Schema(
                id=self._new_id(),
                pre=pre_s,
                action=None,
                post=tuple(PostConditionStats(c, 1, 1) for c in post_s),
                activations=1,
                origin=Origin.OBSERVATION,
            )
            self._install(s)
            return RecordResult(schema=s, created=True, new_post=post_s)
        new, added = self._schemas[sid].observed(post_s, 0.0)
        self._replace(new, added)
        return RecordResult(schema=new, created=False, new_post=added)

    def achieving_schemas(
        self, observed_pre: Iterable[Condition], observed_post: Iterable[Condition]
    ) -> list[Match]:
        """Which of my own schemas achieve what I just saw another agent do.

        The observed goal is :func:`world_change` (objects that appeared
        where they were not); own schemas are linked by the same rule, so this
        is what the mirror links answer. A pantomime (no object change) gives
        ``[]``.

        Returns:
            Matches, specific before general, then most reliable for the goal
            first. A general schema's variables are bound by the goal and then
            by matching its pre-conditions against ``observed_pre``.
        """
        pre_s = normalise_state(_check_ground_set("observed_pre", observed_pre))
        post_s = normalise_state(_check_ground_set("observed_post", observed_post))
        goal = world_change(pre_s, post_s)
        if not goal:
            return []
        out: list[tuple[tuple[bool, float, int], Match]] = []
        for oid in self._mirror.own_for_goal(goal):
            s = self._schemas[oid]
            if oid in self._gen:
                # the goal binds what it can; the rest is bound from the
                # observed pre-state (e.g. where the object was)
                general_goal = self._mirror.goal_of[oid]
                for b in match(general_goal, goal):
                    if frozenset(c.ground(b) for c in general_goal) != goal:
                        continue                 # two patterns on one condition of the goal
                    for b2 in match(s.pre, pre_s, b) if s.variables - set(b) else [b]:
                        if s.variables - set(b2):
                            continue
                        m = Match.of(s, b2)
                        if (m.pre, m.action) in self._by_key:
                            continue  # shadowed by a specific schema
                        out.append(((True, -m.reliability(goal), oid), m))
            else:
                m = self._spec.matches[oid]
                out.append(((False, -m.reliability(goal), oid), m))
        out.sort(key=lambda t: t[0])
        return [m for _, m in out]

    # ------------------------------------------------------------------ recording

    def record(
        self,
        pre: Iterable[Condition],
        action: Action,
        post: Iterable[Condition],
        reward: float = 0.0,
    ) -> RecordResult:
        """Learn from one experience: in state ``pre``, ``action`` led to ``post``.

        * If a specific schema has exactly this context (``pre``, ``action``)
          it is updated.
        * Otherwise, if general schemas cover the context, they are used for
          the prediction and updated; if every one of them is contradicted
          (a predicted post-condition is missing) a specific counter-example
          schema is created and the failures counted.
        * Otherwise a new specific schema is created.

        Args:
            pre: The pre-condition set the caller chose (stored as given).
            action: A ground :class:`MotorAction` or :class:`TargetAction`.
            post: The state after (``touching()`` is added when any sensor
                touches).
            reward: Reward received (a finite number; numpy scalars are taken).

        Raises:
            TypeError / ValueError: Bad conditions, action or reward.
        """
        pre_s = _check_ground_set("pre", pre)
        if not isinstance(action, (MotorAction, TargetAction)):
            raise TypeError(
                f"action must be MotorAction or TargetAction, got {action!r}; "
                "use record_observation for perceptual schemas"
            )
        _check_recorded(pre_s, action)
        post_s = normalise_state(_check_ground_set("post", post))
        reward = number("reward", reward)   # numpy scalars too (an env's rewards)
        pre_s, post_s, action = self._intern(pre_s), self._intern(post_s), self._intern_action(action)

        sid = self._by_key.get((pre_s, action))
        if sid is not None:
            new, added = self._schemas[sid].observed(post_s, reward)
            self._replace(new, added)
            return RecordResult(schema=new, created=False, new_post=added)

        generals = self._gen.for_context(pre_s, action) if self._gen else []
        if generals:
            consistent: list[tuple[float, int, Schema, Mapping[str, Value]]] = []
            failed: list[tuple[float, int, Schema, Mapping[str, Value], frozenset]] = []
            for g, b in generals:
                predicted = frozenset(
                    p.condition.substitute(b) for p in g.post if p.probability >= self.predict_threshold
                )
                conf = g.reliability(p.condition for p in g.post if p.probability >= self.predict_threshold)
                missing = predicted - post_s
                new, _ = g.observed(post_s, reward, b, add_new=False)
                if missing:
                    new = new.with_changes(failures=new.failures + 1)
                    failed.append((conf, g.id, new, b, missing))
                else:
                    consistent.append((conf, g.id, new, b))
                self._replace(new)
            if consistent:
                consistent.sort(key=lambda t: (-t[0], t[1]))
                _, _, g, b = consistent[0]
                if self.retain_experience:
                    s = self._new_specific(pre_s, action, post_s, reward, Origin.EXPERIENCE, None)
                    return RecordResult(schema=s, created=True, new_post=post_s, general=g,
                                        binding=freeze_binding(b))
                return RecordResult(schema=g, created=False, general=g, binding=freeze_binding(b))
            failed.sort(key=lambda t: (-t[0], t[1]))
            _, gid, g, b, missing = failed[0]
            s = self._new_specific(
                pre_s, action, post_s, reward, Origin.COUNTER_EXAMPLE, gid, covering=generals
            )
            return RecordResult(
                schema=s,
                created=True,
                new_post=post_s,
                general=g,
                binding=freeze_binding(b),
                counter_example=True,
                missing=missing,
            )
        s = self._new_specific(pre_s, action, post_s, reward, Origin.EXPERIENCE, None, covering=[])
        return RecordResult(schema=s, created=True, new_post=post_s)

    def _new_specific(
        self,
        pre: frozenset[Condition],
        action: Action,
        post: frozenset[Condition],
        reward: float,
        origin: Origin,
        counter_of: int | None,
        covering: list[tuple[Schema, dict[str, Value]]] | None = None,
    ) -> Schema:
        s = Schema(
            id=self._new_id(),
            pre=pre,
            action=action,
            post=tuple(PostConditionStats(c, 1, 1) for c in post),
            activations=1,
            total_reward=reward,
            rewarded=int(reward > 0),
            origin=origin,
            counter_example_of=counter_of,
        )
        self._install(s, covering)
        return s

    def would_be_new(self, pre: Iterable[Condition], action: Action) -> bool:
        """Would recording in this context create a new schema?

        True when no specific schema has this exact context and no general
        schema covers it (a general schema may still be contradicted, giving a
        counter-example; that is not predictable in advance). For ``action``
        ``None`` the question is about perceptual schemas.

        Raises:
            TypeError: ``pre`` is not a set of conditions, or ``action`` is not
                an action or ``None``.
            ValueError: ``pre`` or ``action`` is not ground (as :meth:`record` and
                :meth:`record_observation` refuse them).
        """
        pre_s = _check_ground_set("pre", pre)
        _check_action(action, perceptual=True)
        if action is None:
            return (normalise_state(pre_s), None) not in self._by_key
        if (pre_s, action) in self._by_key:     # (ground: recorded contexts are)
            return False
        _check_recorded(pre_s, action)    # a context record refuses: the same errors
        if not self._gen:
            return True
        return not self._gen.for_context(pre_s, action)

    # ------------------------------------------------------------------ lookups

    def applicable(self, state: Iterable[Condition] | StateIndex) -> list[Match]:
        """Schemas whose pre-conditions hold in ``state`` (ground conditions, or a
        :class:`StateIndex` of them).

        Specific schemas first (in no particular order), then unshadowed
        general schemas under every binding that grounds them. Perceptual
        schemas are not executable and are not returned.

        Raises:
            TypeError: ``state`` is not an iterable of :class:`Condition`.
            UnboundVariableError: A state condition holds a variable.
        """
        idx = state if isinstance(state, StateIndex) else None
        st = idx.state if idx is not None else normalise_state(state)
        out: list[Match] = []
        buckets = self._spec.buckets
        for ps in self._spec.satisfied_pre_sets(st):
            out.extend(buckets[ps].matches.values())
        if self._gen:
            out.extend(self._gen.matches(idx or StateIndex(st)))
        return out

    def best_for_goal(
        self,
        state: Iterable[Condition] | StateIndex,
        goal: Iterable[Condition],
        *,
        motor_only: bool = False,
        general: bool = True,
    ) -> Match | None:
        """The most reliable applicable schema whose post-conditions hold ``goal``.

        Reliability is the product of the goal conditions' probabilities. Any
        applicable specific schema is preferred to any general one; ties go to
        more activations, then the lower id.

        Args:
            state: The current ground state, or a :class:`StateIndex` of it.
            goal: Ground conditions to achieve (non-empty).
            motor_only: Only schemas with a :class:`MotorAction` — use this to
                resolve a target action without recursing into target actions.
            general: Fall back on general schemas when no specific one applies
                (``False``: specific schemas only).

        Raises:
            ValueError: Empty goal, or a goal holding a variable.
            TypeError: ``state`` or ``goal`` is not an iterable of conditions;
                ``motor_only`` or ``general`` is not a bool.
        """
        motor_only, general = flag("motor_only", motor_only), flag("general", general)
        goal_s = _check_ground_set("goal", goal)
        if not goal_s:
            raise ValueError("goal must not be empty")
        for c in goal_s:
            if not c.is_ground:
                raise ValueError(f"goal must be ground, got {c!r}")
        idx = state if isinstance(state, StateIndex) else None
        st = idx.state if idx is not None else normalise_state(state)
        goal_l = list(goal_s)
        best = self._spec.best_for_goal(st, goal_l, motor_only)
        if best is not None or not general:
            return best
        best_key: tuple[float, int, int] | None = None
        for m in self._gen.goal_matches(idx or StateIndex(st), goal_s):
            if motor_only and not isinstance(m.action, MotorAction):
                continue
            r = m.reliability(goal_l)
            key = (r, m.schema.activations, -m.schema.id)
            if r > 0 and (best_key is None or key > best_key):
                best, best_key = m, key
        return best

    def producers(self, condition: Condition) -> list[Match]:
        """Specific schemas that bring ``condition`` about (in post, not in pre), in id order.

        General schemas that could bring it about: :meth:`general_producers`.

        Raises:
            TypeError: ``condition`` is not a Condition.
            ValueError: ``condition`` holds a variable.
        """
        _check_ground_condition(condition)
        return [self._spec.matches[i] for i in sorted(self._spec.producers.get(condition, ()))]

    # ------------------------------------------------------------------ query surface
    # (what the planner, persistence, the tables and the mirror / word
    # learners use; nothing outside the memory modules reads the indexes)

    def specific_matches(
        self, state: Iterable[Condition] | StateIndex, *, outcomes: set[Condition] | None = None
    ) -> list[Match]:
        """Specific schemas whose pre-conditions all hold in ``state``.

        In no particular order; perceptual schemas are not included.

        Args:
            state: Ground conditions, or a :class:`StateIndex` of them.
            outcomes: If given, every post-condition of the returned schemas is
                added to this set (from the index, cheaper than iterating the
                matches: one step of relaxed reachability).
        """
        st = state.state if isinstance(state, StateIndex) else normalise_state(state)
        return self._specific_in(self._spec.satisfied_pre_sets(st), outcomes)

    def _specific_in(
        self, pre_sets: Iterable[frozenset[Condition]], outcomes: set[Condition] | None
    ) -> list[Match]:
        buckets = self._spec.buckets
        out: list[Match] = []
        for ps in pre_sets:
            bucket = buckets[ps]
            out.extend(bucket.matches.values())
            if outcomes is not None:
                outcomes.update(bucket.by_post)
        return out

    def general_matches(
        self,
        state: Iterable[Condition] | StateIndex,
        *,
        schema_ids: Iterable[int] | None = None,
        binding: Mapping[str, Value] | None = None,
    ) -> list[Match]:
        """General schemas applicable in ``state``, grounded under every binding that does it.

        Instances shadowed by a specific schema with the same grounded context
        are left out. General schemas with the same pre-condition patterns are
        matched together; the order is by their lowest id, then binding.

        Args:
            state: Ground conditions, or a :class:`StateIndex` of them (build
                one to reuse it over many calls).
            schema_ids: Only these general schemas.
            binding: Only bindings that extend this one.

        Raises:
            KeyError: An unknown schema id.
            ValueError: A schema id that is not general.
            TypeError: A bad ``state``, ``schema_ids`` or ``binding``.
        """
        idx = state if isinstance(state, StateIndex) else StateIndex(normalise_state(state))
        if binding is not None and not isinstance(binding, Mapping):
            raise TypeError(f"binding must be a mapping of variable names to values, got {binding!r}")
        ids: list[int] | None = None
        if schema_ids is not None:
            if isinstance(schema_ids, (int, str)):
                raise TypeError(f"schema_ids must be an iterable of ids, got {schema_ids!r}")
            ids = list(schema_ids)
            for gid in ids:
                if not (_is_id(gid) and gid in self._gen):
                    self[gid]
                    raise ValueError(f"schema {gid} is not general")
        return self._gen.matches(idx, ids, binding)

    def newly_applicable(
        self,
        state: Iterable[Condition] | StateIndex,
        added: Iterable[Condition],
        *,
        outcomes: set[Condition] | None = None,
    ) -> list[Match]:
        """Schemas applicable in ``state | added`` but not in ``state``.

        Those that need some condition of ``added``: the step of forward
        chaining (what becomes possible once a step's outcome, a heard word, a
        new object is added). Specific schemas first (in no particular order),
        then unshadowed general instances (ordered as :meth:`general_matches`).
        The cost depends on the schemas touching ``added``, not on ``state``.

        Args:
            state: Ground conditions, or a :class:`StateIndex` of them.
            added: Ground conditions added to it (those already in ``state``
                are ignored).
            outcomes: If given, every post-condition (probability > 0) of the
                returned schemas is added to this set (see
                :meth:`specific_matches`).
        """
        st = state.state if isinstance(state, StateIndex) else normalise_state(state)
        add = normalise_state(added, name="added") - st
        if not add:
            return []
        out = self._specific_in(self._spec.newly_satisfied_pre_sets(st, add), outcomes)
        if self._gen:
            gms = self._gen.new_matches(st, add)
            if outcomes is not None:
                for gm in gms:
                    outcomes.update(c for c, p in gm.post.items() if p > 0)
            out.extend(gms)
        return out

    def rewarding_matches(
        self, state: Iterable[Condition] | StateIndex, *, general: bool = True
    ) -> list[Match]:
        """Schemas applicable in ``state`` that were rewarded at least once.

        Specific schemas first (in no particular order), then unshadowed
        general instances (as :meth:`general_matches`).

        Args:
            state: Ground conditions, or a :class:`StateIndex` of them.
            general: Include general instances (``False``: specific only).

        Raises:
            TypeError: ``general`` is not a bool.
        """
        general = flag("general", general)
        if isinstance(state, StateIndex):
            idx: StateIndex | None = state
            st = state.state
        else:
            idx, st = None, normalise_state(state)
        out: list[Match] = []
        for ps in self._spec.satisfied_pre_sets(st):
            b = self._spec.buckets[ps]
            if b.rewarding:
                out.extend(b.matches[i] for i in b.rewarding)
        if general and self._gen.rewarding:
            out.extend(self._gen.matches(idx or StateIndex(st), self._gen.rewarding))
        return out

    def general_producers(self, condition: Condition) -> list[tuple[Schema, Mapping[str, Value]]]:
        """General schemas that could bring ``condition`` about, with the binding it fixes.

        A general schema qualifies when one of its post-condition patterns
        (not among its pre-condition patterns, probability > 0) grounds to
        ``condition``; the binding is what that grounding fixes. Variables it
        leaves free are bound by a state: pass the pair to
        :meth:`general_matches` (``schema_ids=[schema.id], binding=b``).
        Ordered by schema id, then post-condition.

        Raises:
            TypeError: ``condition`` is not a Condition.
            ValueError: ``condition`` holds a variable.
        """
        _check_ground_condition(condition)
        if not self._gen:
            return []
        schemas = self._schemas
        return [
            (schemas[gid], b)
            for gid, pat, b in self._gen.producer_patterns(condition)
            if schemas[gid].probability(pat) > 0
        ]

    def consumers(self, condition: Condition) -> list[Schema]:
        """Executable schemas that need ``condition`` (among their pre-conditions), in id order.

        For a ground condition: specific schemas holding it and general
        schemas with a pre-condition pattern matching it. For a pattern: specific
        schemas with a pre-condition it matches and general schemas with a
        pre-condition pattern of the same shape. Perceptual schemas are not
        executable: see :meth:`perceptual_with`.

        Raises:
            TypeError: ``condition`` is not a Condition.
        """
        if not isinstance(condition, Condition):
            raise TypeError(f"condition must be a Condition, got {condition!r}")
        spec = self._spec
        ids: set[int] = set()
        if condition.is_ground:
            for ps in spec.pre_sets_by_cond.get(condition, ()):
                ids.update(spec.buckets[ps].matches)
        else:
            for c in spec.pre_conds_by_shape.get(condition.shape, ()):
                if match([condition], [c]):
                    for ps in spec.pre_sets_by_cond[c]:
                        ids.update(spec.buckets[ps].matches)
        ids |= self._gen.consumers(condition)
        return [self._schemas[i] for i in sorted(ids)]

    # ------------------------------------------------------------------ generalisation

    def pending_generalisation(self) -> dict[str, list]:
        """What the next :meth:`generalise` call will re-examine (schema ids; JSON-ready).

        A memory rebuilt by :meth:`restore` re-examines every schema; pass this to
        :meth:`set_pending_generalisation` after restoring so that it generalises next
        exactly as this memory would (saved with a whole robot, see agent files)."""
        return self._generaliser.pending()

    def set_pending_generalisation(self, pending: Mapping[str, Any]) -> None:
        """Restore :meth:`pending_generalisation` of a saved memory (after :meth:`restore`).

        Raises:
            ValueError / KeyError / TypeError: A damaged record.
        """
        self._generaliser.set_pending(pending, self.general_threshold)

    def generalise(self) -> list[Schema]:
        """Make general schemas from groups of specific ones (paper §IV.D).

        A group is ``min_examples`` or more specific schemas that become equal
        when one visual-field value is replaced by ``$x`` throughout the
        pre-conditions, the action and the reliable post-conditions
        (probability >= ``general_threshold``; sensor-specific touch
        conditions are left out, ``touching()`` is kept). ``$x`` must occur
        in all three parts. Motor actions with a known reliable effect (see
        ``lift_threshold``) are first lifted to the target action
        "End effector in field f". Specific schemas are kept. The general
        schema starts with the summed statistics of its examples.

        Incremental: only schemas changed since the last call are re-examined.

        Returns:
            The general schemas created by this call, in id order.
        """
        return self._generaliser.generalise(
            min_examples=self.min_examples,
            general_threshold=self.general_threshold,
            new_id=self._new_id,
            install=self._install,
            replace=self._replace,
        )

    # ------------------------------------------------------------------ planning & graph

    def plan(
        self,
        state: Iterable[Condition] | StateIndex,
        goal: Iterable[Condition] | None = None,
        *,
        to_reward: bool = False,
        max_depth: int = 4,
    ) -> Plan | None:
        """Most reliable chain of schemas; see :func:`socialpoint.agents.planning.plan`."""
        from socialpoint.agents.planning import plan

        return plan(self, state, goal, to_reward=to_reward, max_depth=max_depth)

    def chaining_graph(self) -> nx.DiGraph:
        """The chaining graph (cached until the memory changes).

        See :func:`socialpoint.agents.planning.chaining_graph`.
        """
        from socialpoint.agents.planning import chaining_graph

        if self._graph_cache is None or self._graph_cache[0] != self._version:
            self._graph_cache = (self._version, chaining_graph(self))
        return self._graph_cache[1]
