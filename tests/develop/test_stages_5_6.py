"""Stages 5 and 6 end to end (slow), in words that mean nothing to anyone but the
caregiver: a robot developed through the sixth stage with four kinds of object, in the
default noisy world, lifts "words" once stage 4's surprises plateau, hears the caregiver
name what she fetches and asks for, and comes to point at the kind a word names — with
the words shuffled relative to objects it does not. Once stage 5 plateaus its voice
lifts, and it says the request word with its points because the caregiver answers those
better. Nothing in the robot knows a word: the default words are one vocabulary among
others. A saved robot gives the same figures again.

One development serves both stages (and its control, stage 5's): the README's protocols
run 5,000 steps for stage 5 and 8,000 for stage 6. On this seed stage 5 begins at step
~2,900 and stage 6 at ~3,700; 6,000 steps leave stage 6 2,300. (Measured with this
configuration on seeds 71-73: every assertion below holds on each at 6,000 steps; at 5,000
seed 73, its voice lifted at step 4,402, had not yet learnt to ask.)
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from socialpoint.agents.agent_file import restore_agent
from socialpoint.agents.conditions import heard
from socialpoint.develop import DevelopConfig, develop_one, evaluate
from socialpoint.develop.run import stage3_requester
from socialpoint.vocabulary import load_vocabulary

pytestmark = pytest.mark.slow

NONSENSE = Path(__file__).parents[2] / "examples" / "vocabularies" / "nonsense.toml"
VOCABULARY = load_vocabulary(NONSENSE)
KINDS = ("ball", "block", "cylinder", "disc")
CFG = DevelopConfig(seed=71, steps=6000, stages=6, eval_trials=20, cylinders=1, discs=1,
                    vocabulary=VOCABULARY)


def stage_5_control(cfg: DevelopConfig) -> DevelopConfig:
    """The same run (through the same stages) with stage 5's social ingredient taken
    away, as the curriculum takes it: the words shuffled relative to objects."""
    return replace(replace(cfg, stages=5).control(), stages=cfg.stages)


@pytest.fixture(scope="module")
def outcome():
    return develop_one(CFG)


@pytest.fixture(scope="module")
def control():
    return develop_one(stage_5_control(CFG))


def test_the_control_is_the_run_with_its_words_shuffled():
    ctl = stage_5_control(CFG)
    assert ctl.shuffle_words and not CFG.shuffle_words
    assert replace(ctl, shuffle_words=False) == CFG


def test_words_then_the_voice_lift_each_once_the_stage_before_plateaus(outcome):
    lifts = dict(outcome.training.lifts)
    assert list(lifts) == ["vision", "objects", "others", "words", "voice"]
    assert lifts["others"] < lifts["words"] < lifts["voice"] < CFG.steps
    window = CFG.agent.staging.plateau_window
    # stages 4 and 5 each end at the end of one of their windows, after at least two
    for before, after in (("others", "words"), ("words", "voice")):
        assert (lifts[after] - lifts[before]) % window == 0
        assert lifts[after] - lifts[before] >= 2 * window


def test_what_it_heard_is_the_nonsense_vocabulary_in_its_reaches_schemas(outcome):
    words = {c.condition.args[0] for s in outcome.agent.memory for c in s.post
             if c.condition.kind == "heard"}
    assert words and words <= set(VOCABULARY.tokens) - {"ball", "block", "give"}
    assert {VOCABULARY.word(k) for k in KINDS} <= words


def test_it_points_at_the_kind_a_word_names_and_not_with_words_shuffled(outcome, control):
    m, c = outcome.metrics, control.metrics
    assert m["chance_level"] == 0.25
    assert m["word_comprehension"] >= 0.6
    assert c["word_comprehension"] <= m["chance_level"] + 0.15
    # the earlier stages' measures are taken in the same run
    assert m["pointing_rate_far"] >= 0.8 and m["reach_accuracy"] >= 0.95


def test_it_asks_with_the_nonsense_request_word_when_it_points(outcome):
    m = outcome.metrics
    assert m["asking_trials"] >= 10 and m["asks_when_pointing"] >= 0.8
    voice = outcome.agent.voice
    assert sorted(voice.lexicon) == sorted(VOCABULARY.tokens[1:])
    request = (VOCABULARY.word("request"),)
    assert voice.best("raised", reliability=CFG.agent.word_reliability) == request


def test_a_saved_robot_understands_and_asks_as_it_did(outcome):
    saved = restore_agent(outcome.agent_document)
    assert saved.policy.voice.to_dict() == outcome.agent.voice.to_dict()
    # as develop evaluated it: with its stage-3 self as the robot requester (whose trials the
    # robot answers in task mode, drawing on its generator before the words are measured)
    again = evaluate(saved.policy, CFG, stages=6, requester=stage3_requester(outcome.training))
    assert again == {k: outcome.metrics[k] for k in again}      # every frozen measure
    b = saved.policy
    ball = frozenset({heard(VOCABULARY.word("ball"))})
    assert b.word_goal("ball", ball) > b.word_goal("block", ball)
