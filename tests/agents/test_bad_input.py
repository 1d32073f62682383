"""Bad input to bindings and matches: clear errors naming what is wrong."""

from __future__ import annotations

import pytest

from socialpoint.agents import (
    Match,
    SchemaMemory,
    TargetAction,
    UnboundVariableError,
    UnknownVariableError,
    Var,
    effector,
    obj,
    touching,
)


@pytest.fixture
def general():
    m = SchemaMemory()
    for f in (3, 5, 9):
        m.record([obj("block", f)], TargetAction({effector(f)}), [obj("block", f), effector(f), touching()])
    return m.generalise()[0]


def test_grounding_a_general_schema_needs_exactly_its_variables(general):
    with pytest.raises(UnboundVariableError, match=r"\$x"):
        Match.of(general, {})
    with pytest.raises(UnknownVariableError, match=r"\$y"):
        Match.of(general, {"x": 4, "y": 2})
    with pytest.raises(TypeError, match="'four'"):
        Match.of(general, {"x": "four"})
    m = Match.of(general, {"x": 4})
    assert m.pre == {obj("block", 4)} and m.action == TargetAction({effector(4)})
    assert m.probability(touching()) == 1.0 and m.is_general


def test_lazily_grounded_match_equals_eager_one(general):
    lazy = Match(general, {"x": 6})
    eager = Match.of(general, {"x": 6})
    assert lazy == eager and hash(lazy) == hash(eager)
    assert lazy.pre == eager.pre and lazy.action == eager.action
    assert dict(lazy.post) == dict(eager.post)
    with pytest.raises(AttributeError, match="immutable"):
        lazy.schema = general  # type: ignore[misc]
    with pytest.raises(UnboundVariableError, match=r"\$x"):
        _ = Match(general, {}).pre


def test_unknown_variable_in_plan_goal_and_state():
    m = SchemaMemory()
    with pytest.raises(ValueError, match=r"\$q"):
        m.plan([obj("block", 1)], goal=[obj("block", Var("q"))])
    with pytest.raises(UnboundVariableError, match=r"\$q"):
        m.applicable([obj("block", Var("q"))])
    with pytest.raises(TypeError, match="single"):
        m.best_for_goal([], touching())
