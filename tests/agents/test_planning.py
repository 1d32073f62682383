"""Schema chaining and planning (paper §IV.B, Fig. 2)."""

from __future__ import annotations

import sys

import networkx as nx
import numpy as np
import pytest

from socialpoint.agents import (
    MotorAction,
    SchemaMemory,
    TargetAction,
    Var,
    effector,
    heard,
    obj,
    touching,
)
from socialpoint.agents.planning import MAX_PLAN_DEPTH

FAR, NEAR, MID = 203, 12, 90


def reach(f: int) -> TargetAction:
    return TargetAction({effector(f)})


def pointing_memory() -> SchemaMemory:
    """Only: point at far object (helper brings it near, p=0.8); touch near (reward)."""
    m = SchemaMemory()
    pre = [obj("block", FAR)]
    for brought in (True, True, True, False, True):
        where = NEAR if brought else FAR
        m.record(pre, reach(FAR), [effector(FAR), obj("block", where)])
    for _ in range(3):
        m.record(
            [obj("block", NEAR)],
            reach(NEAR),
            [obj("block", NEAR), effector(NEAR), touching("front")],
            reward=1.0,
        )
    return m


def test_two_step_chain_point_then_touch_to_reward():
    m = pointing_memory()
    point = m.find([obj("block", FAR)], reach(FAR))
    touch = m.find([obj("block", NEAR)], reach(NEAR))
    assert point.probability(obj("block", NEAR)) == pytest.approx(0.8)
    p = m.plan([obj("block", FAR)], to_reward=True)
    assert p is not None and p.schema_ids == [point.id, touch.id]
    assert p.actions == [reach(FAR), reach(NEAR)]
    assert p.reliability == pytest.approx(0.8)
    assert p.steps[0].relied_on == {obj("block", NEAR)}  # not the effector side effect
    assert p.steps[0].probability == pytest.approx(0.8)
    assert obj("block", NEAR) in p.steps[0].predicted
    assert obj("block", FAR) in p.steps[0].predicted  # still possible: p = 0.2
    assert p.expected_reward == pytest.approx(0.8)
    # goal mode finds the same chain
    g = m.plan([obj("block", FAR)], goal=[touching()])
    assert g.schema_ids == [point.id, touch.id] and g.reliability == pytest.approx(0.8)
    # too shallow: no plan
    assert m.plan([obj("block", FAR)], to_reward=True, max_depth=1) is None


def test_direct_reliable_reach_is_preferred_to_the_chain():
    m = pointing_memory()
    direct = m.record(
        [obj("block", FAR)], MotorAction(77), [obj("block", FAR), effector(FAR), touching()], reward=1.0
    ).schema
    p = m.plan([obj("block", FAR)], to_reward=True)
    assert p.schema_ids == [direct.id] and p.reliability == 1.0
    assert m.plan([obj("block", FAR)], goal=[touching()]).schema_ids == [direct.id]


def test_unreliable_direct_reach_loses_to_reliable_chain():
    m = pointing_memory()
    act = MotorAction(77)
    m.record([obj("block", FAR)], act, [obj("block", FAR), effector(FAR), touching()], reward=1.0)
    for _ in range(3):
        m.record([obj("block", FAR)], act, [obj("block", FAR), effector(FAR)])
    p = m.plan([obj("block", FAR)], to_reward=True)
    assert len(p) == 2 and p.reliability == pytest.approx(0.8)
    g = m.plan([obj("block", FAR)], goal=[touching()])
    assert len(g) == 2


def test_chain_through_a_general_schema_grounds_its_variable():
    m = SchemaMemory()
    for f in (3, 5, 9):
        m.record([obj("block", f)], reach(f), [obj("block", f), effector(f), touching()], reward=1.0)
    g = m.generalise()[0]
    for _ in range(2):
        m.record([obj("block", FAR)], reach(FAR), [effector(FAR), obj("block", NEAR)])
    p = m.plan([obj("block", FAR)], to_reward=True)
    assert len(p) == 2
    assert p.steps[1].schema.id == g.id and dict(p.steps[1].binding) == {"x": NEAR}
    assert p.steps[1].action == reach(NEAR)
    assert p.steps[1].pre == {obj("block", NEAR)}


