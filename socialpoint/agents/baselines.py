"""Baseline policies for comparison with the developmental agent.

* :class:`RandomBabbler` — a uniformly random motor field every step, no learning.
* :class:`ReachingLearner` — learns where its own finger appears for every motor field
  (by babbling) and how often reaching for an object seen in each image cell pays off
  (touch); reaches for the object whose cell pays best. No social scaffolding: its
  values are one-step (no chaining through what a caregiver does), so a helper's fetch
  never makes a failed reach worth repeating.

Both follow :class:`socialpoint.agents.policy.Policy`; neither has LCAS constraints
(objects are on the table from the first step).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from socialpoint.agents.rng_state import generator_from_state, generator_state
from socialpoint.contract import KINDS, OBJECT_KINDS, OWNERS
from socialpoint.validation import MAX_STEPS, integer, parts_problem

_EFFECTOR = 1 + KINDS.index("effector")
_SELF = 1 + OWNERS.index("self")
_OBJECT_KINDS = {1 + KINDS.index(k) for k in OBJECT_KINDS}


def _check_params(cls: type, params: Mapping[str, Any], what: str) -> dict[str, Any]:
    known = {f.name for f in fields(cls)}
    unknown = sorted(set(params) - known)
    if unknown:
        raise ValueError(f"unknown {what} parameter {unknown[0]!r}"
                         + (f"; known: {', '.join(sorted(known))}" if known else "; it takes none"))
    return dict(params)


@dataclass
class BabblerState:
    """Episode state of the babbler: steps taken in this episode."""

    t: int = 0


@dataclass(frozen=True, kw_only=True)
class BabblerConfig:
    """The random babbler takes no parameters."""


class RandomBabbler:
    """A uniformly random motor field every step (never learns, never stays).

    Args:
        n_motor_fields: Motor fields of the arm.
        utterance_slots: Token slots of the action (always silent).
        rng: Its random generator.
    """

    def __init__(self, *, n_motor_fields: int, utterance_slots: int, rng: np.random.Generator) -> None:
        self.n_motor_fields = n_motor_fields
        self.utterance_slots = utterance_slots
        self.rng = rng
        self.steps = 0

    def initial_state(self) -> BabblerState:
        """A new episode."""
        return BabblerState()

    def step(self, observation: Mapping[str, np.ndarray], reward: float, state: BabblerState, *,
             learn: bool = True, mode: str = "play") -> tuple[np.ndarray, BabblerState]:
        """A random motor field."""
        if mode not in ("play", "task"):
            raise ValueError(f"mode must be 'play' or 'task', got {mode!r}")
        action = np.zeros(1 + self.utterance_slots, dtype=np.int64)
        action[0] = int(self.rng.integers(self.n_motor_fields))
        if learn:
            self.steps += 1
        return action, BabblerState(state.t + 1)

    def observe_outcome(self, observation: Mapping[str, np.ndarray], reward: float,
                        state: BabblerState) -> None:
        """Nothing to learn."""

    def tally(self, state: BabblerState) -> dict[str, Any]:
        """Per-step counts (it keeps no schemas)."""
        return {"stage": 1, "schemas": 0, "visual_fields": 0, "choice": "motor"}

    def summary(self) -> dict[str, Any]:
        """Final counts."""
        return {"stage": 1, "steps": self.steps}

    def state_dict(self) -> dict[str, Any]:
        """Its generator and step count (for agent files)."""
        return {"steps": self.steps, "rng": generator_state(self.rng)}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`state_dict`.

        Raises:
            ValueError: A part it does not have, or one missing or damaged (named).
        """
        _check_parts(state, ("steps", "rng"), "a random babbler's state")
        steps = integer("steps", state["steps"], lo=0, hi=MAX_STEPS)
        self.rng = generator_from_state(state["rng"])
        self.steps = steps


def make_random_babbler(*, context: Any, rng: np.random.Generator,
                        params: Mapping[str, Any]) -> RandomBabbler:
    """Registry factory of :class:`RandomBabbler`."""
    BabblerConfig(**_check_params(BabblerConfig, params, "random-babbler"))
    return RandomBabbler(n_motor_fields=context.n_motor_fields,
                         utterance_slots=context.utterance_slots, rng=rng)


