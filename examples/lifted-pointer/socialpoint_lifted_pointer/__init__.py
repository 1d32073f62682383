"""An example socialpoint policy plug-in: hold random lifted poses (see README.md)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["LiftedPointer", "PointerState", "make"]


@dataclass(frozen=True)
class PointerState:
    """Episode state: the pose held and for how many more steps."""

    pose: int | None = None
    left: int = 0


class LiftedPointer:
    """Holds a random lifted pose for ``hold`` steps, then picks another.

    Args:
        n_motor_fields: Motor fields of the arm; the last ``lifted`` are the lifted poses.
        utterance_slots: Token slots of the action (always silent).
        rng: Its random generator.
        hold: Steps each pose is held.
        lifted: How many of the motor fields (the last ones) are lifted poses.
    """

    def __init__(self, *, n_motor_fields: int, utterance_slots: int, rng: np.random.Generator,
                 hold: int = 3, lifted: int = 76) -> None:
        if not isinstance(hold, int) or hold < 1:
            raise ValueError(f"lifted-pointer parameter 'hold' must be a positive integer, got {hold!r}")
        if not isinstance(lifted, int) or not 1 <= lifted <= n_motor_fields:
            raise ValueError(f"lifted-pointer parameter 'lifted' must be in [1, {n_motor_fields}], "
                             f"got {lifted!r}")
        self.first_lifted = n_motor_fields - lifted
        self.n_motor_fields = n_motor_fields
        self.utterance_slots = utterance_slots
        self.rng = rng
        self.hold = hold

    def initial_state(self) -> PointerState:
        """A new episode: no pose held."""
        return PointerState()

    def step(self, observation: Mapping[str, np.ndarray], reward: float, state: PointerState, *,
             learn: bool = True, mode: str = "play") -> tuple[np.ndarray, PointerState]:
        """Keep the pose, or pick a new lifted one."""
        if state.pose is None or state.left <= 0:
            state = PointerState(int(self.rng.integers(self.first_lifted, self.n_motor_fields)), self.hold)
        action = np.zeros(1 + self.utterance_slots, dtype=np.int64)
        action[0] = state.pose
        return action, PointerState(state.pose, state.left - 1)

    def observe_outcome(self, observation: Mapping[str, np.ndarray], reward: float,
                        state: PointerState) -> None:
        """Nothing to learn."""

    def tally(self, state: PointerState) -> dict[str, Any]:
        """Per-step counts for the timeline."""
        return {"stage": 1, "schemas": 0, "visual_fields": 0, "choice": "lifted"}


def make(*, context: Any, rng: np.random.Generator, params: Mapping[str, Any]) -> LiftedPointer:
    """The ``lifted-pointer`` factory (entry point of ``socialpoint.policies``)."""
    unknown = sorted(set(params) - {"hold", "lifted"})
    if unknown:
        raise ValueError(f"unknown lifted-pointer parameter {unknown[0]!r}; known: hold, lifted")
    return LiftedPointer(n_motor_fields=context.n_motor_fields, utterance_slots=context.utterance_slots,
                         rng=rng, **params)
