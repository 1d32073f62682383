"""Perceptual schemas and mirror links (paper §IV.E)."""

from __future__ import annotations

import numpy as np

from socialpoint.agents import (
    MotorAction,
    SchemaMemory,
    TargetAction,
    effector,
    hand,
    obj,
    other_effector,
    touching,
    world_change,
)


def own_push(m: SchemaMemory):
    """My schema: pushing the block from field 12 to field 40."""
    return m.record(
        [obj("block", 12), effector(3)], MotorAction(5), [obj("block", 40), effector(40), touching()]
    ).schema


def own_wave(m: SchemaMemory):
    """My schema: moving the arm from 3 to 40 with the block staying put."""
    return m.record([obj("block", 12), effector(3)], MotorAction(6), [obj("block", 12), effector(40)]).schema


def test_world_change_ignores_bodies():
    assert world_change([hand(3)], [hand(40)]) == frozenset()
    assert world_change([obj("block", 1), hand(3)], [obj("block", 2), hand(2)]) == {obj("block", 2)}
    assert world_change([obj("block", 1)], [obj("block", 1), effector(1), touching()]) == frozenset()


def test_watching_a_goal_links_to_my_schema_with_that_goal():
    m = SchemaMemory()
    push, wave = own_push(m), own_wave(m)
    pre, post = [obj("block", 12), hand(3)], [obj("block", 40), hand(40)]
    r = m.record_observation(pre, post)
    assert r.created and r.schema.is_perceptual and r.schema.action is None
    assert m.mirror_links() == {(r.schema.id, push.id)}
    got = m.achieving_schemas(pre, post)
    assert [x.schema.id for x in got] == [push.id]
    assert wave.id not in {b for _, b in m.mirror_links()}
    # a robot seen doing it links the same way: the goal decides, not the body
    r2 = m.record_observation([obj("block", 12), other_effector(30)], [obj("block", 40), other_effector(41)])
    assert (r2.schema.id, push.id) in m.mirror_links()


def test_pantomime_creates_no_link():
    m = SchemaMemory()
    own_push(m)
    own_wave(m)
    # the hand makes the same movement as my arm, but no object changes
    pre, post = [obj("block", 12), hand(3)], [obj("block", 12), hand(40)]
    r = m.record_observation(pre, post)
    assert r.created  # the observation itself is remembered ...
    assert m.mirror_links() == frozenset()  # ... but not linked
    assert m.achieving_schemas(pre, post) == []
    # no object at all
    assert m.achieving_schemas([hand(3)], [hand(40)]) == []


def test_link_made_whichever_comes_first_and_dropped_when_unreliable():
    m = SchemaMemory()
    r = m.record_observation([obj("ball", 200), hand(150)], [obj("ball", 10), hand(10)])
    assert m.mirror_links() == frozenset()
    # later I learn that pointing at the far ball gets it brought to field 10
    point = m.record(
        [obj("ball", 200)], TargetAction({effector(200)}), [effector(200), obj("ball", 10)]
    ).schema
    assert m.mirror_links() == {(r.schema.id, point.id)}
    # the helper stops bringing it: p(ball in 10) falls below link_threshold
    for _ in range(2):
        m.record([obj("ball", 200)], TargetAction({effector(200)}), [effector(200), obj("ball", 200)])
    assert m.goal_of(point.id) == frozenset()
    assert m.mirror_links() == frozenset()


def test_general_own_schema_links_with_binding():
    m = SchemaMemory()
    for f in (201, 202, 203):
        m.record([obj("block", f)], TargetAction({effector(f)}), [obj("block", 56), effector(f)])
    g = m.generalise()[0]
    pre, post = [obj("block", 205), hand(100)], [obj("block", 56), hand(56)]
    r = m.record_observation(pre, post)
    assert (r.schema.id, g.id) in m.mirror_links()
    got = m.achieving_schemas(pre, post)
    ids = [x.schema.id for x in got]
    assert g.id in ids and ids.index(g.id) == len(ids) - 1  # specific ones first
    gm = got[-1]
    assert dict(gm.binding) == {"x": 205} and gm.action == TargetAction({effector(205)})


def test_repeated_observation_updates_one_perceptual_schema():
    m = SchemaMemory()
    pre = [obj("block", 12), hand(3)]
    a = m.record_observation(pre, [obj("block", 40), hand(40)])
    b = m.record_observation(pre, [obj("block", 41), hand(41)])
    assert a.schema.id == b.schema.id and not b.created
    assert b.schema.probability(obj("block", 40)) == 0.5
    assert len(m.perceptual_schemas()) == 1
    assert m.applicable(pre) == []  # perceptual schemas are not executable
    assert not m.would_be_new(pre, None) and m.would_be_new([hand(1)], None)


def test_links_kept_by_schema_agree_with_the_links_after_goals_come_and_go():
    """Each schema's links are indexed so that a changed goal drops its links without a scan:
    after goals are made, lost and made again on both sides, every schema's ``linked`` ids
    are those the set of links names, and lost links are gone from both."""
    rng = np.random.default_rng(7)
    m = SchemaMemory()
    fields = (10, 20, 30)
    for step in range(400):
        # the ball goes where the finger or hand went, then (from step 200) one field on,
        # now and then elsewhere: goals are made, lost and made anew
        i = int(rng.integers(3))
        a = fields[i]
        b = fields[(i + (step >= 200)) % 3] if rng.random() < 0.85 else int(rng.choice(fields))
        if rng.random() < 0.5:
            m.record_observation([obj("ball", 200), hand(a)], [obj("ball", b), hand(b)])
        else:
            m.record([obj("ball", 200)], TargetAction({effector(a)}), [effector(a), obj("ball", b)])
    links = m.mirror_links()
    assert links and len({o for _, o in links}) > 1
    # the rule: a perceptual and an own (specific) schema are linked iff their goals are
    # the same and not empty
    schemas = list(m)
    want = {(p.id, o.id) for p in schemas if p.action is None for o in schemas
            if o.action is not None and m.goal_of(p.id) and m.goal_of(p.id) == m.goal_of(o.id)}
    assert links == want
    for s in schemas:
        partners = sorted({o if p == s.id else p for p, o in links if s.id in (p, o)})
        assert [x.id for x in m.linked_schemas(s.id)] == partners


def test_a_general_goal_links_only_to_a_goal_it_is_condition_for_condition():
    """{block $x, block 9} grounds, with $x = 9, to {block 9}: not the observed goal
    {block 9, ball 3}, though as long and matched by the patterns."""
    from socialpoint.agents import SchemaMemory, TargetAction, effector, hand, obj

    m = SchemaMemory()
    for x in (1, 2, 3):
        m.record([obj("ball", x)], TargetAction({effector(x)}),
                 [obj("ball", x), obj("block", x), obj("block", 9), effector(x)])
    (g,) = m.generalise()
    pre, post = [hand(4), obj("block", 5), obj("ball", 6)], [hand(6), obj("block", 9), obj("ball", 3)]
    m.record_observation(pre, post)
    assert not any(own == g.id for _, own in m.mirror_links())
    assert m.achieving_schemas(pre, post) == []
    from socialpoint.agents.mirror import goal_fits, world_change

    goal = world_change(g.pre, [p.condition for p in g.post])        # {block $x, block 9}
    assert len(goal) == 2
    assert goal_fits(goal, frozenset({obj("block", 7), obj("block", 9)}))
    assert not goal_fits(goal, frozenset({obj("block", 9)}))          # two patterns, one block
