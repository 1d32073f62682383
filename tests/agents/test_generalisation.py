"""Generalisation and counter-examples (paper §IV.D, §V.C-D)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from socialpoint.agents import (
    MotorAction,
    Origin,
    SchemaMemory,
    TargetAction,
    Var,
    effector,
    memory_from_dict,
    memory_to_dict,
    obj,
    touching,
)

X = Var("x")
GENERAL_TOUCH_PRE = frozenset({obj("block", X)})
GENERAL_TOUCH_ACTION = TargetAction({effector(X)})
GENERAL_TOUCH_POST = frozenset({obj("block", X), effector(X), touching()})


def touch_examples(m: SchemaMemory, fields=(3, 5, 9), *, target=True):
    for f in fields:
        action = TargetAction({effector(f)}) if target else MotorAction(100 + f)
        m.record([obj("block", f)], action, [obj("block", f), effector(f), touching()], reward=1.0)


def test_paper_example_target_actions_generalise_to_x():
    m = SchemaMemory()
    touch_examples(m, (3, 5))
    assert m.generalise() == []  # two examples are not enough (min_examples=3)
    touch_examples(m, (9,))
    made = m.generalise()
    assert len(made) == 1
    g = made[0]
    assert g.is_general and g.origin is Origin.GENERALISED
    assert g.pre == GENERAL_TOUCH_PRE
    assert g.action == GENERAL_TOUCH_ACTION
    assert g.post_conditions == GENERAL_TOUCH_POST
    assert g.activations == 3 and g.reward_probability == 1.0
    assert len(g.examples) == 3 and all(not m[e].is_general for e in g.examples)
    assert len(m.specific_schemas()) == 3  # specific schemas are kept
    assert m.generalise() == []  # idempotent


def test_min_examples_is_configurable():
    m = SchemaMemory(min_examples=2)
    touch_examples(m, (3, 5))
    assert len(m.generalise()) == 1


def test_schemas_differing_in_more_than_the_value_do_not_generalise():
    m = SchemaMemory()
    m.record([obj("block", 3)], TargetAction({effector(3)}), [obj("block", 3), effector(3), touching()])
    m.record([obj("block", 5)], TargetAction({effector(5)}), [obj("block", 5), effector(5)])  # no touch
    m.record([obj("ball", 9)], TargetAction({effector(9)}), [obj("ball", 9), effector(9), touching()])
    assert m.generalise() == []


def test_motor_schemas_are_lifted_to_target_actions():
    """"Motor action joint1=..." touching examples become "Target action $x"."""
    m = SchemaMemory()
    # motor-vision mapping: motor field 100+f lands the effector in field f
    for f in (3, 5, 9):
        for _ in range(4):
            m.record([], MotorAction(100 + f), [effector(f)])
    touch_examples(m, (3, 5, 9), target=False)
    made = m.generalise()
    assert [(g.pre, g.action, g.post_conditions) for g in made] == [
        (GENERAL_TOUCH_PRE, GENERAL_TOUCH_ACTION, GENERAL_TOUCH_POST)
    ]


def test_unreliable_motor_effect_is_not_lifted():
    m = SchemaMemory()
    for f in (3, 5, 9):
        m.record([], MotorAction(100 + f), [effector(f)])
        m.record([], MotorAction(100 + f), [effector(f + 1)])  # p(effector f) = 0.5 < 0.8
    touch_examples(m, (3, 5, 9), target=False)
    assert m.generalise() == []


def test_lifting_catches_up_when_the_motor_effect_becomes_reliable():
    m = SchemaMemory()
    touch_examples(m, (3, 5, 9), target=False)
    assert m.generalise() == []  # no motor-vision mapping known yet
    for f in (3, 5, 9):
        m.record([], MotorAction(100 + f), [effector(f)])
    assert len(m.generalise()) == 1


def test_general_schema_predicts_new_fields_without_new_schemas():
    m = SchemaMemory()
    touch_examples(m)
    g = m.generalise()[0]
    assert not m.would_be_new([obj("block", 42)], TargetAction({effector(42)}))
    assert m.would_be_new([obj("block", 42)], MotorAction(7))
    r = m.record(
        [obj("block", 42)], TargetAction({effector(42)}), [obj("block", 42), effector(42), touching()], 1.0
    )
    assert not r.created and not r.counter_example
    assert r.general.id == g.id and dict(r.binding) == {"x": 42}
    assert m[g.id].activations == 4 and m[g.id].failures == 0
    # applicable and goal lookups use the binding
    matches = [x for x in m.applicable([obj("block", 42)]) if x.schema.id == g.id]
    assert len(matches) == 1 and matches[0].action == TargetAction({effector(42)})
    best = m.best_for_goal([obj("block", 42)], [touching()])
    assert best.schema.id == g.id and best.pre == {obj("block", 42)}


def test_pointing_counter_example_is_created_and_preferred():
    """§V.D: target 'end effector in field 203' leaves the object in 56, no touch."""
    m = SchemaMemory()
    touch_examples(m)
    g = m.generalise()[0]
    far = [obj("block", 203)]
    act = TargetAction({effector(203)})
    r = m.record(far, act, [obj("block", 56), effector(203)])
    assert r.created and r.counter_example
    ce = r.schema
    assert ce.origin is Origin.COUNTER_EXAMPLE and ce.counter_example_of == g.id
    assert not ce.is_general and ce.pre == frozenset(far) and ce.action == act
    assert ce.post_conditions == {obj("block", 56), effector(203)}
    assert r.missing == {obj("block", 203), touching()}
    assert m[g.id].failures == 1
    assert m[g.id].probability(touching()) == pytest.approx(3 / 4)
    assert m.counter_examples(g.id) == [ce]
    # the counter-example is now preferred for field 203 ...
    got = m.applicable(far)
    assert [x.schema.id for x in got] == [ce.id]  # the general one is shadowed here
    assert m.best_for_goal(far, [effector(203)]).schema.id == ce.id
    assert m.best_for_goal(far, [touching()]) is None
    # ... and is what the next record in that context updates
    r2 = m.record(far, act, [obj("block", 56), effector(203)])
    assert r2.schema.id == ce.id and not r2.created and m[ce.id].activations == 2
    assert m[g.id].failures == 1
    # other fields still use the general schema
    assert m.best_for_goal([obj("block", 77)], [touching()]).schema.id == g.id


def test_specific_schema_preferred_over_general_for_goal():
    m = SchemaMemory()
    touch_examples(m)
    g = m.generalise()[0]
    # an extra specific schema for field 11 that touches less reliably
    act = MotorAction(50)
    m.record([obj("block", 11)], act, [obj("block", 11), effector(11), touching()])
    m.record([obj("block", 11)], act, [obj("block", 11), effector(11)])
    best = m.best_for_goal([obj("block", 11)], [touching()])
    assert best.schema.action == act and not best.is_general
    assert best.reliability([touching()]) == 0.5 < m[g.id].probability(touching())


def test_counter_examples_generalise_into_a_pointing_schema():
    m = SchemaMemory()
    touch_examples(m)
    m.generalise()
    for f in (201, 202, 203):
        m.record([obj("block", f)], TargetAction({effector(f)}), [obj("block", 56), effector(f)])
    made = m.generalise()
    assert len(made) == 1
    p = made[0]
    assert p.pre == {obj("block", X)} and p.action == TargetAction({effector(X)})
    assert p.post_conditions == {obj("block", 56), effector(X)}
    # with two generals covering a new far field, the outcome decides which one
    r = m.record([obj("block", 204)], TargetAction({effector(204)}), [obj("block", 56), effector(204)])
    assert not r.created and r.general.id == p.id


def test_specific_schema_recorded_before_generalising_shadows_the_general():
    m = SchemaMemory()
    # a specific target-action schema for field 7 exists before the generalisation
    m.record([obj("block", 7)], TargetAction({effector(7)}), [obj("block", 8), effector(7)])
    touch_examples(m)
    g = m.generalise()[0]
    at7 = m.applicable([obj("block", 7)])
    assert [x.schema.id for x in at7] == [0]  # the general instance for $x=7 is shadowed
    assert m.best_for_goal([obj("block", 7)], [touching()]) is None
    at8 = m.applicable([obj("block", 8)])
    assert [(x.schema.id, dict(x.binding)) for x in at8] == [(g.id, {"x": 8})]


def test_general_instance_probabilities_follow_the_general_schema():
    m = SchemaMemory()
    touch_examples(m)
    g = m.generalise()[0]
    before = m.best_for_goal([obj("block", 30)], [touching()])
    assert before.probability(touching()) == 1.0
    m.record([obj("block", 31)], TargetAction({effector(31)}), [obj("block", 31), effector(31)])
    after = m.best_for_goal([obj("block", 30)], [touching()])
    assert after.schema.id == g.id and after.probability(touching()) == 0.75
    assert before.probability(touching()) == 1.0  # old matches are snapshots


def test_ambiguous_motor_effect_is_not_lifted():
    m = SchemaMemory(lift_threshold=0.5)
    for f in (3, 5, 9):
        m.record([], MotorAction(100 + f), [effector(f), effector(f + 50)])  # two fields, 1/1 each
    touch_examples(m, (3, 5, 9), target=False)
    assert m.generalise() == []
    for f in (3, 5, 9):
        m.record([], MotorAction(100 + f), [effector(f)])  # now field f has more successes
    assert len(m.generalise()) == 1


def test_noisy_side_effects_generalise_into_a_reduced_touch_schema():
    """A touching finger ends beside the object and pushes it to another field: those
    post-conditions name other fields, differ every time, and are left out of the
    general pattern; touching, which holds every time, is kept."""
    m = SchemaMemory()
    for f, (eff_at, pushed_to) in {3: (40, 41), 5: (50, 52), 9: (60, 61)}.items():
        for _ in range(2):
            m.record([obj("block", f)], TargetAction({effector(f)}),
                     [effector(eff_at), obj("block", pushed_to), touching()], reward=1.0)
    made = m.generalise()
    assert len(made) == 1
    g = made[0]
    assert g.pre == {obj("block", X)} and g.action == TargetAction({effector(X)})
    assert g.post_conditions == {touching()}
    # It predicts touching for a new field; where it fails, a counter-example is kept.
    assert m.best_for_goal([obj("block", 12)], [touching()]).schema.id == g.id
    r = m.record([obj("block", 203)], TargetAction({effector(203)}),
                 [effector(90), obj("block", 56)])
    assert r.counter_example and r.missing == {touching()}
    assert m.best_for_goal([obj("block", 203)], [touching()]) is None


def test_reduced_pattern_does_not_duplicate_a_full_general():
    m = SchemaMemory()
    touch_examples(m)        # clean examples: post holds only $x conditions and touching
    assert len(m.generalise()) == 1


def test_retain_experience_keeps_specific_schemas_of_correct_predictions():
    plain, keeping = SchemaMemory(), SchemaMemory(retain_experience=True)
    for m in (plain, keeping):
        touch_examples(m)
        m.generalise()
        r = m.record([obj("block", 40)], TargetAction({effector(40)}),
                     [obj("block", 40), effector(40), touching()], reward=1.0)
        assert r.general is not None and not r.counter_example
    assert plain.find([obj("block", 40)], TargetAction({effector(40)})) is None
    kept = keeping.find([obj("block", 40)], TargetAction({effector(40)}))
    assert kept is not None and kept.counter_example_of is None and kept.rewarded == 1
    # the specific schema now answers for field 40; a later failure there updates it
    keeping.record([obj("block", 40)], TargetAction({effector(40)}), [effector(40)])
    assert keeping.find([obj("block", 40)], TargetAction({effector(40)})).activations == 2


def test_repeated_generalisation_of_a_reduced_pattern_makes_one_general():
    m = SchemaMemory(retain_experience=True)
    made = []
    for f in range(3, 30):
        m.record([obj("block", f)], TargetAction({effector(f)}),
                 [effector(f + 100), obj("block", f + 200), touching()], reward=1.0)
        made += m.generalise()
    assert len(made) == 1 and len(m.general_schemas()) == 1
    assert len(m.general_schemas()[0].examples) >= 3


def _ok(f: int) -> list:
    return [obj("block", f), effector(f), touching()]


def test_a_value_keeps_its_other_examples_when_one_leaves_the_template():
    """Two schemas fit a template at the same value (a target reach and a lifted motor
    action at field 3); when the first stops fitting (its touch grows unreliable), the
    second still stands for the value, and the general schema is made once enough values
    have an example — as a memory restored from its file would make it."""
    m = SchemaMemory()
    m.record([], MotorAction(7), [effector(3)])                        # motor 7 lifts to field 3
    m.record([obj("block", 1)], TargetAction({effector(1)}), _ok(1))
    m.record([obj("block", 3)], TargetAction({effector(3)}), _ok(3))   # value 3 ...
    lifted = m.record([obj("block", 3)], MotorAction(7), _ok(3)).schema  # ... and again
    assert m.generalise() == []                                        # two values so far
    for _ in range(2):                                                 # the reach's touch fails
        m.record([obj("block", 3)], TargetAction({effector(3)}), [obj("block", 3), effector(3)])
    third = m.record([obj("block", 2)], TargetAction({effector(2)}), _ok(2)).schema
    made = m.generalise()
    assert len(made) == 1 and lifted.id in made[0].examples and third.id in made[0].examples


def _stream(seed: int, n: int) -> list[tuple]:
    """A seeded stream of experience: motor and target actions on a block or a ball in a few
    fields, with noisy outcomes, and generalisation now and then."""
    rng = np.random.default_rng(seed)
    field_of = {k: int(rng.integers(0, 8)) for k in range(10)}
    out = []
    for _ in range(n):
        what, k = int(rng.integers(0, 5)), int(rng.integers(0, 10))
        f, kind = field_of[k], ("block", "ball")[int(rng.integers(0, 2))]
        if what == 0:
            post = [effector(f if rng.random() < 0.9 else int(rng.integers(0, 8)))]
            out.append(([], MotorAction(k), post))
        elif what == 1:
            post = [obj(kind, f), effector(f)] + ([touching()] if rng.random() < 0.8 else [])
            out.append(([obj(kind, f)], MotorAction(k), post))
        elif what in (2, 3):
            g = int(rng.integers(0, 8))
            post = [effector(g)] + ([obj(kind, g), touching()] if rng.random() < 0.5 else [])
            out.append(([obj(kind, g)], TargetAction({effector(g)}), post))
        else:
            out.append(None)                                           # generalise here
    return out


def _replay(m: SchemaMemory, events: list[tuple]) -> list:
    made = []
    for e in events:
        if e is None:
            made.append([g.id for g in m.generalise()])
        else:
            m.record(*e)
    return made


@pytest.mark.parametrize("seed", range(12))
def test_a_restored_memory_generalises_on_as_the_saved_one_would(seed):
    """Saved mid-stream (with its pending generalisation) and restored, a memory makes the
    same general schemas as the one that went on: what it generalises does not depend on
    the order its schemas came to fit their templates."""
    m = SchemaMemory(lift_threshold=0.7)
    _replay(m, _stream(seed, 250))
    back = memory_from_dict(json.loads(json.dumps(memory_to_dict(m))))
    back.set_pending_generalisation(m.pending_generalisation())
    later = _stream(seed + 1000, 150)
    assert _replay(m, later) == _replay(back, later)
    assert memory_to_dict(m) == memory_to_dict(back)


def test_a_general_schema_applies_only_where_every_pattern_is_its_own_condition():
    """{block $x, block 7} with $x = 7 is {block 7}: a smaller scene than the schema
    describes. It applied there (used, planned with, and never overridden by the specific
    schema recorded in that exact context); now it does not."""
    from socialpoint.agents import SchemaMemory, TargetAction, effector, obj, touching

    m = SchemaMemory()
    for f in (3, 4, 5):
        m.record([obj("block", f), obj("block", 7)], TargetAction({effector(f)}),
                 [obj("block", f), obj("block", 7), effector(f), touching("front")], reward=1.0)
    (g,) = m.generalise()
    assert [mt.schema.id for mt in m.applicable([obj("block", 9), obj("block", 7)])] == [g.id]
    one = [obj("block", 7)]
    assert m.applicable(one) == [] and m.plan(one, to_reward=True) is None
    assert m.best_for_goal(one, [touching()]) is None


def test_general_schemas_with_other_variables_are_grounded_each_under_its_own():
    """Two general schemas with the same pre patterns but other action variables shared a
    grounding cache key: the second got the first's grounding."""
    from socialpoint.agents import SchemaMemory, TargetAction, Var, effector, obj
    from socialpoint.agents.schema import Origin, PostConditionStats, Schema

    x, y, a = Var("x"), Var("y"), Var("a")

    def general(i, act_var):
        return Schema(id=i, pre=frozenset({obj("block", x)}), action=TargetAction({effector(act_var)}),
                      post=(PostConditionStats(effector(act_var), 1, 1),), activations=1,
                      origin=Origin.GENERALISED)

    m = SchemaMemory()
    m.restore([general(0, y), general(1, a)])
    st = [obj("block", 3), obj("block", 5)]
    m.general_matches(st, schema_ids=[0], binding={"y": 5})
    for mt in m.general_matches(st, schema_ids=[1], binding={"a": 3}):
        assert mt.pre == frozenset({obj("block", mt.binding["x"])}), (dict(mt.binding), mt.pre)