def test_three_step_chain_and_depth_limit():
    m = SchemaMemory()
    # point at far object: helper pushes it only half way (to MID)
    for _ in range(2):
        m.record([obj("ball", FAR)], reach(FAR), [effector(FAR), obj("ball", MID)])
    # push from MID to NEAR, reliable 3 of 4
    for ok in (True, True, False, True):
        m.record(
            [obj("ball", MID)], MotorAction(40), [effector(MID), obj("ball", NEAR if ok else MID)]
        )
    m.record([obj("ball", NEAR)], reach(NEAR), [obj("ball", NEAR), effector(NEAR), touching()], reward=2.0)
    p = m.plan([obj("ball", FAR)], to_reward=True, max_depth=3)
    assert [s.action for s in p.steps] == [reach(FAR), MotorAction(40), reach(NEAR)]
    assert obj("ball", FAR) not in p.steps[0].predicted  # the ball's slot was replaced
    assert obj("ball", MID) in p.steps[0].predicted
    assert p.reliability == pytest.approx(0.75)
    assert p.expected_reward == pytest.approx(1.5)
    assert m.plan([obj("ball", FAR)], to_reward=True, max_depth=2) is None
    # goal mode on an intermediate condition
    q = m.plan([obj("ball", FAR)], goal=[obj("ball", NEAR)])
    assert len(q) == 2 and q.reliability == pytest.approx(0.75)


def test_frame_rule_carries_unmentioned_conditions():
    m = SchemaMemory()
    # moving the arm says nothing about objects: they persist
    m.record([], MotorAction(1), [effector(4)])
    m.record([obj("cup", 8), effector(4)], MotorAction(2), [obj("cup", 8), effector(8), touching()], 1.0)
    p = m.plan([obj("cup", 8)], to_reward=True)
    assert [s.action for s in p.steps] == [MotorAction(1), MotorAction(2)]
    assert p.steps[0].relied_on == {effector(4)}
    # words are transient: a heard word does not survive a step
    m2 = SchemaMemory()
    m2.record([], MotorAction(1), [effector(4)])
    m2.record([heard("give"), effector(4)], MotorAction(2), [touching()], 1.0)
    assert m2.plan([heard("give")], to_reward=True) is None


def test_goal_already_true_and_bad_arguments():
    m = pointing_memory()
    p = m.plan([obj("block", NEAR)], goal=[obj("block", NEAR)])
    assert len(p) == 0 and p.reliability == 1.0
    with pytest.raises(ValueError, match="exactly one"):
        m.plan([], goal=[touching()], to_reward=True)
    with pytest.raises(ValueError, match="exactly one"):
        m.plan([])
    with pytest.raises(ValueError, match="max_depth"):
        m.plan([], goal=[touching()], max_depth=0)
    with pytest.raises(ValueError, match=r"\$x"):
        m.plan([], goal=[effector(Var("x"))])
    assert m.plan([obj("ball", 1)], goal=[touching()]) is None


def test_chaining_graph_links_producers_to_consumers():
    m = pointing_memory()
    point = m.find([obj("block", FAR)], reach(FAR))
    touch = m.find([obj("block", NEAR)], reach(NEAR))
    g = m.chaining_graph()
    assert isinstance(g, nx.DiGraph)
    assert set(g.nodes) == {point.id, touch.id}
    assert g.has_edge(point.id, touch.id) and not g.has_edge(touch.id, point.id)
    e = g.edges[point.id, touch.id]
    assert e["weight"] == pytest.approx(0.8) and e["conditions"] == "Object block in field 12"
    assert m.chaining_graph() is g  # cached
    m.record([], MotorAction(3), [effector(3)])
    assert m.chaining_graph() is not g  # rebuilt after a change


def test_chaining_graph_links_a_general_schemas_ground_outcome_to_general_consumers():
    """General pointing (the helper brings the block to 56) chains into general touching
    ($x = 56): a ground post-condition of one general schema feeds another's pattern."""
    m = SchemaMemory()
    for f in (3, 5, 9):
        m.record([obj("block", f)], reach(f), [obj("block", f), effector(f), touching()], reward=1.0)
    touch = m.generalise()[0]
    for f in (201, 202, 203):
        m.record([obj("block", f)], reach(f), [obj("block", 56), effector(f)])
    point = m.generalise()[0]
    g = m.chaining_graph()
    assert g.has_edge(point.id, touch.id)
    assert g.edges[point.id, touch.id]["conditions"] == "Object block in field 56"
    assert not g.has_edge(touch.id, point.id)
    assert list(g.edges) == sorted(g.edges)


# --- specific over general, in plans too (paper §IV.D, §V.C-D) --------------------------------


