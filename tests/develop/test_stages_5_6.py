"""Stage 5 end to end (slow): a robot developed through the fifth stage with four kinds of
object, in the default noisy world, lifts "words" once stage 4's surprises plateau, hears
the caregiver name what she fetches and asks for, and comes to point at the kind a word
names; with the words shuffled relative to objects it does not. A saved robot gives the
same figures again."""

from __future__ import annotations

import pytest

from socialpoint.agents.agent_file import restore_agent
from socialpoint.agents.conditions import heard
from socialpoint.develop import DevelopConfig, develop_one, evaluate
from socialpoint.develop.run import stage3_requester

pytestmark = pytest.mark.slow

#: Stage 5 from step ~2,200-3,800 on the seeds measured (docs/stages.md): 5000 steps (the
#: README's protocol) leave it 1,200 steps at least.
CFG = DevelopConfig(seed=71, steps=5000, stages=5, eval_trials=20, cylinders=1, discs=1)


@pytest.fixture(scope="module")
def outcome():
    return develop_one(CFG)


@pytest.fixture(scope="module")
def control():
    return develop_one(CFG.control())


def test_words_lift_after_others_once_stage_4_plateaus(outcome):
    lifts = dict(outcome.training.lifts)
    assert list(lifts) == ["vision", "objects", "others", "words"]
    assert lifts["others"] < lifts["words"] < CFG.steps
    window = CFG.agent.staging.plateau_window
    # stage 4 ends at the end of one of its windows, after at least two
    assert (lifts["words"] - lifts["others"]) % window == 0
    assert lifts["words"] - lifts["others"] >= 2 * window


def test_what_it_heard_is_in_its_reaches_schemas(outcome):
    words = {c.condition.args[0] for s in outcome.agent.memory for c in s.post
             if c.condition.kind == "heard"}
    assert {"ball", "block", "cylinder", "disc"} <= words


def test_it_points_at_the_kind_a_word_names_and_not_with_words_shuffled(outcome, control):
    m, c = outcome.metrics, control.metrics
    assert m["chance_level"] == 0.25
    assert m["word_comprehension"] >= 0.6
    assert c["word_comprehension"] <= m["chance_level"] + 0.15
    # the earlier stages' measures are taken in the same run
    assert m["pointing_rate_far"] >= 0.8 and m["reach_accuracy"] >= 0.95


def test_a_saved_stage_5_robot_understands_as_it_did(outcome):
    saved = restore_agent(outcome.agent_document)
    # as develop evaluated it: with its stage-3 self as the robot requester (whose trials the
    # robot answers in task mode, drawing on its generator before the words are measured)
    again = evaluate(saved.policy, CFG, stages=5, requester=stage3_requester(outcome.training))
    assert again == {k: outcome.metrics[k] for k in again}      # every frozen measure
    b = saved.policy
    assert b.word_goal("ball", frozenset({heard("ball")})) > b.word_goal(
        "block", frozenset({heard("ball")}))
