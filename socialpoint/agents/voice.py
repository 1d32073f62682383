"""The robot's voice: what it says with its target actions, learnt from how others respond
(paper §I.A.6, stage 6: "supplementary one-word speech with pointing").

Once the "voice" constraint lifts, every target action the robot makes carries an
utterance: silence, or one word it has heard others say since then (its *lexicon*, in the
order first heard; it knows no meanings, only the words). In play it babbles: a word drawn
at random from its lexicon, or silence. It remembers what each utterance brought, as the
outcome of an utterance schema {the plane of its reach} -> say(words) -> what followed,
valued by its own values (``DevelopmentalAgent``): the reward of the step plus, discounted,
what the object it acted on is worth at the next look *if it moved* — the action's
post-condition; an object that stayed where it was brings nothing new (a gesture answered
by a fetch leaves the object in its reach, worth a touch; one ignored leaves it where it
was, worth 0 here). The outcomes are pooled over
every place (``$x`` over places) within a motor plane of the reach (the table plane or the
raised one, from its own joints), so that what a word does for reaching on the table is
not mixed with what it does for reaching beyond it.

In task mode it says the word whose outcomes are best, but only where they beat those of
everything else it said there (silence and its other words together) by at least
``reliability`` standard errors (a z over the two means, their spread pooled as if the word
changed nothing): words that bring nothing more than the rest, as when nobody heeds them,
are not said on whatever their noise favours.

Stage 7 (two-word sentences, §I.A.7: "the learnt speech can be combined ... replacing the
pointing behaviour"): once "sentences" lift the robot may also keep its arm still and say
a sentence about an object it sees — the word it asks with (its best word for raised
reaches) and its own name for the object (the word its reaches for that kind brought most
reliably, stage 5: ``DevelopmentalAgent.name_of``). What sentences brought is pooled as
"<word> $x" over every object and place, by the plane the robot would reach the object in
(:data:`ALONE`), and in task mode it speaks where that beats a reach said with its best word
by ``reliability`` standard errors.

Nothing here knows what a word means, what pointing is or who answers: only which of its
own utterances went with better outcomes.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["ALONE", "CONTEXTS", "NAME", "Utterance", "Voice"]

#: What a robot says with one action: its words, in order (``()``: silence).
Utterance = tuple[str, ...]
#: Where an utterance is said: with a reach on the table plane or the raised plane of the
#: robot's motor space (stage 6), or alone — the arm kept still — about an object it would
#: reach for on that plane (stage 7).
CONTEXTS: tuple[str, ...] = ("table", "raised", "alone table", "alone raised")
#: The contexts of utterances said alone.
ALONE: dict[str, str] = {"table": "alone table", "raised": "alone raised"}
#: The variable of a two-word sentence: "<word> $x" says a word, then the robot's own name
#: for the object it is about (``$x`` over objects, as over places).
NAME = "$x"


@dataclass
class _Outcomes:
    """Running sums of what one utterance brought in one context."""

    n: int = 0
    total: float = 0.0
    squares: float = 0.0

    def add(self, value: float) -> None:
        self.n += 1
        self.total += value
        self.squares += value * value

    @property
    def mean(self) -> float:
        return self.total / self.n if self.n else 0.0

    @property
    def variance(self) -> float:
        """Sample variance (0 with fewer than two outcomes)."""
        if self.n < 2:
            return 0.0
        return max(self.squares - self.total * self.total / self.n, 0.0) / (self.n - 1)


def _known(context: str | None) -> None:
    """Refuse a context it never records in (a misspelt one would read as never said)."""
    if context is not None and context not in CONTEXTS:
        raise ValueError(f"an utterance's context must be one of {CONTEXTS} (or None), "
                         f"got {context!r}")


@dataclass
class Voice:
    """The robot's lexicon and what each utterance brought, by context (:data:`CONTEXTS`).

    Attributes:
        lexicon: Words heard since the voice lifted, in the order first heard.
    """

    lexicon: list[str] = field(default_factory=list)
    _outcomes: dict[tuple[str, Utterance], _Outcomes] = field(default_factory=dict)

    @property
    def empty(self) -> bool:
        """Nothing heard and nothing said yet."""
        return not self.lexicon and not self._outcomes

    def hear(self, words: Iterable[str]) -> None:
        """Add the words heard to the lexicon (the new ones, in the order given: a set of
        them should come sorted)."""
        if isinstance(words, str | bytes):
            raise ValueError(f"hear takes the words heard, not one string: got {words!r}")
        for w in words:
            if not isinstance(w, str) or not w:
                raise ValueError(f"a heard word must be a non-empty string, got {w!r}")
            if w not in self.lexicon:
                self.lexicon.append(w)

    def utterances(self) -> list[Utterance]:
        """What it can say: silence, then each word of its lexicon (one-word speech)."""
        return [(), *((w,) for w in self.lexicon)]

    def babble(self, rng: np.random.Generator) -> Utterance:
        """An utterance drawn at random (play): silence or one of its words."""
        options = self.utterances()
        return options[int(rng.integers(len(options)))]

    def sentences(self) -> list[Utterance]:
        """What it can say alone: a word of its lexicon, then its name for the object."""
        return [(w, NAME) for w in self.lexicon]

    def can_say(self, context: str, utterance: Utterance) -> bool:
        """Whether ``utterance`` is something it says in ``context``: with a reach, silence
        or one word of its lexicon; alone, a word and the object's name."""
        options = self.sentences() if context in ALONE.values() else self.utterances()
        return tuple(utterance) in options

    def record(self, context: str, utterance: Utterance, value: float) -> None:
        """What saying ``utterance`` in ``context`` brought (its value)."""
        if context not in CONTEXTS:
            raise ValueError(f"an utterance's context must be one of {CONTEXTS}, got {context!r}")
        if not self.can_say(context, utterance):
            raise ValueError(f"{tuple(utterance)!r} is not something it says in {context!r} "
                             f"(its lexicon: {self.lexicon})")
        if not math.isfinite(value):
            raise ValueError(f"an utterance's outcome must be finite, got {value!r}")
        self._outcomes.setdefault((context, tuple(utterance)), _Outcomes()).add(float(value))

    def outcome(self, context: str | None, utterance: Utterance) -> tuple[float, int]:
        """(mean value, times said) of ``utterance`` in ``context``."""
        _known(context)
        o = self._outcomes.get((context, tuple(utterance)))
        return (0.0, 0) if o is None else (o.mean, o.n)

    def reliability(self, context: str | None, utterance: Utterance, *,
                    against: tuple[str | None, Utterance] | None = None) -> float:
        """How many standard errors the outcomes of ``utterance`` in ``context`` lie above
        those of everything else it said there (or of ``against``, one other utterance): a
        z over the two means, their spread estimated from both sets together, as if saying
        it changed nothing (the null the test is against, as a two-proportion z pools its
        proportions); 0 with fewer than two outcomes of either, or no spread."""
        _known(context)
        said = self._outcomes.get((context, tuple(utterance)))
        if against is not None:
            other = self._outcomes.get(against)
        else:
            other = _Outcomes()
            for (c, u), o in self._outcomes.items():
                if c == context and u != tuple(utterance):
                    other = _Outcomes(other.n + o.n, other.total + o.total,
                                      other.squares + o.squares)
        if said is None or other is None or said.n < 2 or other.n < 2:
            return 0.0
        both = _Outcomes(said.n + other.n, said.total + other.total, said.squares + other.squares)
        se = math.sqrt(both.variance * (1.0 / said.n + 1.0 / other.n))
        if se <= 0:
            return 0.0
        return (said.mean - other.mean) / se

    def best(self, context: str | None, *, reliability: float) -> Utterance:
        """What to say in task mode: the word whose outcomes in ``context`` are best among
        those that beat everything else said there by at least ``reliability`` standard
        errors (and by more than none), else silence."""
        _known(context)
        best: Utterance = ()
        best_mean = -math.inf
        for u in self.utterances()[1:]:
            mean, _ = self.outcome(context, u)
            z = self.reliability(context, u)
            if z > 0 and z >= reliability and mean > best_mean:
                best, best_mean = u, mean
        return best

    # -- saving -------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready state."""
        return {"lexicon": list(self.lexicon),
                "outcomes": [[c, list(u), o.n, o.total, o.squares]
                             for (c, u), o in self._outcomes.items()]}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Voice:
        """Inverse of :meth:`to_dict`.

        Raises:
            ValueError: A damaged entry (the message names it).
        """
        if not isinstance(data, Mapping) or set(data) != {"lexicon", "outcomes"}:
            raise ValueError(f"voice must hold lexicon and outcomes, got {data!r}")
        lexicon = data["lexicon"]
        if not isinstance(lexicon, list):
            raise ValueError(f"voice lexicon must be a list of words, got {lexicon!r}")
        voice = cls()
        voice.hear(lexicon)
        if voice.lexicon != lexicon:
            raise ValueError(f"voice lexicon {lexicon!r} repeats a word")
        if not isinstance(data["outcomes"], list):
            raise ValueError(f"voice outcomes must be a list, got {data['outcomes']!r}")
        for entry in data["outcomes"]:
            if not isinstance(entry, list | tuple) or len(entry) != 5:
                raise ValueError(f"voice outcome {entry!r} is not [context, words, n, total, "
                                 "squares]")
            context, words, n, total, squares = entry
            if not isinstance(context, str) or context not in CONTEXTS:
                raise ValueError(f"voice outcome context {context!r} is not one of {CONTEXTS}")
            if not isinstance(words, list) or not voice.can_say(context, tuple(words)):
                raise ValueError(f"voice outcome words {words!r} are not something it says "
                                 f"in {context!r}")
            if isinstance(n, bool) or not isinstance(n, int) or n < 1:
                raise ValueError(f"voice outcome count {n!r} is not a positive integer")
            for name, x in (("total", total), ("squares", squares)):
                if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
                    raise ValueError(f"voice outcome {name} {x!r} is not a finite number")
            if squares < total * total / n - 1e-9 * max(1.0, abs(squares)):
                raise ValueError(f"voice outcome {entry!r}: its squares are less than its "
                                 "total allows")
            key = (context, tuple(words))
            if key in voice._outcomes:
                raise ValueError(f"voice outcome {entry!r} repeats an earlier one")
            voice._outcomes[key] = _Outcomes(int(n), float(total), float(squares))
        return voice