def paper_touching_memory(*, failure_first: bool = False, far: int = FAR) -> tuple[SchemaMemory, int]:
    """§V.B-C: motor-vision mapping, then touching a block with motor actions in three
    fields, generalised to "Object block in field $x / Target action: End effector in
    field $x / ... Touching" (the motor actions are lifted). §V.D: reaching for the block in
    a far field fails (a helper moves it to field 56): the specific counter-example. With
    ``failure_first`` that failure is recorded before the generalisation, so the general
    schema's statistics never see it (touching stays at p = 1.0)."""
    m = SchemaMemory()

    def fail() -> None:
        m.record([obj("block", far)], reach(far), [obj("block", 56), effector(far)])

    if failure_first:
        fail()
    for f in (3, 5, 9):
        for _ in range(4):
            m.record([], MotorAction(100 + f), [effector(f)])
        m.record([obj("block", f)], MotorAction(100 + f), [obj("block", f), effector(f), touching("front")],
                 reward=1.0)
    (g,) = m.generalise()
    assert g.action == TargetAction({effector(Var("x"))}) and touching() in g.post_conditions
    if not failure_first:
        fail()
    return m, g.id


def general_steps_at(p, field: int) -> list[int]:
    return [s.schema.id for s in p.steps if s.schema.is_general and obj("block", field) in s.pre]


@pytest.mark.parametrize("failure_first", [False, True])
def test_counter_example_overrides_the_general_touch_in_plans(failure_first, tmp_path):
    from socialpoint.agents import load_memory, save_memory

    m, gid = paper_touching_memory(failure_first=failure_first)
    ce = m.find([obj("block", FAR)], reach(FAR))
    assert m[gid].probability(touching()) == (1.0 if failure_first else 0.75)
    save_memory(m, tmp_path / "m.json")
    for mem in (m, load_memory(tmp_path / "m.json")):
        far = [obj("block", FAR)]
        for p in (mem.plan(far, to_reward=True), mem.plan(far, goal=[touching()])):
            # not "touch the block at the far field with the general schema, reliability 1.0":
            # reach for it (the counter-example: it ends up in 56), then touch it there
            assert general_steps_at(p, FAR) == []
            assert p.schema_ids == [ce.id, gid] and p.steps[1].pre == {obj("block", 56)}
            g = mem[gid]
            assert p.reliability == pytest.approx(g.reward_probability if p.to_reward
                                                  else g.probability(touching()))
        assert mem.best_for_goal(far, [touching()]) is None


def test_plan_prefers_a_specific_schema_like_best_for_goal():
    """A failed touch at field 11 with another action leaves a specific schema that touches
    half the time; the general one (p = 1.0) also applies there. best_for_goal takes the
    specific one, and so does every plan: not the general schema with reliability 1.0."""
    m = SchemaMemory()
    for f in (3, 5, 9):
        m.record([obj("block", f)], reach(f), [obj("block", f), effector(f), touching()], reward=1.0)
    (g,) = m.generalise()
    act = MotorAction(50)
    m.record([obj("block", 11)], act, [obj("block", 11), effector(11), touching()], reward=1.0)
    m.record([obj("block", 11)], act, [obj("block", 11), effector(11)])
    here = [obj("block", 11)]
    specific = m.best_for_goal(here, [touching()])
    assert not specific.is_general and specific.action == act
    assert m.applicable(here)[-1].schema.id == g.id  # the general instance is not shadowed
    p = m.plan(here, to_reward=True)
    assert p.schema_ids == [specific.schema.id] and p.reliability == pytest.approx(0.5)
    q = m.plan(here, goal=[touching()])
    assert q.schema_ids == [specific.schema.id] and q.reliability == pytest.approx(0.5)
    # elsewhere the general schema is still what plans use
    assert m.plan([obj("block", 12)], to_reward=True).schema_ids == [g.id]


def test_plan_prefers_a_specific_schema_in_a_predicted_state():
    """Point at the far block (the helper brings it to NEAR, p = 0.8), then touch it: where a
    specific touching schema for NEAR exists (p = 0.5), it is the second step, not the
    general one (p = 1.0)."""
    m = SchemaMemory()
    for f in (3, 5, 9):
        m.record([obj("block", f)], reach(f), [obj("block", f), effector(f), touching()], reward=1.0)
    (g,) = m.generalise()
    for brought in (True, True, True, False, True):
        m.record([obj("block", FAR)], reach(FAR), [effector(FAR), obj("block", NEAR if brought else FAR)])
    act = MotorAction(60)
    m.record([obj("block", NEAR)], act, [obj("block", NEAR), effector(NEAR), touching()], reward=1.0)
    m.record([obj("block", NEAR)], act, [obj("block", NEAR), effector(NEAR)])
    p = m.plan([obj("block", FAR)], to_reward=True)
    assert [s.action for s in p.steps] == [reach(FAR), act]
    assert p.reliability == pytest.approx(0.8 * 0.5)
    assert general_steps_at(p, NEAR) == []


