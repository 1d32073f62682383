"""The robot's voice (stage 6): a lexicon of heard words, babbling in play, and in task mode
the word whose outcomes reliably beat everything else it said."""

from __future__ import annotations

import numpy as np
import pytest

from socialpoint.agents.voice import Voice


def _voice(outcomes: dict[tuple[str, ...], list[float]], context: str = "raised") -> Voice:
    v = Voice()
    v.hear(["ball", "give"])
    for words, values in outcomes.items():
        for x in values:
            v.record(context, words, x)
    return v


def test_the_lexicon_keeps_the_order_words_were_first_heard():
    v = Voice()
    v.hear(["give"])
    v.hear(["ball", "give"])
    assert v.lexicon == ["give", "ball"]
    assert v.utterances() == [(), ("give",), ("ball",)]


def test_play_babbles_every_utterance_it_can_say():
    v = _voice({})
    rng = np.random.default_rng(0)
    said = {v.babble(rng) for _ in range(200)}
    assert said == {(), ("ball",), ("give",)}


def test_task_mode_says_the_word_that_reliably_brings_more():
    answered, ignored = [0.9] * 18 + [0.3] * 2, [0.9] * 6 + [0.3] * 14
    v = _voice({(): ignored, ("give",): answered, ("ball",): ignored})
    assert v.reliability("raised", ("give",)) > 3
    assert v.best("raised", reliability=3.0) == ("give",)
    # ... only where it brought more: another context keeps silence
    assert v.best("table", reliability=3.0) == ()


def test_words_that_bring_what_silence_brings_are_not_said():
    same = [0.9] * 6 + [0.3] * 14
    v = _voice({(): same, ("give",): list(reversed(same)), ("ball",): same[:10] + same[:10]})
    assert v.best("raised", reliability=3.0) == ()


def test_a_lucky_few_outcomes_are_not_relied_on():
    v = _voice({(): [0.3, 0.9, 0.3], ("give",): [0.9, 0.9]})
    assert 0 < v.reliability("raised", ("give",)) < 3.0
    assert v.best("raised", reliability=3.0) == ()
    assert v.best("raised", reliability=1.0) == ("give",)
    # one outcome alone says nothing, even with no reliability asked for
    once = _voice({(): [0.3, 0.9], ("give",): [0.9]})
    assert once.reliability("raised", ("give",)) == 0.0
    assert once.best("raised", reliability=0.0) == ()


def test_the_voice_survives_saving():
    v = _voice({(): [0.3, 0.9, 0.3], ("give",): [0.9, 0.9, 0.8]})
    w = Voice.from_dict(v.to_dict())
    assert w.to_dict() == v.to_dict() and w.lexicon == ["ball", "give"]
    assert w.outcome("raised", ("give",)) == v.outcome("raised", ("give",))
    assert w.reliability("raised", ("give",)) == v.reliability("raised", ("give",)) > 0
    assert w.best("raised", reliability=1.0) == v.best("raised", reliability=1.0) == ("give",)


@pytest.mark.parametrize("change, needle", [
    (lambda d: d["outcomes"].append(["raised", ["dax"], 1, 0.5, 0.25]), "not something it says"),
    (lambda d: d["outcomes"].append(["raised", ["give", "ball"], 1, 0.5, 0.25]),
     "not something it says"),
    (lambda d: d["outcomes"].append(["up", ["give"], 1, 0.5, 0.25]), "is not one of"),
    (lambda d: d["outcomes"].append([1, ["give"], 1, 0.5, 0.25]), "is not one of"),
    (lambda d: d["outcomes"].append(["alone raised", ["give"], 1, 0.5, 0.25]),
     "not something it says"),
    (lambda d: d["outcomes"].append(["table", [], 0, 0.5, 0.25]), "not a positive integer"),
    (lambda d: d["outcomes"].append(["table", [], 1, float("nan"), 0.25]), "finite"),
    (lambda d: d["outcomes"].append(["table", [], 2, 1.0, -5.0]), "squares"),
    (lambda d: d["outcomes"].append(list(d["outcomes"][0])), "repeats an earlier"),
    (lambda d: d.update(lexicon=["give", "give"]), "repeats a word"),
    (lambda d: d.update(lexicon="ab"), "must be a list"),
    (lambda d: d.pop("lexicon"), "must hold"),
])
def test_a_damaged_voice_is_refused_by_name(change, needle):
    d = _voice({(): [0.3]}).to_dict()
    change(d)
    with pytest.raises(ValueError, match=needle):
        Voice.from_dict(d)


def test_an_outcome_must_be_finite_in_a_plane_and_of_something_it_can_say():
    with pytest.raises(ValueError, match="finite"):
        Voice().record("raised", (), float("inf"))
    with pytest.raises(ValueError, match="context"):
        Voice().record(None, (), 1.0)
    with pytest.raises(ValueError, match="dax"):
        Voice().record("raised", ("dax",), 1.0)


def test_a_word_is_judged_against_everything_else_said_not_a_lucky_silence():
    """Other words bring what silence brings (nobody heeds them): a silence that was lucky
    a few times does not hide a word that beats all the rest (seed 1802's case)."""
    v = _voice({(): [0.9] * 5 + [0.0] * 5, ("ball",): [0.9] * 8 + [0.0] * 32,
                ("give",): [0.9] * 24 + [0.0] * 16})
    assert v.reliability("raised", ("give",), against=("raised", ())) < 3.0
    assert v.reliability("raised", ("give",)) > 3.0
    assert v.best("raised", reliability=3.0) == ("give",)
    assert v.reliability("raised", ("ball",)) < 0
