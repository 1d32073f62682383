"""Recording experience, per-post-condition statistics and lookups."""

from __future__ import annotations

import numpy as np
import pytest

from socialpoint.agents import (
    MotorAction,
    Origin,
    SchemaMemory,
    StateIndex,
    TargetAction,
    Var,
    effector,
    hand,
    heard,
    obj,
    touching,
)

M1, M2, M3 = MotorAction(1), MotorAction(2), MotorAction(3)


def test_record_creates_then_updates_and_reports_novelty():
    m = SchemaMemory()
    assert m.would_be_new([], M1)
    r = m.record([], M1, [])
    assert r.created and r.novel and r.schema.id == 0 and r.new_post == frozenset()
    assert not m.would_be_new([], M1) and m.would_be_new([], M2)
    r = m.record([], M1, [effector(7)])
    assert not r.created and r.new_post == {effector(7)} and r.novel
    r = m.record([], M1, [effector(7)])
    assert not r.novel and r.schema.activations == 3
    assert len(m) == 1
    # a different pre-condition set is a different context
    r = m.record([obj("block", 7)], M1, [obj("block", 7), effector(7)])
    assert r.created and r.schema.id == 1 and len(m) == 2


def test_late_condition_is_not_penalised_for_activations_before_it():
    """Motor babbling with vision off, then vision on (paper §V.A-B)."""
    m = SchemaMemory()
    for _ in range(10):
        m.record([], M1, [])  # vision off: nothing to see
    for _ in range(3):
        r = m.record([], M1, [effector(7)])
    s = r.schema
    assert s.activations == 13
    st = s.stats(effector(7))
    assert (st.successes, st.trials) == (3, 3) and s.probability(effector(7)) == 1.0
    r = m.record([], M1, [effector(8)])  # noise: landed elsewhere once
    s = r.schema
    assert s.probability(effector(7)) == pytest.approx(3 / 4)
    assert s.probability(effector(8)) == 1.0  # first seen now: 1/1
    assert s.stats(effector(8)).trials == 1


def test_each_post_condition_tracked_separately():
    m = SchemaMemory()
    pre = [obj("block", 3)]
    outcomes = [
        [obj("block", 3), effector(3), touching("front")],
        [obj("block", 4), effector(3)],
        [obj("block", 3), effector(3), touching("left")],
        [obj("block", 3), effector(3)],
    ]
    for o in outcomes:
        r = m.record(pre, M1, o)
    s = r.schema
    assert s.probability(effector(3)) == 1.0
    assert s.probability(obj("block", 3)) == 0.75
    assert s.probability(touching()) == 0.5  # any sensor, implied by front/left
    assert s.probability(touching("front")) == 0.25  # seen on the 1st of 4 activations
    assert s.probability(touching("left")) == 0.5  # first seen on the 3rd: 1 of 2
    assert s.probability(obj("block", 4)) == pytest.approx(1 / 3)
    assert s.reliability([effector(3), obj("block", 3)]) == 0.75


def test_reward_total_mean_and_probability():
    m = SchemaMemory()
    for rew in (1.0, 0.0, 2.0, 0.0):
        r = m.record([obj("ball", 2)], M2, [touching()], reward=rew)
    s = r.schema
    assert s.total_reward == 3.0 and s.mean_reward == 0.75
    assert s.rewarded == 2 and s.reward_probability == 0.5


def test_applicable_uses_subset_of_state():
    m = SchemaMemory()
    a = m.record([], M1, [effector(1)]).schema
    b = m.record([obj("block", 3)], M2, [effector(3)]).schema
    c = m.record([obj("block", 3), heard("ball")], M3, [effector(3)]).schema
    d = m.record([obj("ball", 3)], M3, [effector(3)]).schema
    ids = lambda state: sorted(x.schema.id for x in m.applicable(state))  # noqa: E731
    assert ids([]) == [a.id]
    assert ids([obj("block", 3)]) == [a.id, b.id]
    assert ids([obj("block", 3), heard("ball"), effector(9)]) == [a.id, b.id, c.id]
    assert ids([obj("ball", 3)]) == [a.id, d.id]
    assert all(not x.binding for x in m.applicable([obj("block", 3)]))


