"""Schema chaining (paper §IV.B, Fig. 2): the chaining graph and the planner.

Forward model of one step
-------------------------
Executing a schema in a predicted state gives a new predicted state: its
(grounded) post-conditions, each with its probability, plus the conditions of
the previous state that the step says nothing about. "Says nothing about" is
decided per *slot* (:attr:`Condition.slot`: the effector, objects of one kind,
...): a step whose post-conditions mention a slot replaces every prior
condition of that slot. ``touching`` and ``heard`` are transient and never
carried over.

Reliability of a plan
---------------------
The product, over every condition that a later step (its pre-conditions) or
the goal relies on, of the probability of that condition as a post-condition
of the step that produced it; conditions already true at the start count 1.
Side effects nobody relies on do not lower the reliability (paper §IV.C). In
``to_reward`` mode the last step's probability of being rewarded
(:attr:`Schema.reward_probability`) is a factor too. Among equally reliable
plans the shorter wins.

Search
------
Backward (regression) from the goal or from the rewarding schemas, choosing
only schemas that *produce* a condition of the subgoal (producer index; one that holds
in the state too, since an earlier step may undo it and a later one restore it), pruned by
relaxed forward reachability (the conditions reachable from the state in
``k`` steps ignoring deletions) and by branch-and-bound on reliability; each
candidate chain is then checked with the forward model above. The networkx
graph is not used for planning; it is built on demand for inspection and
export.

Specific over general
---------------------
As in :meth:`SchemaMemory.best_for_goal` (paper §IV.D, §V.D: "specific schemas
are always preferred over generalised schemas if both fulfil the same
conditions"): a general instance is never a step where a specific schema holds
its grounded context (shadowing, as everywhere in the memory), and a plan is
refused when one of its general steps starts from a predicted state in which a
specific schema applies that achieves what the step is relied on for (for the
last step of a plan to reward: that is rewarded). The specific schema's own
chain is found instead, however less reliable.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import networkx as nx

from socialpoint.agents.actions import Action
from socialpoint.agents.conditions import (
    Condition,
    StateIndex,
    Value,
    as_condition_set,
    binding_sort_key,
    condition_sort_key,
    normalise_state,
    variables_of,
)
from socialpoint.agents.schema import Schema
from socialpoint.validation import flag, integer

if TYPE_CHECKING:
    from socialpoint.agents.memory import Match, SchemaMemory

__all__ = ["MAX_PLAN_DEPTH", "Plan", "PlanStep", "TRANSIENT_KINDS", "chaining_graph", "plan"]

#: Longest plan :func:`plan` searches for (``max_depth``): the search recurses once per
#: step and keeps one level of relaxed reachability per step, so a depth beyond this
#: would end in a RecursionError or in memory exhausted (the robot plans 3 or 4 deep).
MAX_PLAN_DEPTH = 100

#: Condition kinds that do not persist from one step to the next.
TRANSIENT_KINDS: frozenset[str] = frozenset({"touching", "heard"})


@dataclass(frozen=True, slots=True, kw_only=True)
class PlanStep:
    """One step of a plan.

    Attributes:
        schema: The schema to execute.
        binding: Its variable binding.
        pre: Grounded pre-conditions.
        action: Grounded action (execute this).
        predicted: The predicted state after the step.
        relied_on: Post-conditions of this step that later steps or the goal
            rely on.
        probability: This step's factor of the plan reliability.
    """

    schema: Schema
    binding: Mapping[str, Value] = field(hash=False)
    pre: frozenset[Condition]
    action: Action
    predicted: frozenset[Condition]
    relied_on: frozenset[Condition]
    probability: float


@dataclass(frozen=True, slots=True, kw_only=True)
class Plan:
    """A chain of schemas from a state to a goal or a reward.

    Attributes:
        steps: The steps, first to execute first.
        reliability: Product of the step factors (see module docstring).
        goal: The goal conditions (``None`` in ``to_reward`` mode).
        to_reward: Planned to a rewarding schema.
        expected_reward: For ``to_reward``: probability of reaching the last
            step's pre-conditions times its mean reward; else 0.
    """

    steps: tuple[PlanStep, ...]
    reliability: float
    goal: frozenset[Condition] | None = None
    to_reward: bool = False
    expected_reward: float = 0.0

    def __len__(self) -> int:
        return len(self.steps)

    @property
    def actions(self) -> list[Action]:
        """The grounded actions, in order."""
        return [s.action for s in self.steps]

    @property
    def schema_ids(self) -> list[int]:
        """Ids of the schemas, in order."""
        return [s.schema.id for s in self.steps]

    def __str__(self) -> str:
        head = f"Plan of {len(self.steps)} step(s), reliability {self.reliability:.3f}"
        lines = [head]
        for i, s in enumerate(self.steps, start=1):
            b = (
                " with " + ", ".join(f"${k}={v}" for k, v in sorted(s.binding.items()))
                if s.binding
                else ""
            )
            lines.append(f"  {i}. schema {s.schema.id}{b}: {s.action}  (p={s.probability:.3f})")
        return "\n".join(lines)


# ---------------------------------------------------------------------------


def _simulate(
    state: frozenset[Condition],
    chain: list[Match],
    goal: frozenset[Condition] | None,
    to_reward: bool,
) -> Plan | None:
    """Forward-check ``chain`` from ``state``; the plan or None if invalid."""
    cur: dict[Condition, tuple[float, int | None]] = {c: (1.0, None) for c in state}
    relied: list[set[Condition]] = [set() for _ in chain]
    predicted: list[frozenset[Condition]] = []
    for i, m in enumerate(chain):
        for c in m.pre:
            got = cur.get(c)
            if got is None:
                return None
            if got[1] is not None:
                relied[got[1]].add(c)
        post = {c: p for c, p in m.post.items() if p > 0}
        slots = {c.slot for c in post}
        nxt = {
            c: v
            for c, v in cur.items()
            if c.slot not in slots and c.kind not in TRANSIENT_KINDS
        }
        for c, p in post.items():
            nxt[c] = (p, i)
        cur = nxt
        predicted.append(frozenset(cur))
    if goal is not None:
        for c in goal:
            got = cur.get(c)
            if got is None:
                return None
            if got[1] is not None:
                relied[got[1]].add(c)
    steps = []
    chain_rel = 1.0
    for i, m in enumerate(chain):
        f = 1.0
        for c in sorted(relied[i], key=condition_sort_key):   # (floats: one order everywhere)
            f *= m.post[c]
        chain_rel *= f
        steps.append(
            PlanStep(
                schema=m.schema,
                binding=m.binding,
                pre=m.pre,
                action=m.action,
                predicted=predicted[i],
                relied_on=frozenset(relied[i]),
                probability=f,
            )
        )
    reliability = chain_rel
    expected = 0.0
    if to_reward:
        last = chain[-1].schema
        rp = last.reward_probability
        reliability *= rp
        steps[-1] = PlanStep(
            schema=steps[-1].schema,
            binding=steps[-1].binding,
            pre=steps[-1].pre,
            action=steps[-1].action,
            predicted=steps[-1].predicted,
            relied_on=steps[-1].relied_on,
            probability=steps[-1].probability * rp,
        )
        expected = chain_rel * last.mean_reward
    return Plan(
        steps=tuple(steps),
        reliability=reliability,
        goal=goal,
        to_reward=to_reward,
        expected_reward=expected,
    )


class _Planner:
    def __init__(
        self,
        memory: SchemaMemory,
        state: frozenset[Condition],
        goal: frozenset[Condition] | None,
        to_reward: bool,
        max_depth: int,
    ) -> None:
        self.m = memory
        self.state = state
        self.goal = goal
        self.to_reward = to_reward
        self.max_depth = max_depth
        self.reach: list[frozenset[Condition]] = [state]
        # _new[j]: the schemas applicable in reach[j] but not in reach[j - 1]
        self._new: list[list[Match]] = []
        self._new_general: list[dict[int, list[Match]]] = []
        self._index: dict[int, StateIndex] = {}
        self.best: Plan | None = None
        self._gen_cache: dict[tuple[int, tuple[tuple[str, Value], ...], int], list[Match]] = {}
        self._prod_cache: dict[tuple[Condition, int], list[tuple[tuple, Match]]] = {}
        self._spec_producers: dict[Condition, list[Match]] = {}
        self._pre_bound: dict[int, bool] = {}
        self._level: dict[int, int] = {}  # specific schema id -> first level it applies at
        # id(match) -> slots of its post-conditions (the matches live as long as the planner)
        self._post_slots: dict[int, frozenset[tuple[str, ...]]] = {}

    # relaxed reachability ---------------------------------------------------
    # Semi-naive: the schemas applicable at level j + 1 and not at level j are
    # those needing a condition that level j + 1 added (memory.newly_applicable).

    def reach_at(self, k: int) -> frozenset[Condition]:
        """Conditions reachable in <= k steps, ignoring deletions."""
        m = self.m
        while len(self.reach) <= k:
            j = len(self.reach) - 1
            cur = self.reach[j]
            nxt = set(cur)
            if j == 0:
                new_m = m.specific_matches(cur, outcomes=nxt)
                for gm in m.general_matches(cur):
                    new_m.append(gm)
                    nxt.update(c for c, p in gm.post.items() if p > 0)
            else:
                prev = self.reach[j - 1]
                new_m = (m.newly_applicable(StateIndex(prev), cur - prev, outcomes=nxt)
                         if cur is not prev else [])
            self._new.append(new_m)
            by_gid: dict[int, list[Match]] = {}
            level = self._level
            for mt in new_m:
                if mt.binding:  # general
                    by_gid.setdefault(mt.schema.id, []).append(mt)
                else:
                    level[mt.schema.id] = j
            self._new_general.append(by_gid)
            self.reach.append(frozenset(nxt) if len(nxt) != len(cur) else cur)
        return self.reach[k]

    def applicable_at(self, k: int) -> list[Match]:
        """Schemas whose pre-conditions may hold after <= k steps."""
        self.reach_at(k + 1)
        return [mt for j in range(k + 1) for mt in self._new[j]]

    def index_at(self, k: int) -> StateIndex:
        """The reach set of level ``k`` indexed by shape (cached)."""
        idx = self._index.get(k)
        if idx is None:
            idx = self._index[k] = StateIndex(self.reach_at(k))
        return idx

    # candidates -------------------------------------------------------------

    def _general_for(self, g: Schema, binding: Mapping[str, Value], k: int) -> list[Match]:
        """Instances of general ``g`` extending ``binding`` whose pre may hold after k steps."""
        gid = g.id
        key = (gid, tuple(sorted(binding.items())), k)
        got = self._gen_cache.get(key)
        if got is None:
            bound = self._pre_bound.get(gid)
            if bound is None:
                bound = self._pre_bound[gid] = g.variables <= variables_of(g.pre)
            if bound:  # its instances are among the applicable ones
                self.reach_at(k + 1)
                items = binding.items()
                got = [
                    mt
                    for j in range(k + 1)
                    for mt in self._new_general[j].get(gid, ())
                    if all(mt.binding.get(v) == x for v, x in items)
                ]
                if len(got) > 1:
                    got.sort(key=lambda mt: binding_sort_key(mt.binding))
            else:  # variables only the binding can bind
                got = self.m.general_matches(self.index_at(k), schema_ids=[gid], binding=binding)
            self._gen_cache[key] = got
        return got

    def _producers_of(self, c: Condition, k: int) -> list[tuple[tuple, Match]]:
        key = (c, k)
        got = self._prod_cache.get(key)
        if got is None:
            self.reach_at(k + 1)
            spec = self._spec_producers.get(c)
            if spec is None:
                spec = self._spec_producers[c] = [(mt.schema.id, mt) for mt in self.m.producers(c)]
            level = self._level
            got = [((sid, ()), mt) for sid, mt in spec if level.get(sid, k + 1) <= k]
            for g, b in self.m.general_producers(c):
                for gm in self._general_for(g, b, k):
                    if c not in gm.pre:
                        got.append(((g.id, tuple(sorted(gm.binding.items()))), gm))
            self._prod_cache[key] = got
        return got

    def producers(self, conds: Iterable[Condition], k: int) -> list[Match]:
        """Steps whose pre may hold after k steps and that produce one of ``conds``."""
        seen: set[tuple] = set()
        out: list[Match] = []
        for c in conds:
            for key, mt in self._producers_of(c, k):
                if key not in seen:
                    seen.add(key)
                    out.append(mt)
        return out

    def rewarding(self, k: int) -> list[Match]:
        """Rewarding schemas whose pre may hold after k steps (by id, then binding)."""
        out = [mt for mt in self.applicable_at(k) if mt.schema.rewarded > 0]
        out.sort(key=lambda mt: (mt.schema.id, binding_sort_key(mt.binding)))
        return out

    # search -----------------------------------------------------------------

    def _better(self, p: Plan) -> bool:
        b = self.best
        if b is None:
            return True
        if p.reliability != b.reliability:
            return p.reliability > b.reliability
        if len(p.steps) != len(b.steps):
            return len(p.steps) < len(b.steps)
        return p.expected_reward > b.expected_reward

    def _offer(self, chain: list[Match]) -> None:
        p = _simulate(self.state, chain, self.goal, self.to_reward)
        if p is not None and p.reliability > 0 and self._better(p) and not self._overridden(chain, p):
            self.best = p

    def _overridden(self, chain: list[Match], p: Plan) -> bool:
        """Does a specific schema override a general step of ``p`` (paper §IV.D)?

        A general step is overridden when, in the state it starts from, a
        specific schema applies that achieves what the step is there for: the
        conditions later steps or the goal rely on it for, or (the last step of
        a plan to reward) a reward — the preference of
        :meth:`SchemaMemory.best_for_goal`.
        """
        last = len(chain) - 1
        for i, m in enumerate(chain):
            if not m.is_general:
                continue
            before = self.state if i == 0 else p.steps[i - 1].predicted
            need = p.steps[i].relied_on
            if need:
                if self.m.best_for_goal(before, need, general=False) is not None:
                    return True
            elif self.to_reward and i == last:
                if self.m.rewarding_matches(before, general=False):
                    return True
        return False

    def _pruned(self, ub: float, length: int) -> bool:
        b = self.best
        if b is None:
            return False
        return ub < b.reliability or (ub == b.reliability and length >= len(b.steps))

    def regress(
        self,
        subgoal: frozenset[Condition],
        k: int,
        suffix: list[Match],
        ub: float,
        path: list[frozenset[Condition]],
    ) -> None:
        """Find prefixes of <= k steps making ``subgoal`` hold, then ``suffix``."""
        if subgoal <= self.state:
            self._offer(suffix)
            return
        if k == 0 or not subgoal <= self.reach_at(k):
            return
        if self._pruned(ub, len(suffix) + 1):
            return
        cands = []
        slots_of = self._post_slots
        for mt in self.producers(subgoal, k - 1):
            post = mt.post
            produced = [c for c in subgoal if post.get(c, 0.0) > 0]
            if not produced:
                continue
            post_slots = slots_of.get(id(mt))
            if post_slots is None:
                post_slots = slots_of[id(mt)] = frozenset(c.slot for c, p in post.items() if p > 0)
            rest = []
            ok = True
            for c in subgoal:
                if post.get(c, 0.0) > 0:
                    continue
                if c.slot in post_slots or c.kind in TRANSIENT_KINDS:
                    ok = False  # this step would clobber c
                    break
                rest.append(c)
            if not ok:
                continue
            f = 1.0
            for c in sorted(produced, key=condition_sort_key):  # (a set's order is the hash's)
                f *= post[c]
            cands.append((f, mt, frozenset(rest) | mt.pre))
        cands.sort(key=lambda t: (-t[0], t[1].schema.id))
        for f, mt, new_goal in cands:
            if new_goal in path:
                continue
            nub = ub * f
            if self._pruned(nub, len(suffix) + 1):
                continue
            path.append(new_goal)
            self.regress(new_goal, k - 1, [mt, *suffix], nub, path)
            path.pop()

    def run(self) -> Plan | None:
        D = self.max_depth
        if self.to_reward:
            finals = [(mt.schema.reward_probability, mt) for mt in self.rewarding(D - 1)]
            finals.sort(key=lambda t: (-t[0], t[1].schema.id))
            for f, mt in finals:
                if self._pruned(f, 1):
                    continue
                self.regress(mt.pre, D - 1, [mt], f, [mt.pre])
        else:
            assert self.goal is not None
            self.regress(self.goal, D, [], 1.0, [self.goal])
        return self.best


def plan(
    memory: SchemaMemory,
    state: Iterable[Condition] | StateIndex,
    goal: Iterable[Condition] | None = None,
    *,
    to_reward: bool = False,
    max_depth: int = 4,
) -> Plan | None:
    """The most reliable chain of schemas from ``state`` (see module docstring).

    Args:
        memory: The schema memory.
        state: The current ground state, or a :class:`StateIndex` of it.
        goal: Ground conditions to reach; or pass ``to_reward=True``.
        to_reward: Plan to any rewarding schema instead of a goal.
        max_depth: Maximum number of steps, in [1, :data:`MAX_PLAN_DEPTH`] (100).

    Returns:
        The plan, or None if none is found within ``max_depth``. A goal that
        already holds gives an empty plan of reliability 1.

    Raises:
        ValueError: Neither or both of ``goal`` and ``to_reward``; empty or
            non-ground goal; a ``max_depth`` that is not an integer in [1, 100].
        TypeError: ``memory`` is not a SchemaMemory; ``state`` or ``goal`` is
            not an iterable of conditions; ``to_reward`` is not a bool.
    """
    _check_memory(memory)
    to_reward = flag("to_reward", to_reward)
    if (goal is None) == (not to_reward):
        raise ValueError("pass exactly one of goal=... or to_reward=True")
    max_depth = integer("max_depth", max_depth, lo=1, hi=MAX_PLAN_DEPTH)
    st = state.state if isinstance(state, StateIndex) else normalise_state(state)
    goal_s: frozenset[Condition] | None = None
    if goal is not None:
        goal_s = as_condition_set(goal, name="goal")
        if not goal_s:
            raise ValueError("goal must not be empty")
        for c in goal_s:
            if not c.is_ground:
                raise ValueError(f"goal must be ground, got {c!r}")
        if goal_s <= st:
            return Plan(steps=(), reliability=1.0, goal=goal_s)
    return _Planner(memory, st, goal_s, to_reward, max_depth).run()


def _check_memory(memory: object) -> None:
    from socialpoint.agents.memory import SchemaMemory

    if not isinstance(memory, SchemaMemory):
        raise TypeError(f"expected a SchemaMemory, got {memory!r} ({type(memory).__name__})")


# ---------------------------------------------------------------------------


def _label(s: Schema) -> str:
    pre = ", ".join(str(c) for c in sorted(s.pre, key=condition_sort_key)) or "-"
    post = ", ".join(str(p.condition) for p in s.post) or "-"
    act = "(observed)" if s.action is None else str(s.action)
    return f"[{pre}] / {act} / [{post}]"


def chaining_graph(memory: SchemaMemory) -> nx.DiGraph:
    """Build the chaining graph of ``memory``.

    Nodes are schema ids with attributes ``label``, ``origin``, ``general``
    (bool), ``activations``, ``mean_reward``, ``reward_probability``.
    An edge A -> B (``kind="chain"``) means a post-condition that A produces
    (not among A's pre-conditions) satisfies a pre-condition of B
    (:meth:`SchemaMemory.consumers`: a general B whose pattern matches it, a
    general A's pattern matching B's condition); ``weight`` is the highest
    probability among those linking conditions and ``conditions`` lists them.
    Edges are added in (A, B) order. Mirror links are edges perceptual -> own with
    ``kind="mirror"``. All attributes are strings, numbers or bools, so the
    graph can be written as GraphML.

    Prefer :meth:`SchemaMemory.chaining_graph`, which caches the result.

    Raises:
        TypeError: ``memory`` is not a SchemaMemory.
    """
    _check_memory(memory)
    g = nx.DiGraph()
    for s in memory.schemas():
        g.add_node(
            s.id,
            label=_label(s),
            origin=s.origin.value,
            general=s.is_general,
            activations=s.activations,
            mean_reward=s.mean_reward,
            reward_probability=s.reward_probability,
        )
    links: dict[tuple[int, int], dict[Condition, float]] = {}
    consumers: dict[Condition, list[int]] = {}
    for a in memory.schemas():
        if a.is_perceptual:
            continue
        for st in a.post:
            c = st.condition
            if c in a.pre:
                continue  # not brought about by a
            cons = consumers.get(c)
            if cons is None:
                cons = consumers[c] = [s.id for s in memory.consumers(c)]
            for b in cons:
                if b != a.id:
                    d = links.setdefault((a.id, b), {})
                    d[c] = max(d.get(c, 0.0), st.probability)
    for (a, b), conds in sorted(links.items()):
        g.add_edge(
            a,
            b,
            kind="chain",
            weight=max(conds.values()),
            conditions="; ".join(str(c) for c in sorted(conds, key=condition_sort_key)),
        )
    for pid, oid in sorted(memory.mirror_links()):
        g.add_edge(pid, oid, kind="mirror", weight=1.0, conditions="; ".join(
            str(c) for c in sorted(memory.goal_of(pid), key=condition_sort_key)
        ))
    return g
