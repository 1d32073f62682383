"""Stages 5 and 6 with a nonsense vocabulary (slow): words that mean nothing to anyone but
the caregiver are learnt as the default ones are — the robot comes to point at the kind a
word names, and once its voice lifts, to say the request word with its points because
the caregiver answers those better. Nothing in the robot knows a word."""

from __future__ import annotations

from pathlib import Path

import pytest

from socialpoint.agents.agent_file import restore_agent
from socialpoint.develop import DevelopConfig, develop_one, evaluate
from socialpoint.develop.run import stage3_requester
from socialpoint.vocabulary import load_vocabulary

pytestmark = pytest.mark.slow

NONSENSE = Path(__file__).parents[2] / "examples" / "vocabularies" / "nonsense.toml"
VOCABULARY = load_vocabulary(NONSENSE)
#: Stage 6 from step ~3,100-4,100 on the seeds measured (docs/stages.md).
CFG = DevelopConfig(seed=72, steps=8000, stages=6, eval_trials=20, cylinders=1, discs=1,
                    vocabulary=VOCABULARY)


@pytest.fixture(scope="module")
def outcome():
    return develop_one(CFG)


def test_the_voice_lifts_after_words_once_stage_5_plateaus(outcome):
    lifts = dict(outcome.training.lifts)
    assert list(lifts) == ["vision", "objects", "others", "words", "voice"]
    window = CFG.agent.staging.plateau_window
    assert (lifts["voice"] - lifts["words"]) % window == 0
    assert lifts["voice"] - lifts["words"] >= 2 * window


def test_a_nonsense_vocabulary_is_heard_and_understood(outcome):
    words = {c.condition.args[0] for s in outcome.agent.memory for c in s.post
             if c.condition.kind == "heard"}
    assert words and words <= set(VOCABULARY.tokens) - {"ball", "block", "give"}
    assert {VOCABULARY.word(k) for k in ("ball", "block", "cylinder", "disc")} <= words
    m = outcome.metrics
    assert m["word_comprehension"] >= 0.6 > m["chance_level"] + 0.15


def test_it_asks_with_the_nonsense_request_word_when_it_points(outcome):
    m = outcome.metrics
    assert m["asking_trials"] >= 10 and m["asks_when_pointing"] >= 0.8
    voice = outcome.agent.voice
    assert sorted(voice.lexicon) == sorted(VOCABULARY.tokens[1:])
    request = (VOCABULARY.word("request"),)
    assert voice.best("raised", reliability=CFG.agent.word_reliability) == request
    # the earlier stages' measures are taken in the same run
    assert m["pointing_rate_far"] >= 0.8 and m["reach_accuracy"] >= 0.95


def test_a_saved_stage_6_robot_asks_as_it_did(outcome):
    saved = restore_agent(outcome.agent_document)
    assert saved.policy.voice.to_dict() == outcome.agent.voice.to_dict()
    # as develop evaluated it: with its stage-3 self as the robot requester
    again = evaluate(saved.policy, CFG, stages=6, requester=stage3_requester(outcome.training))
    assert again == {k: outcome.metrics[k] for k in again}      # every frozen measure