def test_best_for_goal_picks_most_reliable_applicable():
    m = SchemaMemory()
    for _ in range(4):
        m.record([], M1, [effector(5)])
    for o in ([effector(5)], [effector(6)]):
        m.record([], M2, o)
    best = m.best_for_goal([], [effector(5)])
    assert best is not None and best.action == M1 and best.reliability([effector(5)]) == 1.0
    assert m.best_for_goal([], [effector(6)]).action == M2
    assert m.best_for_goal([], [effector(99)]) is None
    # a schema needing an object is not applicable without it
    for _ in range(3):
        m.record([obj("block", 5)], M3, [obj("block", 5), effector(5), touching()])
    assert m.best_for_goal([], [touching()]) is None
    assert m.best_for_goal([obj("block", 5)], [touching()]).action == M3
    # motor_only refuses target-action schemas
    m.record([obj("cup", 1)], TargetAction({effector(1)}), [effector(1), touching()])
    assert m.best_for_goal([obj("cup", 1)], [touching()]).action == TargetAction({effector(1)})
    assert m.best_for_goal([obj("cup", 1)], [touching()], motor_only=True) is None


def test_find_and_lookup_errors():
    m = SchemaMemory()
    s = m.record([obj("block", 1)], M1, [effector(1)]).schema
    assert m.find([obj("block", 1)], M1) == s
    assert m.find([obj("block", 2)], M1) is None
    assert m[s.id] is s and s.id in m
    with pytest.raises(KeyError, match="99"):
        m[99]
    assert s.origin is Origin.EXPERIENCE


@pytest.mark.parametrize(
    "args, exc, needle",
    [
        (([], None, []), TypeError, "record_observation"),
        (([], "move", []), TypeError, "'move'"),
        (([obj("block", Var("x"))], MotorAction(1), []), ValueError, "ground"),
        (([], TargetAction({effector(Var("x"))}), []), ValueError, "ground"),
        (([], MotorAction(1), ["effector 3"]), TypeError, "'effector 3'"),
        ((effector(3), MotorAction(1), []), TypeError, "single"),
    ],
)
def test_record_rejects_bad_input(args, exc, needle):
    m = SchemaMemory()
    with pytest.raises(exc) as info:
        m.record(*args)
    assert needle in str(info.value)


def test_record_rejects_bad_reward_and_goal():
    m = SchemaMemory()
    with pytest.raises(ValueError, match="nan"):
        m.record([], M1, [], reward=float("nan"))
    with pytest.raises(ValueError, match="empty"):
        m.best_for_goal([], [])
    with pytest.raises(ValueError, match=r"\$x"):
        m.best_for_goal([], [effector(Var("x"))])
    with pytest.raises(ValueError, match="min_examples"):
        SchemaMemory(min_examples=1)
    with pytest.raises(ValueError, match="predict_threshold"):
        SchemaMemory(predict_threshold=1.5)


def test_snapshots_are_immutable_and_not_changed_by_learning():
    m = SchemaMemory()
    s1 = m.record([], M1, [effector(1)]).schema
    s2 = m.record([], M1, [effector(1)]).schema
    assert s1.activations == 1 and s2.activations == 2 and s1.id == s2.id
    with pytest.raises(AttributeError):
        s2.activations = 5  # type: ignore[misc]


def test_changed_since_names_each_change_in_order():
    """Every version of the memory is one change of one schema: ``changed_since`` lists
    the ids changed after a version, in order (for caches that keep what changes leave
    alone), and refuses a version the memory never had."""
    m = SchemaMemory()
    v0 = m.version
    a = m.record([], MotorAction(1), [effector(3)]).schema
    b = m.record([], MotorAction(2), [effector(4)]).schema
    v2 = m.version
    m.record([], MotorAction(1), [effector(3)])
    assert m.changed_since(v0) == [a.id, b.id, a.id]
    assert m.changed_since(v2) == [a.id]
    assert m.changed_since(m.version) == []
    for bad in (-1, m.version + 1, 1.0, True):
        with pytest.raises(ValueError, match="version must be"):
            m.changed_since(bad)


def test_lookup_finds_what_find_finds_for_a_context_made_as_a_frozenset():
    """``lookup``, the unchecked hot path, answers as ``find`` for a frozenset context and
    an action: the same schema, the newest version of it, None for an unknown one."""
    m = SchemaMemory()
    goto = TargetAction({effector(4)})
    s = m.record([obj("block", 4), effector(2)], goto, [obj("block", 5)]).schema
    pre = frozenset({obj("block", 4), effector(2)})
    assert m.lookup(pre, goto) is m.find(pre, goto) is s
    again = m.record([obj("block", 4), effector(2)], goto, [obj("block", 5)], reward=1.0).schema
    assert again.id == s.id and m.lookup(pre, goto) is again and again.total_reward == 1.0
    assert m.lookup(frozenset({obj("block", 4)}), goto) is None
    assert m.lookup(pre, TargetAction({effector(5)})) is None


