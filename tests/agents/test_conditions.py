"""Conditions, variables, bindings and actions."""

from __future__ import annotations

import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest
from conftest import assert_imports_only

from socialpoint.agents import (
    Condition,
    MotorAction,
    TargetAction,
    UnboundVariableError,
    Var,
    effector,
    hand,
    heard,
    match,
    normalise_state,
    obj,
    other_effector,
    touching,
)
from socialpoint.agents.actions import substitute_action

X, Y = Var("x"), Var("y")


def test_conditions_are_hashable_immutable_and_value_equal():
    a, b = obj("block", 3), obj("block", 3)
    assert a == b and hash(a) == hash(b) and a is not b
    assert a != obj("block", 4) and a != obj("ball", 3)
    assert len({a, b, effector(3)}) == 2
    with pytest.raises(AttributeError):
        a.kind = "effector"  # type: ignore[misc]


def test_printing_matches_paper_vocabulary():
    assert str(obj("block", 3)) == "Object block in field 3"
    assert str(effector(7)) == "End effector in field 7"
    assert str(touching()) == "Touching"
    assert str(touching("front")) == "Touching front"
    assert str(heard("ball")) == 'Heard "ball"'
    assert str(other_effector(4)) == "Other effector in field 4"
    assert str(hand(4)) == "Hand in field 4"
    assert str(obj("block", X)) == "Object block in field $x"
    assert str(X) == "$x"
    assert str(MotorAction(5, joints=(0.69, 0.87, 0.0))) == "Motor action joint1=0.69 joint2=0.87 joint3=0"
    assert str(TargetAction({effector(X)})) == "Target action: End effector in field $x"


def test_numpy_integer_fields_are_stored_as_int():
    c = effector(np.int64(5))
    assert c == effector(5) and type(c.args[0]) is int


@pytest.mark.parametrize(
    "make, exc, needle",
    [
        (lambda: obj("block", -1), ValueError, "-1"),
        (lambda: obj("block", "3"), TypeError, "'3'"),
        (lambda: effector(True), TypeError, "True"),
        (lambda: effector(2.0), TypeError, "2.0"),
        (lambda: obj("", 3), ValueError, "''"),
        (lambda: touching("top"), ValueError, "'top'"),
        (lambda: heard(5), TypeError, "5"),
        (lambda: Condition("smell", ("roses",)), ValueError, "'smell'"),
        (lambda: Condition("effector", (1, 2)), ValueError, "(1, 2)"),
        (lambda: Condition("object", ("block",)), ValueError, "('block',)"),
        (lambda: Condition("touching", ("front", "back")), ValueError, "2"),
        (lambda: Var("1x"), ValueError, "'1x'"),
        (lambda: Var(""), ValueError, "''"),
        (lambda: MotorAction(-2), ValueError, "-2"),
        (lambda: MotorAction("a"), TypeError, "'a'"),
        (lambda: TargetAction(set()), ValueError, "at least one"),
        (lambda: TargetAction({"x"}), TypeError, "'x'"),
    ],
)
def test_malformed_conditions_raise_naming_the_value(make, exc, needle):
    with pytest.raises(exc) as info:
        make()
    assert needle in str(info.value)


def test_substitution_and_grounding():
    c = obj("block", X)
    assert not c.is_ground and c.variables() == {"x"}
    assert c.substitute({"x": 5}) == obj("block", 5)
    assert c.substitute({"y": 5}) == c  # free variable stays
    with pytest.raises(UnboundVariableError, match=r"\$x"):
        c.ground({"y": 5})
    with pytest.raises(TypeError):
        c.substitute({"x": "five"})  # a field cannot be a str
    assert obj(Y, X).ground({"x": 2, "y": "ball"}) == obj("ball", 2)
    t = TargetAction({effector(X)})
    assert substitute_action(t, {"x": 9}) == TargetAction({effector(9)})
    with pytest.raises(UnboundVariableError, match=r"\$x"):
        substitute_action(t, {}, ground=True)


def test_match_finds_all_consistent_bindings():
    state = {obj("block", 3), obj("block", 5), effector(5), obj("ball", 9)}
    assert match([obj("block", X)], state) == [{"x": 3}, {"x": 5}]
    assert match([obj("block", X), effector(X)], state) == [{"x": 5}]
    assert match([obj(Y, X)], state, {"x": 9}) == [{"x": 9, "y": "ball"}]
    assert match([obj("block", X), obj("ball", X)], state) == []
    assert match([effector(5)], state) == [{}]
    assert match([effector(6)], state) == []
    # two variables bound independently
    got = match([obj("block", X), obj("ball", Y)], state)
    assert sorted((b["x"], b["y"]) for b in got) == [(3, 9), (5, 9)]


def test_normalise_state_adds_any_touch_and_rejects_variables():
    s = normalise_state([touching("left"), effector(2)])
    assert touching() in s and touching("left") in s
    assert touching() not in normalise_state([effector(2)])
    with pytest.raises(UnboundVariableError):
        normalise_state([effector(X)])
    with pytest.raises(TypeError):
        normalise_state(["effector 2"])


def test_motor_actions_equal_by_field_only():
    assert MotorAction(3, joints=(0.1, 0.2)) == MotorAction(3)
    assert MotorAction(3) != MotorAction(4)
    assert TargetAction([effector(3)]) == TargetAction(frozenset({effector(3)}))


def test_schema_memory_modules_import_no_pybullet_and_no_global_random():
    root = pathlib.Path(__file__).resolve().parents[2] / "socialpoint" / "agents"
    # only simulator-free modules: the agents package, atomic output, the vocabulary, the
    # curriculum (which itself imports nothing of socialpoint)
    paths = assert_imports_only(root, ("socialpoint.agents", "socialpoint.io",
                                       "socialpoint.contract", "socialpoint.curriculum",
                                       "socialpoint.validation"))
    assert len(paths) >= 10


def test_importing_the_schema_memory_loads_no_simulator():
    code = (
        "import sys, socialpoint.agents, socialpoint.agents.memory, socialpoint.agents.planning, "
        "socialpoint.agents.persistence; print('pybullet' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


@pytest.mark.parametrize("joints", [0.5, np.float64(0.5), "0.5", b"05"])
def test_motor_joints_that_are_not_a_sequence_are_refused_naming_them(joints):
    # a number failed with "'float' object is not iterable"; a string was read a character
    # at a time ("joint angle must be a number, got '0'")
    needle = f"joints must be a sequence of numbers or None, got {joints!r}"
    with pytest.raises(TypeError, match=re.escape(needle)):
        MotorAction(3, joints=joints)
    assert MotorAction(3, joints=np.array([0.5, 1.0])).joints == (0.5, 1.0)


def test_a_target_action_of_one_string_is_refused_naming_it():
    with pytest.raises(TypeError, match="iterable of Condition, got 'effector 3'"):
        TargetAction("effector 3")       # was: "must be a Condition, got 'e'"


def test_every_condition_kind_has_its_factory_in_socialpoint_agents():
    import socialpoint.agents as agents
    from socialpoint.agents import CONDITION_KINDS

    # present() and attending() were only in socialpoint.agents.conditions, though an
    # unknown kind's error names them among the kinds
    factories = {"object": "obj"}
    for kind in CONDITION_KINDS:
        name = factories.get(kind, kind)
        assert name in agents.__all__, name
        assert getattr(agents, name).__module__ == "socialpoint.agents.conditions"
    assert str(agents.present()) == "Someone present" and agents.attending().kind == "attending"
