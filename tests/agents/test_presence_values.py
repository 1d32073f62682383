"""A robot that sees who is there keeps its reaches apart by who is there, and learns whether
that matters from its own reaches (issue 15)."""

from __future__ import annotations

import numpy as np
import pytest

from socialpoint.agents.conditions import attending, obj, present
from socialpoint.agents.developmental import (
    DevelopmentalAgent,
    DevelopmentalConfig,
    split_key,
    subject_key,
)
from socialpoint.agents.staging import StagingConfig
from tests.agents.test_values import _place

ATTENDED = subject_key("block", frozenset({present(), attending()}))
ALONE = subject_key("block")


def _seeing_agent() -> DevelopmentalAgent:
    cfg = DevelopmentalConfig(staging=StagingConfig(see_presence=True))
    agent = DevelopmentalAgent(n_motor_fields=10, image_width=780, utterance_slots=2,
                               rng=np.random.default_rng(0), config=cfg)
    agent.staging.lifted = [("vision", 1), ("objects", 2)]
    return agent


def test_keys_carry_who_is_there_into_the_context():
    assert ALONE == "block" and ATTENDED == "block@attending+present"
    assert split_key(ATTENDED) == ("block", frozenset({present(), attending()}))
    agent = _seeing_agent()
    pre, _ = agent.reach_context(ATTENDED, 3)
    assert pre == {obj("block", 3), present(), attending()}
    assert agent.reach_context(ALONE, 3)[0] == {obj("block", 3)}
    assert "presence" not in agent.staging.constrained


#: Where the robot reached with her attending (rewarded: she fetched), around the place asked.
HELPED = {(300 + 30 * i, 300): [0.9] for i in range(-3, 4) if i}
#: Where it reached with nobody there, far from the place asked (beyond the neighbour radius).
ALONE_FAR = {(100 + 25 * i, 100): [0.0] for i in range(8)}
QUERY = (300, 300)


def test_a_place_unknown_with_nobody_there_is_worth_what_it_is_with_her_when_alone_was_never_seen():
    agent = _seeing_agent()
    _place(agent, HELPED, kind=ATTENDED)
    f = agent.memory.visual_fields.observe(*QUERY)
    # never reached with nobody there: who is there has made no difference yet
    assert agent.target_value(ALONE, f) == pytest.approx(agent.target_value(ATTENDED, f), abs=0.05)
    assert agent.target_value(ALONE, f) > DevelopmentalConfig().min_task_value


def test_once_reaching_alone_differs_it_counts_and_an_untried_place_alone_is_worth_little():
    agent = _seeing_agent()
    _place(agent, HELPED, kind=ATTENDED)
    _place(agent, ALONE_FAR, kind=ALONE)
    f = agent.memory.visual_fields.observe(*QUERY)
    assert agent.target_value(ATTENDED, f) > 0.8
    assert agent.target_value(ALONE, f) < DevelopmentalConfig().min_task_value


def test_when_reaching_alone_brought_the_same_who_is_there_does_not_count():
    agent = _seeing_agent()
    _place(agent, HELPED, kind=ATTENDED)
    _place(agent, {p: [0.9] for p in ALONE_FAR}, kind=ALONE)
    f = agent.memory.visual_fields.observe(*QUERY)
    assert agent.target_value(ALONE, f) == pytest.approx(agent.target_value(ATTENDED, f), abs=0.05)


def test_a_robot_that_does_not_see_presence_values_as_before():
    agent = DevelopmentalAgent(n_motor_fields=10, image_width=780, utterance_slots=2,
                               rng=np.random.default_rng(0))
    _place(agent, ALONE_FAR, kind=ALONE)
    f = agent.memory.visual_fields.observe(*QUERY)
    # no place near, no presence prior: the general schema's value (none yet: 0)
    assert agent.target_value(ALONE, f) == agent._general_value(ALONE, f)