def test_find_reads_a_perceptual_context_as_it_is_stored():
    """A watched scene whose pre names a touch sensor is stored with ``touching()`` implied;
    ``find`` with the same context finds it, as ``would_be_new`` says."""
    m = SchemaMemory()
    s = m.record_observation([hand(3), touching("front")], [hand(4)]).schema
    assert not m.would_be_new([hand(3), touching("front")], None)
    assert m.find([hand(3), touching("front")], None) is s


def test_queries_that_take_a_state_take_a_state_index_too():
    m = SchemaMemory()
    for f in (3, 5, 9):
        m.record([obj("block", f)], TargetAction({effector(f)}),
                 [obj("block", f), effector(f), touching()], reward=1.0)
    m.generalise()
    state = frozenset({obj("block", 7), effector(1)})
    idx = StateIndex(state)
    assert m.applicable(idx) == m.applicable(state) != []
    goal = [effector(7)]
    assert m.best_for_goal(idx, goal) == m.best_for_goal(state, goal) is not None
    assert str(m.plan(idx, to_reward=True)) == str(m.plan(state, to_reward=True)) != "None"


@pytest.mark.parametrize("reward", [np.float32(1.0), np.int64(1), np.float16(1.0)])
def test_record_takes_numpy_rewards_as_an_env_gives_them(reward):
    m = SchemaMemory()
    s = m.record([], M1, [effector(1)], reward=reward).schema
    assert s.total_reward == 1.0 and type(s.total_reward) is float and s.rewarded == 1
    with pytest.raises(ValueError, match="reward must be a finite number.*nan"):
        m.record([], M1, [], reward=np.float32("nan"))
    with pytest.raises(ValueError, match="reward must be a finite number.*True"):
        m.record([], M1, [], reward=np.True_)


def test_min_examples_takes_a_numpy_integer_as_the_shared_validator_does():
    """min_examples refused np.int64(3) (its own isinstance(..., int)) where every other
    integer setting takes numpy integers; it is kept as an int (a memory's saved config)."""
    import json

    import numpy as np
    m = SchemaMemory(min_examples=np.int64(3))
    assert m.min_examples == 3 and type(m.min_examples) is int
    assert json.loads(json.dumps(m.config()))["min_examples"] == 3
    for bad in (1, True, 2.0, np.float64(3.0)):
        with pytest.raises(ValueError, match=r"^min_examples must be an integer >= 2, got "):
            SchemaMemory(min_examples=bad)


def test_would_be_new_refuses_a_context_record_refuses():
    """would_be_new answered True (or, under a general schema, False) for a non-ground
    pre-condition or target, where record refuses that context: it raises record's error."""
    x = Var("x")
    for m in (SchemaMemory(), SchemaMemory(min_examples=2)):
        for f in (3, 5, 9):           # (the second memory makes a general schema of them)
            m.record([obj("block", f)], TargetAction({effector(f)}),
                     [obj("block", f), effector(f), touching()], reward=1.0)
        m.generalise()
        for pre, action, needle in (
                ([effector(x)], M1, r"^recorded pre-condition must be ground, got effector\(\$x\)$"),
                ([obj("block", x)], TargetAction({effector(x)}),
                 r"^recorded action must be ground, got "),
                ([obj("block", x)], TargetAction({effector(3)}),
                 r"^recorded pre-condition must be ground, got object\('block', \$x\)$")):
            with pytest.raises(ValueError, match=needle) as recorded:
                m.record(pre, action, [])
            with pytest.raises(ValueError, match=needle) as asked:
                m.would_be_new(pre, action)
            assert str(asked.value) == str(recorded.value)
        assert not m.would_be_new([obj("block", 3)], TargetAction({effector(3)}))
        assert m.would_be_new([obj("block", 3)], M1)


def test_retain_experience_takes_a_numpy_boolean_as_the_shared_validator_does():
    """It refused np.True_ (its own isinstance(..., bool)) where every other flag takes numpy
    booleans; kept as a bool, and anything else is still refused, naming it."""
    import numpy as np

    m = SchemaMemory(retain_experience=np.True_)
    assert m.retain_experience is True
    for bad in (1, "yes", None):
        with pytest.raises(TypeError, match=r"^retain_experience must be true or false, got "):
            SchemaMemory(retain_experience=bad)
