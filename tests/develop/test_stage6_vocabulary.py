"""Stage 5 with a nonsense vocabulary (slow): words that mean nothing to anyone but the
caregiver are learnt as the default ones are — nothing in the robot knows a word."""

from __future__ import annotations

from pathlib import Path

import pytest

from socialpoint.develop import DevelopConfig, develop_one
from socialpoint.vocabulary import load_vocabulary

pytestmark = pytest.mark.slow

NONSENSE = Path(__file__).parents[2] / "examples" / "vocabularies" / "nonsense.toml"


def test_a_nonsense_vocabulary_is_learnt_the_same_way():
    vocabulary = load_vocabulary(NONSENSE)
    cfg = DevelopConfig(seed=72, steps=4500, stages=5, eval_trials=20, cylinders=1, discs=1,
                        vocabulary=vocabulary)
    out = develop_one(cfg)
    assert [n for n, _ in out.training.lifts][-1] == "words"
    words = {c.condition.args[0] for s in out.agent.memory for c in s.post
             if c.condition.kind == "heard"}
    assert words and words <= set(vocabulary.tokens) - {"ball", "block", "give"}
    assert {vocabulary.word(k) for k in ("ball", "block", "cylinder", "disc")} <= words
    assert out.metrics["word_comprehension"] >= 0.6 > out.metrics["chance_level"] + 0.15