@dataclass(frozen=True, kw_only=True)
class ReachingConfig:
    """Parameters of :class:`ReachingLearner`.

    Attributes:
        grid: Image cells across (the rows follow the aspect ratio).
        epsilon: Probability of babbling instead of reaching, in play.
        threshold: Reach only for objects in cells whose touch rate is at least this.
        prior: Optimistic touch rate of an untried cell (one pseudo-trial).
    """

    grid: int = 16
    epsilon: float = 0.1
    threshold: float = 0.2
    prior: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.grid, int) or isinstance(self.grid, bool) or not 1 <= self.grid <= 64:
            raise ValueError(f"reaching-learner parameter 'grid' must be an integer in [1, 64], "
                             f"got {self.grid!r}")
        for name in ("epsilon", "threshold", "prior"):
            v = getattr(self, name)
            if not isinstance(v, int | float) or isinstance(v, bool) or not 0 <= v <= 1:
                raise ValueError(f"reaching-learner parameter {name!r} must be in [0, 1], got {v!r}")


@dataclass
class ReachState:
    """Episode state: the motor field last sent and the cell it reached for (or -1)."""

    motor: int | None = None
    cell: int = -1


class ReachingLearner:
    """One-step reaching by a learnt motor -> finger-pixel map (see the module docstring).

    Args:
        n_motor_fields: Motor fields of the arm.
        image_size: (width, height) of its camera image.
        utterance_slots: Token slots of the action (always silent).
        rng: Its random generator.
        config: Its parameters.
    """

    def __init__(self, *, n_motor_fields: int, image_size: tuple[int, int], utterance_slots: int,
                 rng: np.random.Generator, config: ReachingConfig | None = None) -> None:
        self.cfg = config or ReachingConfig()
        self.n_motor_fields = n_motor_fields
        self.utterance_slots = utterance_slots
        self.rng = rng
        w, h = image_size
        self.cols = self.cfg.grid
        self.rows = max(1, round(self.cfg.grid * h / w))
        self.cell_size = (w / self.cols, h / self.rows)
        self.eff_sum = np.zeros((n_motor_fields, 2))
        self.eff_n = np.zeros(n_motor_fields, dtype=np.int64)
        self.touch_sum = np.zeros(self.cols * self.rows)
        self.reach_n = np.zeros(self.cols * self.rows, dtype=np.int64)
        self.steps = 0

    def initial_state(self) -> ReachState:
        """A new episode."""
        return ReachState()

    # -- perception ---------------------------------------------------------------------

    @staticmethod
    def _detections(observation: Mapping[str, np.ndarray]) -> tuple[np.ndarray | None, list[np.ndarray]]:
        mask = np.asarray(observation["det_mask"], dtype=bool)
        kind = np.asarray(observation["det_kind"])
        owner = np.asarray(observation["det_owner"])
        uv = np.asarray(observation["det_uv"], dtype=np.float64)
        finger = None
        objects = []
        for i in np.flatnonzero(mask):
            if kind[i] == _EFFECTOR and owner[i] == _SELF:
                finger = uv[i]
            elif kind[i] in _OBJECT_KINDS:
                objects.append(uv[i])
        return finger, objects

    def _cell(self, uv: np.ndarray) -> int:
        c = min(self.cols - 1, max(0, int(uv[0] // self.cell_size[0])))
        r = min(self.rows - 1, max(0, int(uv[1] // self.cell_size[1])))
        return r * self.cols + c

    def cell_value(self, cell: int) -> float:
        """Touch rate of reaching into ``cell`` (with the optimistic prior)."""
        return float((self.touch_sum[cell] + self.cfg.prior) / (self.reach_n[cell] + 1))

    # -- the protocol -------------------------------------------------------------------

    def _learn(self, observation: Mapping[str, np.ndarray], reward: float, state: ReachState) -> None:
        if state.motor is None:
            return
        finger, _ = self._detections(observation)
        if finger is not None:
            self.eff_sum[state.motor] += finger
            self.eff_n[state.motor] += 1
        if state.cell >= 0:
            self.reach_n[state.cell] += 1
            self.touch_sum[state.cell] += float(reward > 0)

    def _reach(self, uv: np.ndarray) -> int | None:
        known = np.flatnonzero(self.eff_n)
        if len(known) == 0:
            return None
        centres = self.eff_sum[known] / self.eff_n[known, None]
        return int(known[int(np.argmin(np.sum((centres - uv) ** 2, axis=1)))])

    def step(self, observation: Mapping[str, np.ndarray], reward: float, state: ReachState, *,
             learn: bool = True, mode: str = "play") -> tuple[np.ndarray, ReachState]:
        """Learn from the previous reach, then reach for the best-paying object or babble."""
        if mode not in ("play", "task"):
            raise ValueError(f"mode must be 'play' or 'task', got {mode!r}")
        if learn:
            self._learn(observation, reward, state)
            self.steps += 1
        _, objects = self._detections(observation)
        best, best_v = None, -1.0
        for uv in objects:
            v = self.cell_value(self._cell(uv))
            if v > best_v:
                best, best_v = uv, v
        motor, cell = None, -1
        explore = mode == "play" and float(self.rng.random()) < self.cfg.epsilon
        if best is not None and best_v >= self.cfg.threshold and not explore:
            motor = self._reach(best)
            cell = self._cell(best) if motor is not None else -1
        if motor is None and mode == "play":
            untried = np.flatnonzero(self.eff_n == 0)
            pool = untried if len(untried) else np.arange(self.n_motor_fields)
            motor = int(pool[int(self.rng.integers(len(pool)))])
        action = np.zeros(1 + self.utterance_slots, dtype=np.int64)
        action[0] = self.n_motor_fields if motor is None else motor
        return action, ReachState(motor, cell)

    def observe_outcome(self, observation: Mapping[str, np.ndarray], reward: float,
                        state: ReachState) -> None:
        """Learn from the episode's last reach."""
        self._learn(observation, reward, state)

    def tally(self, state: ReachState) -> dict[str, Any]:
        """Per-step counts: ``schemas`` counts what it has learnt (mapped motor fields + tried cells)."""
        return {"stage": 1, "schemas": int(np.count_nonzero(self.eff_n) + np.count_nonzero(self.reach_n)),
                "visual_fields": int(np.count_nonzero(self.reach_n)),
                "choice": "stay" if state.motor is None else ("target" if state.cell >= 0 else "motor")}

    def summary(self) -> dict[str, Any]:
        """Final counts."""
        return {"stage": 1, "steps": self.steps, "motor_fields_mapped": int(np.count_nonzero(self.eff_n)),
                "cells_tried": int(np.count_nonzero(self.reach_n))}

    def object_value(self, observation: Mapping[str, np.ndarray]) -> float | None:
        """Mean touch rate of reaching into the cells of the objects it sees."""
        _, objects = self._detections(observation)
        if not objects:
            return None
        return float(np.mean([self.cell_value(self._cell(uv)) for uv in objects]))

    def state_dict(self) -> dict[str, Any]:
        """What it has learnt and its generator (for agent files)."""
        return {"steps": self.steps, "eff_sum": self.eff_sum.tolist(), "eff_n": self.eff_n.tolist(),
                "touch_sum": self.touch_sum.tolist(), "reach_n": self.reach_n.tolist(),
                "rng": generator_state(self.rng)}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`state_dict`."""
        arrays = {"eff_sum": (self.eff_sum.shape, np.float64), "eff_n": (self.eff_n.shape, np.int64),
                  "touch_sum": (self.touch_sum.shape, np.float64),
                  "reach_n": (self.reach_n.shape, np.int64)}
        _check_parts(state, ("steps", *arrays, "rng"), "a reaching learner's state")
        loaded = {}
        for name, (shape, dtype) in arrays.items():
            try:
                a = np.asarray(state[name], dtype=np.float64)
            except (TypeError, ValueError):
                raise ValueError(f"{name} must be an array of numbers, got {state[name]!r:.80}"
                                 ) from None
            if a.shape != shape:
                raise ValueError(f"{name} has shape {a.shape}, expected {shape}")
            if not np.all(np.isfinite(a)):
                raise ValueError(f"{name} holds a value that is not a finite number")
            if dtype is np.int64:
                if np.any(a < 0) or np.any(a != np.round(a)) or np.any(a > MAX_STEPS):
                    raise ValueError(f"{name} must hold counts (integers in [0, {MAX_STEPS:,}])")
                a = a.astype(np.int64)
            loaded[name] = a
        steps = integer("steps", state["steps"], lo=0, hi=MAX_STEPS)
        rng = generator_from_state(state["rng"])
        for name, a in loaded.items():
            setattr(self, name, a)
        self.steps = steps
        self.rng = rng


def make_reaching_learner(*, context: Any, rng: np.random.Generator,
                          params: Mapping[str, Any]) -> ReachingLearner:
    """Registry factory of :class:`ReachingLearner`."""
    cfg = ReachingConfig(**_check_params(ReachingConfig, params, "reaching-learner"))
    return ReachingLearner(n_motor_fields=context.n_motor_fields,
                           image_size=(context.image_width, context.image_height),
                           utterance_slots=context.utterance_slots, rng=rng, config=cfg)


def _check_parts(state: Any, parts: tuple[str, ...], what: str) -> None:
    """Every part of ``parts`` there, and nothing else (a :exc:`ValueError` naming it)."""
    if not isinstance(state, Mapping):
        raise ValueError(f"{what} must be an object, got {state!r:.80}")
    problem = parts_problem(state, parts, what)
    missing = [p for p in parts if p not in state]
    if problem or missing:
        raise ValueError(problem or f"{what} has no {missing[0]!r} (its parts: {', '.join(parts)})")