def test_without_shadowing_plans_would_touch_at_the_far_field(monkeypatch):
    """What the test above guards against: were shadowing switched off, the plan from the
    far field would be the general touch there, with reliability 1.0."""
    from socialpoint.agents.general_index import GeneralIndex

    monkeypatch.setattr(GeneralIndex, "shadow", lambda self, covering: None)
    monkeypatch.setattr(GeneralIndex, "shadow_existing", lambda self, g: None)
    m, gid = paper_touching_memory(failure_first=True)
    p = m.plan([obj("block", FAR)], to_reward=True)
    assert general_steps_at(p, FAR) == [gid] and p.reliability == 1.0


@pytest.mark.parametrize("finger", [0, 1])
def test_a_plan_may_undo_a_condition_of_the_state_and_restore_it(finger):
    """The same chain is found whether or not its third step's context (the finger in field
    1) holds at the start: moving the block takes the finger away, and a motor action puts
    it back before the last step."""
    m = SchemaMemory()
    back = m.record([], MotorAction(1), [effector(1)]).schema                        # finger to 1
    move = m.record([obj("block", 2)], TargetAction({effector(2)}),
                    [obj("block", 0), effector(2)]).schema                           # block 2 -> 0
    last = m.record([effector(1), obj("block", 0)], MotorAction(5),
                    [obj("block", 4), effector(3)]).schema                           # block 0 -> 4
    p = m.plan([effector(finger), obj("block", 2)], [obj("block", 4)], max_depth=4)
    assert p is not None and p.reliability == 1.0
    assert [s.schema.id for s in p.steps] == [move.id, back.id, last.id]


_ORDER_PROBE = """
from socialpoint.agents import SchemaMemory, TargetAction, effector, obj
m = SchemaMemory()
pre = [obj("block", 5)]
for i in range(10):      # ball in 1 of 10, disc in 2, cylinder in 3: 0.1 * 0.2 * 0.3
    post = [effector(5)] + [c for c, n in ((obj("ball", 7), 1), (obj("disc", 8), 2),
                                          (obj("cylinder", 9), 3)) if i < n]
    m.record(pre, TargetAction({effector(5)}), post)
p = m.plan(pre, goal=[obj("ball", 7), obj("disc", 8), obj("cylinder", 9)])
print(repr(p.reliability), repr(p.steps[0].probability))
"""


def test_a_plans_probabilities_are_the_same_bytes_in_every_process():
    """The product of the probabilities a step is relied on for is taken in one order, not
    a set's (which follows str hashing, random per process: 0.1 * 0.2 * 0.3 is
    0.006000000000000001 in one order and 0.006 in another)."""
    import os
    import subprocess
    import sys

    got = set()
    for seed in range(8):
        env = {**os.environ, "PYTHONHASHSEED": str(seed)}
        out = subprocess.run([sys.executable, "-c", _ORDER_PROBE], env=env, check=True,
                             capture_output=True, text=True).stdout.split()
        assert float(out[0]) == pytest.approx(0.006)
        got.add(tuple(out))
    assert len(got) == 1, got


def _pushing_chain(n: int) -> SchemaMemory:
    """Pushes that move a ball one field on, n times, and a rewarded touch at the end."""
    m = SchemaMemory()
    for f in range(n):
        m.record([obj("ball", f)], MotorAction(f), [obj("ball", f + 1)])
    m.record([obj("ball", n)], reach(n), [obj("ball", n), touching()], reward=1.0)
    return m


def test_max_depth_has_a_bound_not_a_recursion_error_or_exhausted_memory():
    m = _pushing_chain(120)
    assert MAX_PLAN_DEPTH == 100
    # a deeper search recursed once per step (RecursionError at ~1000 steps) and kept a
    # level of reachability per step (max_depth=10**9 was killed for memory)
    for bad in (MAX_PLAN_DEPTH + 1, 10**9, sys.maxsize, True, 2.0):
        with pytest.raises(ValueError, match=r"max_depth must be an integer in \[1, 100\]"):
            m.plan([obj("ball", 0)], to_reward=True, max_depth=bad)
    p = m.plan([obj("ball", 21)], to_reward=True, max_depth=MAX_PLAN_DEPTH)
    assert len(p) == 100 and p.reliability == 1.0
    assert len(m.plan([obj("ball", 118)], to_reward=True, max_depth=np.int64(3))) == 3
