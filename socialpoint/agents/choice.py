"""What the developmental controller considers and remembers between steps: a
:class:`Choice` (an action with its value and excitement) and the memo its values are kept
in."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from socialpoint.agents.actions import Action
from socialpoint.agents.conditions import Condition

__all__ = ["Choice"]

_NO_PRE: frozenset[Condition] = frozenset()


class _Memo(dict):
    """A memo that holds for one version of what it was computed from: :meth:`fresh`
    empties it when the version has moved on."""

    def __init__(self) -> None:
        super().__init__()
        self.version: Any = None

    def fresh(self, version: Any) -> _Memo:
        if self.version != version:
            self.clear()
            self.version = version
        return self


@dataclass(frozen=True)
class Choice:
    """An action the controller considered.

    Attributes:
        kind: ``"motor"``, ``"target"``, ``"stay"`` or ``"speak"`` (stage 7: a sentence
            said with the arm kept still).
        motor: The motor field sent to the arm (None to stay).
        pre: Pre-conditions of the schema context.
        action: The schema action (MotorAction or TargetAction), None to stay.
        novel: Would recording it create a schema?
        value: Predicted (chained) reward.
        activations: Activations of the schema (0 if novel).
        excitement: novelty and reward, weighted.
        say: Token ids uttered with the action (the env's utterance slots); words are
            behind the "words" constraint, so nothing is said before that lifts.
        expected: For a chosen target action once objects are seen: the reward the robot
            expects from this very step (its schema's reward probability, or the prior of
            nearby places; unchained) — what a stage with objects saturates on.
        words: What it says with a target action once its voice lifts (stage 6: silence
            ``()`` or words it heard; ``say`` holds their token ids), or alone (kind
            ``"speak"``, stage 7: a word and ``$x``, its name for the object); None before.
        spoken_in: Where a sentence said alone is said (``agents.voice.ALONE``'s contexts).
    """

    kind: str
    motor: int | None
    pre: frozenset[Condition] = _NO_PRE
    action: Action = None
    novel: bool = False
    value: float = 0.0
    activations: int = 0
    excitement: float = 0.0
    say: tuple[int, ...] = ()
    expected: float | None = None
    words: tuple[str, ...] | None = None
    spoken_in: str | None = None
